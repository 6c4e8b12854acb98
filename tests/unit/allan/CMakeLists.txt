imurt_add_test(NAME unit_allan SOURCES allan_test.cpp LIBS imurt::allan yaml-cpp LABELS unit)
