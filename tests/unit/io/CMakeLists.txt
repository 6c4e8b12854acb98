imurt_add_test(NAME unit_io SOURCES transport_test.cpp capture_test.cpp clock_map_test.cpp LIBS imurt::io LABELS unit)
imurt_add_test(NAME unit_io_session SOURCES session_test.cpp LIBS imurt::io LABELS unit threaded)
imurt_add_test(NAME unit_io_alloc SOURCES alloc_test.cpp LIBS imurt::io LABELS unit threaded)
