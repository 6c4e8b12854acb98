imurt_add_test(NAME unit_corrector SOURCES fixed_test.cpp LIBS imurt::corrector LABELS unit)
