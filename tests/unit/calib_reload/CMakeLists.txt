# unit: the streaming daemon's calibration reloads (pipeline/calib_reload.hpp) and the SIGHUP flag.
imurt_add_test(NAME unit_calib_reload SOURCES calib_reload_test.cpp LIBS imurt::pipeline LABELS unit)
