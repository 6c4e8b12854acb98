imurt_add_test(NAME unit_capture SOURCES capture_test.cpp LIBS imurt::capture imurt::transport LABELS unit)
