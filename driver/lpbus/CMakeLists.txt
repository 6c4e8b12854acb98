imurt_add_component(NAME lpbus DEPS imurt::core)
