# tools/ros2: ROS 2 messages over DDS without a ROS installation (docs/daemon.md): the message types as ROS 2's rmw
# layers name them (idl/ros2_msgs.idl, compiled by Cyclone DDS's idlc at build time), their type hashes, and a
# Cyclone DDS participant (C API) with reliable keep-last writers carrying USER_DATA typehash, loopback-only unless
# configured otherwise.
find_package(CycloneDDS REQUIRED)
enable_language(C)
# idlc's C output is third-party code: compiled without the project's warnings, included as a system header.
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(idl ${CMAKE_CURRENT_SOURCE_DIR}/idl/ros2_msgs.idl)
add_custom_command(OUTPUT ${gen_dir}/ros2_msgs.c ${gen_dir}/ros2_msgs.h
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
                   COMMAND idlc -x final -o ${gen_dir} ${idl}
                   DEPENDS ${idl} COMMENT "idlc -x final ros2_msgs.idl" VERBATIM)
add_library(imurt_ros2_msgs STATIC ${gen_dir}/ros2_msgs.c)
target_include_directories(imurt_ros2_msgs SYSTEM PUBLIC $<BUILD_INTERFACE:${gen_dir}> $<INSTALL_INTERFACE:include/imurt/ros2_msgs>)
target_link_libraries(imurt_ros2_msgs PUBLIC CycloneDDS::ddsc)
set_target_properties(imurt_ros2_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON C_CLANG_TIDY "")
install(TARGETS imurt_ros2_msgs EXPORT imurtTargets)
install(FILES ${gen_dir}/ros2_msgs.h DESTINATION include/imurt/ros2_msgs)
imurt_add_component(NAME ros2 DEPS imurt::core imurt_ros2_msgs CycloneDDS::ddsc)
