#pragma once
// The trajectory file, version 2: lossless, uncompressed, one definition shared by the
// writer (engine) and the reader (replay). The byte layout is in docs/trajectory-format.md.
// A file holds one or more named recordings (for example "consecutive" and "averages") and
// the events of the run (outlet opened, re-insertions, arch removals, clog onsets).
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
  std::uint32_t version = 2;
  std::string model = "planar";
  std::uint32_t particles = 0;         // particles in the scene
  double dt = 0.0;                     // s
  std::string scene_toml;              // the resolved scene
  std::vector<std::string> recordings; // names; frames refer to them by index
};

// One recorded state: what the engine held after `step`, for the particles listed (by id).
struct Frame {
  std::uint32_t recording = 0;
  std::uint64_t step = 0;
  double time = 0.0;
  std::vector<std::uint32_t> id;
  std::vector<double> x, z, vx, vz, w; // m, m/s, rad/s
  std::vector<double> fx, fz, t;       // contact force (N) and torque (N m), gravity excluded
  std::size_t size() const { return id.size(); }
};

// Something that happened at a step, so that an analysis never mistakes a teleport for motion.
struct Event {
  enum class Kind : std::uint32_t {
    outlet_opened = 1, // value: outlet width, m
    reinserted = 2,    // ids moved to the top (after exiting or an arch removal)
    arch_removed = 3,  // ids moved below the outlet; value: avalanche size before it
    clog_onset = 4,    // value: onset time (the last exit before detection), s
    exited = 5,        // ids whose centre crossed z = 0 through the outlet this step
  };
  Kind kind = Kind::outlet_opened;
  std::uint64_t step = 0;
  double time = 0.0;
  double value = 0.0;
  std::vector<std::uint32_t> ids;
};

class TrajectoryWriter {
public:
  TrajectoryWriter(const std::string& path, const TrajectoryHeader& header);
  // Reopens a file for appending at `offset` (a resumed run): what lies beyond is dropped.
  TrajectoryWriter(const std::string& path, std::uint64_t offset);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;
  void write(const Frame& frame);
  void write(const Event& event);
  void flush();
  std::uint64_t offset() const { return offset_; } // bytes written so far
  void close(); // flushes; throws TrajectoryError if the data did not reach the file

private:
  void put(const void* data, std::size_t bytes);
  std::FILE* f_ = nullptr;
  std::string path_;
  std::uint64_t offset_ = 0;
};

class TrajectoryReader {
public:
  explicit TrajectoryReader(const std::string& path);
  ~TrajectoryReader();
  TrajectoryReader(const TrajectoryReader&) = delete;
  TrajectoryReader& operator=(const TrajectoryReader&) = delete;
  const TrajectoryHeader& header() const { return header_; }
  // Reads the next frame, skipping events; false at the clean end of the file. A record cut
  // short or corrupt throws TrajectoryError naming it.
  bool next(Frame& frame);
  // Reads the next record: returns 1 for a frame, 2 for an event, 0 at the end.
  int next(Frame& frame, Event& event);

private:
  std::FILE* f_ = nullptr;
  std::string path_;
  TrajectoryHeader header_;
  std::uint64_t records_read_ = 0;
};

} // namespace silo
