# Benchmarks: programs, not tests. Results and the commands that made them are in docs/.
add_executable(trajectory_bench trajectory_bench.cpp)
target_link_libraries(trajectory_bench PRIVATE silo_format silo_kernels)
