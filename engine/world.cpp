#include "world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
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
  measure_sizes();
  index_ids();
}

void World::measure_sizes() {
  max_radius_ = 0.0;
  for (double r : p_.radius) max_radius_ = std::max(max_radius_, r);
  common_radius_ = common_mass_ = 0.0;
  if (!config_.common_sizes || p_.size() == 0) return;
  const double r = p_.radius[0], m = p_.mass[0];
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (p_.radius[i] != r || p_.mass[i] != m) return;
  if (r > 0.0 && m > 0.0) common_radius_ = r, common_mass_ = m;
}

ParticleState World::kernel_state() {
  ParticleState s = p_.state();
  s.common_radius = common_radius_, s.common_mass = common_mass_;
  return s;
}

void World::index_ids() {
  std::uint32_t max_id = 0;
  for (auto i : p_.id) max_id = std::max(max_id, i);
  index_of_id_.assign(p_.size() ? std::size_t(max_id) + 1 : 0, 0);
  for (std::size_t k = 0; k < p_.size(); ++k) index_of_id_[p_.id[k]] = std::uint32_t(k);
}

namespace {
template <bool S> double kinetic_t(const ParticleState& p, std::size_t i) {
  const double m = p.mass[i], r = p.radius[i];
  if constexpr (S)
    return 0.5 * m * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]) +
           0.5 * 0.4 * m * r * r * (p.wx[i] * p.wx[i] + p.w[i] * p.w[i] + p.wz[i] * p.wz[i]);
  else
    return 0.5 * m * (p.vx[i] * p.vx[i] + p.vz[i] * p.vz[i]) +
           0.5 * 0.4 * m * r * r * p.w[i] * p.w[i];
}
template <bool S> double kinetic_t(const Particles& p, std::size_t i) {
  return kinetic_t<S>(const_cast<Particles&>(p).state(), i); // read only
}
} // namespace

double World::particle_kinetic(std::size_t i) const {
  if (!kick_owed_) return p_.spatial ? kinetic_t<true>(p_, i) : kinetic_t<false>(p_, i);
  // The step's last kick still owed: the energy of the particle as kick() leaves it, from a
  // kicked copy of its velocities.
  auto& p = const_cast<Particles&>(p_); // read only
  const ParticleState at = p.state().sub(i, i + 1);
  double x = 0.0, z = 0.0, vx = at.vx[0], vz = at.vz[0], w = at.w[0];
  double y = 0.0, vy = 0.0, wx = 0.0, wz = 0.0;
  if (p_.spatial) vy = at.vy[0], wx = at.wx[0], wz = at.wz[0];
  auto one = [](double& v) { return std::span<double>(&v, 1); };
  ParticleState copy{one(x), one(z), one(vx), one(vz), one(w), at.radius, at.mass};
  if (p_.spatial) copy.y = one(y), copy.vy = one(vy), copy.wx = one(wx), copy.wz = one(wz);
  kick(copy, p.forces().sub(i, i + 1), config_.gravity, config_.dt);
  return p_.spatial ? kinetic_t<true>(copy, 0) : kinetic_t<false>(copy, 0);
}

double World::kinetic_energy() const {
  settle();
  // Sums over fixed blocks of particles, added in block order: the same bits whatever the
  // threads (each thread's blocks are about its integration range).
  constexpr std::size_t block = 256;
  const std::size_t n = p_.size(), blocks = (n + block - 1) / block;
  block_sums_.assign(blocks, 0.0);
  split(blocks, n > chunk, [&](std::size_t, std::size_t b0, std::size_t b1) {
    for (std::size_t b = b0; b < b1; ++b) {
      const std::size_t first = b * block, last = std::min(n, first + block);
      double e = 0.0;
      if (p_.spatial)
        for (std::size_t i = first; i < last; ++i) e += kinetic_t<true>(p_, i);
      else
        for (std::size_t i = first; i < last; ++i) e += kinetic_t<false>(p_, i);
      block_sums_[b] = e;
    }
  });
  double e = 0.0;
  for (double s : block_sums_) e += s;
  return e;
}

bool World::kinetic_energy_above(double limit, std::span<const std::uint32_t> some) const {
  // Energies are not negative, so the sum only grows: it can stop as soon as it is enough (in
  // a discharge the first particle below the outlet is).
  if (limit >= 0.0) {
    const double enough = limit * (1.0 + 1e-9);
    double part = 0.0;
    for (const std::uint32_t i : some)
      if ((part += particle_kinetic(i)) > enough) return true;
  }
  return !(kinetic_energy() <= limit);
}

namespace {
// Appends the particles b .. e whose height is below z, in ascending order; runs of eight
// wholly above are passed over with one test (most of a silo is above its outlet).
void list_below(std::span<const double> height, std::size_t b, std::size_t e, double z,
                std::vector<std::uint32_t>& out) {
  std::size_t i = b;
  for (; i + 8 <= e; i += 8) {
    bool any = false;
    for (std::size_t k = 0; k < 8; ++k) any |= height[i + k] < z;
    if (!any) continue;
    for (std::size_t k = i; k < i + 8; ++k)
      if (height[k] < z) out.push_back(std::uint32_t(k));
  }
  for (; i < e; ++i)
    if (height[i] < z) out.push_back(std::uint32_t(i));
}
} // namespace

void World::below(double z, std::vector<std::uint32_t>& out) const {
  if (z == watch_z_ && watched_version_ == version_) { // from the last step's last pass
    out = watched_;
    return;
  }
  range_lists_.resize(range_count());
  for_ranges_indexed(p_.size(), [&](std::size_t t, std::size_t b, std::size_t e) {
    range_lists_[t].clear();
    list_below(p_.z, b, e, z, range_lists_[t]);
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
  // One particle's pairs from the share that owns it, where the shares are ahead of the list:
  // it holds all of them, with their present shear, in the list's order (order_pairs() keeps
  // each particle's), so the same sum, without bringing the whole list up to date first.
  Share* owner = nullptr;
  if (only < p_.size() && shares_ahead_)
    for (Share& s : self.shares_)
      if (s.owned().has(std::uint32_t(only))) owner = &s;
  if (!owner) sync_pairs();
  double e = pair_elastic_energy(config_.pair_law, state,
                                 owner ? owner->view() : self.pairs_.view(), only);
  for (std::size_t w = 0; w < walls_.size(); ++w)
    e += wall_elastic_energy(config_.wall_law, walls_[w], state, self.wall_shear(w), only);
  return e;
}

Energy World::energy() const {
  Energy e; // (kinetic_energy() makes an owed kick first; the rest reads positions and shear)
  e.kinetic = kinetic_energy();
  for (std::size_t i = 0; i < p_.size(); ++i) e.gravitational += particle_gravitational(i);
  e.elastic = elastic_energy();
  return e;
}

double World::highest_touching() const {
  // Each range's highest so far; a pair or particle no higher than it is passed over without
  // its contact test (most are: the highest is found early), so the answer is the maximum
  // over every particle that touches, whatever the ranges.
  std::vector<double> top(range_count(), 0.0);
  const auto pi = pairs_.first(), pj = pairs_.second();
  for_ranges_indexed(pi.size(), [&](std::size_t t, std::size_t b, std::size_t e) {
    double& h = top[t];
    for (std::size_t k = b; k < e; ++k) {
      const auto i = pi[k], j = pj[k];
      const double z = std::max(p_.z[i], p_.z[j]);
      if (!(z > h)) continue;
      const double dx = p_.x[i] - p_.x[j], dz = p_.z[i] - p_.z[j];
      const double rs = p_.radius[i] + p_.radius[j];
      if (p_.spatial ? in_contact(dx, p_.y[i] - p_.y[j], dz, rs) : in_contact(dx, dz, rs)) h = z;
    }
  });
  double pairs_top = 0.0;
  for (double h : top) pairs_top = std::max(pairs_top, h);
  // Every particle (not the near lists: a particle placed since the last rebuild is missing
  // from them until the next force evaluation).
  std::fill(top.begin(), top.end(), pairs_top);
  for_ranges_indexed(p_.size(), [&](std::size_t t, std::size_t b, std::size_t e) {
    double& h = top[t];
    for (std::size_t i = b; i < e; ++i) {
      if (!(p_.z[i] > h)) continue;
      for (const Wall& w : walls_)
        if (p_.spatial
                ? wall_touches(w, wall_contact(w, Vec3{p_.x[i], p_.y[i], p_.z[i]}), p_.radius[i])
                : wall_touches(w, wall_contact(w, Vec2{p_.x[i], p_.z[i]}), p_.radius[i])) {
          h = p_.z[i];
          break;
        }
    }
  });
  double highest = 0.0;
  for (double h : top) highest = std::max(highest, h);
  return highest;
}

bool World::list_stale() const {
  return config_.rebuild_every_step || force_rebuild_ || x_built_.size() != p_.size() ||
         wall_near_.size() != walls_.size();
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
  // Two stable counting sorts, in parallel: by the higher id, then by the lower one (least
  // significant digit first). In each, every thread counts the keys of its run of the input;
  // the buckets' offsets follow, bucket by bucket and thread by thread; each thread scatters
  // its keys in input order. A stable sort of unique keys has one result, whatever the
  // threads. (An insertion sort of each lower id's bucket after one counting sort, as before,
  // spent most of a rebuild in mispredicted branches: 150 of 600 us at 5000 particles.)
  const std::size_t ids = index_of_id_.size(), nb = band_keys_.size();
  std::size_t total = 0;
  for (const auto& k : band_keys_) total += k.size();
  keys_.resize(total);
  sort_tmp_.resize(total);
  const std::size_t threads = total > chunk ? range_count() : 1;
  sort_count_.resize(threads * (ids + 1));
  sort_before_.resize(threads);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const std::size_t t = std::size_t(omp_get_thread_num()),
                      nt = std::size_t(omp_get_num_threads());
    std::uint32_t* count = sort_count_.data() + t * (ids + 1);
    // The offsets from the counts: thread u's first slot in each bucket, bucket by bucket and
    // thread by thread; each thread takes a range of buckets, from the number of keys in the
    // ranges before its own.
    const std::size_t id0 = ids * t / nt, id1 = ids * (t + 1) / nt;
    auto offsets = [&] {
#pragma omp barrier
      std::uint32_t in_range = 0;
      for (std::size_t u = 0; u < nt; ++u)
        for (std::size_t id = id0; id < id1; ++id) in_range += sort_count_[u * (ids + 1) + id];
      sort_before_[t] = in_range;
#pragma omp barrier
      std::uint32_t at = 0;
      for (std::size_t u = 0; u < t; ++u) at += sort_before_[u];
      for (std::size_t id = id0; id < id1; ++id)
        for (std::size_t u = 0; u < nt; ++u) {
          std::uint32_t& c = sort_count_[u * (ids + 1) + id];
          const std::uint32_t n = c;
          c = at;
          at += n;
        }
#pragma omp barrier
    };
    // 1. By the higher id, from this thread's run of bands into sort_tmp_.
    const std::size_t b0 = nb * t / nt, b1 = nb * (t + 1) / nt;
    std::fill(count, count + ids + 1, 0u);
    for (std::size_t b = b0; b < b1; ++b)
      for (const std::uint64_t k : band_keys_[b]) ++count[k & 0xffffffffu];
    offsets();
    for (std::size_t b = b0; b < b1; ++b)
      for (const std::uint64_t k : band_keys_[b]) sort_tmp_[count[k & 0xffffffffu]++] = k;
#pragma omp barrier
    // 2. By the lower id, from this thread's run of sort_tmp_ into keys_.
    const std::size_t k0 = total * t / nt, k1 = total * (t + 1) / nt;
    std::fill(count, count + ids + 1, 0u);
    for (std::size_t k = k0; k < k1; ++k) ++count[sort_tmp_[k] >> 32];
    offsets();
    for (std::size_t k = k0; k < k1; ++k) keys_[count[sort_tmp_[k] >> 32]++] = sort_tmp_[k];
  }
}

void World::build_grid() {
  // CellGrid's build in parts, a part of the particles per thread (the grid of one part).
  const std::size_t n = p_.size();
  const double cell = 2.0 * max_radius_ + config_.skin;
  const std::size_t threads = n > chunk ? range_count() : 1;
  if (threads == 1) {
    grid_.build(p_.x, p_.z, p_.radius, p_.id, cell);
    return;
  }
  grid_bounds_.resize(threads);
  grid_firsts_.resize(threads);
#pragma omp parallel num_threads(threads)
  {
    const std::size_t t = std::size_t(omp_get_thread_num()),
                      nt = std::size_t(omp_get_num_threads());
    const std::size_t b = n * t / nt, e = n * (t + 1) / nt;
    grid_bounds_[t] = CellGrid::bounds(p_.x, p_.z, b, e);
#pragma omp barrier
#pragma omp single
    {
      CellGrid::Bounds all;
      for (std::size_t u = 0; u < nt; ++u) all.merge(grid_bounds_[u]);
      grid_.frame(all, n, cell, nt);
    } // (single's barrier)
    grid_.count(t, p_.x, p_.z, b, e);
#pragma omp barrier
    const std::size_t cells = grid_.cells(), c0 = cells * t / nt, c1 = cells * (t + 1) / nt;
    grid_firsts_[t] = grid_.count_cells(c0, c1);
#pragma omp barrier
    std::uint32_t first = 0;
    for (std::size_t u = 0; u < t; ++u) first += grid_firsts_[u];
    grid_.offsets(c0, c1, first);
#pragma omp barrier
    grid_.place(t, p_.x, p_.z, p_.radius, p_.id, b, e);
  }
}

void World::rebuild_neighbours() {
  const bool carry = can_carry_shares();
  if (!carry) sync_pairs(); // the new list keeps the shear of the pairs in both
  placed_.clear();
  build_grid();
  // Candidates by bands of cell rows in parallel, then sorted together (sort_keys(); the
  // sorted list does not depend on how the rows were split).
  const std::int64_t rows = grid_.rows(), band = 16;
  const std::int64_t bands = (rows + band - 1) / band;
  band_keys_.resize(std::size_t(bands));
  // Dynamic: the bands near the free surface and above it hold few particles.
#pragma omp parallel for schedule(dynamic) if (bands > 1 && p_.size() > chunk)
  for (std::int64_t b = 0; b < bands; ++b) {
    auto& keys = band_keys_[std::size_t(b)];
    keys.clear();
    const std::int64_t first = b * band, end = std::min(rows, (b + 1) * band);
    config_.simd ? grid_.candidate_pairs_simd(config_.skin, keys, first, end)
                 : grid_.candidate_pairs(config_.skin, keys, first, end);
  }
  sort_keys();
  pairs_.rebuild(keys_, index_of_id_, p_.spatial, !carry);
  // Separated pairs keep their shear until here only with keep_until_rebuild; otherwise the
  // contact law, which runs next on the same positions, zeroes them itself.
  if (config_.pair_law.keep_shear_until_rebuild) {
    const auto list = pairs_.view();
    for_ranges(pairs_.size(), [&](std::size_t b, std::size_t e) {
      forget_separated(p_.state(), list.subrange(b, e));
    });
  }
  shares_valid_ = false;
  built_step_ = step_;
  // The positions at this build, and the walls' lists.
  x_built_ = p_.x;
  z_built_ = p_.z;
  y_built_ = p_.y;
  rebuild_wall_lists();
  force_rebuild_ = false;
  if (carry) carry_shares();
}

bool World::can_carry_shares() const {
  // (Memory order after the rebuild as before it: only the list's age could change it, and
  // the shares were built in the list's order.)
  // (And while the paces call for no other cut: a new one takes the path through the list.)
  const std::size_t nt = pass_threads();
  if (!(config_.carry_shares && nt > 1 && shares_fit(nt) && shares_.back().hi == p_.size() &&
        !shares_by_memory_ && !memory_order(step_) && !config_.pair_law.keep_shear_until_rebuild))
    return false;
  paced_ends(nt, share_ends_);
  const double off = recut_from * double(p_.size());
  for (std::size_t t = 0; t + 1 < nt; ++t)
    if (std::abs(double(share_ends_[t]) - double(shares_[t].hi)) > off) return false;
  return true;
}

void World::carry_shares() {
  // Each share's new pairs (those with a particle of its own, in the list's order, as
  // build_shares() finds them) take the shear of the same pairs among its old ones, which it
  // holds in the same order: a merge by key, the old keys from the ids of the old pairs'
  // particles (which have not moved in memory since). A pair across two owners was in both
  // with the same values, so each takes what the list would have carried over.
  const auto pi = pairs_.first(), pj = pairs_.second();
  const auto keys = pairs_.keys();
  const std::span<const std::uint32_t> id = p_.id;
  const bool spatial = p_.spatial;
  const std::size_t nt = shares_.size();
#pragma omp parallel for schedule(static, 1) num_threads(nt)
  for (std::size_t t = 0; t < nt; ++t) {
    Share& s = shares_[t];
    const Owned own = s.owned();
    s.old_i.swap(s.i), s.old_j.swap(s.j);
    s.old_sx.swap(s.sx), s.old_sz.swap(s.sz), s.old_sy.swap(s.sy);
    const std::size_t m = owned_positions(pi, pj, own, s.at);
    for (auto* a : {&s.i, &s.j}) a->resize(m);
    for (auto* a : {&s.sx, &s.sz}) a->resize(m);
    s.sy.resize(spatial ? m : 0);
    const std::size_t old = s.old_i.size();
    auto old_key = [&](std::size_t a) {
      return a < old ? pair_key(id[s.old_i[a]], id[s.old_j[a]]) : UINT64_MAX;
    };
    std::size_t a = 0;
    std::uint64_t at_a = old_key(0);
    for (std::size_t q = 0; q < m; ++q) {
      const std::uint32_t k = s.at[q];
      const std::uint64_t key = keys[k];
      while (at_a < key) at_a = old_key(++a);
      const bool kept = at_a == key;
      s.i[q] = pi[k], s.j[q] = pj[k];
      s.sx[q] = kept ? s.old_sx[a] : 0.0, s.sz[q] = kept ? s.old_sz[a] : 0.0;
      if (spatial) s.sy[q] = kept ? s.old_sy[a] : 0.0;
    }
  }
  if (uses_rows()) rows_.take(p_.size(), ForceRows::width(p_.spatial));
  shares_valid_ = true;
  shares_ahead_ = true; // pairs_' shear is not written
}

void World::rebuild_wall_lists() {
  // Each thread lists its range of particles for every wall; the lists are joined in range
  // order (ascending indices, as one pass would list them).
  const std::size_t nw = walls_.size(), nt = p_.size() > chunk ? range_count() : 1;
  wall_near_.resize(nw);
  wall_parts_.resize(nt * nw);
  for (auto& part : wall_parts_) part.clear();
  const auto state = p_.state();
  for_ranges_indexed(p_.size(), [&](std::size_t t, std::size_t b, std::size_t e) {
    for (std::size_t w = 0; w < nw; ++w) {
      auto& part = wall_parts_[t * nw + w];
      (config_.simd ? wall_near_list_simd
                    : wall_near_list)(walls_[w], state.sub(b, e), config_.skin, part,
                                      wall_shear(w).sub(b, e), tracked_force(w, b, e));
      for (auto& i : part) i += std::uint32_t(b);
    }
  });
  for (std::size_t w = 0; w < nw; ++w) {
    wall_near_[w].clear();
    for (std::size_t t = 0; t < nt; ++t)
      wall_near_[w].insert(wall_near_[w].end(), wall_parts_[t * nw + w].begin(),
                           wall_parts_[t * nw + w].end());
  }
}

bool World::memory_order(std::uint64_t built_step) const {
  using O = WorldConfig::PairOrder;
  if (config_.pair_order != O::automatic) return config_.pair_order == O::memory;
  const std::uint64_t lasting = config_.memory_order_lasting;
  return p_.size() >= config_.memory_order_from ||
         (p_.spatial && lasting > 0 && step_ >= built_step + lasting);
}

void World::order_pairs() {
  // Kahn's order of the pairs under each particle's order (the list's: ascending partner id),
  // swept along memory. A pair may run once it is the next one of both its particles and both
  // have been swept; the sweep's particle p tries its next pair, and each pair that runs tries
  // the next pairs of its two particles. So a pair runs as soon as the sweep has passed both
  // its particles and they are free, close behind the sweep: the gathers stay in cache. Every
  // pair runs (the list's first pair not yet run is always free once swept, and the last of its
  // particles' earlier pairs to run tries it).
  const auto pi = pairs_.first(), pj = pairs_.second();
  const std::size_t np = pi.size(), n = p_.size();
  // The top bit of an entry's other particle: that one is the pair's second (memory indices
  // stay below it).
  constexpr std::uint32_t second = 1u << 31;
  if (n >= second) throw std::length_error("order_pairs(): more than 2^31 particles");
  incidence_start_.assign(n + 1, 0);
  for (std::size_t k = 0; k < np; ++k) ++incidence_start_[pi[k] + 1], ++incidence_start_[pj[k] + 1];
  for (std::size_t p = 0; p < n; ++p) incidence_start_[p + 1] += incidence_start_[p];
  order_next_.assign(incidence_start_.begin(), incidence_start_.end() - 1);
  incidence_.resize(2 * np), incidence_other_.resize(2 * np);
  for (std::size_t k = 0; k < np; ++k) { // in list order: each particle's in ascending partner id
    const std::uint32_t a = order_next_[pi[k]]++, b = order_next_[pj[k]]++;
    incidence_[a] = incidence_[b] = std::uint32_t(k);
    incidence_other_[a] = pj[k] | second, incidence_other_[b] = pi[k];
  }
  order_next_.assign(incidence_start_.begin(), incidence_start_.end() - 1); // next to run
  order_.clear(), order_i_.clear(), order_j_.clear();
  order_.reserve(np), order_i_.reserve(np), order_j_.reserve(np);
  // The stack holds particles whose next pair may have become free.
  for (std::uint32_t p = 0; p < n; ++p) {
    order_stack_.assign(1, p);
    while (!order_stack_.empty()) {
      const std::uint32_t q = order_stack_.back();
      order_stack_.pop_back();
      const std::uint32_t e = order_next_[q];
      if (e == incidence_start_[q + 1]) continue; // q has run all its pairs
      const std::uint32_t k = incidence_[e], o = incidence_other_[e], r = o & ~second;
      if (q > p || r > p || order_next_[r] == incidence_start_[r + 1] ||
          incidence_[order_next_[r]] != k)
        continue; // not swept, or not free
      order_.push_back(k);
      order_i_.push_back(o & second ? q : r), order_j_.push_back(o & second ? r : q);
      ++order_next_[q], ++order_next_[r];
      order_stack_.push_back(q), order_stack_.push_back(r);
    }
  }
  if (order_.size() != np) throw std::logic_error("order_pairs(): a pair was left out");
}

std::size_t World::owned_positions(std::span<const std::uint32_t> pi,
                                   std::span<const std::uint32_t> pj, Owned own,
                                   std::vector<std::uint32_t>& at) const {
  // Without a branch (whether a pair has a particle of the range follows no pattern in the
  // list's order: a test per pair was mostly mispredicted), on SIMD lanes where they run.
  const std::size_t np = pi.size();
  at.resize(np + 16);
  std::size_t m = 0;
  if (config_.simd) {
    m = owned_pairs_simd({pi.data(), pj.data(), np, own.begin, own.end - own.begin, at.data()});
  } else {
    for (std::size_t u = 0; u < np; ++u) {
      at[m] = std::uint32_t(u);
      m += own.has(pi[u]) || own.has(pj[u]) ? 1 : 0;
    }
  }
  at.resize(m);
  return m;
}

void World::paced_ends(std::size_t nt, std::vector<std::uint32_t>& ends) const {
  // Each share's range of particles: even while the threads' paces are unknown, then inverse
  // to them (the cut changes no bit, only who adds what).
  const std::size_t n = p_.size();
  bool known = share_pace_.size() == nt;
  for (double p : share_pace_) known = known && p > 0.0;
  double total = 0.0;
  for (std::size_t t = 0; t < nt; ++t) total += known ? 1.0 / share_pace_[t] : 1.0;
  ends.resize(nt);
  double before = 0.0;
  for (std::size_t t = 0; t < nt; ++t) {
    before += known ? 1.0 / share_pace_[t] : 1.0;
    ends[t] =
        t + 1 == nt
            ? std::uint32_t(n)
            : std::uint32_t(std::min<double>(double(n), std::round(double(n) * before / total)));
  }
}

void World::build_shares(std::size_t nt) {
  sync_pairs(); // shares for another number of threads may be ahead of the list
  const std::size_t n = p_.size();
  if (share_pace_.size() != nt) share_pace_.assign(nt, 0.0);
  paced_ends(nt, share_ends_);
  shares_.resize(nt);
  for (std::size_t t = 0; t < nt; ++t)
    shares_[t].lo = t == 0 ? 0 : shares_[t - 1].hi, shares_[t].hi = share_ends_[t];
  const bool by_memory = memory_order();
  if (by_memory) order_pairs();
  const auto pi = pairs_.first(), pj = pairs_.second();
  const auto v = pairs_.view();
  const bool spatial = p_.spatial;
#pragma omp parallel for schedule(static, 1) num_threads(nt) if (nt > 1)
  for (std::size_t t = 0; t < nt; ++t) {
    Share& s = shares_[t];
    const Owned own{s.lo, s.hi};
    const auto oi = by_memory ? std::span<const std::uint32_t>(order_i_) : pi;
    const auto oj = by_memory ? std::span<const std::uint32_t>(order_j_) : pj;
    // The positions of its pairs first, then their fields.
    const std::size_t m = owned_positions(oi, oj, own, s.at);
    for (auto* a : {&s.i, &s.j}) a->resize(m);
    for (auto* a : {&s.sx, &s.sz}) a->resize(m);
    s.sy.resize(spatial ? m : 0);
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t u = s.at[q], k = by_memory ? order_[u] : u;
      s.i[q] = oi[u], s.j[q] = oj[u], s.at[q] = std::uint32_t(k);
      s.sx[q] = v.sx[k], s.sz[q] = v.sz[k];
      if (spatial) s.sy[q] = v.sy[k];
    }
  }
  // The rows' room taken here, on the calling thread: the shares' passes only use it.
  if (uses_rows()) rows_.take(n, ForceRows::width(p_.spatial));
  shares_valid_ = true;
  shares_ahead_ = false;
  shares_by_memory_ = by_memory;
}

void World::sync_pairs() const {
  if (!shares_ahead_) return;
  // Each pair from the share that owns its i (a pair across two owners holds the same values
  // in both).
  const auto v = const_cast<ContactList&>(pairs_).view();
  const bool spatial = p_.spatial;
  split(shares_.size(), shares_.size() > 1, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t t = b; t < e; ++t) {
      const Share& s = shares_[t];
      const Owned own{s.lo, s.hi};
      for (std::size_t k = 0; k < s.i.size(); ++k) {
        if (!own.has(s.i[k])) continue;
        v.sx[s.at[k]] = s.sx[k], v.sz[s.at[k]] = s.sz[k];
        if (spatial) v.sy[s.at[k]] = s.sy[k];
      }
    }
  });
  shares_ahead_ = false;
}

std::span<double> World::tracked_force(std::size_t w, std::size_t b, std::size_t e) {
  const std::span<double> o = tracked_force(w);
  return o.empty() ? o : o.subspan(b, e - b);
}

std::span<double> World::tracked_force(std::size_t w) {
  for (std::size_t k = 0; k < tracked_.size(); ++k)
    if (tracked_[k] == w) return wfx_[k];
  return {};
}

std::size_t World::pass_threads() const {
  return p_.size() > chunk ? range_count() : 1;
}

void World::zero_forces(std::size_t b, std::size_t e) {
  const auto f = p_.forces();
  for (auto* v : {&f.fx, &f.fz, &f.t, &f.fy, &f.tx, &f.tz})
    if (!v->empty()) std::fill(v->begin() + std::ptrdiff_t(b), v->begin() + std::ptrdiff_t(e), 0.0);
}

bool World::begin_pass(std::size_t threads, bool step_end) {
  range_stats_.assign(threads, ContactStats{});
  const bool watching = step_end && !std::isnan(watch_z_);
  if (watching) range_lists_.resize(threads);
  return watching;
}

void World::range_walls(std::size_t t, std::size_t b, std::size_t e, bool update_shear) {
  const auto state = kernel_state();
  const auto forces = p_.forces();
  ContactStats s;
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    if (config_.simd && p_.spatial && w + 1 < walls_.size() && walls_[w].kind == Wall::Kind::face &&
        walls_[w + 1].kind == Wall::Kind::face) {
      // The front and back faces in one pass over the range (faces_forces_simd()).
      merge(s, faces_forces_simd(config_.wall_law, walls_[w], walls_[w + 1], state.sub(b, e),
                                 wall_shear(w).sub(b, e), wall_shear(w + 1).sub(b, e),
                                 forces.sub(b, e), config_.dt, update_shear, tracked_force(w, b, e),
                                 tracked_force(w + 1, b, e)));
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
  merge(range_stats_[t], s);
}

void World::range_watch(std::size_t t, std::size_t b, std::size_t e) {
  // The particles of this range below the watched height.
  range_lists_[t].clear();
  list_below(p_.z, b, e, watch_z_, range_lists_[t]);
}

void World::settle() const {
  if (!kick_owed_) return;
  auto& self = const_cast<World&>(*this); // the state completed, as a reader expects it
  for_ranges(p_.size(), [&](std::size_t b, std::size_t e) {
    self.advance(self.kernel_state(), self.p_.forces(), b, e, false);
  });
  kick_owed_ = false;
}

void World::owned_forces(bool update_shear, bool watching) {
  // Called by every thread of a team (orphaned work-sharing; a thread may take several shares).
  // The team's end waits for every share: nothing follows in the team (the step's last kick is
  // owed to the next step's first pass, or to a reader: settle()).
  const std::size_t threads = shares_.size();
#pragma omp for schedule(static, 1) nowait
  for (std::size_t t = 0; t < threads; ++t) share_forces(t, update_shear, watching);
}

void World::share_forces(std::size_t t, bool update_shear, bool watching) {
  const auto state = kernel_state();
  const auto forces = p_.forces();
  const double start = omp_get_wtime();
  Share& sh = shares_[t];
  const Owned own = sh.owned();
  // With rows_ (sized where the shares were built) the pass sets the forces, else it adds.
  double* const rows = uses_rows() ? rows_.ready(p_.size(), ForceRows::width(p_.spatial)) : nullptr;
  if (!rows) zero_forces(sh.lo, sh.hi);
  const ContactStats ps =
      config_.simd
          ? pair_forces_simd(config_.pair_law, state, sh.view(), forces, 0, sh.i.size(), config_.dt,
                             update_shear, own, sh.dense, rows)
          : pair_forces(config_.pair_law, state, sh.view(), forces, config_.dt, update_shear, own);
  sh.dense = dense_pairs(ps.contacts, sh.i.size(), config_.dense_from);
  merge(range_stats_[t], ps);
  range_walls(t, sh.lo, sh.hi, update_shear);
  if (sh.hi > sh.lo) {
    const double pace = (omp_get_wtime() - start) / double(sh.hi - sh.lo);
    share_pace_[t] = share_pace_[t] > 0.0 ? 0.9 * share_pace_[t] + 0.1 * pace : pace;
  }
  if (watching) range_watch(t, sh.lo, sh.hi);
}

StepFailure World::end_pass(bool watching) {
  ContactStats stats;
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

StepFailure World::compute_forces(bool update_shear, const Scan* scanned, bool step_end) {
  Scan here;
  if (!scanned) {
    for_ranges(p_.size(), [&](std::size_t b, std::size_t e) { scan(b, e, here); });
    scanned = &here;
  }
  if (scanned->bad.load()) {
    std::size_t i = 0;
    const auto state = p_.state();
    while (finite_state(state, i)) ++i; // the first one, whatever the threads
    char buf[200];
    std::snprintf(buf, sizeof buf, "particle %u has a non-finite position or velocity at step %llu",
                  p_.id[i], (unsigned long long)step_);
    return {true, buf};
  }
  if (list_stale() || scanned->moved.load())
    rebuild_neighbours();
  else if (!placed_.empty())
    update_placed();
  // Pairs first, then the walls in scene order: the order LIGGGHTS sums them in. Each particle
  // sums its pairs in list order (pair_forces()); on several threads each owns a range of
  // particles and runs the pairs of its own (shares_), so the sums are the same additions in
  // the same order on any number of threads. The statistics are a count and a maximum.
  const std::size_t threads = pass_threads(), n = p_.size();
  const bool watching = begin_pass(threads, step_end);
  if (threads == 1) {
    // The list itself, or one share of every pair in memory order.
    const bool by_memory = memory_order();
    if (by_memory && !shares_fit(1)) build_shares(1);
    if (!by_memory) sync_pairs(), shares_valid_ = false; // the list runs ahead of the shares now
    const PairListView list = by_memory ? shares_[0].view() : pairs_.view();
    if (by_memory) shares_ahead_ = true;
    double* const rows = uses_rows() ? rows_.take(n, ForceRows::width(p_.spatial)) : nullptr;
    if (!rows) zero_forces(0, n);
    const auto forces = p_.forces();
    range_stats_[0] =
        config_.simd
            ? pair_forces_simd(config_.pair_law, kernel_state(), list, forces, 0, list.i.size(),
                               config_.dt, update_shear, {}, dense_, rows)
            : pair_forces(config_.pair_law, p_.state(), list, forces, config_.dt, update_shear);
    dense_ = dense_pairs(range_stats_[0].contacts, list.i.size(), config_.dense_from);
    range_walls(0, 0, n, update_shear);
    if (watching) range_watch(0, 0, n);
  } else {
    if (!shares_fit(threads)) build_shares(threads);
    shares_ahead_ = true;
#pragma omp parallel num_threads(threads)
    owned_forces(update_shear, watching);
  }
  kick_owed_ = step_end;
  return end_pass(watching);
}

StepFailure World::setup_forces() {
  settle();
  return compute_forces(false);
}

void World::advance(const ParticleState& s, const ParticleForces& f, std::size_t b, std::size_t e,
                    bool drift_too, unsigned kicks) {
  if (config_.simd) {
    integrate_simd(s.sub(b, e), f.sub(b, e), config_.gravity, config_.dt, drift_too, {}, kicks);
    return;
  }
  for (unsigned k = 0; k < kicks; ++k) kick(s.sub(b, e), f.sub(b, e), config_.gravity, config_.dt);
  if (drift_too) drift(s.sub(b, e), config_.dt);
}

World::FirstPass World::first_pass() {
  FirstPass fp{kernel_state(), p_.forces(), anchors(), kick_owed_ ? 2u : 1u};
  kick_owed_ = false;
  return fp;
}

void World::drift_range(const FirstPass& fp, std::size_t b, std::size_t e, Scan& scanned) {
  if (config_.simd) {
    record(integrate_simd(fp.s.sub(b, e), fp.f.sub(b, e), config_.gravity, config_.dt, true,
                          fp.at.sub(b, e), fp.kicks),
           scanned);
    return;
  }
  advance(fp.s, fp.f, b, e, true, fp.kicks);
  scan(b, e, scanned);
}

StepFailure World::step() {
  return steps([] { return false; });
}

StepFailure World::steps(const std::function<bool()>& between) {
  // A step: the last step's final kick where it is still owed (nothing read the state since),
  // this step's first kick and the drift, and the scan of the new positions that the forces
  // begin with, in one parallel pass (the two kicks are kick()'s additions one after the
  // other); then the forces. A placement's list update reads the anchors only, so it goes
  // first: after one that finds no new pair the shares stand, and the step is ordinary.
  for (;;) {
    if (!placed_.empty() && !list_stale()) update_placed();
    const std::size_t threads = pass_threads();
    if (!ordinary_step(threads)) {
      Scan scanned;
      const FirstPass fp = first_pass();
      for_ranges(p_.size(), [&](std::size_t b, std::size_t e) { drift_range(fp, b, e, scanned); });
      ++step_;
      ++version_;
      // The step's last kick is owed from here (a failed step is never written, kicked or not).
      if (auto f = compute_forces(true, &scanned, true); f.failed) return f;
      if (!between()) return {};
      continue;
    }
    // Ordinary steps in one region: each thread on its own shares (its particles)
    // throughout, with a barrier after the first pass and one after the forces (unless the
    // scan calls for a rebuild, or fails: then the forces after the region, as above);
    // then the calling thread ends the step, runs between() (whose parallel loops the others
    // run with it: Team) and sets up the next, and its release lets the team go on, or leave
    // where a step is not ordinary.
    enum class Next { step, leave, forces, failed, stop };
    Next next = Next::step;
    Team team;
    Scan scanned;
    FirstPass fp = first_pass();
    bool watching = begin_pass(threads, true);
    StepFailure failure;
    std::exception_ptr error;
    SpinBarrier& barrier = team.barrier;
#pragma omp parallel num_threads(threads)
    {
      const std::size_t t = std::size_t(omp_get_thread_num()),
                        nt = std::size_t(omp_get_num_threads());
#pragma omp single
      barrier.reset(unsigned(nt)), team.threads = nt; // (the single's barrier: before any wait)
      for (;;) {
        for (std::size_t s = t; s < threads; s += nt)
          drift_range(fp, shares_[s].lo, shares_[s].hi, scanned);
        barrier.wait();
        const bool go = !scanned.bad.load() && !scanned.moved.load(); // alike for every thread
        if (go)
          for (std::size_t s = t; s < threads; s += nt) share_forces(s, true, watching);
        barrier.wait();
        if (t == 0) {
          ++step_;
          ++version_;
          if (!go) {
            next = Next::forces; // a rebuild is due, or the scan failed: the forces after
          } else {
            shares_ahead_ = true;
            kick_owed_ = true;
            failure = end_pass(watching);
            bool more = false;
            Team* const outer = team_; // (a steps() within between() has its own)
            team_ = &team;             // between()'s loops run on the team
            if (!failure.failed) try {
                more = between();
              } catch (...) {
                error = std::current_exception();
              }
            team_ = outer;
            next = failure.failed           ? Next::failed
                   : !more                  ? Next::stop
                   : ordinary_step(threads) ? Next::step
                                            : Next::leave;
            if (next == Next::step) {
              scanned.bad.store(false), scanned.moved.store(false);
              fp = first_pass();
              watching = begin_pass(threads, true);
            }
          }
          team.release();
        } else {
          team.serve(t); // between()'s loops, until the step's end is decided
        }
        if (next != Next::step) break;
      }
    }
    if (error) std::rethrow_exception(error);
    switch (next) {
    case Next::failed:
      return failure;
    case Next::stop:
      return {};
    case Next::forces:
      if (auto f = compute_forces(true, &scanned, true); f.failed) return f;
      if (!between()) return {};
      break;
    default:
      break;
    }
  }
}

void World::permute(std::span<const std::uint32_t> order) {
  settle();
  ++version_;
  sync_pairs();
  shares_valid_ = false; // memory indices change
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
  if (wall_near_.size() == walls_.size()) rebuild_wall_lists(); // memory indices changed
}

std::size_t World::add_particle(std::uint32_t id, Vec3 x, Vec3 v, Vec3 w, double radius,
                                double mass) {
  settle();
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
  // The sizes so far: the first particle's, kept while every new one has them.
  if (p_.size() == 1)
    measure_sizes();
  else if (radius != common_radius_ || mass != common_mass_)
    common_radius_ = common_mass_ = 0.0;
  max_radius_ = std::max(max_radius_, radius);
  force_rebuild_ = true;
  return p_.size() - 1;
}

void World::place(std::size_t i, Vec3 x, Vec3 v, Vec3 w) {
  settle();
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
  // Its pairs are found again from its new place before the next force evaluation (its old
  // ones and their histories dropped: it was placed apart from everything). With histories
  // kept until a rebuild, a full rebuild, which zeroes the separated ones.
  if (list_stale() || config_.pair_law.keep_shear_until_rebuild) {
    force_rebuild_ = true;
    return;
  }
  placed_.push_back(p_.id[i]);
  x_built_[i] = x.x, z_built_[i] = x.z; // its anchor: where it is placed
  if (p_.spatial) y_built_[i] = x.y;
}

void World::update_placed() {
  // The list stays a neighbour list of the anchors (the positions at the last build, or at a
  // placement): every pair within R_i + R_j + skin of each other's anchors, so no pair left out
  // can touch before some particle moves half the skin from its anchor (the rebuild test). The
  // pairs left out or added in excess of a full rebuild are apart and add nothing, so the
  // forces are those a rebuild gives, bit for bit.
  std::sort(placed_.begin(), placed_.end());
  placed_.erase(std::unique(placed_.begin(), placed_.end()), placed_.end());
  placed_mark_.assign(index_of_id_.size(), 0);
  for (const std::uint32_t id : placed_) placed_mark_[id] = 1;
  added_keys_.clear();
  const std::size_t n = p_.size();
  for (const std::uint32_t q : placed_) {
    const std::size_t i = index_of_id_[q];
    const double xi = x_built_[i], zi = z_built_[i], ri = p_.radius[i];
    for (std::size_t o = 0; o < n; ++o) {
      const std::uint32_t id = p_.id[o];
      if (o == i || (placed_mark_[id] && id < q)) continue; // two placed: found from the lower
      if (candidate(xi - x_built_[o], zi - z_built_[o], ri, p_.radius[o], config_.skin))
        added_keys_.push_back(pair_key(q, id));
    }
    // Its walls: every one within reach of its anchor (it may stay in the others' lists,
    // where it gets zero shear and force while apart).
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      const double r = p_.spatial ? wall_contact(walls_[w], Vec3{xi, y_built_[i], zi}).r
                                  : wall_contact(walls_[w], Vec2{xi, zi}).r;
      if (!within_reach(r, ri, config_.skin)) continue;
      auto& near = wall_near_[w];
      const auto at = std::lower_bound(near.begin(), near.end(), std::uint32_t(i));
      if (at == near.end() || *at != i) near.insert(at, std::uint32_t(i));
    }
  }
  placed_.clear();
  // No placed particle within reach of another (as most re-insertions above the free surface
  // are: 80-93 % of the updates in the reference silo's discharge): the list keeps their old
  // pairs, apart now (a placement puts a particle apart from everything), until the next
  // rebuild; the list and the threads' shares stand.
  if (added_keys_.empty()) return;
  sync_pairs();
  keys_.clear();
  for (const std::uint64_t k : pairs_.keys())
    if (!placed_mark_[k >> 32] && !placed_mark_[k & 0xffffffffu]) keys_.push_back(k);
  std::sort(added_keys_.begin(), added_keys_.end());
  const std::size_t kept = keys_.size();
  keys_.insert(keys_.end(), added_keys_.begin(), added_keys_.end());
  std::inplace_merge(keys_.begin(), keys_.begin() + std::ptrdiff_t(kept), keys_.end());
  pairs_.rebuild(keys_, index_of_id_, p_.spatial);
  shares_valid_ = false;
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
  settle();
  put_vec(f, p_.id);
  for (const auto* v : const_cast<Particles&>(p_).arrays()) put_vec(f, *v);
  for (const auto* v : {&x_built_, &z_built_, &y_built_}) put_vec(f, *v);
  sync_pairs();
  pairs_.save(f);
  const std::uint64_t nw = walls_.size();
  std::fwrite(&nw, sizeof nw, 1, f);
  for (const auto& w : walls_) std::fwrite(&w, sizeof w, 1, f);
  for (std::size_t k = 0; k < walls_.size(); ++k)
    put_vec(f, wsx_[k]), put_vec(f, wsz_[k]), put_vec(f, wsy_[k]);
  // Particles placed since the last update: a rebuild after loading finds their pairs.
  const std::uint64_t meta[2] = {step_, force_rebuild_ || !placed_.empty() ? 1u : 0u};
  std::fwrite(meta, sizeof meta, 1, f);
}

void World::load(std::FILE* f) {
  kick_owed_ = false; // the state saved was complete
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
  placed_.clear();
  measure_sizes();
  index_ids();
  pairs_.remap(index_of_id_);
  shares_valid_ = false, shares_ahead_ = false;
  for (auto& v : wfx_) v.assign(p_.size(), 0.0);
  // Not saved: rebuilt from the positions (valid until the next rebuild, see
  // wall_near_list); only particles out of reach, whose wall shear is already zero, are left out.
  rebuild_wall_lists();
}

void World::clear_shear_history() {
  shares_valid_ = false, shares_ahead_ = false; // rebuilt from the cleared list
  auto v = pairs_.view();
  std::fill(v.sx.begin(), v.sx.end(), 0.0);
  std::fill(v.sz.begin(), v.sz.end(), 0.0);
  std::fill(v.sy.begin(), v.sy.end(), 0.0);
  for (auto* ws : {&wsx_, &wsz_, &wsy_})
    for (auto& s : *ws) std::fill(s.begin(), s.end(), 0.0);
}

void World::sort_by_cells() {
  build_grid();
  std::vector<std::uint32_t> order(grid_.cell_order().begin(), grid_.cell_order().end());
  permute(order);
}

} // namespace silo
