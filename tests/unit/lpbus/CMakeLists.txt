imurt_add_test(NAME unit_lpbus SOURCES codec_test.cpp parser_test.cpp data_test.cpp plausibility_test.cpp LIBS imurt::lpbus LABELS unit)
