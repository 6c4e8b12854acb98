imurt_add_test(NAME unit_calib_methods SOURCES methods_test.cpp LIBS imurt::calib_methods LABELS unit)
# Accuracy on B's simulator (IG1 noise): fast default-run version; the 50-seed honesty run is label 'slow'.
imurt_add_test(NAME unit_calib_methods_sim SOURCES sim_accuracy_test.cpp LIBS imurt::calib_methods imurt::sim
               LABELS unit)
imurt_add_test(NAME slow_calib_methods_honesty SOURCES sim_honesty_slow_test.cpp LIBS imurt::calib_methods imurt::sim
               LABELS slow)
