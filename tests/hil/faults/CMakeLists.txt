# The fault matrix and the soak on the simulator's pty (docs/reliability.md, "Fault matrix", "Soak").
# Not 'threaded' (the TSan pass): the matrix is ~2 min of real-time pacing in release, too long under TSan.
imurt_add_test(NAME hil_faults SOURCES fault_matrix_test.cpp LIBS imurt::pipeline LABELS hil TIMEOUT 150)
# The soak: 2 minutes (label soak: the release pass only, never under ASan), 1 hour (label slow, outside the default
# run: ctest --preset release -R SlowSoak).
imurt_add_test(NAME soak_faults SOURCES soak_test.cpp LIBS imurt::pipeline LABELS soak TIMEOUT 300)
imurt_add_test(NAME slow_soak SOURCES soak_test.cpp LIBS imurt::pipeline LABELS slow TIMEOUT 4500)
target_compile_definitions(soak_faults PRIVATE IMURT_SOAK_SECONDS=115 IMURT_SOAK_SUITE=Soak)
target_compile_definitions(slow_soak PRIVATE IMURT_SOAK_SECONDS=3590 IMURT_SOAK_SUITE=SlowSoak)
foreach(t hil_faults soak_faults slow_soak)
  target_compile_definitions(${t} PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
  add_dependencies(${t} imurt)
endforeach()
