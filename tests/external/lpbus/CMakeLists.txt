imurt_add_test(NAME external_lpbus SOURCES cu3_capture_test.cpp LIBS imurt::lpbus LABELS external)
