imurt_add_test(NAME unit_ring SOURCES ring_test.cpp LIBS imurt::ring LABELS unit)
imurt_add_test(NAME unit_ring_stress SOURCES ring_stress_test.cpp LIBS imurt::ring LABELS unit threaded)
# Work-around until imurt_add_test passes multi-valued LABELS through gtest_discover_tests intact (it currently writes
# "LABELS unit threaded", i.e. only "unit", so the TSan pass (-L threaded) would not run these tests): a ctest include
# file, evaluated after the discovered tests, sets the full label list on every test of the target.
function(imurt_c_set_test_labels target)
  set(file ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${file} "foreach(t IN LISTS ${target}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARGN}\")\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${file})
endfunction()
imurt_c_set_test_labels(unit_ring_stress unit threaded)
