# The trajectory format, shared by the writer (engine) and the reader (replay).
add_library(silo_format STATIC trajectory.cpp)
target_include_directories(silo_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
