imurt_add_test(NAME replay_driver SOURCES replay_test.cpp LIBS imurt::pipeline LABELS replay)
target_compile_definitions(replay_driver PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(replay_driver imurt)
