# One executable, one file per subcommand (cmd_<name>.cpp); main.cpp only wires them.
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(imurt ${cli_srcs})
target_link_libraries(imurt PRIVATE imurt::all CLI11::CLI11)
imurt_project_options(imurt)
install(TARGETS imurt)
