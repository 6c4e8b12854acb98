# driver/can: the pure decoder, encoder and candump line format on constructed frames (no kernel, no files).
imurt_add_test(NAME unit_can SOURCES decoder_test.cpp candump_test.cpp LIBS imurt::can LABELS unit)
