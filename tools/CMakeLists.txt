# tools/: the composition layer (pipeline/) and the executables over it (imurt/, bench/).
add_subdirectory(pipeline)
add_subdirectory(imurt)
if(IMURT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
