# fuzz_lpbus_parser: run as ./fuzz_lpbus_parser -max_total_time=60 [corpus dir]
add_executable(fuzz_lpbus_parser fuzz_parser.cpp)
target_link_libraries(fuzz_lpbus_parser PRIVATE imurt::lpbus)
target_compile_options(fuzz_lpbus_parser PRIVATE -fsanitize=fuzzer,address,undefined -g)
target_link_options(fuzz_lpbus_parser PRIVATE -fsanitize=fuzzer,address,undefined)
imurt_project_options(fuzz_lpbus_parser)
