# hil: `imurt calib capture` against `imurt sim --pty` (both real child processes), sped-up protocol (~25 s each).
imurt_add_test(NAME hil_calib_capture SOURCES calib_capture_test.cpp LIBS imurt::readers imurt::calib_file imurt::corrector yaml-cpp
               LABELS hil TIMEOUT 150)
target_compile_definitions(hil_calib_capture PRIVATE IMURT_CLI="$<TARGET_FILE:imurt>")
add_dependencies(hil_calib_capture imurt)
