#include "trajectory.hpp"

#include <bit>
#include <cstring>

#include <unistd.h>

namespace silo {

static_assert(std::endian::native == std::endian::little, "the format is little-endian");

namespace {

constexpr char magic[8] = {'S', 'I', 'L', 'O', 'T', 'R', 'J', '\0'};
constexpr std::uint32_t frame_tag = 0x324d5246; // "FRM2"
constexpr std::uint32_t event_tag = 0x31545645; // "EVT1"
constexpr std::uint64_t max_name_len = 256;
constexpr std::uint64_t max_scene_len = std::uint64_t(1) << 32;
constexpr std::uint32_t max_recordings = 64;

} // namespace

void TrajectoryWriter::put(const void* data, std::size_t bytes) {
  std::fwrite(data, 1, bytes, f_);
  offset_ += bytes;
}

TrajectoryWriter::TrajectoryWriter(const std::string& path, const TrajectoryHeader& h)
    : path_(path) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw TrajectoryError(path + ": cannot create the trajectory file");
  auto u32 = [&](std::uint32_t v) { put(&v, sizeof v); };
  auto str = [&](const std::string& s) {
    const std::uint64_t n = s.size();
    put(&n, sizeof n);
    put(s.data(), s.size());
  };
  put(magic, sizeof magic);
  u32(h.version);
  str(h.model);
  u32(h.particles);
  put(&h.dt, sizeof h.dt);
  str(h.scene_toml);
  u32(std::uint32_t(h.recordings.size()));
  for (const auto& r : h.recordings) str(r);
}

TrajectoryWriter::TrajectoryWriter(const std::string& path, std::uint64_t offset) : path_(path) {
  f_ = std::fopen(path.c_str(), "r+b");
  if (!f_) throw TrajectoryError(path + ": cannot reopen the trajectory file to resume");
  std::fseek(f_, 0, SEEK_END);
  if (std::uint64_t(std::ftell(f_)) < offset)
    throw TrajectoryError(path + ": shorter than the checkpoint says; cannot resume");
  std::fclose(f_);
  if (truncate(path.c_str(), off_t(offset)) != 0)
    throw TrajectoryError(path + ": cannot cut the trajectory back to the checkpoint");
  f_ = std::fopen(path.c_str(), "ab");
  if (!f_) throw TrajectoryError(path + ": cannot reopen the trajectory file to resume");
  offset_ = offset;
}

TrajectoryWriter::~TrajectoryWriter() {
  if (f_) std::fclose(f_);
}

void TrajectoryWriter::write(const Frame& fr) {
  const std::uint32_t tag = frame_tag, n = std::uint32_t(fr.size());
  put(&tag, 4);
  put(&fr.recording, 4);
  put(&fr.step, 8);
  put(&fr.time, 8);
  put(&n, 4);
  put(fr.id.data(), 4 * fr.size());
  for (const auto* v : {&fr.x, &fr.z, &fr.vx, &fr.vz, &fr.w, &fr.fx, &fr.fz, &fr.t})
    put(v->data(), 8 * fr.size());
}

void TrajectoryWriter::write(const Event& e) {
  const std::uint32_t tag = event_tag, kind = std::uint32_t(e.kind),
                      n = std::uint32_t(e.ids.size());
  put(&tag, 4);
  put(&kind, 4);
  put(&e.step, 8);
  put(&e.time, 8);
  put(&e.value, 8);
  put(&n, 4);
  put(e.ids.data(), 4 * e.ids.size());
}

void TrajectoryWriter::flush() {
  if (f_ && std::fflush(f_) != 0) throw TrajectoryError(path_ + ": writing the trajectory failed");
}

void TrajectoryWriter::close() {
  if (!f_) return;
  const bool ok = std::fflush(f_) == 0 && !std::ferror(f_);
  const bool closed = std::fclose(f_) == 0;
  f_ = nullptr;
  if (!ok || !closed) throw TrajectoryError(path_ + ": writing the trajectory failed");
}

TrajectoryReader::TrajectoryReader(const std::string& path) : path_(path) {
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throw TrajectoryError(path + ": cannot open the trajectory file");
  auto bad = [&](const std::string& what) { throw TrajectoryError(path + ": " + what); };
  char m[8];
  const std::size_t got = std::fread(m, 1, sizeof m, f_);
  if (got == 0) bad("the file is empty");
  if (got < sizeof m || std::memcmp(m, magic, sizeof m) != 0)
    bad("not a silo trajectory (wrong magic bytes)");
  auto get = [&](auto& v, const char* what) {
    if (std::fread(&v, sizeof v, 1, f_) != 1)
      bad(std::string("the header is truncated (") + what + ")");
  };
  auto get_str = [&](std::string& s, std::uint64_t limit, const char* what) {
    std::uint64_t n = 0;
    get(n, what);
    if (n > limit)
      bad(std::string("the header is corrupt (") + what + " length " + std::to_string(n) + ")");
    s.resize(n);
    if (n && std::fread(s.data(), 1, n, f_) != n)
      bad(std::string("the header is truncated (") + what + ")");
  };
  get(header_.version, "version");
  if (header_.version != 2)
    bad("format version " + std::to_string(header_.version) +
        " is not supported by this build (it reads version 2)");
  get_str(header_.model, max_name_len, "model");
  get(header_.particles, "particle count");
  get(header_.dt, "time step");
  get_str(header_.scene_toml, max_scene_len, "scene");
  std::uint32_t nrec = 0;
  get(nrec, "recording count");
  if (nrec > max_recordings) bad("the header is corrupt (" + std::to_string(nrec) + " recordings)");
  header_.recordings.resize(nrec);
  for (auto& r : header_.recordings) get_str(r, max_name_len, "recording name");
}

TrajectoryReader::~TrajectoryReader() {
  if (f_) std::fclose(f_);
}

bool TrajectoryReader::next(Frame& fr) {
  Event e;
  int kind;
  while ((kind = next(fr, e)) == 2) {
  }
  return kind == 1;
}

int TrajectoryReader::next(Frame& fr, Event& ev) {
  std::uint32_t tag = 0;
  const std::size_t got = std::fread(&tag, 1, sizeof tag, f_);
  if (got == 0 && std::feof(f_)) return 0;
  const std::string where = path_ + ": record " + std::to_string(records_read_);
  auto read = [&](void* p, std::size_t bytes) {
    if (bytes && std::fread(p, 1, bytes, f_) != bytes)
      throw TrajectoryError(where + " is truncated");
  };
  if (got != sizeof tag) throw TrajectoryError(where + " is truncated");
  std::uint32_t n = 0;
  if (tag == frame_tag) {
    read(&fr.recording, 4);
    read(&fr.step, 8);
    read(&fr.time, 8);
    read(&n, 4);
    if (fr.recording >= header_.recordings.size())
      throw TrajectoryError(where + " is corrupt (recording " + std::to_string(fr.recording) + ")");
    if (n > header_.particles)
      throw TrajectoryError(where + " is corrupt (" + std::to_string(n) +
                            " particles, the scene has " + std::to_string(header_.particles) + ")");
    fr.id.resize(n);
    read(fr.id.data(), 4 * std::size_t(n));
    for (auto* v : {&fr.x, &fr.z, &fr.vx, &fr.vz, &fr.w, &fr.fx, &fr.fz, &fr.t}) {
      v->resize(n);
      read(v->data(), 8 * std::size_t(n));
    }
    ++records_read_;
    return 1;
  }
  if (tag == event_tag) {
    std::uint32_t kind = 0;
    read(&kind, 4);
    read(&ev.step, 8);
    read(&ev.time, 8);
    read(&ev.value, 8);
    read(&n, 4);
    if (kind < 1 || kind > 5) throw TrajectoryError(where + " is corrupt (event kind)");
    if (n > header_.particles) throw TrajectoryError(where + " is corrupt (event size)");
    ev.kind = Event::Kind(kind);
    ev.ids.resize(n);
    read(ev.ids.data(), 4 * std::size_t(n));
    ++records_read_;
    return 2;
  }
  throw TrajectoryError(where + " is corrupt (unknown record tag)");
}

} // namespace silo
