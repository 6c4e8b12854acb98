imurt_add_test(NAME unit_calib_methods SOURCES methods_test.cpp LIBS imurt::calib_methods LABELS unit)
