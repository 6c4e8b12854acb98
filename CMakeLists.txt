cmake_minimum_required(VERSION 3.25)
project(imurt VERSION 0.1.0 DESCRIPTION "Real-time IMU driver and calibration toolkit for IG1-class IMUs" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(IMURT_WERROR "Treat warnings in project code as errors" ON)
option(IMURT_BUILD_BENCHMARKS "Build the benchmark executables under tools/bench" ON)
option(IMURT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; project code gets -fsanitize=fuzzer-no-link)" OFF)
set(IMURT_SANITIZE "" CACHE STRING "Sanitizers for project code: '', 'address,undefined' or 'thread'")
include(CTest)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ImurtHelpers)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)

# Where the shared third-party data lives (external test tier); tests skip with a message when absent.
set(IMURT_EXTERNAL_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data/external" CACHE PATH "Real third-party data")

add_subdirectory(driver)
add_subdirectory(calib)
add_subdirectory(firmware_sim)
add_subdirectory(tools)
# imurt::all: every component, for the CLI, benchmarks and tests that wire things together.
get_property(imurt_components GLOBAL PROPERTY IMURT_COMPONENTS)
add_library(imurt_all INTERFACE)
target_link_libraries(imurt_all INTERFACE ${imurt_components})
add_library(imurt::all ALIAS imurt_all)
imurt_check_layers()
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

include(CMakePackageConfigHelpers)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/imurtConfigVersion.cmake COMPATIBILITY SameMajorVersion)
configure_package_config_file(cmake/imurtConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/imurtConfig.cmake
                              INSTALL_DESTINATION lib/cmake/imurt)
install(EXPORT imurtTargets NAMESPACE imurt:: DESTINATION lib/cmake/imurt)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/imurtConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/imurtConfigVersion.cmake
        DESTINATION lib/cmake/imurt)
