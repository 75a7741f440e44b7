# The replay depends on the trajectory format and the shared contact test, never on the
# engine's stepping code.
add_library(silo_analysis STATIC contacts.cpp disc_union.cpp analysis.cpp stats.cpp spectrum.cpp
  fit.cpp report.cpp)
target_include_directories(silo_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(silo_analysis PUBLIC silo_format silo_kernels Eigen3::Eigen PkgConfig::FFTW3
  PRIVATE tomlplusplus::tomlplusplus)

add_executable(silo_replay silo_replay.cpp)
target_link_libraries(silo_replay PRIVATE silo_analysis CLI11::CLI11)
