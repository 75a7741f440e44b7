# Hot loops only: contact law, force kernels, integration, cell grid. No I/O, no policy.
# The SIMD kernels (pairs, walls, integration, the candidate search) are compiled once per
# instruction set, each file with its own flags, and chosen at run time
# (kernels/pair_kernel_simd.hpp); no other file needs those flags.
set(silo_simd_sources simd_avx512f.cpp simd_avx2.cpp simd_sse2.cpp simd_walls_avx512f.cpp
  simd_walls_avx2.cpp simd_walls_sse2.cpp simd_cells_avx512f.cpp simd_cells_avx2.cpp
  simd_cells_sse2.cpp)
add_library(silo_kernels STATIC contact_kernels.cpp integrate.cpp cell_grid.cpp
  pair_kernel_simd.cpp ${silo_simd_sources})
target_include_directories(silo_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# xsimd is header-only in /usr/include (its CMake target drags in an xtl link that Debian does
# not ship as a library), so no target is linked.
# (GCC 12's _mm512_undefined_pd(), which xsimd's sqrt passes as the masked-off source, reads
# itself uninitialised on purpose: 105 false -Wmaybe-uninitialized warnings, silenced here only.)
set_source_files_properties(simd_avx512f.cpp simd_walls_avx512f.cpp simd_cells_avx512f.cpp
                            PROPERTIES COMPILE_OPTIONS "-mavx512f;-Wno-maybe-uninitialized")
set_source_files_properties(simd_avx2.cpp simd_walls_avx2.cpp simd_cells_avx2.cpp
                            PROPERTIES COMPILE_OPTIONS "-mavx2")
# Under the sanitizers (SILO_SANITIZE) the SIMD kernels keep AddressSanitizer's bounds checks
# and all of UBSan, but not ASan's use-after-scope poisoning, which marks each of the law's batch
# temporaries live and dead as it goes: with it, "World::steps() gives the bits of a loop of
# step()s" took 121 s instead of 16 s, and each instruction set's pair kernel compiled in
# 190-205 s instead of 22-52 s. No pointer into a kernel's locals outlives its call.
if(SILO_SANITIZE)
  set_property(SOURCE ${silo_simd_sources} APPEND PROPERTY COMPILE_OPTIONS
               -fno-sanitize-address-use-after-scope)
endif()
