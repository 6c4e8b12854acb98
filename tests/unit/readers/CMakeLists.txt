imurt_add_test(NAME unit_readers SOURCES readers_test.cpp LIBS imurt::calib_io imurt::io imurt::lpbus LABELS unit)
