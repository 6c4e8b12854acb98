imurt_add_test(NAME unit_guided_capture SOURCES guided_capture_test.cpp LIBS imurt::guided_capture LABELS unit)
