# The imurt executable's handling of bad inputs (missing, unreadable files): runs the CLI as a child process, no
# simulator on a pty, a few milliseconds per case.
imurt_add_test(NAME unit_cli_inputs SOURCES cli_inputs_test.cpp LABELS unit)
target_compile_definitions(unit_cli_inputs PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(unit_cli_inputs imurt)
# The executable's signal flags (tools/imurt/signals.cpp, linked as the executable links it).
imurt_add_test(NAME unit_cli_signals SOURCES signals_test.cpp LIBS imurt_cli_signals LABELS unit)
# Rules 5-8 and progress/noise of docs/reliability.md through the executable (sim-made inputs, ~10 s; forkpty for the
# terminal case).
imurt_add_test(NAME unit_cli_rules SOURCES cli_rules_test.cpp LIBS util LABELS unit)
target_compile_definitions(unit_cli_rules PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(unit_cli_rules imurt)
