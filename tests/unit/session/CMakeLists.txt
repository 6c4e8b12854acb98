imurt_add_test(NAME unit_session SOURCES session_test.cpp LIBS imurt::session LABELS unit threaded)
imurt_add_test(NAME unit_session_alloc SOURCES alloc_test.cpp LIBS imurt::session LABELS unit threaded)
# The handshake's CAN output registers (LPBUS 110-121) against the simulated device itself, in process.
imurt_add_test(NAME unit_session_can_output SOURCES can_output_test.cpp LIBS imurt::session imurt::sim LABELS unit)
# Start-up time: the first samples of a stream, after a reconnect and after a sensor reset are period-spaced.
imurt_add_test(NAME unit_session_startup SOURCES startup_time_test.cpp LIBS imurt::session LABELS unit)
# Aux records (quaternion, magnetometer, temperature) from data frames in memory: emission, order, pairing keys.
imurt_add_test(NAME unit_session_aux SOURCES aux_test.cpp LIBS imurt::session LABELS unit)
# False frames: seeded garbage and bit-flipped frames through the session's path, with and without the plausibility
# checks (tests/support/false_frames.hpp; the 1e9-byte figures: bench_false_frames).
imurt_add_test(NAME unit_session_false_frames SOURCES false_frames_test.cpp LIBS imurt::session LABELS unit)
