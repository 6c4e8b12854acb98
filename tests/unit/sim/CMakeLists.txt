imurt_add_test(NAME unit_sim SOURCES generator_test.cpp config_test.cpp config_ranges_test.cpp device_test.cpp faults_test.cpp LIBS imurt::sim imurt::corrector LABELS unit)
