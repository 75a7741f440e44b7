#include "recorder.hpp"

#include <algorithm>
#include <numeric>

namespace silo {

Frame capture(const World& world) {
  const Particles& p = world.particles();
  std::vector<std::uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
  Frame f;
  f.step = world.step_count();
  f.time = world.time();
  for (auto* v : {&f.x, &f.z, &f.vx, &f.vz, &f.w, &f.fx, &f.fz, &f.t}) v->reserve(p.size());
  f.id.reserve(p.size());
  for (auto k : order) {
    f.id.push_back(p.id[k]);
    f.x.push_back(p.x[k]), f.z.push_back(p.z[k]);
    f.vx.push_back(p.vx[k]), f.vz.push_back(p.vz[k]), f.w.push_back(p.w[k]);
    f.fx.push_back(p.fx[k]), f.fz.push_back(p.fz[k]), f.t.push_back(p.t[k]);
  }
  return f;
}

} // namespace silo
