# State and policy: the world, scenes, the run loop, silo_run. No SIMD here.
add_library(silo_engine STATIC world.cpp stability.cpp contact_list.cpp scene.cpp recorder.cpp run.cpp protocol.cpp)
target_include_directories(silo_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(silo_engine PUBLIC silo_kernels silo_format PRIVATE tomlplusplus::tomlplusplus)
# Threads for the per-step loops of the World (deterministic: fixed chunks, ordered merges).
if(OpenMP_CXX_FOUND)
  target_link_libraries(silo_engine PUBLIC OpenMP::OpenMP_CXX)
endif()

add_executable(silo_run silo_run.cpp)
target_link_libraries(silo_run PRIVATE silo_engine CLI11::CLI11)
