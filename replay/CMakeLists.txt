# The replay depends on the trajectory format and the shared contact test, never on the
# engine's stepping code.
add_executable(silo_replay silo_replay.cpp)
target_link_libraries(silo_replay PRIVATE silo_format CLI11::CLI11)
target_include_directories(silo_replay PRIVATE ${PROJECT_SOURCE_DIR}/kernels)
