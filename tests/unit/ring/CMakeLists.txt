imurt_add_test(NAME unit_ring SOURCES ring_test.cpp LIBS imurt::ring imurt::core LABELS unit)
imurt_add_test(NAME unit_ring_stress SOURCES ring_stress_test.cpp LIBS imurt::ring imurt::core LABELS unit threaded)
