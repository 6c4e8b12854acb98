# driver/transport: byte transports (libserialport, termios/poll for ptys, replay of captures, recording decorator).
imurt_add_component(NAME transport DEPS imurt::capture imurt::core PkgConfig::SERIALPORT)
