# imurtd: the daemon (docs/daemon.md). Thin: option parsing and signals over imurt::daemon.
add_executable(imurtd main.cpp)
target_link_libraries(imurtd PRIVATE imurt::daemon imurt_cli_signals CLI11::CLI11)
imurt_project_options(imurtd)
install(TARGETS imurtd)
