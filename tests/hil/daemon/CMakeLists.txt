# hil: `imurt stream --calib` as a daemon process against `imurt sim --pty`: SIGHUP reloads of good and bad files.
imurt_add_test(NAME hil_daemon SOURCES daemon_reload_test.cpp LABELS hil TIMEOUT 240)
target_compile_definitions(hil_daemon PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(hil_daemon imurt)
# hil: imurtd on `imurt sim --pty`, read back through Cyclone DDS readers on loopback (and a fake NOTIFY_SOCKET).
imurt_add_test(NAME hil_daemon_dds SOURCES daemon_dds_test.cpp LIBS imurt::all LABELS hil TIMEOUT 300)
target_compile_definitions(hil_daemon_dds PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>" IMURTD="$<TARGET_FILE:imurtd>")
add_dependencies(hil_daemon_dds imurt imurtd)
# hil: imurtd read by Fast DDS (the default ROS 2 rmw's stack): the same IDL compiled by fastddsgen at build time
# (third-party output: its own library, no project warnings), a loopback-only Fast DDS participant.
find_package(fastrtps QUIET)
find_program(FASTDDSGEN fastddsgen)
if(fastrtps_FOUND AND FASTDDSGEN)
  set(fdds_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
  set(fdds_idl ${fdds_dir}/ros2_msgs_fastdds.idl)
  add_custom_command(OUTPUT ${fdds_dir}/ros2_msgs_fastdds.cxx ${fdds_dir}/ros2_msgs_fastddsPubSubTypes.cxx
                     COMMAND ${CMAKE_COMMAND} -E make_directory ${fdds_dir}
                     COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/tools/ros2/idl/ros2_msgs.idl ${fdds_idl}
                     COMMAND ${FASTDDSGEN} -replace -d ${fdds_dir} ${fdds_idl}
                     DEPENDS ${PROJECT_SOURCE_DIR}/tools/ros2/idl/ros2_msgs.idl COMMENT "fastddsgen ros2_msgs.idl" VERBATIM)
  add_library(hil_daemon_fastdds_msgs STATIC ${fdds_dir}/ros2_msgs_fastdds.cxx ${fdds_dir}/ros2_msgs_fastddsPubSubTypes.cxx)
  target_include_directories(hil_daemon_fastdds_msgs SYSTEM PUBLIC ${fdds_dir})
  target_link_libraries(hil_daemon_fastdds_msgs PUBLIC fastrtps fastcdr)
  set_target_properties(hil_daemon_fastdds_msgs PROPERTIES CXX_CLANG_TIDY "")
  imurt_add_test(NAME hil_daemon_fastdds SOURCES daemon_fastdds_test.cpp LIBS hil_daemon_fastdds_msgs imurt::corrector
                 LABELS hil TIMEOUT 180)
  target_compile_definitions(hil_daemon_fastdds PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>" IMURTD="$<TARGET_FILE:imurtd>")
  add_dependencies(hil_daemon_fastdds imurt imurtd)
else()
  message(FATAL_ERROR "hil_daemon_fastdds needs Fast DDS (libfastrtps-dev) and fastddsgen: tools/setup-deps.sh "
                      "installs them")
endif()
