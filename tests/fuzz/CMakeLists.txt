# libFuzzer targets for every reader of outside bytes (docs/reliability.md "Fuzzing"). Only with -DIMURT_FUZZ=ON
# (preset fuzz: clang-14, ASan+UBSan). Each target is a ctest test (label fuzz) that runs for IMURT_FUZZ_SECONDS
# on its committed seeds (tests/fuzz/corpus/<target>/, read only) plus a build-tree corpus of what it finds.
if(NOT IMURT_FUZZ)
  return()
endif()
set(IMURT_FUZZ_SECONDS 8 CACHE STRING "Seconds per fuzz target in the test command")
add_custom_target(fuzz_targets)

# imurt_add_fuzz(NAME n SOURCE file LIBS ... [DEFS ...])
function(imurt_add_fuzz)
  cmake_parse_arguments(ARG "" "NAME;SOURCE" "LIBS;DEFS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCE})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS})
  target_compile_definitions(${ARG_NAME} PRIVATE ${ARG_DEFS})
  imurt_project_options(${ARG_NAME})
  target_link_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_targets ${ARG_NAME})
  set(found ${CMAKE_CURRENT_BINARY_DIR}/found/${ARG_NAME})
  file(MAKE_DIRECTORY ${found})
  add_test(NAME ${ARG_NAME}
           COMMAND ${ARG_NAME} -max_total_time=${IMURT_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
                   -print_final_stats=1 ${found} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${ARG_NAME})
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

imurt_add_fuzz(NAME fuzz_lpbus SOURCE fuzz_lpbus.cpp LIBS imurt::lpbus)
imurt_add_fuzz(NAME fuzz_sim_device SOURCE fuzz_sim_device.cpp LIBS imurt::sim)
imurt_add_fuzz(NAME fuzz_capture SOURCE fuzz_readers.cpp LIBS imurt::readers DEFS IMURT_FUZZ_FORMAT=0)
imurt_add_fuzz(NAME fuzz_euroc SOURCE fuzz_readers.cpp LIBS imurt::readers DEFS IMURT_FUZZ_FORMAT=1)
imurt_add_fuzz(NAME fuzz_imu_tk SOURCE fuzz_readers.cpp LIBS imurt::readers DEFS IMURT_FUZZ_FORMAT=2)
imurt_add_fuzz(NAME fuzz_calib_yaml SOURCE fuzz_yaml.cpp LIBS imurt::calib_file DEFS IMURT_FUZZ_YAML=0)
imurt_add_fuzz(NAME fuzz_sim_config SOURCE fuzz_yaml.cpp LIBS imurt::sim DEFS IMURT_FUZZ_YAML=1)
imurt_add_fuzz(NAME fuzz_candump SOURCE fuzz_candump.cpp LIBS imurt::can)
imurt_add_fuzz(NAME fuzz_daemon_config SOURCE fuzz_daemon_config.cpp LIBS imurt::daemon)
