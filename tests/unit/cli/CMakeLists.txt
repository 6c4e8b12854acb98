# The imurt executable's handling of bad inputs (missing, unreadable files): runs the CLI as a child process, no
# simulator on a pty, a few milliseconds per case.
imurt_add_test(NAME unit_cli_inputs SOURCES cli_inputs_test.cpp LABELS unit)
target_compile_definitions(unit_cli_inputs PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(unit_cli_inputs imurt)
# The executable's signal flags (tools/imurt/signals.cpp, linked as the executable links it).
imurt_add_test(NAME unit_cli_signals SOURCES signals_test.cpp LIBS imurt_cli_signals LABELS unit)
# The bad-input catalogue (docs/reliability.md): every reader on bad files, every numeric flag of imurt and imurtd
# on the invalid classes of rule 2 (read from --help), outputs that cannot be written. The executables as child
# processes, about a thousand runs of a few milliseconds.
imurt_add_test(NAME unit_cli_catalogue SOURCES cli_catalogue_test.cpp LABELS unit)
target_compile_definitions(unit_cli_catalogue PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>" IMURTD="$<TARGET_FILE:imurtd>")
add_dependencies(unit_cli_catalogue imurt imurtd)

# Rules 5-8 and progress/noise of docs/reliability.md through the executable (sim-made inputs, ~10 s; forkpty for the
# terminal case).
imurt_add_test(NAME unit_cli_rules SOURCES cli_rules_test.cpp LIBS util LABELS unit)
target_compile_definitions(unit_cli_rules PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(unit_cli_rules imurt)
