# The trajectory format, shared by the writer (engine) and the reader (replay).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD QUIET IMPORTED_TARGET libzstd)
if(NOT ZSTD_FOUND)
  message(FATAL_ERROR "silo needs zstd: install the Debian package 'libzstd-dev'")
endif()
add_library(silo_format STATIC trajectory.cpp)
target_include_directories(silo_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(silo_format PRIVATE PkgConfig::ZSTD)
