imurt_add_test(NAME external_calib SOURCES xsens_multi_pose_test.cpp LIBS imurt::methods imurt::readers
               LABELS external)
