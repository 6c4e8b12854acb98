imurt_add_test(NAME unit_session SOURCES session_test.cpp LIBS imurt::session LABELS unit threaded)
imurt_add_test(NAME unit_session_alloc SOURCES alloc_test.cpp LIBS imurt::session LABELS unit threaded)
