#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "contact_kernels.hpp"
#include "integrate.hpp"

namespace silo {

World::World(Particles particles, std::vector<Wall> walls, const WorldConfig& config)
    : p_(std::move(particles)), walls_(std::move(walls)), config_(config) {
  wsx_.assign(walls_.size(), std::vector<double>(p_.size(), 0.0));
  wsz_.assign(walls_.size(), std::vector<double>(p_.size(), 0.0));
  for (double r : p_.radius) max_radius_ = std::max(max_radius_, r);
  std::uint32_t max_id = 0;
  for (auto i : p_.id) max_id = std::max(max_id, i);
  index_of_id_.assign(p_.size() ? std::size_t(max_id) + 1 : 0, 0);
  for (std::size_t k = 0; k < p_.size(); ++k) index_of_id_[p_.id[k]] = std::uint32_t(k);
}

double World::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double m = p_.mass[i], r = p_.radius[i];
    e += 0.5 * m * (p_.vx[i] * p_.vx[i] + p_.vz[i] * p_.vz[i]) +
         0.5 * 0.4 * m * r * r * p_.w[i] * p_.w[i];
  }
  return e;
}

bool World::needs_rebuild() const {
  if (config_.rebuild_every_step || x_built_.size() != p_.size()) return true;
  const double half = 0.5 * config_.skin;
  const double limit = half * half;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double dx = p_.x[i] - x_built_[i], dz = p_.z[i] - z_built_[i];
    if (!(dx * dx + dz * dz <= limit)) return true; // also true for NaN
  }
  return false;
}

void World::rebuild_neighbours() {
  grid_.build(p_.x, p_.z, 2.0 * max_radius_ + config_.skin);
  keys_.clear();
  grid_.candidate_pairs(p_.x, p_.z, p_.radius, p_.id, config_.skin, keys_);
  std::sort(keys_.begin(), keys_.end());
  pairs_.rebuild(keys_, index_of_id_);
  forget_separated(p_.state(), pairs_.view());
  x_built_ = p_.x;
  z_built_ = p_.z;
  ++builds_;
}

StepFailure World::compute_forces(bool update_shear) {
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!std::isfinite(p_.x[i]) || !std::isfinite(p_.z[i]) || !std::isfinite(p_.vx[i]) ||
        !std::isfinite(p_.vz[i]) || !std::isfinite(p_.w[i])) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "particle %u has a non-finite position or velocity at step %llu", p_.id[i],
                    (unsigned long long)step_);
      return {true, buf};
    }
  }
  if (needs_rebuild()) rebuild_neighbours();
  std::fill(p_.fx.begin(), p_.fx.end(), 0.0);
  std::fill(p_.fz.begin(), p_.fz.end(), 0.0);
  std::fill(p_.t.begin(), p_.t.end(), 0.0);
  // Pairs first, then the walls in scene order: the order LIGGGHTS sums them in.
  auto stats = pair_forces(config_.pair_law, p_.state(), pairs_.view(), p_.forces(), config_.dt,
                           update_shear);
  for (std::size_t w = 0; w < walls_.size(); ++w)
    merge(stats, wall_forces(config_.wall_law, walls_[w], p_.state(), wsx_[w], wsz_[w], p_.forces(),
                             config_.dt, update_shear));
  contacts_ = stats.contacts;
  max_overlap_ = stats.max_overlap_ratio;
  if (!(max_overlap_ <= config_.max_overlap_ratio)) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "overlap of %.3g radii at step %llu exceeds the limit of %.3g radii: the time "
                  "step is too large for the impact speeds in this scene, or particles passed "
                  "through a wall",
                  max_overlap_, (unsigned long long)step_, config_.max_overlap_ratio);
    return {true, buf};
  }
  return {};
}

StepFailure World::setup_forces() {
  return compute_forces(false);
}

StepFailure World::step() {
  auto s = p_.state();
  auto f = p_.forces();
  kick(s, f, config_.gravity, config_.dt);
  drift(s, config_.dt);
  ++step_;
  auto failure = compute_forces(true);
  if (failure.failed) return failure;
  kick(s, f, config_.gravity, config_.dt);
  return {};
}

void World::permute(std::span<const std::uint32_t> order) {
  p_.permute(order);
  auto apply = [&](std::vector<double>& v) {
    std::vector<double> out(v.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
    v.swap(out);
  };
  for (auto& v : wsx_) apply(v);
  for (auto& v : wsz_) apply(v);
  if (x_built_.size() == order.size()) apply(x_built_), apply(z_built_);
  for (std::size_t k = 0; k < p_.size(); ++k) index_of_id_[p_.id[k]] = std::uint32_t(k);
  pairs_.remap(index_of_id_);
}

void World::clear_shear_history() {
  auto v = pairs_.view();
  std::fill(v.sx.begin(), v.sx.end(), 0.0);
  std::fill(v.sz.begin(), v.sz.end(), 0.0);
  for (auto& s : wsx_) std::fill(s.begin(), s.end(), 0.0);
  for (auto& s : wsz_) std::fill(s.begin(), s.end(), 0.0);
}

void World::sort_by_cells() {
  grid_.build(p_.x, p_.z, 2.0 * max_radius_ + config_.skin);
  std::vector<std::uint32_t> order(grid_.cell_order().begin(), grid_.cell_order().end());
  permute(order);
}

} // namespace silo
