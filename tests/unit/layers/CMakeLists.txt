# The layer rules of docs/architecture.md, checked on the tree as it is (label unit):
#  - unit_layers: every include of every component is one it links, every link is included, names match folders, no
#    link cycle (tools/checks/check_layers.py over the configure's component list);
#  - unit_layers_checker_fails: the checker itself fails when a component includes what it does not link;
#  - unit_layers_cmake_assertion: a configure in which driver/session links calib/corrector stops with
#    "layer rule broken" (the CMake assertion of the top-level CMakeLists.txt).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(checker ${PROJECT_SOURCE_DIR}/tools/checks/check_layers.py)
set(listing ${PROJECT_BINARY_DIR}/imurt_components.txt)
add_test(NAME unit_layers COMMAND Python3::Interpreter ${checker} ${PROJECT_SOURCE_DIR} ${listing})
set_tests_properties(unit_layers PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION " 0 violation")
add_test(NAME unit_layers_checker_fails
         COMMAND sh -c "sed 's/^session|\\(.*\\)imurt::transport,/session|\\1/' '${listing}' > '${CMAKE_CURRENT_BINARY_DIR}/broken.txt' && exec '${Python3_EXECUTABLE}' '${checker}' '${PROJECT_SOURCE_DIR}' '${CMAKE_CURRENT_BINARY_DIR}/broken.txt'")
set_tests_properties(unit_layers_checker_fails PROPERTIES LABELS unit
                     PASS_REGULAR_EXPRESSION "includes imurt/transport/ but session does not link imurt::transport")
add_test(NAME unit_layers_cmake_assertion
         COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/violation -DBUILD_TESTING=OFF
                 -DIMURT_BUILD_BENCHMARKS=OFF -DIMURT_LAYER_SELFTEST_VIOLATION=session:corrector)
set_tests_properties(unit_layers_cmake_assertion PROPERTIES LABELS unit TIMEOUT 120
                     PASS_REGULAR_EXPRESSION "layer rule broken: imurt_session \\(driver/\\) links imurt_corrector")
