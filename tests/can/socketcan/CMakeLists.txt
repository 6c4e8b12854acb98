# driver/can_source on vcan: frames sent by one raw socket arrive through the CanSource, decoded, once and in order;
# error frames counted by class; interface down/up and removal survived. Creates its own vcan interface.
option(IMURT_STATIC_CAN_TESTS "Link the can-tier test programs statically (VM initramfs)" OFF)
imurt_add_test(NAME can_socketcan SOURCES socketcan_test.cpp LIBS imurt::can_source imurt::can LABELS can
               TIMEOUT 120)
if(IMURT_STATIC_CAN_TESTS)
  target_link_options(can_socketcan PRIVATE -static)
endif()
