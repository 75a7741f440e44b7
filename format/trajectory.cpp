#include "trajectory.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <unistd.h>
#include <zstd.h>

namespace silo {

static_assert(std::endian::native == std::endian::little, "the format is little-endian");

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xff] ^ (crc >> 8);
  return ~crc;
}

namespace {

constexpr char magic[8] = {'S', 'I', 'L', 'O', 'T', 'R', 'J', '\0'};
constexpr char end_magic[8] = {'S', 'I', 'L', 'O', 'E', 'N', 'D', '\0'};
constexpr std::uint32_t chunk_tag = 0x334b4843; // "CHK3"
constexpr std::uint32_t index_tag = 0x33584449; // "IDX3"
constexpr std::uint8_t rec_frame = 1, rec_event = 2;
constexpr std::uint64_t max_raw_chunk = std::uint64_t(1) << 31;
constexpr std::size_t chunk_raw_target = std::size_t(4) << 20;

struct Out {
  std::vector<unsigned char> b;
  template <class T> void put(const T& v) {
    const auto* p = reinterpret_cast<const unsigned char*>(&v);
    b.insert(b.end(), p, p + sizeof v);
  }
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    b.insert(b.end(), c, c + n);
  }
  void str(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes(s.data(), s.size());
  }
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      b.push_back(static_cast<unsigned char>(v | 0x80));
      v >>= 7;
    }
    b.push_back(static_cast<unsigned char>(v));
  }
  void zigzag(std::int64_t v) { varint((std::uint64_t(v) << 1) ^ std::uint64_t(v >> 63)); }
};

// Bounds-checked reading of a decoded buffer: past the end is corruption, never a crash.
struct In {
  const unsigned char* p;
  const unsigned char* end;
  const std::string* where;
  [[noreturn]] void corrupt() const { throw TrajectoryError(*where + " is corrupt"); }
  template <class T> T get() {
    if (std::size_t(end - p) < sizeof(T)) corrupt();
    T v;
    std::memcpy(&v, p, sizeof v);
    p += sizeof v;
    return v;
  }
  std::string str(std::uint64_t limit) {
    const auto n = get<std::uint64_t>();
    if (n > limit || n > std::uint64_t(end - p)) corrupt();
    std::string s(reinterpret_cast<const char*>(p), n);
    p += n;
    return s;
  }
  std::uint64_t varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p == end) corrupt();
      const unsigned char c = *p++;
      v |= std::uint64_t(c & 0x7f) << shift;
      if (!(c & 0x80)) return v;
    }
    corrupt();
  }
  std::int64_t zigzag() {
    const std::uint64_t u = varint();
    return std::int64_t(u >> 1) ^ -std::int64_t(u & 1);
  }
};

void encode_header(Out& o, const TrajectoryHeader& h) {
  o.str(h.model);
  o.put<std::uint32_t>(h.particles);
  o.put<double>(h.dt);
  o.str(h.scene_toml);
  o.put<std::uint64_t>(h.radius.size());
  o.bytes(h.radius.data(), 8 * h.radius.size());
  o.put<std::uint32_t>(std::uint32_t(h.recordings.size()));
  for (const auto& r : h.recordings) {
    o.str(r.name);
    o.put<std::uint8_t>(r.forces ? 1 : 0);
  }
  const auto& q = h.precision;
  for (double v : {q.position, q.velocity, q.omega, q.force, q.torque}) o.put<double>(v);
}

// The per-recording prediction state of a chunk: the previous stored value of each quantity
// of each particle (zero at the chunk's start, so every chunk decodes on its own).
struct Predictor {
  std::vector<std::array<std::int64_t, 15>> prev; // by particle id, per quantity (Quantities)
  std::vector<std::uint64_t> step;                // of the previous record, by id; ~0: none
  void reset(std::size_t n) {
    prev.assign(n, {});
    step.assign(n, ~std::uint64_t(0));
  }
};

// Quantised positions are predicted from the previous record of the same particle in the
// chunk and the mean of its stored velocities then and now (the trapezoidal rule):
//   x_pred = x_prev + llround(0.5 (v_prev + v_now) q_v (s - s_prev) dt / q_x)
// in integer quanta. Encoder and decoder evaluate exactly this, in IEEE double arithmetic
// without contraction; the residual x - x_pred is what is stored (docs/trajectory-size.md).
inline std::int64_t position_prediction(const Predictor& p, std::uint32_t id, int c,
                                        std::int64_t v_prev, std::int64_t v_now, std::uint64_t step,
                                        double dt, const Precision& q) {
  if (p.step[id] == ~std::uint64_t(0)) return 0;
  const double v = 0.5 * (double(v_prev) + double(v_now)) * q.velocity;
  return p.prev[id][c] + std::llround(v * (double(step - p.step[id]) * dt) / q.position);
}

// The step range, event count and per-recording frame ranges of a chunk, as both the chunk
// header and the footer index store them.
void put_ranges(Out& o, const ChunkInfo& c) {
  o.put<std::uint64_t>(c.first_step);
  o.put<std::uint64_t>(c.last_step);
  o.put<std::uint32_t>(c.events);
  for (std::size_t r = 0; r < c.frames.size(); ++r) {
    o.put<std::uint64_t>(c.first_frame[r]);
    o.put<std::uint64_t>(c.frames[r]);
  }
}

void get_ranges(In& r, ChunkInfo& c, std::size_t recordings) {
  c.first_step = r.get<std::uint64_t>();
  c.last_step = r.get<std::uint64_t>();
  c.events = r.get<std::uint32_t>();
  c.first_frame.resize(recordings);
  c.frames.resize(recordings);
  for (std::size_t k = 0; k < recordings; ++k) {
    c.first_frame[k] = r.get<std::uint64_t>();
    c.frames[k] = r.get<std::uint64_t>();
  }
}

double quantum(const Precision& q, int k) {
  switch (k) {
  case 0:
  case 1:
  case 8:
    return q.position;
  case 2:
  case 3:
  case 9:
    return q.velocity;
  case 4:
  case 10:
  case 11:
    return q.omega;
  case 5:
  case 6:
  case 12:
    return q.force;
  default:
    return q.torque;
  }
}

// A frame's quantities by number: 0 x, 1 z, 2 vx, 3 vz, 4 w, 5 fx, 6 fz, 7 t (the planar
// model's, version 3), then the quasi-2D model's (version 4) 8 y, 9 vy, 10 wx, 11 wz, 12 fy,
// 13 tx, 14 tz. Velocities come before positions (a position's prediction uses its
// velocity); forces (5-7, 12-14) only in recordings that store them.
struct Quantities {
  std::array<std::vector<double>*, 15> q;
  explicit Quantities(Frame& f)
      : q{&f.x, &f.z,  &f.vx, &f.vz, &f.w,  &f.fx, &f.fz, &f.t,
          &f.y, &f.vy, &f.wx, &f.wz, &f.fy, &f.tx, &f.tz} {}
  static constexpr int order[15] = {2, 3, 4, 0, 1, 5, 6, 7, 9, 10, 11, 8, 12, 13, 14};
  static int count(bool spatial) { return spatial ? 15 : 8; }
  static bool is_force(int c) { return (c >= 5 && c <= 7) || c >= 12; }
  static bool is_position(int c) { return c == 0 || c == 1 || c == 8; }
  static int velocity_of(int c) { return c == 8 ? 9 : c + 2; }
  static int slot(int c) { return c == 8 ? 2 : c; } // of its velocity's previous value below
};
using VPrev = std::array<std::int64_t, 3>; // previous vx, vz, vy quanta of a particle
inline VPrev velocities_before(const Predictor& pr, std::uint32_t id) {
  return {pr.prev[id][2], pr.prev[id][3], pr.prev[id][9]};
}

} // namespace

// ---------------------------------------------------------------------------------------
// Writer

struct TrajectoryWriter::Impl {
  std::string path;
  std::FILE* f = nullptr;
  ~Impl() {
    if (f) std::fclose(f);
  }
  TrajectoryHeader h;
  std::uint32_t frames_per_chunk = 64;
  std::uint64_t offset = 0; // end of the last complete chunk
  std::vector<ChunkInfo> index;
  std::vector<std::uint64_t> frame_counts; // per recording, written or buffered
  // The chunk being filled.
  Out raw;
  ChunkInfo cur;
  bool cur_empty = true;
  std::uint32_t cur_frames = 0;
  std::vector<Predictor> pred;

  void start_chunk() {
    raw.b.clear();
    cur = ChunkInfo{};
    cur.first_frame = frame_counts;
    cur.frames.assign(h.recordings.size(), 0);
    cur_empty = true;
    cur_frames = 0;
    for (auto& p : pred) p.reset(h.particles);
  }

  void note_step(std::uint64_t step) {
    if (cur_empty) cur.first_step = step;
    cur.last_step = step;
    cur_empty = false;
  }

  void emit() {
    if (cur_empty) return;
    const std::size_t bound = ZSTD_compressBound(raw.b.size());
    std::vector<unsigned char> z(bound);
    // Level 1: the encoding already removed most redundancy; higher levels cost time for
    // a few per cent of size.
    const std::size_t zn = ZSTD_compress(z.data(), bound, raw.b.data(), raw.b.size(), 1);
    if (ZSTD_isError(zn)) throw TrajectoryError(path + ": compression failed");
    z.resize(zn);
    Out hdr;
    hdr.put<std::uint32_t>(chunk_tag);
    put_ranges(hdr, cur);
    hdr.put<std::uint64_t>(raw.b.size());
    hdr.put<std::uint64_t>(zn);
    std::uint32_t crc = crc32(hdr.b.data(), hdr.b.size());
    crc = crc32(z.data(), z.size(), crc);
    hdr.put<std::uint32_t>(crc);
    cur.offset = offset;
    cur.raw_bytes = raw.b.size();
    cur.stored_bytes = hdr.b.size() + zn;
    // One write per chunk: a kill leaves at most this chunk incomplete.
    hdr.bytes(z.data(), z.size());
    if (std::fwrite(hdr.b.data(), 1, hdr.b.size(), f) != hdr.b.size())
      throw TrajectoryError(path + ": writing the trajectory failed");
    offset += hdr.b.size();
    index.push_back(cur);
    start_chunk();
  }
};

TrajectoryWriter::TrajectoryWriter(const std::string& path, const TrajectoryHeader& header,
                                   std::uint32_t frames_per_chunk)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.path = path;
  m.h = header;
  m.h.version = header.model == "quasi2d" ? 4 : 3;
  m.frames_per_chunk = frames_per_chunk ? frames_per_chunk : 1;
  m.f = std::fopen(path.c_str(), "wb");
  if (!m.f) throw TrajectoryError(path + ": cannot create the trajectory file");
  Out body;
  encode_header(body, m.h);
  Out o;
  o.bytes(magic, sizeof magic);
  o.put<std::uint32_t>(m.h.version);
  o.put<std::uint64_t>(body.b.size());
  o.bytes(body.b.data(), body.b.size());
  o.put<std::uint32_t>(crc32(body.b.data(), body.b.size()));
  if (std::fwrite(o.b.data(), 1, o.b.size(), m.f) != o.b.size() || std::fflush(m.f) != 0)
    throw TrajectoryError(path + ": writing the trajectory failed");
  m.offset = o.b.size();
  m.frame_counts.assign(m.h.recordings.size(), 0);
  m.pred.resize(m.h.recordings.size());
  m.start_chunk();
}

TrajectoryWriter::TrajectoryWriter(const std::string& path, std::uint64_t offset,
                                   const std::vector<unsigned char>& pending,
                                   std::uint32_t frames_per_chunk)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.path = path;
  m.frames_per_chunk = frames_per_chunk ? frames_per_chunk : 1;
  if (truncate(path.c_str(), off_t(offset)) != 0)
    throw TrajectoryError(path + ": cannot cut the trajectory back to the checkpoint");
  {
    TrajectoryReader r(path); // scans the chunks up to `offset`
    if (r.data_end() != offset)
      throw TrajectoryError(path + ": the checkpoint's offset is not a chunk boundary");
    m.h = r.header();
    m.index = r.chunks();
    for (std::uint32_t k = 0; k < m.h.recordings.size(); ++k)
      m.frame_counts.push_back(r.frame_count(k));
  }
  m.f = std::fopen(path.c_str(), "ab");
  if (!m.f) throw TrajectoryError(path + ": cannot reopen the trajectory file to resume");
  m.offset = offset;
  m.pred.resize(m.h.recordings.size());
  m.start_chunk();
  // The chunk that was being filled at the checkpoint.
  const std::string w = path + ": the checkpoint's pending chunk";
  In r{pending.data(), pending.data() + pending.size(), &w};
  const auto nraw = r.get<std::uint64_t>();
  if (nraw > max_raw_chunk || nraw > pending.size()) r.corrupt();
  m.raw.b.assign(r.p, r.p + nraw);
  r.p += nraw;
  m.cur_empty = r.get<std::uint8_t>() != 0;
  m.cur_frames = r.get<std::uint32_t>();
  m.cur.first_step = r.get<std::uint64_t>();
  m.cur.last_step = r.get<std::uint64_t>();
  m.cur.events = r.get<std::uint32_t>();
  for (std::size_t k = 0; k < m.h.recordings.size(); ++k) {
    m.cur.first_frame[k] = r.get<std::uint64_t>();
    m.cur.frames[k] = r.get<std::uint64_t>();
    m.frame_counts[k] = r.get<std::uint64_t>();
    for (auto& a : m.pred[k].prev)
      for (auto& v : a) v = r.get<std::int64_t>();
    for (auto& s : m.pred[k].step) s = r.get<std::uint64_t>();
  }
}

std::vector<unsigned char> TrajectoryWriter::pending() const {
  const auto& m = *impl_;
  Out o;
  o.put<std::uint64_t>(m.raw.b.size());
  o.bytes(m.raw.b.data(), m.raw.b.size());
  o.put<std::uint8_t>(m.cur_empty ? 1 : 0);
  o.put<std::uint32_t>(m.cur_frames);
  o.put<std::uint64_t>(m.cur.first_step);
  o.put<std::uint64_t>(m.cur.last_step);
  o.put<std::uint32_t>(m.cur.events);
  for (std::size_t k = 0; k < m.h.recordings.size(); ++k) {
    o.put<std::uint64_t>(m.cur.first_frame[k]);
    o.put<std::uint64_t>(m.cur.frames[k]);
    o.put<std::uint64_t>(m.frame_counts[k]);
    for (const auto& a : m.pred[k].prev)
      for (auto v : a) o.put<std::int64_t>(v);
    for (auto s : m.pred[k].step) o.put<std::uint64_t>(s);
  }
  return o.b;
}

void TrajectoryWriter::sync() {
  if (std::fflush(impl_->f) != 0)
    throw TrajectoryError(impl_->path + ": writing the trajectory failed");
}

TrajectoryWriter::~TrajectoryWriter() = default;

std::uint64_t TrajectoryWriter::offset() const {
  return impl_->offset;
}

void TrajectoryWriter::write(const Frame& fr) {
  auto& m = *impl_;
  if (fr.recording >= m.h.recordings.size()) throw TrajectoryError(m.path + ": no such recording");
  const bool forces = m.h.recordings[fr.recording].forces;
  const std::size_t n = fr.size();
  m.note_step(fr.step);
  Out& o = m.raw;
  o.put<std::uint8_t>(rec_frame);
  o.put<std::uint32_t>(fr.recording);
  o.put<std::uint64_t>(fr.step);
  o.put<double>(fr.time);
  o.varint(n);
  std::uint32_t last = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (fr.id[k] >= m.h.particles || (k && fr.id[k] <= last))
      throw TrajectoryError(m.path + ": frame ids must be ascending and below the particle count");
    o.varint(k ? fr.id[k] - last : fr.id[k]);
    last = fr.id[k];
  }
  const Quantities q(const_cast<Frame&>(fr)); // read only
  auto& pr = m.pred[fr.recording];
  const bool predict = m.h.precision.position > 0 && m.h.precision.velocity > 0;
  std::vector<VPrev> v_prev(n);
  for (std::size_t k = 0; k < n; ++k) v_prev[k] = velocities_before(pr, fr.id[k]);
  for (int oc = 0; oc < Quantities::count(m.h.version == 4); ++oc) {
    const int c = Quantities::order[oc];
    if (!forces && Quantities::is_force(c)) continue;
    const auto& v = *q.q[c];
    if (v.size() != n) throw TrajectoryError(m.path + ": a frame quantity has the wrong length");
    const double qu = quantum(m.h.precision, c);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t id = fr.id[k];
      std::int64_t cur;
      if (qu == 0.0) {
        cur = std::bit_cast<std::int64_t>(v[k]);
        o.varint(std::uint64_t(cur ^ pr.prev[id][c]));
      } else {
        const double s = v[k] / qu;
        if (!(std::fabs(s) < 4e18))
          throw TrajectoryError(m.path + ": value " + std::to_string(v[k]) +
                                " cannot be stored at a quantum of " + std::to_string(qu));
        cur = std::llround(s);
        const std::int64_t base =
            (Quantities::is_position(c) && predict)
                ? position_prediction(pr, id, c, v_prev[k][Quantities::slot(c)],
                                      pr.prev[id][Quantities::velocity_of(c)], fr.step, m.h.dt,
                                      m.h.precision)
                : pr.prev[id][c];
        o.zigzag(cur - base);
      }
      pr.prev[id][c] = cur;
    }
  }
  for (std::size_t k = 0; k < n; ++k) pr.step[fr.id[k]] = fr.step;
  ++m.frame_counts[fr.recording];
  ++m.cur.frames[fr.recording];
  if (++m.cur_frames >= m.frames_per_chunk || o.b.size() >= chunk_raw_target) m.emit();
}

void TrajectoryWriter::write(const Event& e) {
  auto& m = *impl_;
  m.note_step(e.step);
  Out& o = m.raw;
  o.put<std::uint8_t>(rec_event);
  o.put<std::uint32_t>(std::uint32_t(e.kind));
  o.put<std::uint64_t>(e.step);
  o.put<double>(e.time);
  o.put<double>(e.value);
  o.varint(e.ids.size());
  for (auto id : e.ids) o.varint(id);
  ++m.cur.events;
  if (o.b.size() >= chunk_raw_target) m.emit();
}

void TrajectoryWriter::flush() {
  auto& m = *impl_;
  m.emit();
  if (std::fflush(m.f) != 0) throw TrajectoryError(m.path + ": writing the trajectory failed");
}

void TrajectoryWriter::close() {
  auto& m = *impl_;
  if (!m.f) return;
  m.emit();
  Out o;
  o.put<std::uint32_t>(index_tag);
  o.put<std::uint64_t>(m.index.size());
  for (const auto& c : m.index) {
    o.put<std::uint64_t>(c.offset);
    put_ranges(o, c);
    o.put<std::uint64_t>(c.stored_bytes);
    o.put<std::uint64_t>(c.raw_bytes);
  }
  o.put<std::uint32_t>(crc32(o.b.data(), o.b.size()));
  o.put<std::uint64_t>(m.offset);
  o.bytes(end_magic, sizeof end_magic);
  const bool ok = std::fwrite(o.b.data(), 1, o.b.size(), m.f) == o.b.size() &&
                  std::fflush(m.f) == 0 && !std::ferror(m.f);
  const bool closed = std::fclose(m.f) == 0;
  m.f = nullptr;
  if (!ok || !closed) throw TrajectoryError(m.path + ": writing the trajectory failed");
}

// ---------------------------------------------------------------------------------------
// Reader

struct TrajectoryReader::Impl {
  std::string path;
  std::FILE* f = nullptr;
  ~Impl() { // also when the constructor throws: no file is left open
    if (f) std::fclose(f);
  }
  TrajectoryHeader h;
  std::vector<ChunkInfo> chunks;
  std::string truncation;
  std::uint64_t data_start = 0, data_end = 0, file_bytes = 0;
  std::size_t next_chunk = 0;
  // The decoded chunk.
  std::vector<unsigned char> raw;
  In in{nullptr, nullptr, nullptr};
  std::string where;
  std::vector<Predictor> pred;
  std::vector<VPrev> v_prev;
  bool loaded = false;

  [[noreturn]] void bad(const std::string& what) const {
    throw TrajectoryError(path + ": " + what);
  }

  std::size_t chunk_header_bytes() const {
    return 4 + 8 + 8 + 4 + 16 * h.recordings.size() + 8 + 8 + 4;
  }

  bool read_at(std::uint64_t off, void* p, std::size_t n) {
    if (std::fseek(f, long(off), SEEK_SET) != 0) return false;
    return std::fread(p, 1, n, f) == n;
  }

  // Parses a chunk header at `off` into c; false if the file ends within it.
  bool chunk_header(std::uint64_t off, ChunkInfo& c, std::uint32_t& crc, std::uint32_t& tag) {
    std::vector<unsigned char> b(chunk_header_bytes());
    if (off + b.size() > file_bytes) return false;
    if (!read_at(off, b.data(), b.size())) return false;
    const std::string w = "chunk at byte " + std::to_string(off);
    In r{b.data(), b.data() + b.size(), &w};
    tag = r.get<std::uint32_t>();
    if (tag != chunk_tag) return true;
    c.offset = off;
    get_ranges(r, c, h.recordings.size());
    c.raw_bytes = r.get<std::uint64_t>();
    const std::uint64_t zn = r.get<std::uint64_t>();
    crc = r.get<std::uint32_t>();
    // (A payload longer than the file cannot be whole; kept from wrapping the sum around.)
    c.stored_bytes = zn > file_bytes ? std::numeric_limits<std::uint64_t>::max() : b.size() + zn;
    return true;
  }

  void scan() {
    // No usable footer: walk the chunks from the header on.
    chunks.clear();
    auto frames = [&] { // in the whole chunks found so far
      std::uint64_t n = 0;
      for (const auto& k : chunks)
        for (auto f : k.frames) n += f;
      return std::to_string(n);
    };
    std::uint64_t off = data_start;
    while (off < file_bytes) {
      ChunkInfo c;
      std::uint32_t crc = 0, tag = 0;
      const bool whole = chunk_header(off, c, crc, tag);
      if (whole && tag == index_tag) break; // a footer we could not use
      if (whole && tag != chunk_tag)
        bad("chunk at byte " + std::to_string(off) + " is corrupt (bad tag)");
      if (!whole || c.raw_bytes > max_raw_chunk || c.stored_bytes > file_bytes - off) {
        truncation = "truncated after frame " + frames() + " (byte " + std::to_string(off) +
                     " of " + std::to_string(file_bytes) + "): the last chunk is incomplete";
        break;
      }
      chunks.push_back(c);
      off += c.stored_bytes;
    }
    if (truncation.empty() && off >= file_bytes) { // whole chunks, but no footer after them
      truncation = "ends after frame " + frames() + " (byte " + std::to_string(off) +
                   ") without its index: the writer did not close it (killed, or still "
                   "writing), so later frames may be missing";
    }
    data_end = off;
  }

  bool read_footer() {
    if (file_bytes < data_start + 16) return false;
    unsigned char tail[16];
    if (!read_at(file_bytes - 16, tail, 16) || std::memcmp(tail + 8, end_magic, 8) != 0)
      return false;
    std::uint64_t idx;
    std::memcpy(&idx, tail, 8);
    if (idx < data_start || idx > file_bytes - 16) return false;
    std::vector<unsigned char> b(file_bytes - 16 - idx);
    if (b.size() < 16 || !read_at(idx, b.data(), b.size())) return false;
    std::uint32_t stored_crc;
    std::memcpy(&stored_crc, b.data() + b.size() - 4, 4);
    if (crc32(b.data(), b.size() - 4) != stored_crc) return false;
    const std::string w = "the footer index";
    In r{b.data(), b.data() + b.size() - 4, &w};
    if (r.get<std::uint32_t>() != index_tag) return false;
    const auto n = r.get<std::uint64_t>();
    if (n > b.size()) return false;
    chunks.resize(n);
    for (auto& c : chunks) {
      c.offset = r.get<std::uint64_t>();
      get_ranges(r, c, h.recordings.size());
      c.stored_bytes = r.get<std::uint64_t>();
      c.raw_bytes = r.get<std::uint64_t>();
      if (c.offset < data_start || c.offset > idx || c.stored_bytes > idx - c.offset ||
          c.stored_bytes < chunk_header_bytes())
        return false;
    }
    data_end = idx;
    return true;
  }

  void load(std::size_t k) {
    const ChunkInfo& c = chunks[k];
    where = path + ": chunk " + std::to_string(k) + " (byte " + std::to_string(c.offset) + ")";
    ChunkInfo check;
    std::uint32_t crc = 0, tag = 0;
    if (!chunk_header(c.offset, check, crc, tag) || tag != chunk_tag)
      throw TrajectoryError(where + " is corrupt (bad chunk header)");
    const std::size_t hb = chunk_header_bytes();
    if (check.stored_bytes != c.stored_bytes || check.raw_bytes > max_raw_chunk ||
        c.stored_bytes < hb)
      throw TrajectoryError(where + " is corrupt (its size disagrees with the index)");
    std::vector<unsigned char> b(c.stored_bytes);
    if (!read_at(c.offset, b.data(), b.size())) throw TrajectoryError(where + " is truncated");
    std::uint32_t got = crc32(b.data(), hb - 4);
    got = crc32(b.data() + hb, b.size() - hb, got);
    if (got != crc) throw TrajectoryError(where + ": checksum error (the data is damaged)");
    raw.resize(check.raw_bytes);
    const std::size_t n = ZSTD_decompress(raw.data(), raw.size(), b.data() + hb, b.size() - hb);
    if (ZSTD_isError(n) || n != raw.size()) throw TrajectoryError(where + " is corrupt (zstd)");
    in = In{raw.data(), raw.data() + raw.size(), &where};
    for (auto& p : pred) p.reset(h.particles);
    loaded = true;
  }

  int pop(Frame& fr, Event& ev) {
    while (!loaded || in.p == in.end) {
      if (next_chunk >= chunks.size()) return 0;
      load(next_chunk++);
    }
    const auto type = in.get<std::uint8_t>();
    if (type == rec_event) {
      const auto kind = in.get<std::uint32_t>();
      if (kind < 1 || kind > 5) in.corrupt();
      ev.kind = Event::Kind(kind);
      ev.step = in.get<std::uint64_t>();
      ev.time = in.get<double>();
      ev.value = in.get<double>();
      const auto n = in.varint();
      if (n > h.particles) in.corrupt();
      ev.ids.resize(n);
      for (auto& id : ev.ids) {
        const auto v = in.varint();
        if (v >= h.particles) in.corrupt();
        id = std::uint32_t(v);
      }
      return 2;
    }
    if (type != rec_frame) in.corrupt();
    fr.recording = in.get<std::uint32_t>();
    if (fr.recording >= h.recordings.size()) in.corrupt();
    fr.step = in.get<std::uint64_t>();
    fr.time = in.get<double>();
    const auto n = in.varint();
    if (n > h.particles) in.corrupt();
    fr.id.resize(n);
    std::uint64_t id = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto d = in.varint();
      if (k && d == 0) in.corrupt();
      id = k ? id + d : d;
      if (id >= h.particles) in.corrupt();
      fr.id[k] = std::uint32_t(id);
    }
    const bool forces = h.recordings[fr.recording].forces;
    const Quantities q(fr);
    auto& pr = pred[fr.recording];
    const bool predict = h.precision.position > 0 && h.precision.velocity > 0;
    v_prev.resize(n);
    for (std::size_t k = 0; k < n; ++k) v_prev[k] = velocities_before(pr, fr.id[k]);
    const int count = Quantities::count(h.version == 4);
    for (int c = count; c < 15; ++c) q.q[c]->clear(); // a planar frame has no 3-D quantities
    for (int oc = 0; oc < count; ++oc) {
      const int c = Quantities::order[oc];
      auto& v = *q.q[c];
      if (Quantities::is_force(c) && !forces) {
        v.clear();
        continue;
      }
      v.resize(n);
      const double qu = quantum(h.precision, c);
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t id = fr.id[k];
        std::int64_t& p = pr.prev[id][c];
        if (qu == 0.0) {
          p = std::int64_t(in.varint()) ^ p;
          v[k] = std::bit_cast<double>(p);
        } else {
          const std::int64_t base =
              (Quantities::is_position(c) && predict)
                  ? position_prediction(pr, id, c, v_prev[k][Quantities::slot(c)],
                                        pr.prev[id][Quantities::velocity_of(c)], fr.step, h.dt,
                                        h.precision)
                  : p;
          p = base + in.zigzag();
          v[k] = double(p) * qu;
        }
      }
    }
    for (std::size_t k = 0; k < n; ++k) pr.step[fr.id[k]] = fr.step;
    return 1;
  }
};

TrajectoryReader::TrajectoryReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.path = path;
  m.f = std::fopen(path.c_str(), "rb");
  if (!m.f) m.bad("cannot open the trajectory file");
  std::fseek(m.f, 0, SEEK_END);
  m.file_bytes = std::uint64_t(std::ftell(m.f));
  std::fseek(m.f, 0, SEEK_SET);
  if (m.file_bytes == 0) m.bad("the file is empty");
  char mg[8];
  const std::size_t got = std::fread(mg, 1, sizeof mg, m.f);
  if (got < sizeof mg || std::memcmp(mg, magic, sizeof mg) != 0)
    m.bad("not a silo trajectory (wrong magic bytes)");
  std::uint32_t version = 0;
  std::uint64_t body_len = 0;
  if (std::fread(&version, 4, 1, m.f) != 1) m.bad("the header is truncated (version)");
  if (version != 3 && version != 4)
    m.bad("format version " + std::to_string(version) +
          (version > 4 ? " is newer than this build reads (3 and 4): update silo"
                       : " is older than this build reads (3 and 4)"));
  if (std::fread(&body_len, 8, 1, m.f) != 1) m.bad("the header is truncated (length)");
  if (body_len > m.file_bytes)
    m.bad("the header is truncated (it claims " + std::to_string(body_len) + " bytes)");
  std::vector<unsigned char> body(body_len);
  std::uint32_t crc = 0;
  if (std::fread(body.data(), 1, body_len, m.f) != body_len || std::fread(&crc, 4, 1, m.f) != 1)
    m.bad("the header is truncated");
  if (crc32(body.data(), body.size()) != crc) m.bad("the header is corrupt (checksum error)");
  const std::string w = path + ": the header";
  In r{body.data(), body.data() + body.size(), &w};
  auto& h = m.h;
  h.version = version;
  h.model = r.str(256);
  if ((version == 4) != (h.model == "quasi2d"))
    m.bad("the header is corrupt (model \"" + h.model.substr(0, 32) + "\" in a version " +
          std::to_string(version) + " file)");
  h.particles = r.get<std::uint32_t>();
  if (h.particles > (1u << 28)) r.corrupt(); // far beyond any scene; guards the allocations
  h.dt = r.get<double>();
  h.scene_toml = r.str(std::uint64_t(1) << 32);
  const auto nr = r.get<std::uint64_t>();
  if (nr > h.particles) r.corrupt();
  h.radius.resize(nr);
  for (auto& v : h.radius) v = r.get<double>();
  const auto nrec = r.get<std::uint32_t>();
  if (nrec > 64) r.corrupt();
  h.recordings.resize(nrec);
  for (auto& rec : h.recordings) {
    rec.name = r.str(256);
    rec.forces = r.get<std::uint8_t>() != 0;
  }
  auto& q = h.precision;
  for (double* v : {&q.position, &q.velocity, &q.omega, &q.force, &q.torque}) *v = r.get<double>();
  m.data_start = 8 + 4 + 8 + body_len + 4;
  m.pred.resize(nrec);
  if (!m.read_footer()) m.scan();
}

TrajectoryReader::~TrajectoryReader() = default;

const TrajectoryHeader& TrajectoryReader::header() const {
  return impl_->h;
}
const std::vector<ChunkInfo>& TrajectoryReader::chunks() const {
  return impl_->chunks;
}
const std::string& TrajectoryReader::truncation() const {
  return impl_->truncation;
}
std::uint64_t TrajectoryReader::file_bytes() const {
  return impl_->file_bytes;
}
std::uint64_t TrajectoryReader::data_end() const {
  return impl_->data_end;
}

std::uint64_t TrajectoryReader::frame_count(std::uint32_t recording) const {
  std::uint64_t n = 0;
  for (const auto& c : impl_->chunks)
    if (recording < c.frames.size()) n += c.frames[recording];
  return n;
}

int TrajectoryReader::next(Frame& frame, Event& event) {
  return impl_->pop(frame, event);
}

bool TrajectoryReader::next(Frame& frame) {
  Event e;
  int k;
  while ((k = impl_->pop(frame, e)) == 2) {
  }
  return k == 1;
}

bool TrajectoryReader::frame_at(std::uint32_t recording, std::uint64_t index, Frame& frame) {
  auto& m = *impl_;
  if (recording >= m.h.recordings.size()) return false;
  for (std::size_t k = 0; k < m.chunks.size(); ++k) {
    const auto& c = m.chunks[k];
    if (index < c.first_frame[recording] || index >= c.first_frame[recording] + c.frames[recording])
      continue;
    m.load(k);
    m.next_chunk = k + 1;
    std::uint64_t at = c.first_frame[recording];
    Event e;
    int kind;
    while ((kind = m.pop(frame, e)) != 0)
      if (kind == 1 && frame.recording == recording && at++ == index) return true;
    return false;
  }
  return false;
}

bool TrajectoryReader::frame_at_step(std::uint32_t recording, std::uint64_t step, Frame& frame) {
  auto& m = *impl_;
  if (recording >= m.h.recordings.size()) return false;
  for (std::size_t k = 0; k < m.chunks.size(); ++k) {
    const auto& c = m.chunks[k];
    if (c.frames[recording] == 0 || c.last_step < step) continue;
    m.load(k);
    m.next_chunk = k + 1;
    Event e;
    int kind;
    while ((kind = m.pop(frame, e)) != 0)
      if (kind == 1 && frame.recording == recording && frame.step >= step) return true;
    return false;
  }
  return false;
}

} // namespace silo
