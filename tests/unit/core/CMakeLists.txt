imurt_add_test(NAME unit_core SOURCES core_test.cpp LIBS imurt::core imurt::corrector LABELS unit)
