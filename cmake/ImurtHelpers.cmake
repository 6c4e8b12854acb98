# Shared build helpers. Every component is a folder with include/ and src/; its sources are globbed so that
# adding a file needs no edit of a shared CMakeLists.

function(imurt_project_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  if(IMURT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(IMURT_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${IMURT_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${IMURT_SANITIZE})
  endif()
endfunction()

# imurt_add_component(NAME name DEPS dep...): library imurt_<name>, alias imurt::<name>, from ./src/*.cpp and ./include.
# Header-only when src/ holds no .cpp.
function(imurt_add_component)
  cmake_parse_arguments(ARG "" "NAME" "DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  set(tgt imurt_${ARG_NAME})
  if(srcs)
    add_library(${tgt} STATIC ${srcs})
    target_include_directories(${tgt} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:include>)
    target_link_libraries(${tgt} PUBLIC ${ARG_DEPS})
    imurt_project_options(${tgt})
    set_target_properties(${tgt} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${ARG_NAME})
  else()
    add_library(${tgt} INTERFACE)
    target_include_directories(${tgt} INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<INSTALL_INTERFACE:include>)
    target_link_libraries(${tgt} INTERFACE ${ARG_DEPS})
    set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${ARG_NAME})
  endif()
  add_library(imurt::${ARG_NAME} ALIAS ${tgt})
  set_property(GLOBAL APPEND PROPERTY IMURT_COMPONENTS ${tgt})
  install(TARGETS ${tgt} EXPORT imurtTargets)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION include)
endfunction()

# imurt_add_test(NAME n SOURCES s... LIBS l... LABELS unit|replay|hil|external [threaded] [TIMEOUT s])
# One gtest executable; its tests are registered one by one with the given labels.
# Label 'threaded' marks the tests the TSan pass runs.
function(imurt_add_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  # Shared test helpers (allocation counters, simulator processes): tests/support/*.hpp.
  target_include_directories(${ARG_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${ARG_NAME} PRIVATE IMURT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                 IMURT_EXTERNAL_DATA_DIR="${IMURT_EXTERNAL_DATA_DIR}"
                                                 IMURT_BINARY_DIR="${PROJECT_BINARY_DIR}")
  imurt_project_options(${ARG_NAME})
  if("threaded" IN_LIST ARG_LABELS)
    if(NOT TARGET threaded_tests)
      add_custom_target(threaded_tests)
    endif()
    add_dependencies(threaded_tests ${ARG_NAME})
  endif()
  include(GoogleTest)
  gtest_discover_tests(${ARG_NAME} PROPERTIES TIMEOUT ${ARG_TIMEOUT} TEST_LIST ${ARG_NAME}_TESTS
                       DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  # gtest_discover_tests flattens a list-valued LABELS property to its first element; apply the full list from a
  # file that ctest reads after the discovered tests.
  set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${ARG_NAME}_labels.cmake)
  file(WRITE ${labels_file} "foreach(t IN LISTS ${ARG_NAME}_TESTS)\n"
                            "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABELS}\")\n"
                            "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
endfunction()

# Adds every immediate subfolder holding a CMakeLists.txt (tests/<tier>/<area>/).
function(imurt_add_subfolders)
  file(GLOB children RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT children)
  foreach(child ${children})
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${child} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt)
      add_subdirectory(${child})
    endif()
  endforeach()
endfunction()
