#pragma once
// The particle state as a structure of arrays. Memory order may change (reordering for
// locality); the stable id of a particle never does.
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include "particle_view.hpp"

namespace silo {

struct Particles {
  // The quasi-2D model fills the out-of-plane arrays (y, vy, wx, wz, fy, tx, tz); the planar
  // model leaves them empty, and its kernels never see them.
  bool spatial = false;
  std::vector<std::uint32_t> id;
  std::vector<double> x, z, vx, vz, w; // state (w: the spin about y)
  std::vector<double> radius, mass;    // properties
  std::vector<double> fx, fz, t;       // contact force and torque of the last evaluation
  std::vector<double> y, vy, wx, wz;   // quasi-2D: out of the plane, the in-plane spin axes
  std::vector<double> fy, tx, tz;      // quasi-2D

  std::size_t size() const { return id.size(); }

  void add(std::uint32_t pid, Vec3 p, Vec3 v, Vec3 s, double r, double m) {
    id.push_back(pid);
    x.push_back(p.x), z.push_back(p.z), vx.push_back(v.x), vz.push_back(v.z), w.push_back(s.y);
    radius.push_back(r), mass.push_back(m);
    fx.push_back(0.0), fz.push_back(0.0), t.push_back(0.0);
    if (!spatial) return;
    y.push_back(p.y), vy.push_back(v.y), wx.push_back(s.x), wz.push_back(s.z);
    fy.push_back(0.0), tx.push_back(0.0), tz.push_back(0.0);
  }

  ParticleState state() { return {x, z, vx, vz, w, radius, mass, y, vy, wx, wz}; }
  ParticleForces forces() { return {fx, fz, t, fy, tx, tz}; }

  // Every per-particle array, for permutations and state files.
  std::vector<std::vector<double>*> arrays() {
    return {&x, &z, &vx, &vz, &w, &radius, &mass, &fx, &fz, &t, &y, &vy, &wx, &wz, &fy, &tx, &tz};
  }

  // new[k] = old[order[k]] for every array.
  void permute(std::span<const std::uint32_t> order) {
    auto apply = [&](auto& v) {
      if (v.empty()) return; // an array of the other model
      std::remove_reference_t<decltype(v)> out(v.size());
      for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
      v.swap(out);
    };
    apply(id);
    for (auto* a : arrays()) apply(*a);
  }
};

} // namespace silo
