# hil: `imurt stream --calib` as a daemon process against `imurt sim --pty`: SIGHUP reloads of good and bad files.
imurt_add_test(NAME hil_daemon SOURCES daemon_reload_test.cpp LABELS hil TIMEOUT 240)
target_compile_definitions(hil_daemon PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(hil_daemon imurt)
