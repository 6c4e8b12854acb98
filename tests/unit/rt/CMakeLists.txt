# The RT loop, its hot swap and real-time set-up (threads: run under TSan too).
imurt_add_test(NAME unit_rt SOURCES rt_loop_test.cpp LIBS imurt::rt imurt::corrector LABELS unit threaded)
# Proves that the loop allocates nothing after start-up: counts malloc/new in this binary (see the source).
imurt_add_test(NAME unit_rt_noalloc SOURCES rt_noalloc_test.cpp LIBS imurt::rt imurt::corrector LABELS unit threaded)
