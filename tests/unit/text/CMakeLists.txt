# driver/text: number formatting and the YAML reader's values and messages.
imurt_add_test(NAME unit_text SOURCES text_test.cpp LIBS imurt::text LABELS unit)
