imurt_add_component(NAME ring DEPS imurt::core)
