# Hot loops only: contact law, force kernels, integration, cell grid. No I/O, no policy.
add_library(silo_kernels STATIC contact_kernels.cpp integrate.cpp cell_grid.cpp)
target_include_directories(silo_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
