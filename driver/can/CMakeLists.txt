# driver/can: the IG1-CAN output as pure code: CAN frames in, ImuSamples and counters out (CANopen TPDOs or
# sequential frames, 16/32-bit, the channel mapping), the simulator's frame encoder and the candump -L log line
# format. No OS call, allocation or exception per frame; the sockets and files are driver/can_source's.
imurt_add_component(NAME can DEPS imurt::clock imurt::lpbus imurt::core)
