imurt_add_test(NAME hil_driver SOURCES hil_driver_test.cpp LIBS imurt::pipeline LABELS hil threaded TIMEOUT 120)
target_compile_definitions(hil_driver PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(hil_driver imurt)
