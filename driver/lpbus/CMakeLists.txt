imurt_add_component(NAME lpbus DEPS imurt::core)

# libFuzzer target for the parser and the data decoder (clang only): cmake -DIMURT_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
option(IMURT_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(IMURT_FUZZ)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_subdirectory(fuzz)
  else()
    message(WARNING "IMURT_FUZZ needs clang (CMAKE_CXX_COMPILER_ID is ${CMAKE_CXX_COMPILER_ID}); fuzz targets skipped")
  endif()
endif()
