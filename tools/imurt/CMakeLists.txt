# One executable, one file per subcommand (cmd_<name>.cpp); main.cpp only wires them.
# The signal flags are a library of their own so that their test links the code the executable runs.
add_library(imurt_cli_signals STATIC signals.cpp)
target_include_directories(imurt_cli_signals PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
imurt_project_options(imurt_cli_signals)
# The range checks of numeric flags likewise, shared with imurtd (one message for every flag of both).
add_library(imurt_cli_checks STATIC flag_checks.cpp)
target_include_directories(imurt_cli_checks PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(imurt_cli_checks PUBLIC CLI11::CLI11 imurt::text)
imurt_project_options(imurt_cli_checks)
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM cli_srcs ${CMAKE_CURRENT_SOURCE_DIR}/signals.cpp ${CMAKE_CURRENT_SOURCE_DIR}/flag_checks.cpp)
add_executable(imurt ${cli_srcs})
target_link_libraries(imurt PRIVATE imurt_cli_signals imurt_cli_checks imurt::all CLI11::CLI11)
imurt_project_options(imurt)
install(TARGETS imurt)
