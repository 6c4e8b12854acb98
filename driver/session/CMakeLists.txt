# driver/session: the LPBUS device session (handshake, streaming, stalls, reconnect) over a transport: a sample source.
imurt_add_component(NAME session DEPS imurt::transport imurt::clock imurt::lpbus imurt::core)
