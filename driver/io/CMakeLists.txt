# driver/io: transports (libserialport, termios/poll for ptys, replay, recording), captures, device session,
# sensor-to-host clock mapping.
imurt_add_component(NAME io DEPS imurt::lpbus imurt::core PkgConfig::SERIALPORT Threads::Threads)
