#include "world.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "contact_kernels.hpp"
#include "contact_test.hpp"
#include "integrate.hpp"
#include "pair_kernel_simd.hpp"
#include "state_io.hpp"
#include "wall_geometry.hpp"

#ifndef _OPENMP // a build without OpenMP: one thread
namespace {
int omp_get_thread_num() {
  return 0;
}
int omp_get_num_threads() {
  return 1;
}
double omp_get_wtime() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
} // namespace
#endif

namespace silo {

World::World(Particles particles, std::vector<Wall> walls, const WorldConfig& config)
    : p_(std::move(particles)), walls_(std::move(walls)), config_(config) {
  wsx_.assign(walls_.size(), std::vector<double>(p_.size(), 0.0));
  wsz_.assign(walls_.size(), std::vector<double>(p_.size(), 0.0));
  wsy_.assign(walls_.size(), std::vector<double>(p_.spatial ? p_.size() : 0, 0.0));
  for (double r : p_.radius) max_radius_ = std::max(max_radius_, r);
  index_ids();
}

void World::index_ids() {
  std::uint32_t max_id = 0;
  for (auto i : p_.id) max_id = std::max(max_id, i);
  index_of_id_.assign(p_.size() ? std::size_t(max_id) + 1 : 0, 0);
  for (std::size_t k = 0; k < p_.size(); ++k) index_of_id_[p_.id[k]] = std::uint32_t(k);
}

namespace {
template <bool S> double kinetic_t(const Particles& p, std::size_t i) {
  const double m = p.mass[i], r = p.radius[i];
  if constexpr (S)
    return 0.5 * m * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]) +
           0.5 * 0.4 * m * r * r * (p.wx[i] * p.wx[i] + p.w[i] * p.w[i] + p.wz[i] * p.wz[i]);
  else
    return 0.5 * m * (p.vx[i] * p.vx[i] + p.vz[i] * p.vz[i]) +
           0.5 * 0.4 * m * r * r * p.w[i] * p.w[i];
}
} // namespace

double World::particle_kinetic(std::size_t i) const {
  return p_.spatial ? kinetic_t<true>(p_, i) : kinetic_t<false>(p_, i);
}

double World::kinetic_energy() const {
  // Sums over fixed blocks of particles, added in block order: the same bits whatever the
  // threads (each thread's blocks are about its integration range).
  constexpr std::size_t block = 256;
  const std::size_t n = p_.size(), blocks = (n + block - 1) / block;
  block_sums_.assign(blocks, 0.0);
#pragma omp parallel for schedule(static) if (n > chunk)
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t first = b * block, last = std::min(n, first + block);
    double e = 0.0;
    if (p_.spatial)
      for (std::size_t i = first; i < last; ++i) e += kinetic_t<true>(p_, i);
    else
      for (std::size_t i = first; i < last; ++i) e += kinetic_t<false>(p_, i);
    block_sums_[b] = e;
  }
  double e = 0.0;
  for (double s : block_sums_) e += s;
  return e;
}

bool World::kinetic_energy_above(double limit, std::span<const std::uint32_t> some) const {
  double part = 0.0;
  for (const std::uint32_t i : some) part += particle_kinetic(i);
  if (part > limit * (1.0 + 1e-9) && limit >= 0.0) return true;
  return !(kinetic_energy() <= limit);
}

void World::below(double z, std::vector<std::uint32_t>& out) const {
  if (z == watch_z_ && watched_version_ == version_) { // from the last step's last pass
    out = watched_;
    return;
  }
  range_lists_.resize(range_count());
  for_ranges_indexed(p_.size(), [&](std::size_t t, std::size_t b, std::size_t e) {
    auto& l = range_lists_[t];
    l.clear();
    for (std::size_t i = b; i < e; ++i)
      if (p_.z[i] < z) l.push_back(std::uint32_t(i));
  });
  out.clear();
  for (const auto& l : range_lists_) out.insert(out.end(), l.begin(), l.end());
}

double World::particle_energy(std::size_t i) const {
  return particle_kinetic(i) + particle_gravitational(i);
}

double World::particle_gravitational(std::size_t i) const {
  return -(p_.mass[i] * (config_.gravity.x * p_.x[i] + config_.gravity.z * p_.z[i]));
}

double World::elastic_energy(std::size_t only) const {
  auto& self = const_cast<World&>(*this); // the views are mutable; nothing is written
  const auto state = self.p_.state();
  double e = pair_elastic_energy(config_.pair_law, state, self.pairs_.view(), only);
  for (std::size_t w = 0; w < walls_.size(); ++w)
    e += wall_elastic_energy(config_.wall_law, walls_[w], state, self.wall_shear(w), only);
  return e;
}

Energy World::energy() const {
  Energy e;
  e.kinetic = kinetic_energy();
  for (std::size_t i = 0; i < p_.size(); ++i) e.gravitational += particle_gravitational(i);
  e.elastic = elastic_energy();
  return e;
}

std::vector<std::uint8_t> World::touching() const {
  std::vector<std::uint8_t> t(p_.size(), 0);
  const auto pi = pairs_.first(), pj = pairs_.second();
  for_ranges(pi.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const auto i = pi[k], j = pj[k];
      const double dx = p_.x[i] - p_.x[j], dz = p_.z[i] - p_.z[j];
      const double rs = p_.radius[i] + p_.radius[j];
      if (p_.spatial ? in_contact(dx, p_.y[i] - p_.y[j], dz, rs) : in_contact(dx, dz, rs)) {
        // Threads may mark the same particle: each writes 1.
        std::atomic_ref<std::uint8_t>(t[i]).store(1, std::memory_order_relaxed);
        std::atomic_ref<std::uint8_t>(t[j]).store(1, std::memory_order_relaxed);
      }
    }
  });
  // Every particle (not the near lists: a particle placed since the last rebuild is missing
  // from them until the next force evaluation).
  for_ranges(p_.size(), [&](std::size_t b, std::size_t e) {
    for (const Wall& w : walls_)
      for (std::size_t i = b; i < e; ++i) {
        if (t[i]) continue;
        if (p_.spatial
                ? wall_touches(w, wall_contact(w, Vec3{p_.x[i], p_.y[i], p_.z[i]}), p_.radius[i])
                : wall_touches(w, wall_contact(w, Vec2{p_.x[i], p_.z[i]}), p_.radius[i]))
          t[i] = 1;
      }
  });
  return t;
}

bool World::list_stale() const {
  return config_.rebuild_every_step || force_rebuild_ || x_built_.size() != p_.size() ||
         wall_near_.size() != walls_.size();
}

bool World::finite(std::size_t i) const {
  return std::isfinite(p_.x[i]) && std::isfinite(p_.z[i]) && std::isfinite(p_.vx[i]) &&
         std::isfinite(p_.vz[i]) && std::isfinite(p_.w[i]) &&
         (!p_.spatial || (std::isfinite(p_.y[i]) && std::isfinite(p_.vy[i]) &&
                          std::isfinite(p_.wx[i]) && std::isfinite(p_.wz[i])));
}

Anchors World::anchors() const {
  // The displacement test only where the list may still hold (else a rebuild is due anyway).
  if (list_stale()) return {};
  const double half = 0.5 * config_.skin;
  return {x_built_, z_built_,
          p_.spatial ? std::span<const double>(y_built_) : std::span<const double>{}, half * half};
}

void World::scan(std::size_t b, std::size_t e, Scan& out) {
  record(scan_state(p_.state().sub(b, e), anchors().sub(b, e)), out);
}

void World::record(const StateScan& s, Scan& out) {
  if (s.bad) out.bad.store(true, std::memory_order_relaxed);
  if (s.moved) out.moved.store(true, std::memory_order_relaxed);
}

void World::sort_keys() {
  // A counting sort on the lower id, in parallel: each thread counts the keys of a run of
  // bands; the buckets' offsets follow, bucket by bucket and thread by thread; each thread
  // scatters its keys, then sorts its share of the buckets by the higher id (insertion: a
  // bucket holds a few keys). The keys are unique, so the sorted list does not depend on the
  // threads.
  const std::size_t ids = index_of_id_.size(), nb = band_keys_.size();
  std::size_t total = 0;
  for (const auto& k : band_keys_) total += k.size();
  keys_.resize(total);
  const std::size_t threads = total > chunk ? range_count() : 1;
  sort_count_.assign(threads * (ids + 1), 0);
  sort_start_.resize(ids + 1);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const std::size_t t = std::size_t(omp_get_thread_num()),
                      nt = std::size_t(omp_get_num_threads());
    std::uint32_t* count = sort_count_.data() + t * (ids + 1);
    const std::size_t b0 = nb * t / nt, b1 = nb * (t + 1) / nt;
    for (std::size_t b = b0; b < b1; ++b)
      for (const std::uint64_t k : band_keys_[b]) ++count[k >> 32];
#pragma omp barrier
#pragma omp single
    {
      std::uint32_t at = 0;
      for (std::size_t id = 0; id < ids; ++id) {
        sort_start_[id] = at;
        for (std::size_t u = 0; u < nt; ++u) {
          std::uint32_t& c = sort_count_[u * (ids + 1) + id];
          const std::uint32_t n = c;
          c = at; // thread u's next slot in bucket id
          at += n;
        }
      }
      sort_start_[ids] = at;
    }
    for (std::size_t b = b0; b < b1; ++b)
      for (const std::uint64_t k : band_keys_[b]) keys_[count[k >> 32]++] = k;
#pragma omp barrier
    const std::size_t i0 = ids * t / nt, i1 = ids * (t + 1) / nt;
    for (std::size_t id = i0; id < i1; ++id) {
      const std::size_t begin = sort_start_[id], end = sort_start_[id + 1];
      for (std::size_t a = begin + 1; a < end; ++a)
        for (std::size_t c = a; c > begin && keys_[c - 1] > keys_[c]; --c)
          std::swap(keys_[c - 1], keys_[c]);
    }
  }
}

void World::rebuild_neighbours() {
  grid_.build(p_.x, p_.z, p_.radius, p_.id, 2.0 * max_radius_ + config_.skin);
  // Candidates by bands of cell rows in parallel, then sorted together (sort_keys(); the
  // sorted list does not depend on how the rows were split).
  const std::int64_t rows = grid_.rows(), band = 16;
  const std::int64_t bands = (rows + band - 1) / band;
  band_keys_.resize(std::size_t(bands));
  // Dynamic: the bands near the free surface and above it hold few particles.
#pragma omp parallel for schedule(dynamic) if (bands > 1 && p_.size() > chunk)
  for (std::int64_t b = 0; b < bands; ++b) {
    band_keys_[std::size_t(b)].clear();
    grid_.candidate_pairs(config_.skin, band_keys_[std::size_t(b)], b * band,
                          std::min(rows, (b + 1) * band));
  }
  sort_keys();
  pairs_.rebuild(keys_, index_of_id_, p_.spatial);
  // Separated pairs keep their shear until here only with keep_until_rebuild; otherwise the
  // contact law, which runs next on the same positions, zeroes them itself.
  if (config_.pair_law.keep_shear_until_rebuild) {
    const auto list = pairs_.view();
    for_ranges(pairs_.size(), [&](std::size_t b, std::size_t e) {
      forget_separated(p_.state(), list.subrange(b, e));
    });
  }
  // The incidence lists and the positions at this build, beside the walls' lists.
#pragma omp parallel sections if (p_.size() > chunk)
  {
#pragma omp section
    {
      pair_incidence(pairs_.first(), pairs_.second(), p_.size(), incidence_start_, slot_of_);
      x_built_ = p_.x;
      z_built_ = p_.z;
      y_built_ = p_.y;
    }
#pragma omp section
    rebuild_wall_lists();
  }
  force_rebuild_ = false;
}

void World::rebuild_wall_lists() {
  wall_near_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w)
    wall_near_list(walls_[w], p_.state(), config_.skin, wall_near_[w], wall_shear(w),
                   tracked_force(w));
}

std::span<double> World::tracked_force(std::size_t w) {
  for (std::size_t k = 0; k < tracked_.size(); ++k)
    if (tracked_[k] == w) return wfx_[k];
  return {};
}

StepFailure World::compute_forces(bool update_shear, const Scan* scanned, bool kick_after) {
  Scan here;
  if (!scanned) {
    for_ranges(p_.size(), [&](std::size_t b, std::size_t e) { scan(b, e, here); });
    scanned = &here;
  }
  if (scanned->bad.load()) {
    std::size_t i = 0;
    while (finite(i)) ++i; // the first one, whatever the threads
    char buf[200];
    std::snprintf(buf, sizeof buf, "particle %u has a non-finite position or velocity at step %llu",
                  p_.id[i], (unsigned long long)step_);
    return {true, buf};
  }
  if (list_stale() || scanned->moved.load()) rebuild_neighbours();
  // Pairs first, then the walls in scene order: the order LIGGGHTS sums them in. The pairs in
  // two passes that threads share without changing a bit: the contact law on fixed chunks of
  // the list, each pair writing its own results, then every particle sums its pairs' results
  // in list order (the incidence lists), as the one-pass kernel would, and adds its walls'
  // forces in scene order. The statistics are a count and a maximum: the same in any order.
  const std::size_t np = pairs_.size(), n = p_.size();
  const auto state = p_.state();
  const auto forces = p_.forces();
  const auto list = pairs_.view();
  ContactStats stats;
  // On one thread the pairs add their forces in list order themselves (pair_forces(): the
  // same additions in the same order as the slots' sums, without the slots).
  const bool one_pass = range_count() == 1;
  if (one_pass) {
    for (auto* v : {&forces.fx, &forces.fz, &forces.t, &forces.fy, &forces.tx, &forces.tz})
      std::fill(v->begin(), v->end(), 0.0);
    stats = config_.simd
                ? pair_forces_simd(config_.pair_law, state, list, forces, 0, np, config_.dt,
                                   update_shear)
                : pair_forces(config_.pair_law, state, list, forces, config_.dt, update_shear);
  } else {
    if (p_.spatial)
      slots3_.resize(2 * np);
    else
      slots_.resize(2 * np);
    const PairResults res{slots_, slot_of_, slots3_};
    // Each thread takes a contiguous run of chunks (so that a pair's shear and slots stay in
    // one core's cache from step to step). The runs are cut so that they should take the same
    // time: a chunk's cost is its pairs plus its contacts thrice (at the last step), and each
    // thread's share of the cost is inverse to its seconds per unit of cost, averaged over the
    // last steps (the list is in stable-id order, its dense and sparse parts are not spread
    // evenly over it, and the cores of a shared machine do not run equally fast). The cut
    // changes no bit: each pair writes its own results, and the statistics are a count and a
    // maximum.
    constexpr std::size_t pchunk = 256;
    const std::size_t nchunks = (np + pchunk - 1) / pchunk;
    if (chunk_cost_.size() != nchunks) chunk_cost_.assign(nchunks, 1.0);
    chunk_stats_.assign(std::max<std::size_t>(nchunks, 1), ContactStats{});
    chunk_prefix_.resize(nchunks + 1);
    chunk_prefix_[0] = 0.0;
    for (std::size_t c = 0; c < nchunks; ++c)
      chunk_prefix_[c + 1] = chunk_prefix_[c] + chunk_cost_[c];
    const std::size_t threads = range_count();
    if (thread_pace_.size() != threads) thread_pace_.assign(threads, 0.0);
    auto pair_chunk = [&](std::size_t c) {
      const std::size_t b = c * pchunk, e = std::min(np, b + pchunk);
      chunk_stats_[c] = config_.simd ? pair_results_simd(config_.pair_law, state, list, res, b, e,
                                                         config_.dt, update_shear)
                                     : pair_results(config_.pair_law, state, list, res, b, e,
                                                    config_.dt, update_shear);
    };
#pragma omp parallel if (np > chunk)
    {
      const std::size_t t = std::size_t(omp_get_thread_num()),
                        nt = std::size_t(omp_get_num_threads());
      // Thread u's share of the cost: 1 / pace, or even while a pace is unknown.
      bool known = true;
      for (std::size_t u = 0; u < nt; ++u) known = known && thread_pace_[u] > 0.0;
      double total = 0.0;
      for (std::size_t u = 0; u < nt; ++u) total += known ? 1.0 / thread_pace_[u] : 1.0;
      auto cut = [&](std::size_t u) { // the first chunk of thread u's run
        double before = 0.0;
        for (std::size_t v = 0; v < u; ++v) before += known ? 1.0 / thread_pace_[v] : 1.0;
        const double target = chunk_prefix_[nchunks] * before / total;
        return std::size_t(std::lower_bound(chunk_prefix_.begin(), chunk_prefix_.end(), target) -
                           chunk_prefix_.begin());
      };
      const std::size_t cb = t == 0 ? 0 : cut(t), ce = t + 1 == nt ? nchunks : cut(t + 1);
#pragma omp barrier
      const double start = omp_get_wtime();
      for (std::size_t c = cb; c < ce; ++c) pair_chunk(c);
      const double seconds = omp_get_wtime() - start;
      double cost = 0.0;
      for (std::size_t c = cb; c < ce; ++c) {
        const std::size_t pairs = std::min(np, (c + 1) * pchunk) - c * pchunk;
        chunk_cost_[c] = double(pairs) + 3.0 * double(chunk_stats_[c].contacts);
        cost += chunk_cost_[c];
      }
      if (cost > 0.0) {
        const double pace = seconds / cost;
        thread_pace_[t] = thread_pace_[t] > 0.0 ? 0.9 * thread_pace_[t] + 0.1 * pace : pace;
      }
    }
    for (std::size_t c = 0; c < nchunks; ++c) merge(stats, chunk_stats_[c]);
  }
  range_stats_.assign(range_count(), ContactStats{});
  const bool watching = kick_after && !std::isnan(watch_z_);
  if (watching) range_lists_.resize(range_count());
  for_ranges_indexed(n, [&](std::size_t t, std::size_t b, std::size_t e) {
    if (!one_pass && p_.spatial) accumulate_pairs(incidence_start_, slots3_, forces, b, e);
    if (!one_pass && !p_.spatial) accumulate_pairs(incidence_start_, slots_, forces, b, e);
    ContactStats s;
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      if (config_.simd && p_.spatial && w + 1 < walls_.size() &&
          walls_[w].kind == Wall::Kind::face && walls_[w + 1].kind == Wall::Kind::face) {
        // The front and back faces in one pass over the range (faces_forces_simd()).
        auto part = [&](const ShearView& v) {
          return ShearView{v.x.subspan(b, e - b), v.z.subspan(b, e - b), v.y.subspan(b, e - b)};
        };
        auto out = [&](std::size_t k) {
          const std::span<double> o = tracked_force(k);
          return o.empty() ? o : o.subspan(b, e - b);
        };
        merge(s, faces_forces_simd(config_.wall_law, walls_[w], walls_[w + 1], state.sub(b, e),
                                   part(wall_shear(w)), part(wall_shear(w + 1)), forces.sub(b, e),
                                   config_.dt, update_shear, out(w), out(w + 1)));
        ++w;
        continue;
      }
      // This range's part of the wall's list (which is in memory order).
      const std::span<const std::uint32_t> near = wall_near_[w];
      const auto lo = std::lower_bound(near.begin(), near.end(), std::uint32_t(b));
      const auto hi = std::lower_bound(lo, near.end(), std::uint32_t(e));
      const auto part = near.subspan(std::size_t(lo - near.begin()), std::size_t(hi - lo));
      if (part.empty()) continue;
      const std::span<double> ox = tracked_force(w);
      merge(s, config_.simd ? wall_forces_simd(config_.wall_law, walls_[w], state, part,
                                               wall_shear(w), forces, config_.dt, update_shear, ox)
                            : wall_forces(config_.wall_law, walls_[w], state, part, wall_shear(w),
                                          forces, config_.dt, update_shear, ox));
    }
    range_stats_[t] = s;
    if (kick_after) {
      // The step's last kick, on forces that are complete for this range; and the particles
      // below the watched height (the kick moves none).
      advance(state, forces, b, e, false);
      if (watching) {
        auto& l = range_lists_[t];
        l.clear();
        for (std::size_t i = b; i < e; ++i)
          if (p_.z[i] < watch_z_) l.push_back(std::uint32_t(i));
      }
    }
  });
  for (const auto& s : range_stats_) merge(stats, s);
  if (watching) {
    watched_.clear();
    for (const auto& l : range_lists_) watched_.insert(watched_.end(), l.begin(), l.end());
    watched_version_ = version_;
  }
  contacts_ = stats.contacts;
  max_overlap_ = stats.max_overlap_ratio;
  if (!(max_overlap_ <= config_.max_overlap_ratio)) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "overlap of %.3g radii at step %llu exceeds %.3g radii, the deepest that the "
                  "fastest impact or the whole weight can press in this scene: particles passed "
                  "into each other or through a wall",
                  max_overlap_, (unsigned long long)step_, config_.max_overlap_ratio);
    return {true, buf};
  }
  return {};
}

StepFailure World::setup_forces() {
  return compute_forces(false);
}

void World::advance(const ParticleState& s, const ParticleForces& f, std::size_t b, std::size_t e,
                    bool drift_too) {
  if (config_.simd) {
    integrate_simd(s.sub(b, e), f.sub(b, e), config_.gravity, config_.dt, drift_too);
    return;
  }
  kick(s.sub(b, e), f.sub(b, e), config_.gravity, config_.dt);
  if (drift_too) drift(s.sub(b, e), config_.dt);
}

StepFailure World::step() {
  // Kick and drift, and the scan of the new positions that the forces begin with, in one
  // parallel pass.
  const auto s = p_.state();
  const auto f = p_.forces();
  Scan scanned;
  const Anchors at = anchors();
  for_ranges(p_.size(), [&](std::size_t b, std::size_t e) {
    if (config_.simd) {
      record(
          integrate_simd(s.sub(b, e), f.sub(b, e), config_.gravity, config_.dt, true, at.sub(b, e)),
          scanned);
      return;
    }
    advance(s, f, b, e, true);
    scan(b, e, scanned);
  });
  ++step_;
  ++version_;
  // The last kick goes with the forces' last pass (a failed step is never written, kicked or
  // not).
  return compute_forces(true, &scanned, true);
}

void World::permute(std::span<const std::uint32_t> order) {
  ++version_;
  p_.permute(order);
  auto apply = [&](std::vector<double>& v) {
    std::vector<double> out(v.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
    v.swap(out);
  };
  for (auto& v : wsx_) apply(v);
  for (auto& v : wsz_) apply(v);
  if (p_.spatial)
    for (auto& v : wsy_) apply(v);
  for (auto& v : wfx_) apply(v);
  if (x_built_.size() == order.size()) apply(x_built_), apply(z_built_);
  if (p_.spatial && y_built_.size() == order.size()) apply(y_built_);
  for (std::size_t k = 0; k < p_.size(); ++k) index_of_id_[p_.id[k]] = std::uint32_t(k);
  pairs_.remap(index_of_id_);
  pair_incidence(pairs_.first(), pairs_.second(), p_.size(), incidence_start_, slot_of_);
  if (wall_near_.size() == walls_.size()) rebuild_wall_lists(); // memory indices changed
}

std::size_t World::add_particle(std::uint32_t id, Vec3 x, Vec3 v, Vec3 w, double radius,
                                double mass) {
  ++version_;
  p_.add(id, x, v, w, radius, mass);
  external_work_ += particle_energy(p_.size() - 1); // placed apart from every other
  for (auto& s : wsx_) s.push_back(0.0);
  for (auto& s : wsz_) s.push_back(0.0);
  if (p_.spatial)
    for (auto& s : wsy_) s.push_back(0.0);
  for (auto& s : wfx_) s.push_back(0.0);
  if (index_of_id_.size() <= id) index_of_id_.resize(std::size_t(id) + 1, 0);
  index_of_id_[id] = std::uint32_t(p_.size() - 1);
  max_radius_ = std::max(max_radius_, radius);
  force_rebuild_ = true;
  return p_.size() - 1;
}

void World::place(std::size_t i, Vec3 x, Vec3 v, Vec3 w) {
  ++version_;
  // The energy it takes along (its contacts' springs included) and brings to a place where
  // it touches nothing.
  external_work_ -= particle_energy(i) + elastic_energy(i);
  p_.x[i] = x.x, p_.z[i] = x.z, p_.vx[i] = v.x, p_.vz[i] = v.z, p_.w[i] = w.y;
  if (p_.spatial) p_.y[i] = x.y, p_.vy[i] = v.y, p_.wx[i] = w.x, p_.wz[i] = w.z;
  external_work_ += particle_energy(i);
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    wsx_[k][i] = 0.0, wsz_[k][i] = 0.0;
    if (p_.spatial) wsy_[k][i] = 0.0;
  }
  // Its pair histories go with the forced rebuild: old partners leave the candidate list or,
  // no longer overlapping, are zeroed by forget_separated.
  force_rebuild_ = true;
}

void World::set_walls(std::vector<Wall> walls) {
  const auto state = p_.state();
  for (std::size_t w = 0; w < walls_.size(); ++w)
    external_work_ -= wall_elastic_energy(config_.wall_law, walls_[w], state, wall_shear(w));
  walls_ = std::move(walls);
  wsx_.assign(walls_.size(), std::vector<double>(p_.size(), 0.0));
  wsz_.assign(walls_.size(), std::vector<double>(p_.size(), 0.0));
  wsy_.assign(walls_.size(), std::vector<double>(p_.spatial ? p_.size() : 0, 0.0));
  for (std::size_t w = 0; w < walls_.size(); ++w)
    external_work_ += wall_elastic_energy(config_.wall_law, walls_[w], state, wall_shear(w));
  rebuild_wall_lists(); // from the present positions: valid until the next rebuild
}

void World::track_wall_forces(std::vector<std::size_t> walls) {
  tracked_ = std::move(walls);
  wfx_.assign(tracked_.size(), std::vector<double>(p_.size(), 0.0));
}

void World::save(std::FILE* f) const {
  put_vec(f, p_.id);
  for (const auto* v : const_cast<Particles&>(p_).arrays()) put_vec(f, *v);
  for (const auto* v : {&x_built_, &z_built_, &y_built_}) put_vec(f, *v);
  pairs_.save(f);
  const std::uint64_t nw = walls_.size();
  std::fwrite(&nw, sizeof nw, 1, f);
  for (const auto& w : walls_) std::fwrite(&w, sizeof w, 1, f);
  for (std::size_t k = 0; k < walls_.size(); ++k)
    put_vec(f, wsx_[k]), put_vec(f, wsz_[k]), put_vec(f, wsy_[k]);
  const std::uint64_t meta[2] = {step_, force_rebuild_ ? 1u : 0u};
  std::fwrite(meta, sizeof meta, 1, f);
}

void World::load(std::FILE* f) {
  ++version_;
  get_vec(f, p_.id);
  for (auto* v : p_.arrays()) get_vec(f, *v);
  for (auto* v : {&x_built_, &z_built_, &y_built_}) get_vec(f, *v);
  if (!p_.id.empty() && (p_.y.size() == p_.id.size()) != p_.spatial)
    throw std::runtime_error("the state file was saved with the other model");
  pairs_.load(f);
  std::uint64_t nw = 0;
  if (std::fread(&nw, sizeof nw, 1, f) != 1 || nw > 1024)
    throw std::runtime_error("the state file is truncated or corrupt");
  walls_.resize(nw);
  for (auto& w : walls_)
    if (std::fread(&w, sizeof w, 1, f) != 1)
      throw std::runtime_error("the state file is truncated");
  wsx_.resize(nw), wsz_.resize(nw), wsy_.resize(nw);
  for (std::size_t k = 0; k < nw; ++k)
    get_vec(f, wsx_[k]), get_vec(f, wsz_[k]), get_vec(f, wsy_[k]);
  std::uint64_t meta[2];
  if (std::fread(meta, sizeof meta, 1, f) != 1)
    throw std::runtime_error("the state file is truncated");
  step_ = meta[0], force_rebuild_ = meta[1] != 0;
  max_radius_ = 0.0;
  for (double r : p_.radius) max_radius_ = std::max(max_radius_, r);
  index_ids();
  pairs_.remap(index_of_id_);
  pair_incidence(pairs_.first(), pairs_.second(), p_.size(), incidence_start_, slot_of_);
  for (auto& v : wfx_) v.assign(p_.size(), 0.0);
  // Not saved: rebuilt from the positions (valid until the next rebuild, see
  // wall_near_list); only particles out of reach, whose wall shear is already zero, are left out.
  rebuild_wall_lists();
}

void World::clear_shear_history() {
  auto v = pairs_.view();
  std::fill(v.sx.begin(), v.sx.end(), 0.0);
  std::fill(v.sz.begin(), v.sz.end(), 0.0);
  std::fill(v.sy.begin(), v.sy.end(), 0.0);
  for (auto* ws : {&wsx_, &wsz_, &wsy_})
    for (auto& s : *ws) std::fill(s.begin(), s.end(), 0.0);
}

void World::sort_by_cells() {
  grid_.build(p_.x, p_.z, p_.radius, p_.id, 2.0 * max_radius_ + config_.skin);
  std::vector<std::uint32_t> order(grid_.cell_order().begin(), grid_.cell_order().end());
  permute(order);
}

} // namespace silo
