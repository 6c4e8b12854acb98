add_subdirectory(imurt)
if(IMURT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
