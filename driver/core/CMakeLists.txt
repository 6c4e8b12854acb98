imurt_add_component(NAME core DEPS Threads::Threads)
