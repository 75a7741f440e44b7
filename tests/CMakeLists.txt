# One Catch2 executable; every TEST_CASE is its own CTest test.
file(GLOB_RECURSE SILO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
add_executable(silo_tests main.cpp ${SILO_TEST_SOURCES})
target_include_directories(silo_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(silo_tests PRIVATE silo_engine silo_analysis Catch2::Catch2)
target_compile_definitions(silo_tests PRIVATE
  SILO_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference"
  SILO_RUN_EXE="$<TARGET_FILE:silo_run>"
  SILO_REPLAY_EXE="$<TARGET_FILE:silo_replay>")
add_dependencies(silo_tests silo_run silo_replay)
include(Catch)
catch_discover_tests(silo_tests)
