# tools/: the composition layer (pipeline/, ros2/, daemon/) and the executables over it (imurt/, imurtd/, bench/).
add_subdirectory(pipeline)
add_subdirectory(ros2)
add_subdirectory(daemon)
add_subdirectory(imurt)
add_subdirectory(imurtd)
if(IMURT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
