#include "protocol.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <optional>
#include <sstream>
#include <unistd.h>
#include <utility>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "cell_grid.hpp"
#include "contact_test.hpp"
#include "pair_kernel_simd.hpp"
#include "recorder.hpp"
#include "rng.hpp"
#include "stability.hpp"
#include "state_io.hpp"
#include "trajectory.hpp"
#include "wall_geometry.hpp"

namespace silo {

namespace {

namespace fs = std::filesystem;

enum Phase : std::uint32_t { fill = 0, settle, warmup, record_consecutive, record_averages, done };
const char* const phase_names[] = {
    "fill", "settle", "warmup", "record_consecutive", "record_averages", "done"};

// Everything the protocol needs to continue exactly where it stopped (saved in checkpoints).
struct State {
  std::uint32_t phase = fill;
  std::uint32_t batch = 0;      // fill batches inserted so far
  std::uint64_t phase_step = 0; // steps since the phase began
  std::uint64_t batch_end = 0;  // world step at which the next batch goes in
  std::uint64_t exits = 0;      // since opening
  std::uint64_t exits_since_removal = 0;
  double last_exit_time = 0.0;
  std::uint64_t reinserted = 0;
  std::uint32_t waiting_for_exit = 0; // an arch was removed and no exit followed yet
  double removal_time = 0.0;
  std::uint32_t layers_removed = 0;
  std::uint32_t unresolved = 0;     // the clog could not be cleared
  std::uint64_t frames[2] = {0, 0}; // consecutive, averages
  std::uint64_t janssen_samples = 0;
  double record_start = -1.0;     // time the recording began
  double clogged_in_record = 0.0; // s of clogged time during the recording
  std::uint64_t opened_step = 0;
  double phase_wall[done] = {0, 0, 0, 0, 0};
  double record_wall[2] = {0, 0}; // s spent capturing, encoding and writing frames
  std::uint64_t phase_steps[done] = {0, 0, 0, 0, 0};
  double phase_particle_steps[done] = {0, 0, 0, 0, 0};
};

struct Clog {
  double onset_time;
  std::uint64_t detection_step;
  double detection_time;
  std::uint64_t avalanche;
  std::uint32_t layers = 1;
};

constexpr char state_magic[8] = {'S', 'I', 'L', 'O', 'C', 'K', 'P', '1'};

class SiloRun {
public:
  SiloRun(const Scene& scene, const SiloOptions& opt)
      : s_(scene), q_(scene.silo), opt_(opt), world_(make_silo_world(scene)), rng_(q_.seed),
        checks_(scene, assess(scene, fastest_speed(scene))) {
    d_ = q_.diameter;
    width_ = q_.width_d * d_;
    height_ = q_.height_d * d_;
    outlet_ = q_.outlet_d * d_;
    exited_.assign(q_.particles, 0);
    janssen_left_.assign(std::size_t(std::ceil(q_.height_d * 2)) + 1, 0.0);
    janssen_right_ = janssen_left_;
    world_.track_wall_forces({0, 1});
    world_.watch_below(0.0); // the exits, after every step
  }

  RunResult run();

private:
  static World make_silo_world(const Scene& s) {
    Scene copy = s;
    copy.particles.clear();
    copy.walls.clear();
    const double w = s.silo.width_d * s.silo.diameter;
    copy.walls = {{Wall::Kind::plane, {0.0, 0.0}, {1.0, 0.0}, {}, {}},
                  {Wall::Kind::plane, {w, 0.0}, {-1.0, 0.0}, {}, {}},
                  {Wall::Kind::plane, {0.0, 0.0}, {0.0, 1.0}, {}, {}}};
    copy.skin = s.resolved_skin();
    return make_world(copy);
  }

  // Every particle's radius, drawn before anything else (the trajectory header lists them).
  void draw_radii() {
    const double p = q_.polydispersity;
    radii_.resize(q_.particles);
    for (auto& r : radii_) r = 0.5 * d_ * (p > 0 ? rng_.uniform(1 - p, 1 + p) : 1.0);
  }
  // The insertion velocity with its noise (quasi2d: vy noise too, drawn after the others).
  Vec3 insert_velocity() {
    Vec3 v{q_.insert_velocity.x + rng_.uniform(-q_.insert_noise, q_.insert_noise), 0.0,
           q_.insert_velocity.z + rng_.uniform(-q_.insert_noise, q_.insert_noise)};
    if (s_.quasi2d()) v.y = rng_.uniform(-q_.insert_noise, q_.insert_noise);
    return v;
  }
  // quasi2d: a random y with the sphere of radius r inside the box; planar: 0 (no draw).
  double insert_y(double r) {
    if (!s_.quasi2d()) return 0.0;
    const double room = 0.5 * s_.depth() - r;
    return room > 0.0 ? rng_.uniform(-room, room) : 0.0;
  }
  // The walls after the opening: the side walls, the bottom on both sides of the outlet
  // (segments whose ends are the outlet edges) and, quasi2d, the front and back walls.
  std::vector<Wall> open_walls() const {
    const double a = 0.5 * (width_ - outlet_), b = 0.5 * (width_ + outlet_);
    std::vector<Wall> walls{world_.walls()[0], world_.walls()[1]};
    walls.push_back({Wall::Kind::segment, {}, {}, {0.0, 0.0}, {a, 0.0}});
    walls.push_back({Wall::Kind::segment, {}, {}, {b, 0.0}, {width_, 0.0}});
    if (s_.quasi2d())
      walls.push_back(front_wall(s_.depth())), walls.push_back(back_wall(s_.depth()));
    return walls;
  }
  double highest() const {
    double z = 0.0;
    for (double v : world_.particles().z) z = std::max(z, v);
    return z;
  }

  void insert_batch();
  void open_outlet();
  void after_step();
  void remove_arch();
  void reinsert(std::size_t i, double z_top, std::vector<std::uint32_t>& ids);
  // The highest centre among the particles touching another particle or a wall (the
  // packing; particles in free flight touch nothing).
  double packing_top() const { return world_.highest_touching(); }
  bool in_roi(double x, double z, double r) const;
  void record(std::uint32_t recording);
  void sample_janssen();
  void log_line();
  void event(Event::Kind kind, double value, std::vector<std::uint32_t> ids) {
    Event e;
    e.kind = kind, e.step = world_.step_count(), e.time = world_.time(), e.value = value;
    e.ids = std::move(ids);
    out_->write(e);
  }
  // The bounds follow the highest insertion: a particle dropped from higher hits harder.
  void inserted_at(double z) {
    if (z <= top_) return;
    top_ = z;
    checks_.set_stability(assess(s_, fastest_speed(s_, top_)));
    if (!(s_.max_overlap_ratio > 0.0))
      world_.set_max_overlap_ratio(checks_.stability().overlap_limit);
  }
  // The energy balance; on success the records held since the last check are written.
  bool checked() {
    if (auto what = checks_.check(world_); !what.empty()) {
      failure_ = what;
      return false;
    }
    out_->release();
    return true;
  }
  void enter(Phase p);
  void save_state(const std::string& path);
  void load_state(const std::string& path, bool packing);
  void write_summary(double wall);
  void progress(bool force);

  Scene s_;
  SiloSpec q_;
  SiloOptions opt_;
  World world_;
  Rng rng_;
  State st_;
  double d_, width_, height_, outlet_;
  std::vector<std::uint8_t> exited_;
  std::vector<std::uint32_t> low_; // below(), reused
  std::vector<double> radii_;
  Frame frame_; // reused by record()
  std::vector<Clog> clogs_;
  std::vector<double> janssen_left_, janssen_right_;
  std::vector<double> record_exit_times_;
  // Check mode (record.count_collisions): the engine's own count of new contacts in the window
  // at every consecutive frame, from its pair list, for comparison with silo_replay.
  void count_collisions();
  std::vector<std::uint64_t> eng_touching_;   // touching pairs at the previous frame
  std::vector<std::uint32_t> eng_teleported_; // ids moved since the previous frame
  std::vector<double> eng_collisions_;        // times of the window's new contacts
  std::vector<double> eng_clogged_;           // [onset, flowing again) pairs
  std::uint32_t eng_clog_open_ = 0;
  bool eng_started_ = false;
  std::unique_ptr<TrajectoryWriter> traj_;
  std::unique_ptr<CheckedWriter> out_; // records wait there for the next passed check
  RunChecks checks_;
  double top_ = 0.0; // the highest insertion so far (m)
  std::FILE* log_ = nullptr;
  std::string failure_, report_;
  std::chrono::steady_clock::time_point phase_t0_, last_progress_;
};

void SiloRun::insert_batch() {
  const std::uint32_t n_total = q_.particles, batches = q_.fill_batches;
  const std::uint32_t first = std::uint32_t(std::uint64_t(n_total) * st_.batch / batches);
  const std::uint32_t last = std::uint32_t(std::uint64_t(n_total) * (st_.batch + 1) / batches);
  const double rmax = 0.5 * d_ * (1 + q_.polydispersity);
  // The band starts a diameter above the highest particle and holds the batch at an area
  // fraction of 0.25, so that random placement with rejection finds room quickly.
  const double z0 = (world_.particles().size() ? highest() : 0.0) + 2 * rmax;
  const double inner = width_ - 2 * rmax;
  const double area = (last - first) * std::numbers::pi * rmax * rmax;
  double band = std::max(2 * rmax, area / (0.25 * inner));
  // A cell grid over the band for the overlap test against this batch.
  const double cell = 2 * rmax;
  const std::size_t nx = std::size_t(width_ / cell) + 1;
  std::vector<std::vector<std::uint32_t>> grid;
  std::vector<Vec2> placed;
  std::vector<double> radii;
  auto cell_of = [&](Vec2 p) {
    return std::size_t((p.z - z0) / cell) * nx + std::min(nx - 1, std::size_t(p.x / cell));
  };
  for (std::uint32_t id = first; id < last; ++id) {
    const double r = radii_[id];
    Vec2 pos;
    for (int tries = 0;; ++tries) {
      if (tries > 0 && tries % 1000 == 0) band *= 1.5; // crowded: make room
      pos = {rng_.uniform(r, width_ - r), z0 + rng_.uniform(0.0, band)};
      const std::size_t cz = std::size_t((pos.z - z0) / cell), cx = std::size_t(pos.x / cell);
      bool free = true;
      for (std::size_t zz = cz ? cz - 1 : 0; free && zz <= cz + 1; ++zz)
        for (std::size_t xx = cx ? cx - 1 : 0; free && xx <= std::min(nx - 1, cx + 1); ++xx) {
          const std::size_t c = zz * nx + xx;
          if (c >= grid.size()) continue;
          for (auto k : grid[c]) {
            const Vec2 dd = pos - placed[k];
            const double rs = r + radii[k];
            if (dot(dd, dd) < rs * rs) {
              free = false;
              break;
            }
          }
        }
      if (free) break;
    }
    const std::size_t c = cell_of(pos);
    if (c >= grid.size()) grid.resize(c + 1);
    grid[c].push_back(std::uint32_t(placed.size()));
    placed.push_back(pos);
    radii.push_back(r);
    const double y = insert_y(r);
    world_.add_particle(id, {pos.x, y, pos.z}, insert_velocity(), {}, r,
                        sphere_mass(r, s_.material.density));
    inserted_at(pos.z);
  }
  ++st_.batch;
  // Let the batch fall onto the pile: free-fall time from the top of the band, plus 50 ms.
  const double top = z0 + band;
  const double v0 = std::fabs(q_.insert_velocity.z);
  const double t_fall = (-v0 + std::sqrt(v0 * v0 + 2 * 9.81 * top)) / 9.81 + 0.05;
  st_.batch_end = world_.step_count() + std::uint64_t(std::ceil(t_fall / s_.dt));
}

void SiloRun::open_outlet() {
  world_.set_walls(open_walls());
  world_.track_wall_forces({0, 1});
  st_.opened_step = world_.step_count();
  event(Event::Kind::outlet_opened, outlet_, {});
}

void SiloRun::reinsert(std::size_t i, double z_top, std::vector<std::uint32_t>& ids) {
  // At the top of the silo (z = H), or 2 d above the top of the packing if that is higher; x at
  // random, drawn again until the disc overlaps nothing (the particles still falling from
  // earlier re-insertions included), one diameter higher after every 100 draws. Reading "2 d
  // above the highest particle" as above every particle, falling ones included, would stack
  // each re-insertion 2 d above the previous one: in a fast discharge (5000 exits/s at D =
  // 15 d) the insertion height then climbs by metres per second and the silo drains.
  const auto& p = world_.particles();
  const double r = p.radius[i];
  double z = std::max(height_, z_top + 2 * d_);
  Vec2 pos;
  for (int tries = 1;; ++tries) {
    pos = {rng_.uniform(r, width_ - r), z};
    bool free = true;
    for (std::size_t k = 0; k < p.size() && free; ++k) {
      if (k == i) continue;
      const double dx = p.x[k] - pos.x, dz = p.z[k] - pos.z, rs = p.radius[k] + r;
      free = dx * dx + dz * dz >= rs * rs;
    }
    if (free) break;
    if (tries % 100 == 0) z += d_;
  }
  const double y = insert_y(r);
  world_.place(i, {pos.x, y, pos.z}, insert_velocity(), {});
  inserted_at(pos.z);
  const std::uint32_t id = world_.particles().id[i];
  exited_[id] = 0;
  ids.push_back(id);
  if (q_.count_collisions) eng_teleported_.push_back(id);
  ++st_.reinserted;
}

void SiloRun::remove_arch() {
  // The arch: centres within the outlet's span, within 1.5 d of the lowest such centre.
  const auto& p = world_.particles();
  const double cx = 0.5 * width_, half = 0.5 * outlet_;
  double zlow = INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (std::fabs(p.x[i] - cx) < half && p.z[i] > -d_) zlow = std::min(zlow, p.z[i]);
  std::vector<std::uint32_t> ids;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (std::fabs(p.x[i] - cx) < half && p.z[i] > -d_ && p.z[i] <= zlow + 1.5 * d_)
      idx.push_back(i);
  std::sort(idx.begin(), idx.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
  // Distinct places below the base, at rest, 1.5 d apart: at least (drop + 1) d down.
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const Vec2 pos{cx, -(q_.reinsert_drop_d + 1.0 + 1.5 * double(k)) * d_};
    world_.place(idx[k], {pos.x, 0.0, pos.z}, {}, {});
    exited_[p.id[idx[k]]] = 1; // moved, not exited: never counted as an exit
    ids.push_back(p.id[idx[k]]);
    if (q_.count_collisions) eng_teleported_.push_back(p.id[idx[k]]);
  }
  if (eng_clog_open_) eng_clogged_.back() = world_.time();
  event(Event::Kind::arch_removed, double(st_.exits_since_removal), ids);
  ++st_.layers_removed;
  st_.waiting_for_exit = 1;
  st_.removal_time = world_.time();
}

bool SiloRun::in_roi(double x, double z, double r) const {
  const double half = 0.5 * q_.window() * d_ + q_.roi_margin_d * d_;
  const double x0 = 0.5 * width_ - half, x1 = 0.5 * width_ + half;
  const double z0 = -q_.roi_margin_d * d_, z1 = (q_.window() + q_.roi_margin_d) * d_;
  const double dx = x < x0 ? x0 - x : (x > x1 ? x - x1 : 0.0);
  const double dz = z < z0 ? z0 - z : (z > z1 ? z - z1 : 0.0);
  return dx * dx + dz * dz < r * r;
}

void SiloRun::record(std::uint32_t recording) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto& p = world_.particles();
  Frame& f = frame_;
  if (recording == 0) { // the region of interest only; a bounding-box test rejects most
    const double half =
        0.5 * q_.window() * d_ + q_.roi_margin_d * d_ + d_ * (1 + q_.polydispersity);
    const double x0 = 0.5 * width_ - half, x1 = 0.5 * width_ + half;
    const double z0 = -half, z1 = (q_.window() + q_.roi_margin_d + 1 + q_.polydispersity) * d_;
    capture_if(
        world_,
        [&](std::size_t k) {
          const double x = p.x[k], z = p.z[k];
          return x > x0 && x < x1 && z > z0 && z < z1 && in_roi(x, z, p.radius[k]);
        },
        s_.consecutive_forces, f);
  } else
    f = capture(world_);
  f.recording = recording;
  if (recording == 0 && q_.count_collisions) count_collisions();
  out_->write(f);
  ++st_.frames[recording];
  st_.record_wall[recording] +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void SiloRun::count_collisions() {
  // The engine's contact set: the pairs of its candidate list (which holds every touching
  // pair) that pass the contact test at the present positions, as sorted stable-id keys.
  const auto& p = world_.particles();
  const auto& list = world_.pairs();
  auto a = list.first(), b = list.second();
  std::vector<std::uint64_t> now;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::uint32_t i = a[k], j = b[k];
    const double dx = p.x[i] - p.x[j], dz = p.z[i] - p.z[j], rs = p.radius[i] + p.radius[j];
    if (p.spatial ? in_contact(dx, p.y[i] - p.y[j], dz, rs) : in_contact(dx, dz, rs))
      now.push_back(pair_key(p.id[i], p.id[j]));
  }
  std::sort(now.begin(), now.end());
  if (eng_started_) {
    std::sort(eng_teleported_.begin(), eng_teleported_.end());
    const double D = q_.window() * d_, x0 = 0.5 * (width_ - D), x1 = 0.5 * (width_ + D);
    for (auto key : now) {
      if (std::binary_search(eng_touching_.begin(), eng_touching_.end(), key)) continue;
      const auto ia = std::uint32_t(key >> 32), ib = std::uint32_t(key & 0xffffffffu);
      if (std::binary_search(eng_teleported_.begin(), eng_teleported_.end(), ia) ||
          std::binary_search(eng_teleported_.begin(), eng_teleported_.end(), ib))
        continue;
      const std::size_t i = world_.index_of(ia), j = world_.index_of(ib);
      const Point c =
          p.spatial ? [&] {
            const Point3 c3 = contact_point(p.x[i], p.y[i], p.z[i], p.radius[i], p.x[j], p.y[j],
                                            p.z[j], p.radius[j]);
            return Point{c3.x, c3.z};
          }()
                    : contact_point(p.x[i], p.z[i], p.radius[i], p.x[j], p.z[j], p.radius[j]);
      if (c.x >= x0 && c.x <= x1 && c.z >= 0.0 && c.z <= D)
        eng_collisions_.push_back(world_.time());
    }
  }
  eng_started_ = true;
  eng_touching_ = std::move(now);
  eng_teleported_.clear();
}

void SiloRun::sample_janssen() {
  // Horizontal force of each side wall on the particles, summed per 1 d height bin of the
  // contact (the particle centre's height), averaged over the samples.
  const auto& p = world_.particles();
  for (int side = 0; side < 2; ++side) {
    auto fx = world_.wall_force_x(side);
    auto& bins = side == 0 ? janssen_left_ : janssen_right_;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (fx[i] == 0.0 || p.z[i] < 0.0) continue;
      const std::size_t b = std::size_t(p.z[i] / d_);
      if (b < bins.size()) bins[b] += std::fabs(fx[i]);
    }
  }
  ++st_.janssen_samples;
}

void SiloRun::log_line() {
  std::fprintf(log_, "%llu,%.9g,%s,%.6e,%llu,%.6e,%llu,%zu,%llu,%.6g\n",
               (unsigned long long)world_.step_count(), world_.time(), phase_names[st_.phase],
               world_.kinetic_energy(), (unsigned long long)world_.contacts(),
               world_.max_overlap_ratio(), (unsigned long long)st_.exits, clogs_.size(),
               (unsigned long long)st_.reinserted, packing_top() / d_);
}

void SiloRun::enter(Phase p) {
  const auto now = std::chrono::steady_clock::now();
  st_.phase_wall[st_.phase] += std::chrono::duration<double>(now - phase_t0_).count();
  phase_t0_ = now;
  if (!opt_.quiet && st_.phase < done)
    std::fprintf(stderr,
                 "%s%-19s done: %llu steps, t = %.4f s, %.3g s wall, %llu exits, %zu clogs\n",
                 opt_.progress_tty ? "\r" : "", phase_names[st_.phase],
                 (unsigned long long)st_.phase_steps[st_.phase], world_.time(),
                 st_.phase_wall[st_.phase], (unsigned long long)st_.exits, clogs_.size());
  st_.phase = p;
  st_.phase_step = 0;
  if (p == record_consecutive && st_.record_start < 0) st_.record_start = world_.time();
  log_line();
}

void SiloRun::progress(bool force) {
  if (!opt_.progress_tty || opt_.quiet) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_progress_ < std::chrono::milliseconds(500)) return;
  last_progress_ = now;
  const double wall =
      st_.phase_wall[st_.phase] + std::chrono::duration<double>(now - phase_t0_).count();
  const double rate = wall > 0 ? st_.phase_particle_steps[st_.phase] / wall : 0.0;
  std::string eta = "";
  std::uint64_t total = 0;
  if (st_.phase == warmup) total = q_.warmup_steps;
  if (st_.phase == record_consecutive) total = q_.consecutive_frames * q_.stride_steps;
  if (st_.phase == record_averages) total = q_.average_frames * q_.average_every_steps;
  if (total && st_.phase_step && rate > 0) {
    const double left = double(total - std::min(total, st_.phase_step)) * wall / st_.phase_step;
    eta = ", ETA " + std::to_string(int(left)) + " s";
  }
  std::fprintf(stderr, "\r%-19s t = %.4f s, %.3g particle-steps/s, %llu exits%s   ",
               phase_names[st_.phase], world_.time(), rate, (unsigned long long)st_.exits,
               eta.c_str());
}

void SiloRun::after_step() {
  // Ids and heights only: reading them leaves the step's last kick owed (World::settle()).
  const auto id = world_.ids();
  const auto z = world_.heights();
  const double t = world_.time();
  ++st_.phase_step;
  ++st_.phase_steps[st_.phase];
  st_.phase_particle_steps[st_.phase] += double(id.size());
  const bool open = st_.phase >= warmup;
  if (open) {
    // Exits: a centre crossing z = 0 (only possible through the outlet).
    world_.below(0.0, low_);
    std::vector<std::uint32_t> out;
    for (const std::uint32_t i : low_) {
      if (!exited_[id[i]]) {
        exited_[id[i]] = 1;
        out.push_back(id[i]);
      }
    }
    if (!out.empty()) {
      std::sort(out.begin(), out.end());
      st_.exits += out.size();
      st_.exits_since_removal += out.size();
      st_.last_exit_time = t;
      st_.waiting_for_exit = 0;
      st_.layers_removed = 0;
      eng_clog_open_ = 0;
      if (st_.phase >= record_consecutive)
        record_exit_times_.insert(record_exit_times_.end(), out.size(), t);
      event(Event::Kind::exited, 0.0, out);
    }
    // Clogs: armed after an exit since opening or the last removal.
    bool moved = false; // by an arch removal, below
    if (st_.exits_since_removal > 0 && !world_.kinetic_energy_above(q_.clog_energy, low_)) {
      clogs_.push_back({st_.last_exit_time, world_.step_count(), t, st_.exits_since_removal});
      event(Event::Kind::clog_onset, st_.last_exit_time, {});
      if (q_.count_collisions) {
        eng_clogged_.push_back(st_.last_exit_time);
        eng_clogged_.push_back(INFINITY);
        eng_clog_open_ = 1;
      }
      if (st_.phase >= record_consecutive)
        st_.clogged_in_record += t - std::max(st_.last_exit_time, st_.record_start);
      remove_arch();
      moved = true;
      st_.exits_since_removal = 0;
    } else if (st_.waiting_for_exit && t - st_.removal_time > q_.arch_wait) {
      if (st_.layers_removed >= q_.arch_max_layers) {
        st_.unresolved = 1;
      } else {
        if (st_.phase >= record_consecutive) st_.clogged_in_record += t - st_.removal_time;
        remove_arch();
        moved = true;
        ++clogs_.back().layers;
      }
    }
    // Re-insertion of everything 4 d below the outlet (exited or moved there).
    // (after the arch removal above, which moves particles down there too)
    const double drop_z = -q_.reinsert_drop_d * d_;
    std::vector<std::size_t> drop;
    if (moved) world_.below(drop_z, low_); // else low_ (below 0) holds them all
    for (const std::uint32_t i : low_)
      if (z[i] < drop_z) drop.push_back(i);
    if (!drop.empty()) {
      std::sort(drop.begin(), drop.end(), [&](auto a, auto b) { return id[a] < id[b]; });
      const double top = packing_top();
      std::vector<std::uint32_t> ids;
      for (auto i : drop) reinsert(i, top, ids);
      event(Event::Kind::reinserted, 0.0, ids);
    }
  }
  if (world_.step_count() % q_.log_every_steps == 0) log_line();

  switch (st_.phase) {
  case fill:
    if (world_.step_count() >= st_.batch_end) {
      if (st_.batch < q_.fill_batches)
        insert_batch();
      else
        enter(settle);
    }
    break;
  case settle:
    if (world_.kinetic_energy() <= q_.settle_energy) {
      if (!opt_.save_packing.empty()) {
        if (!checked()) break;
        save_state(opt_.save_packing);
      }
      open_outlet();
      enter(warmup);
      if (q_.warmup_steps == 0) enter(record_consecutive);
    } else if (st_.phase_step >= q_.max_settle_steps) {
      char buf[300];
      std::snprintf(buf, sizeof buf,
                    "the packing did not settle: kinetic energy %.3g J > protocol.settle_energy = "
                    "%.3g J after protocol.max_settle_steps = %llu steps",
                    world_.kinetic_energy(), q_.settle_energy,
                    (unsigned long long)q_.max_settle_steps);
      // A pile that keeps jittering at a large time step is the integrator heating it
      // (docs/speed-vs-accuracy.md, "Where each method fails").
      failure_ = checks_.explain(buf);
    }
    break;
  case warmup:
    if (st_.phase_step >= q_.warmup_steps) {
      enter(record_consecutive);
      if (q_.consecutive_frames) record(0);
    }
    break;
  case record_consecutive:
    if (st_.frames[0] >= q_.consecutive_frames) {
      enter(record_averages);
      if (q_.average_frames) record(1);
    } else if (st_.phase_step % q_.stride_steps == 0) {
      record(0);
    }
    break;
  case record_averages:
    if (st_.frames[1] >= q_.average_frames)
      enter(done);
    else if (st_.phase_step % q_.average_every_steps == 0)
      record(1);
    break;
  default:
    break;
  }
  if (st_.phase >= record_consecutive && st_.phase < done &&
      world_.step_count() % q_.janssen_every_steps == 0)
    sample_janssen();
  if (st_.phase == record_averages && st_.frames[1] >= q_.average_frames) enter(done);
  if (st_.phase == record_consecutive && q_.consecutive_frames == 0) {
    enter(record_averages);
    if (q_.average_frames) record(1);
  }
  progress(false);
}

void SiloRun::save_state(const std::string& path) {
  out_->release(); // callers check first
  traj_->sync();
  std::fflush(log_);
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw TrajectoryError(path + ": cannot write the state file");
  std::fwrite(state_magic, 1, sizeof state_magic, f);
  const std::string scene = s_.resolved_toml();
  put_vec(f, std::vector<char>(scene.begin(), scene.end()));
  std::fwrite(&st_, sizeof st_, 1, f);
  std::fwrite(&rng_, sizeof rng_, 1, f);
  put_vec(f, exited_);
  put_vec(f, clogs_);
  put_vec(f, janssen_left_);
  put_vec(f, janssen_right_);
  put_vec(f, record_exit_times_);
  put_vec(f, radii_);
  put_vec(f, eng_touching_), put_vec(f, eng_teleported_), put_vec(f, eng_collisions_);
  put_vec(f, eng_clogged_);
  const std::uint32_t eng_flags[2] = {eng_clog_open_, eng_started_ ? 1u : 0u};
  std::fwrite(eng_flags, sizeof eng_flags, 1, f);
  put_vec(f, traj_->pending());
  const std::uint64_t offsets[2] = {traj_->offset(), std::uint64_t(std::ftell(log_))};
  std::fwrite(offsets, sizeof offsets, 1, f);
  world_.save(f);
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  std::fclose(f);
  if (!ok) throw TrajectoryError(path + ": writing the state file failed");
  fs::rename(tmp, path);
}

} // namespace

Scene scene_of_state_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw SceneError(path + ": cannot open the checkpoint or packing file");
  char m[8];
  std::vector<char> text;
  try {
    if (std::fread(m, 1, 8, f) != 8 || std::memcmp(m, state_magic, 8) != 0)
      throw std::runtime_error("not a silo checkpoint or packing");
    get_vec(f, text);
  } catch (const std::exception& e) {
    std::fclose(f);
    throw SceneError(path + ": " + e.what());
  }
  std::fclose(f);
  return parse_scene(std::string(text.begin(), text.end()), path);
}

namespace {

void SiloRun::load_state(const std::string& path, bool packing) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw SceneError(path + ": cannot open the state file");
  try {
    char m[8];
    std::vector<char> text;
    if (std::fread(m, 1, 8, f) != 8 || std::memcmp(m, state_magic, 8) != 0)
      throw std::runtime_error("not a silo checkpoint or packing");
    get_vec(f, text);
    State st;
    Rng rng;
    if (std::fread(&st, sizeof st, 1, f) != 1 || std::fread(&rng, sizeof rng, 1, f) != 1)
      throw std::runtime_error("truncated");
    std::vector<std::uint8_t> exited;
    std::vector<Clog> clogs;
    std::vector<double> jl, jr, times;
    std::vector<double> radii;
    get_vec(f, exited), get_vec(f, clogs), get_vec(f, jl), get_vec(f, jr), get_vec(f, times);
    get_vec(f, radii);
    std::vector<std::uint64_t> e_touching;
    std::vector<std::uint32_t> e_teleported;
    std::vector<double> e_coll, e_clogged;
    get_vec(f, e_touching), get_vec(f, e_teleported), get_vec(f, e_coll), get_vec(f, e_clogged);
    std::uint32_t eng_flags[2];
    if (std::fread(eng_flags, sizeof eng_flags, 1, f) != 1) throw std::runtime_error("truncated");
    std::vector<unsigned char> pending;
    get_vec(f, pending);
    std::uint64_t offsets[2];
    if (std::fread(offsets, sizeof offsets, 1, f) != 1) throw std::runtime_error("truncated");
    if (packing) {
      const Scene old = parse_scene(std::string(text.begin(), text.end()), path);
      const SiloSpec& o = old.silo;
      if (old.model != s_.model || (s_.quasi2d() && old.depth_d != s_.depth_d))
        throw SceneError(path + ": the packing was made with model = \"" + old.model + "\"" +
                         (old.quasi2d() ? " and depth_d = " + std::to_string(old.depth_d) : "") +
                         "; this scene has model = \"" + s_.model +
                         "\" (the model and the depth must match)");
      if (o.particles != q_.particles || o.diameter != q_.diameter ||
          o.polydispersity != q_.polydispersity || o.width_d != q_.width_d ||
          o.height_d != q_.height_d)
        throw SceneError(
            path + ": the packing was made for silo.particles = " + std::to_string(o.particles) +
            ", width_d, height_d, diameter, "
            "polydispersity of its own; this scene differs in one of them (only "
            "the outlet, friction, restitution, time step, seed and recording may "
            "change after settling)");
    }
    world_.load(f);
    if (packing) {
      world_.force_rebuild(); // the scene may use another skin
      // A settled packing starts the protocol at the opening: only the state of the grains.
      st_ = State{};
      st_.phase = settle;
      st_.batch = q_.fill_batches;
    } else {
      st_ = st, rng_ = rng, exited_ = exited, clogs_ = clogs;
      janssen_left_ = jl, janssen_right_ = jr, record_exit_times_ = times;
      traj_ = std::make_unique<TrajectoryWriter>((fs::path(s_.out_dir) / "traj.bin").string(),
                                                 offsets[0], pending);
      out_ = std::make_unique<CheckedWriter>(*traj_);
      radii_ = radii;
      eng_touching_ = e_touching, eng_teleported_ = e_teleported, eng_collisions_ = e_coll;
      eng_clogged_ = e_clogged, eng_clog_open_ = eng_flags[0], eng_started_ = eng_flags[1] != 0;
      if (truncate((fs::path(s_.out_dir) / "log.csv").c_str(), off_t(offsets[1])) != 0)
        throw std::runtime_error("cannot cut log.csv back to the checkpoint");
    }
  } catch (const SceneError&) {
    std::fclose(f);
    throw;
  } catch (const std::exception& e) {
    std::fclose(f);
    throw SceneError(path + ": " + e.what());
  }
  std::fclose(f);
}

void SiloRun::write_summary(double wall) {
  const std::string path = (fs::path(s_.out_dir) / "summary.json").string();
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw TrajectoryError(path + ": cannot write the summary");
  const double m_mean = sphere_mass(0.5 * d_, s_.material.density);
  // Flow rate over the recording, clogged intervals excluded; error from 20 blocks.
  const double t_end = world_.time();
  const double t0 = st_.record_start;
  const double flowing = t0 >= 0 ? (t_end - t0) - st_.clogged_in_record : 0.0;
  const double rate = flowing > 0 ? double(record_exit_times_.size()) / flowing : 0.0;
  double err = 0.0;
  const int blocks = 20;
  if (t0 >= 0 && t_end > t0 && record_exit_times_.size() > 1) {
    std::vector<double> counts(blocks, 0.0);
    for (double t : record_exit_times_)
      counts[std::min(blocks - 1, int((t - t0) / (t_end - t0) * blocks))] += 1;
    const double bt = (t_end - t0) / blocks;
    double mean = 0, var = 0;
    for (double c : counts) mean += c / bt / blocks;
    for (double c : counts) var += (c / bt - mean) * (c / bt - mean) / (blocks - 1);
    err = std::sqrt(var / blocks);
  }
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
#else
  const int threads = 1;
#endif
  std::fprintf(f,
               "{\n  \"version\": \"0.1.0\",\n  \"threads\": %d,\n  \"simd\": \"%s\",\n  "
               "\"wall_seconds\": %.3f,\n",
               threads, s_.simd ? simd_arch().c_str() : "scalar", wall);
  std::string scene = s_.resolved_toml(), esc;
  for (char c : scene) {
    if (c == '"' || c == '\\')
      esc += '\\', esc += c;
    else if (c == '\n')
      esc += "\\n";
    else
      esc += c;
  }
  std::fprintf(f, "  \"scene\": \"%s\",\n  \"phases\": [\n", esc.c_str());
  for (int k = 0; k < int(done); ++k)
    std::fprintf(f,
                 "    {\"name\": \"%s\", \"steps\": %llu, \"wall_seconds\": %.3f, "
                 "\"particle_steps_per_second\": %.4g}%s\n",
                 phase_names[k], (unsigned long long)st_.phase_steps[k], st_.phase_wall[k],
                 st_.phase_wall[k] > 0 ? st_.phase_particle_steps[k] / st_.phase_wall[k] : 0.0,
                 k + 1 < int(done) ? "," : "");
  const double cw = st_.phase_wall[record_consecutive], aw = st_.phase_wall[record_averages];
  std::fprintf(f,
               "  ],\n  \"recording_write_seconds\": {\"consecutive\": %.4f, \"averages\": %.4f, "
               "\"consecutive_fraction\": %.4g, \"averages_fraction\": %.4g},\n",
               st_.record_wall[0], st_.record_wall[1], cw > 0 ? st_.record_wall[0] / cw : 0.0,
               aw > 0 ? st_.record_wall[1] / aw : 0.0);
  std::fprintf(f,
               "  \"flow_rate\": {\"particles_per_second\": %.6g, \"kg_per_second\": %.6g, "
               "\"stderr\": %.3g, \"stderr_kg_per_second\": %.3g, \"flowing_seconds\": %.6g, "
               "\"exits\": %zu, \"blocks\": %d},\n",
               rate, rate * m_mean, err, err * m_mean, flowing, record_exit_times_.size(), blocks);
  if (q_.count_collisions) {
    std::uint64_t flowing_new = 0;
    for (double t : eng_collisions_) {
      bool clogged = false;
      for (std::size_t k = 0; k + 1 < eng_clogged_.size(); k += 2)
        clogged = clogged || (t >= eng_clogged_[k] && t < eng_clogged_[k + 1]);
      flowing_new += clogged ? 0 : 1;
    }
    std::fprintf(f, "  \"engine_collisions\": {\"window_new_contacts\": %llu, \"all\": %zu},\n",
                 (unsigned long long)flowing_new, eng_collisions_.size());
  }
  {
    const Stability& b = checks_.stability();
    std::fprintf(f,
                 "  \"checks\": {\"v_max\": %.4g, \"overlap_limit\": %.4g, \"hertz_time\": %.4g, "
                 "\"rayleigh_time\": %.4g, \"dt_safe\": %.4g, \"dt_refuse\": %.4g, "
                 "\"energy_margin\": %.4g, \"energy_worst\": %.4g},\n",
                 b.v_max, world_.config().max_overlap_ratio, b.t_hertz, b.t_rayleigh, b.dt_safe,
                 b.dt_refuse, s_.energy_margin, checks_.worst());
  }
  std::fprintf(f, "  \"exits\": %llu,\n  \"reinserted\": %llu,\n  \"clog_unresolved\": %s,\n",
               (unsigned long long)st_.exits, (unsigned long long)st_.reinserted,
               st_.unresolved ? "true" : "false");
  std::fprintf(f, "  \"clogs\": [");
  for (std::size_t k = 0; k < clogs_.size(); ++k)
    std::fprintf(f,
                 "%s\n    {\"time\": %.9g, \"step\": %llu, \"detection_time\": %.9g, "
                 "\"avalanche_size\": %llu, \"layers_removed\": %u}",
                 k ? "," : "", clogs_[k].onset_time, (unsigned long long)clogs_[k].detection_step,
                 clogs_[k].detection_time, (unsigned long long)clogs_[k].avalanche,
                 clogs_[k].layers);
  std::fprintf(f, "%s],\n  \"janssen\": {\"bin_d\": 1, \"samples\": %llu, \"z_d\": [",
               clogs_.empty() ? "" : "\n  ", (unsigned long long)st_.janssen_samples);
  std::size_t nb = janssen_left_.size();
  while (nb > 0 && janssen_left_[nb - 1] == 0.0 && janssen_right_[nb - 1] == 0.0) --nb;
  for (std::size_t b = 0; b < nb; ++b) std::fprintf(f, "%s%.1f", b ? ", " : "", b + 0.5);
  const double ns = st_.janssen_samples ? double(st_.janssen_samples) : 1.0;
  std::fprintf(f, "],\n    \"left_N\": [");
  for (std::size_t b = 0; b < nb; ++b)
    std::fprintf(f, "%s%.6g", b ? ", " : "", janssen_left_[b] / ns);
  std::fprintf(f, "],\n    \"right_N\": [");
  for (std::size_t b = 0; b < nb; ++b)
    std::fprintf(f, "%s%.6g", b ? ", " : "", janssen_right_[b] / ns);
  std::fprintf(f, "]}\n}\n");
  std::fclose(f);
  // The same profile as CSV, for silo_replay's plot.
  if (std::FILE* j = std::fopen((fs::path(s_.out_dir) / "janssen.csv").string().c_str(), "w")) {
    std::fprintf(j, "z_d,left_N,right_N\n");
    for (std::size_t b = 0; b < nb; ++b)
      std::fprintf(j, "%.1f,%.9g,%.9g\n", b + 0.5, janssen_left_[b] / ns, janssen_right_[b] / ns);
    std::fclose(j);
  }
  double mean_avalanche = 0;
  for (const auto& c : clogs_) mean_avalanche += double(c.avalanche) / double(clogs_.size());
  char buf[600];
  std::snprintf(buf, sizeof buf,
                "  flow rate %.1f +- %.1f particles/s (%.4g kg/s) over %.3f s of flow, %llu exits "
                "since opening, %zu clogs%s",
                rate, err, rate * m_mean, flowing, (unsigned long long)st_.exits, clogs_.size(),
                clogs_.empty() ? ""
                               : (", mean avalanche " + std::to_string(mean_avalanche)).c_str());
  report_ = buf;
}

RunResult SiloRun::run() {
  const auto t0 = std::chrono::steady_clock::now();
  phase_t0_ = last_progress_ = t0;
  RunResult res;
  check_time_step(s_, checks_.stability()); // throws when refused (silo_run warns before)
  const std::string traj_path = (fs::path(s_.out_dir) / "traj.bin").string();
  const std::string log_path = (fs::path(s_.out_dir) / "log.csv").string();
  const bool resume = !opt_.resume_dir.empty();
  // Where the settled packing goes: its folder must be there (or be the output folder) and
  // take files, checked before the run rather than after its fill and settling.
  auto check_packing_path = [&] {
    if (opt_.save_packing.empty()) return;
    const fs::path dir = fs::path(opt_.save_packing).parent_path();
    const fs::path where = dir.empty() ? fs::path(".") : dir;
    std::error_code ec;
    if (!fs::is_directory(where, ec) || access(where.c_str(), W_OK) != 0 ||
        fs::is_directory(opt_.save_packing, ec))
      throw SceneError("--save-packing = " + opt_.save_packing +
                       ": cannot be written (its folder " + where.string() +
                       " is not there or takes no files)");
  };
  if (resume) {
    load_state((fs::path(opt_.resume_dir) / "checkpoint.bin").string(), false);
    fs::create_directories(s_.out_dir);
    check_packing_path();
    log_ = std::fopen(log_path.c_str(), "a");
  } else {
    if (!opt_.from_packing.empty()) {
      load_state(opt_.from_packing, true); // before the output folder is made
      const auto& p = world_.particles();
      radii_.assign(q_.particles, 0.0);
      for (std::size_t k = 0; k < p.size(); ++k) radii_[p.id[k]] = p.radius[k];
    } else {
      draw_radii();
    }
    fs::create_directories(s_.out_dir);
    check_packing_path();
    TrajectoryHeader h;
    h.model = s_.model;
    h.particles = q_.particles;
    h.dt = s_.dt;
    h.scene_toml = s_.resolved_toml();
    h.radius = radii_;
    h.recordings = {{"consecutive", s_.consecutive_forces}, {"averages", true}};
    h.precision = storage_precision(s_, d_);
    traj_ = std::make_unique<TrajectoryWriter>(traj_path, h);
    out_ = std::make_unique<CheckedWriter>(*traj_);
    log_ = std::fopen(log_path.c_str(), "w");
    if (log_)
      std::fprintf(log_, "step,time,phase,kinetic_energy,contacts,max_overlap,exits,clogs,"
                         "reinserted,packing_top_d\n");
  }
  if (!log_) throw TrajectoryError(log_path + ": cannot write the log");
  auto finish = [&](int code, std::string msg) {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (code == exit_numerical_failure)
      out_->drop(); // after the last check that passed
    else
      out_->release();
    if (code == exit_ok) write_summary(wall);
    traj_->close();
    std::fclose(log_);
    res.exit_code = code;
    res.message = std::move(msg);
    res.steps = world_.step_count();
    res.frames = out_->frames();
    res.energy_worst = checks_.worst();
    res.wall_seconds = wall;
    res.report = report_;
    return res;
  };
  if (!resume) {
    if (opt_.from_packing.empty()) {
      if (auto f = world_.setup_forces(); f.failed)
        return finish(exit_numerical_failure, checks_.explain(f.what));
      insert_batch();
    }
    log_line();
  }
  inserted_at(highest()); // a packing or checkpoint: as high as its highest particle
  checks_.start(world_);
  const std::string ckpt = (fs::path(s_.out_dir) / "checkpoint.bin").string();
  // The loop of steps, as World::steps() runs it: before_step() and after() say whether a step
  // follows; where the run ends otherwise, ended holds its exit code and message.
  std::optional<std::pair<int, std::string>> ended;
  auto before_step = [&] {
    if (st_.phase == done) return false;
    const bool interrupted =
        (opt_.stop && opt_.stop->load()) ||
        (opt_.interrupt_at_step && world_.step_count() == opt_.interrupt_at_step);
    if (interrupted) {
      if (!checked()) {
        ended.emplace(exit_numerical_failure, failure_);
      } else {
        save_state(ckpt);
        ended.emplace(exit_interrupted, "interrupted: checkpoint written to " + ckpt +
                                            "; continue with silo_run --resume " + s_.out_dir);
      }
      return false;
    }
    if (s_.sort_every && world_.step_count() % s_.sort_every == 0) world_.sort_by_cells();
    return true;
  };
  auto after = [&] {
    after_step();
    if (!failure_.empty()) return ended.emplace(exit_numerical_failure, failure_), false;
    const bool checkpoint =
        opt_.checkpoint_every && world_.step_count() % opt_.checkpoint_every == 0;
    if ((checks_.due(world_) || checkpoint || st_.phase == done || st_.unresolved ||
         out_->full()) &&
        !checked())
      return ended.emplace(exit_numerical_failure, failure_), false;
    if (st_.unresolved) {
      enter(done);
      ended.emplace(exit_ok, "stopped: the clog could not be cleared after " +
                                 std::to_string(q_.arch_max_layers) + " arch removals");
      return false;
    }
    if (checkpoint) save_state(ckpt);
    return before_step();
  };
  if (before_step())
    if (auto f = world_.steps(after); f.failed)
      return finish(exit_numerical_failure, checks_.explain(f.what));
  if (ended) return finish(ended->first, std::move(ended->second));
  return finish(exit_ok, "");
}

} // namespace

RunResult run_silo(const Scene& scene, const SiloOptions& options) {
  SiloRun run(scene, options);
  return run.run();
}

} // namespace silo
