# driver/can_source on a scripted frame link (no kernel CAN): streaming, the interface going down and coming back,
# stalls, the end of a replay, no allocation per frame; the SocketCAN link's failure message on this machine.
imurt_add_test(NAME unit_can_source SOURCES can_source_test.cpp LIBS imurt::can_source imurt::can LABELS unit)
