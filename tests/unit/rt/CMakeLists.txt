# The RT loop, its hot swap and real-time set-up (threads: run under TSan too).
imurt_add_test(NAME unit_rt SOURCES rt_loop_test.cpp LIBS imurt::rt imurt::corrector LABELS unit threaded)
# Proves that the loop allocates nothing after start-up: counts malloc/new in this binary (see the source).
imurt_add_test(NAME unit_rt_noalloc SOURCES rt_noalloc_test.cpp LIBS imurt::rt imurt::corrector LABELS unit threaded)
# Work-around until imurt_add_test passes multi-valued LABELS through gtest_discover_tests intact (it currently writes
# "LABELS unit threaded", i.e. only "unit", so the TSan pass (-L threaded) would not run these tests): a ctest include
# file, evaluated after the discovered tests, sets the full label list on every test of the target.
function(imurt_c_set_test_labels target)
  set(file ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${file} "foreach(t IN LISTS ${target}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARGN}\")\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${file})
endfunction()
imurt_c_set_test_labels(unit_rt unit threaded)
imurt_c_set_test_labels(unit_rt_noalloc unit threaded)
