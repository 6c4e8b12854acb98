# Benchmarks print figures; they are not tests. Each bench_<name>.cpp becomes an executable.
find_package(benchmark REQUIRED)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE imurt::all benchmark::benchmark Threads::Threads)
  # The benchmarks measure the inputs the tests check: tests/support/*.hpp.
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  imurt_project_options(${name})
endforeach()
# bench_daemon runs the simulator and imurtd as processes.
target_compile_definitions(bench_daemon PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>" IMURTD="$<TARGET_FILE:imurtd>")
add_dependencies(bench_daemon imurt imurtd)
