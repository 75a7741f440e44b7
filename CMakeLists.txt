cmake_minimum_required(VERSION 3.25)
project(silo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SILO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SILO_TESTS "Build the tests" ON)
option(SILO_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

# Determinism: no fused multiply-add contraction anywhere (scalar and SIMD code must give the
# same bits), no fast-math. See the README's Determinism paragraph.
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra)
if(SILO_FUZZ)
  # The libraries the fuzz targets link get the coverage instrumentation too.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SILO_SANITIZE)
  # -g1: the line tables that the sanitizers' stack traces need, not the variables' debug
  # information, which took a third of the sanitized build's compile time (1112 against 732
  # CPU-seconds; a debugger wants a Debug build anyway). No uninitialised-value warnings: under
  # the sanitizers GCC 12 gave 46 false ones, all in system headers (std::function, from
  # <regex>; _mm512_sqrt_pd's deliberately undefined source); the Release build keeps them.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
                      -g1 -Wno-maybe-uninitialized -Wno-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

# A missing dependency stops the configuration with the Debian package that provides it.
macro(silo_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "silo needs ${pkg}: install the Debian package '${debian}' (or run .ci/setup)")
  endif()
endmacro()

silo_require(tomlplusplus libtomlplusplus-dev)
silo_require(CLI11 libcli11-dev)
silo_require(Eigen3 libeigen3-dev)
silo_require(xsimd libxsimd-dev)
# OpenMP: with GCC from libgomp; a clang build (the fuzz target) needs Debian's libomp-14-dev.
# Without it the engine runs on one thread, with the same results.
find_package(OpenMP QUIET)
if(NOT OpenMP_CXX_FOUND)
  message(WARNING "OpenMP not found (clang: install libomp-14-dev): the engine will use one thread")
endif()
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(FFTW3 QUIET IMPORTED_TARGET fftw3)
endif()
if(NOT FFTW3_FOUND)
  message(FATAL_ERROR "silo needs FFTW3: install the Debian packages 'libfftw3-dev' and 'pkg-config'")
endif()
if(SILO_TESTS)
  silo_require(Catch2 catch2)
endif()

add_subdirectory(kernels)
add_subdirectory(format)
add_subdirectory(engine)
add_subdirectory(replay)
add_subdirectory(perf)
if(SILO_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SILO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
