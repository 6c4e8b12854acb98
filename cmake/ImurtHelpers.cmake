# Shared build helpers. Every component is a folder with include/ and src/; its sources are globbed so that
# adding a file needs no edit of a shared CMakeLists.

function(imurt_project_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  if(IMURT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(IMURT_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${IMURT_SANITIZE} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${IMURT_SANITIZE})
  endif()
  if(IMURT_FUZZ)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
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
  # The layer is the top-level folder (driver, calib, firmware_sim, tools): imurt_check_layers() reads it.
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  string(REGEX REPLACE "/.*" "" layer "${rel}")
  set_target_properties(${tgt} PROPERTIES IMURT_LAYER ${layer})
  string(REPLACE ";" "," deps_text "${ARG_DEPS}")
  set_property(GLOBAL APPEND PROPERTY IMURT_COMPONENT_LINES "${ARG_NAME}|${layer}|${rel}|${deps_text}")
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

# The layers may link downwards only: driver -> driver; calib -> calib, driver; firmware_sim -> firmware_sim, driver;
# tools -> anything. Walks every component's link closure (aliases resolved) and stops the configure with the
# offending chain when a component reaches a layer it may not see: "driver/ never sees calibration" cannot rot.
# IMURT_LAYER_SELFTEST_VIOLATION=<from>:<to> links component <from> to <to> first (the test that this check fails).
function(imurt_check_layers)
  set(allowed_driver driver)
  set(allowed_calib calib driver)
  set(allowed_firmware_sim firmware_sim driver)
  set(allowed_tools tools calib firmware_sim driver)
  get_property(components GLOBAL PROPERTY IMURT_COMPONENTS)
  if(IMURT_LAYER_SELFTEST_VIOLATION)
    string(REPLACE ":" ";" pair "${IMURT_LAYER_SELFTEST_VIOLATION}")
    list(GET pair 0 from)
    list(GET pair 1 to)
    target_link_libraries(imurt_${from} PUBLIC imurt::${to})
  endif()
  foreach(tgt IN LISTS components)
    get_target_property(layer ${tgt} IMURT_LAYER)
    set(todo ${tgt})
    set(seen "")
    while(todo)
      list(POP_FRONT todo cur)
      # What the target really links (not only what imurt_add_component was told): a target_link_libraries added
      # anywhere else is caught too.
      get_target_property(type ${cur} TYPE)
      set(deps "")
      if(NOT type STREQUAL "INTERFACE_LIBRARY")
        get_target_property(deps ${cur} LINK_LIBRARIES)
      endif()
      get_target_property(ideps ${cur} INTERFACE_LINK_LIBRARIES)
      foreach(dep IN LISTS deps ideps)
        string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" dep "${dep}")
        if(NOT TARGET ${dep})
          continue()
        endif()
        get_target_property(real ${dep} ALIASED_TARGET)
        if(NOT real)
          set(real ${dep})
        endif()
        get_target_property(dep_layer ${real} IMURT_LAYER)
        if(NOT dep_layer OR real IN_LIST seen)
          continue()
        endif()
        if(NOT dep_layer IN_LIST allowed_${layer})
          message(FATAL_ERROR "layer rule broken: ${tgt} (${layer}/) links ${real} (${dep_layer}/) through ${cur}; "
                              "${layer}/ may link only ${allowed_${layer}} (docs/architecture.md)")
        endif()
        list(APPEND seen ${real})
        list(APPEND todo ${real})
      endforeach()
    endwhile()
  endforeach()
  # For tools/checks/check_layers.py (test unit_layers): name|layer|folder|deps of every component.
  get_property(lines GLOBAL PROPERTY IMURT_COMPONENT_LINES)
  file(WRITE ${PROJECT_BINARY_DIR}/imurt_components.txt "")
  foreach(line IN LISTS lines)
    file(APPEND ${PROJECT_BINARY_DIR}/imurt_components.txt "${line}\n")
  endforeach()
endfunction()
