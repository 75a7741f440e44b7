#pragma once
// The trajectory file, version 1: lossless, uncompressed, one definition shared by the
// writer (engine) and the reader (replay). The byte layout is in docs/trajectory-format.md.
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace silo {

struct TrajectoryError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct TrajectoryHeader {
  std::uint32_t version = 1;
  std::string model = "planar";
  std::uint32_t particles = 0; // particles in the scene
  double dt = 0.0;             // s
  std::string scene_toml;      // the resolved scene
};

// One recorded state: what the engine held after `step`, for the particles listed (by id).
struct Frame {
  std::uint64_t step = 0;
  double time = 0.0;
  std::vector<std::uint32_t> id;
  std::vector<double> x, z, vx, vz, w; // m, m/s, rad/s
  std::vector<double> fx, fz, t;       // contact force (N) and torque (N m), gravity excluded
  std::size_t size() const { return id.size(); }
};

class TrajectoryWriter {
public:
  TrajectoryWriter(const std::string& path, const TrajectoryHeader& header);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;
  void write(const Frame& frame);
  void close(); // flushes; throws TrajectoryError if the data did not reach the file

private:
  std::FILE* f_ = nullptr;
  std::string path_;
};

class TrajectoryReader {
public:
  explicit TrajectoryReader(const std::string& path);
  ~TrajectoryReader();
  TrajectoryReader(const TrajectoryReader&) = delete;
  TrajectoryReader& operator=(const TrajectoryReader&) = delete;
  const TrajectoryHeader& header() const { return header_; }
  // Reads the next frame; false at the clean end of the file. A frame cut short throws
  // TrajectoryError naming the frame.
  bool next(Frame& frame);

private:
  std::FILE* f_ = nullptr;
  std::string path_;
  TrajectoryHeader header_;
  std::uint64_t frames_read_ = 0;
};

} // namespace silo
