// libFuzzer target for the trajectory reader: any input either reads back or fails with a
// TrajectoryError; never a crash, a hang, a sanitizer report or an unbounded allocation.
//   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DSILO_FUZZ=ON -DSILO_TESTS=OFF
//   cmake --build build-fuzz --target trajectory_fuzz
//   build-fuzz/tests/fuzz/trajectory_fuzz tests/fuzz/corpus -max_total_time=600 -rss_limit_mb=2048
#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

#include "trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/silo_fuzz_" + std::to_string(getpid()) + ".bin";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    silo::TrajectoryReader in(path);
    silo::Frame fr;
    silo::Event ev;
    std::uint64_t n = 0;
    while (in.next(fr, ev) != 0 && ++n < 100000) {
    }
    for (std::uint32_t r = 0; r < in.header().recordings.size(); ++r) {
      in.frame_at(r, 1, fr);
      in.frame_at_step(r, 3, fr);
    }
  } catch (const silo::TrajectoryError&) {
  }
  return 0;
}
