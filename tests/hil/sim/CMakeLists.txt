# hil: `imurt sim --pty --link` as a real child process, driven over the pty with termios.
imurt_add_test(NAME hil_sim SOURCES sim_pty_test.cpp LIBS imurt::lpbus LABELS hil TIMEOUT 120)
target_compile_definitions(hil_sim PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(hil_sim imurt)
