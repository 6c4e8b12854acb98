imurt_add_component(NAME ring)
