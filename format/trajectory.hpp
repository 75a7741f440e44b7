#pragma once
// The trajectory file, versions 3 (planar) and 4 (quasi-2D: the y quantities too): frames grouped
// in zstd-compressed, checksummed chunks, a footer index for random access, fixed-point
// quantisation at a declared precision per quantity (or lossless), deltas between frames. One
// definition shared by the writer (engine) and the reader (replay); the byte layout is in
// docs/trajectory-format.md.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace silo {

struct TrajectoryError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Quanta of the stored quantities; 0 stores that quantity losslessly (every bit).
struct Precision {
  double position = 0.0; // m
  double velocity = 0.0; // m/s
  double omega = 0.0;    // rad/s
  double force = 0.0;    // N
  double torque = 0.0;   // N m
  bool lossless() const {
    return position == 0 && velocity == 0 && omega == 0 && force == 0 && torque == 0;
  }
};

struct Recording {
  std::string name;
  bool forces = true; // frames carry fx, fz, torque
};

struct TrajectoryHeader {
  std::uint32_t version = 3;
  std::string model = "planar";
  std::uint32_t particles = 0; // particles in the scene
  double dt = 0.0;             // s
  std::string scene_toml;      // the resolved scene
  std::vector<double> radius;  // m, by particle id
  std::vector<Recording> recordings;
  Precision precision;
};

// One recorded state: what the engine held after `step`, for the particles listed (by id).
struct Frame {
  std::uint32_t recording = 0;
  std::uint64_t step = 0;
  double time = 0.0;
  std::vector<std::uint32_t> id;       // ascending
  std::vector<double> x, z, vx, vz, w; // m, m/s, rad/s
  std::vector<double> fx, fz, t;       // contact force (N) and torque (N m), gravity excluded;
                                       // empty when the recording stores no forces
  // The quasi-2D model's other components (w, t above are the y ones); empty when planar.
  std::vector<double> y, vy, wx, wz;
  std::vector<double> fy, tx, tz;
  std::size_t size() const { return id.size(); }
  // Sizes every quantity for n particles: the 3-D ones only when spatial, the forces only
  // when forces.
  void resize(std::size_t n, bool spatial, bool forces) {
    for (auto* v : {&x, &z, &vx, &vz, &w}) v->resize(n);
    for (auto* v : {&fx, &fz, &t}) v->resize(forces ? n : 0);
    for (auto* v : {&y, &vy, &wx, &wz}) v->resize(spatial ? n : 0);
    for (auto* v : {&fy, &tx, &tz}) v->resize(spatial && forces ? n : 0);
  }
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

// Where the chunks of a file are (the footer index, or a scan when the footer is missing).
// A chunk holds records (frames of any recording, and events) in the order they were written.
struct ChunkInfo {
  std::uint64_t offset = 0;                    // of the chunk's tag
  std::uint64_t first_step = 0, last_step = 0; // of its records
  std::uint32_t events = 0;
  std::vector<std::uint64_t> first_frame; // per recording: index of its first frame here
  std::vector<std::uint64_t> frames;      // per recording: frames here
  std::uint64_t stored_bytes = 0, raw_bytes = 0;
};

class TrajectoryWriter {
public:
  // A chunk is written when it holds frames_per_chunk frames or about 4 MB.
  TrajectoryWriter(const std::string& path, const TrajectoryHeader& header,
                   std::uint32_t frames_per_chunk = 64);
  // Reopens a file to append at `offset` with the chunk that was being filled (offset() and
  // pending() at a checkpoint; a resumed run): what lies beyond is dropped, and the file
  // continues exactly as it would have without the interruption.
  TrajectoryWriter(const std::string& path, std::uint64_t offset,
                   const std::vector<unsigned char>& pending, std::uint32_t frames_per_chunk = 64);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;
  void write(const Frame& frame);
  void write(const Event& event);
  // Writes the buffered records as a chunk and flushes the file: what was written is safe.
  void flush();
  // Flushes the complete chunks to the file, keeping the chunk being filled in memory.
  void sync();
  std::uint64_t offset() const; // bytes in complete chunks so far (after sync(): the file)
  std::vector<unsigned char> pending() const; // the chunk being filled, for a checkpoint
  // Flushes and writes the footer index; throws TrajectoryError if the data did not reach
  // the file.
  void close();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class TrajectoryReader {
public:
  // Opens a file; refuses a wrong magic, an empty file, a truncated or corrupt header and a
  // format version it does not know (TrajectoryError, with the reason). A file without its
  // footer (a run that was killed) is scanned: its complete chunks all read back, and
  // truncation() says where it ends.
  explicit TrajectoryReader(const std::string& path);
  ~TrajectoryReader();
  TrajectoryReader(const TrajectoryReader&) = delete;
  TrajectoryReader& operator=(const TrajectoryReader&) = delete;
  const TrajectoryHeader& header() const;
  const std::vector<ChunkInfo>& chunks() const;
  // Empty for a complete file; otherwise, for example, "truncated after frame 1234".
  const std::string& truncation() const;
  std::uint64_t frame_count(std::uint32_t recording) const;
  std::uint64_t file_bytes() const;
  std::uint64_t data_end() const; // end of the last complete chunk

  // Streaming, in write order; memory stays bounded by one chunk. next(frame) skips events;
  // next(frame, event) returns 1 for a frame, 2 for an event, 0 at the end. A chunk whose
  // checksum fails throws TrajectoryError naming it.
  bool next(Frame& frame);
  int next(Frame& frame, Event& event);

  // Random access within a recording: by frame index, or the first frame at or after a step.
  // False when there is no such frame. Streaming continues after the frame found.
  bool frame_at(std::uint32_t recording, std::uint64_t index, Frame& frame);
  bool frame_at_step(std::uint32_t recording, std::uint64_t step, Frame& frame);

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// CRC-32 (IEEE 802.3), the checksum of chunks, header and index.
std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc = 0);

} // namespace silo
