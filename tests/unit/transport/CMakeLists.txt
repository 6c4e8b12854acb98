imurt_add_test(NAME unit_transport SOURCES transport_test.cpp LIBS imurt::transport LABELS unit)
