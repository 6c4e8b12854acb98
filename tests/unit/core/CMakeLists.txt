imurt_add_test(NAME unit_core SOURCES core_test.cpp LIBS imurt::core imurt::corrector LABELS unit)
# Counter sets: a writer/reader pair (threads: run under TSan too).
imurt_add_test(NAME unit_core_counters SOURCES counters_test.cpp LIBS imurt::core LABELS unit threaded)
