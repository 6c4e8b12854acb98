# imurtd's configuration (every error names file:line:column and the key), the stamp clock, and the executable's
# --check-config / bad-configuration exits (the daemon as a child process; no simulator, no DDS traffic).
imurt_add_test(NAME unit_daemon_config SOURCES config_test.cpp config_ranges_test.cpp stamp_test.cpp json_lines_test.cpp LIBS imurt::daemon imurt::calib_file LABELS unit)
imurt_add_test(NAME unit_daemon_cli SOURCES cli_test.cpp LABELS unit)
target_compile_definitions(unit_daemon_cli PRIVATE IMURTD="$<TARGET_FILE:imurtd>" IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(unit_daemon_cli imurtd)
