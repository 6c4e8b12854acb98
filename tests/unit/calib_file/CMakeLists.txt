imurt_add_test(NAME unit_calib_file SOURCES calib_file_test.cpp LIBS imurt::corrector imurt::calib_file LABELS unit)
