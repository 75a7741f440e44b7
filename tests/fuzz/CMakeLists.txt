# The reader's fuzz target (clang only): see trajectory_fuzz.cpp.
add_executable(trajectory_fuzz trajectory_fuzz.cpp)
target_compile_options(trajectory_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(trajectory_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(trajectory_fuzz PRIVATE silo_format)
