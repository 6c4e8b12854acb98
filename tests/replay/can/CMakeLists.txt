# IG1-CAN replays (no kernel CAN needed): the committed candump log written by can-utils' own tools, the simulator's
# candump output through `imurt replay --format candump` against the simulator's truth, and the CLI's refusals.
imurt_add_test(NAME replay_can SOURCES can_replay_test.cpp can_cli_test.cpp LIBS imurt::pipeline imurt::can_source
               LABELS replay)
target_compile_definitions(replay_can PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(replay_can imurt)
