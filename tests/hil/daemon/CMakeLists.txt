# hil: `imurt stream --calib` as a daemon process against `imurt sim --pty`: SIGHUP reloads of good and bad files.
imurt_add_test(NAME hil_daemon SOURCES daemon_reload_test.cpp LABELS hil TIMEOUT 240)
target_compile_definitions(hil_daemon PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(hil_daemon imurt)
# hil: imurtd on `imurt sim --pty`, read back through Cyclone DDS readers on loopback (and a fake NOTIFY_SOCKET).
imurt_add_test(NAME hil_daemon_dds SOURCES daemon_dds_test.cpp LIBS imurt::all LABELS hil TIMEOUT 300)
target_compile_definitions(hil_daemon_dds PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>" IMURTD="$<TARGET_FILE:imurtd>")
add_dependencies(hil_daemon_dds imurt imurtd)
