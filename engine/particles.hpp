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
  std::vector<std::uint32_t> id;
  std::vector<double> x, z, vx, vz, w; // state
  std::vector<double> radius, mass;    // properties
  std::vector<double> fx, fz, t;       // contact force and torque of the last evaluation

  std::size_t size() const { return id.size(); }

  void add(std::uint32_t pid, double px, double pz, double pvx, double pvz, double pw, double r,
           double m) {
    id.push_back(pid);
    x.push_back(px), z.push_back(pz), vx.push_back(pvx), vz.push_back(pvz), w.push_back(pw);
    radius.push_back(r), mass.push_back(m);
    fx.push_back(0.0), fz.push_back(0.0), t.push_back(0.0);
  }

  PlanarState state() { return {x, z, vx, vz, w, radius, mass}; }
  PlanarForces forces() { return {fx, fz, t}; }

  // new[k] = old[order[k]] for every array.
  void permute(std::span<const std::uint32_t> order) {
    auto apply = [&](auto& v) {
      std::remove_reference_t<decltype(v)> out(v.size());
      for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
      v.swap(out);
    };
    apply(id), apply(x), apply(z), apply(vx), apply(vz), apply(w);
    apply(radius), apply(mass), apply(fx), apply(fz), apply(t);
  }
};

} // namespace silo
