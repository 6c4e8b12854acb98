imurt_add_test(NAME unit_readers SOURCES readers_test.cpp LIBS imurt::calib_io imurt::io imurt::lpbus LABELS unit)
imurt_add_test(NAME unit_readers_guided SOURCES guided_capture_test.cpp LIBS imurt::calib_io LABELS unit)
