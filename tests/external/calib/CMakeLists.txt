imurt_add_test(NAME external_calib SOURCES xsens_multi_pose_test.cpp LIBS imurt::calib_methods imurt::calib_io
               LABELS external)
