# The fault matrix and the soak on the simulator's pty (docs/reliability.md, "Fault matrix", "Soak").
imurt_add_test(NAME hil_faults SOURCES fault_matrix_test.cpp LIBS imurt::pipeline LABELS hil threaded TIMEOUT 150)
# The soak: 2 minutes in the default run, 1 hour (label slow) outside it.
imurt_add_test(NAME hil_soak SOURCES soak_test.cpp LIBS imurt::pipeline LABELS hil threaded TIMEOUT 300)
imurt_add_test(NAME slow_soak SOURCES soak_test.cpp LIBS imurt::pipeline LABELS slow TIMEOUT 4500)
target_compile_definitions(hil_soak PRIVATE IMURT_SOAK_SECONDS=115)
target_compile_definitions(slow_soak PRIVATE IMURT_SOAK_SECONDS=3590)
foreach(t hil_faults hil_soak slow_soak)
  target_compile_definitions(${t} PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
  add_dependencies(${t} imurt)
endforeach()
