# imurtd: the daemon (docs/daemon.md). Thin: option parsing and signals over imurt::daemon.
add_executable(imurtd main.cpp)
target_link_libraries(imurtd PRIVATE imurt::daemon imurt_cli_signals imurt_cli_checks CLI11::CLI11)
imurt_project_options(imurtd)
install(TARGETS imurtd)
# systemd unit, sysusers entry, udev rule example and an example configuration (docs/daemon.md, "systemd").
include(GNUInstallDirs)
configure_file(systemd/imurtd.service.in ${CMAKE_CURRENT_BINARY_DIR}/imurtd.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/imurtd.service DESTINATION ${CMAKE_INSTALL_LIBDIR}/systemd/system)
install(FILES systemd/imurt.sysusers.conf DESTINATION ${CMAKE_INSTALL_LIBDIR}/sysusers.d RENAME imurt.conf)
install(FILES systemd/99-imurt.rules imurtd.example.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/imurt)
