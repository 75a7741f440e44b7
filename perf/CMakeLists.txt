# Benchmarks: programs, not tests. Results and the commands that made them are in docs/.
add_executable(trajectory_bench trajectory_bench.cpp)
target_link_libraries(trajectory_bench PRIVATE silo_analysis)
add_executable(replay_bench replay_bench.cpp)
target_link_libraries(replay_bench PRIVATE silo_analysis)
add_executable(fit_calibration fit_calibration.cpp)
target_link_libraries(fit_calibration PRIVATE silo_analysis)
target_include_directories(fit_calibration PRIVATE ${PROJECT_SOURCE_DIR}/engine)
