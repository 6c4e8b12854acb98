# driver/rt: the real-time loop (SCHED_FIFO, mlockall, no allocation per sample).
imurt_add_component(NAME rt DEPS imurt::ring imurt::core Threads::Threads)
