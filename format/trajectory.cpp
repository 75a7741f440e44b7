#include "trajectory.hpp"

#include <bit>
#include <cstring>

namespace silo {

static_assert(std::endian::native == std::endian::little, "the format is little-endian");

namespace {

constexpr char magic[8] = {'S', 'I', 'L', 'O', 'T', 'R', 'J', '\0'};
constexpr std::uint32_t frame_tag = 0x314d5246; // "FRM1"
constexpr std::uint32_t max_model_len = 64;
constexpr std::uint64_t max_scene_len = std::uint64_t(1) << 32;

template <class T> void put(std::FILE* f, const T& v) {
  std::fwrite(&v, sizeof v, 1, f);
}
void put_bytes(std::FILE* f, const std::string& s) {
  put<std::uint64_t>(f, s.size());
  std::fwrite(s.data(), 1, s.size(), f);
}

} // namespace

TrajectoryWriter::TrajectoryWriter(const std::string& path, const TrajectoryHeader& h)
    : path_(path) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw TrajectoryError(path + ": cannot create the trajectory file");
  std::fwrite(magic, 1, sizeof magic, f_);
  put<std::uint32_t>(f_, h.version);
  put_bytes(f_, h.model);
  put<std::uint32_t>(f_, h.particles);
  put<double>(f_, h.dt);
  put_bytes(f_, h.scene_toml);
}

TrajectoryWriter::~TrajectoryWriter() {
  if (f_) std::fclose(f_);
}

void TrajectoryWriter::write(const Frame& fr) {
  put<std::uint32_t>(f_, frame_tag);
  put<std::uint64_t>(f_, fr.step);
  put<double>(f_, fr.time);
  put<std::uint32_t>(f_, std::uint32_t(fr.size()));
  std::fwrite(fr.id.data(), sizeof(std::uint32_t), fr.size(), f_);
  for (const auto* v : {&fr.x, &fr.z, &fr.vx, &fr.vz, &fr.w, &fr.fx, &fr.fz, &fr.t})
    std::fwrite(v->data(), sizeof(double), fr.size(), f_);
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
  auto get_bytes = [&](std::string& s, std::uint64_t limit, const char* what) {
    std::uint64_t n = 0;
    get(n, what);
    if (n > limit)
      bad(std::string("the header is corrupt (") + what + " length " + std::to_string(n) + ")");
    s.resize(n);
    if (n && std::fread(s.data(), 1, n, f_) != n)
      bad(std::string("the header is truncated (") + what + ")");
  };
  get(header_.version, "version");
  if (header_.version != 1)
    bad("format version " + std::to_string(header_.version) +
        " is not supported by this silo_replay (it reads version 1)");
  get_bytes(header_.model, max_model_len, "model");
  get(header_.particles, "particle count");
  get(header_.dt, "time step");
  get_bytes(header_.scene_toml, max_scene_len, "scene");
}

TrajectoryReader::~TrajectoryReader() {
  if (f_) std::fclose(f_);
}

bool TrajectoryReader::next(Frame& fr) {
  std::uint32_t tag = 0;
  const std::size_t got = std::fread(&tag, 1, sizeof tag, f_);
  if (got == 0 && std::feof(f_)) return false;
  const std::string where = path_ + ": frame " + std::to_string(frames_read_);
  if (got != sizeof tag) throw TrajectoryError(where + " is truncated");
  if (tag != frame_tag) throw TrajectoryError(where + " is corrupt (bad frame tag)");
  std::uint32_t n = 0;
  if (std::fread(&fr.step, sizeof fr.step, 1, f_) != 1 ||
      std::fread(&fr.time, sizeof fr.time, 1, f_) != 1 || std::fread(&n, sizeof n, 1, f_) != 1)
    throw TrajectoryError(where + " is truncated");
  if (n > header_.particles)
    throw TrajectoryError(where + " is corrupt (" + std::to_string(n) +
                          " particles, the scene has " + std::to_string(header_.particles) + ")");
  fr.id.resize(n);
  if (std::fread(fr.id.data(), sizeof(std::uint32_t), n, f_) != n)
    throw TrajectoryError(where + " is truncated");
  for (auto* v : {&fr.x, &fr.z, &fr.vx, &fr.vz, &fr.w, &fr.fx, &fr.fz, &fr.t}) {
    v->resize(n);
    if (std::fread(v->data(), sizeof(double), n, f_) != n)
      throw TrajectoryError(where + " is truncated");
  }
  ++frames_read_;
  return true;
}

} // namespace silo
