imurt_add_test(NAME unit_fixed SOURCES fixed_test.cpp LIBS imurt::corrector LABELS unit)
