#include "run.hpp"

#include <chrono>
#include <optional>
#include <string>
#include <utility>

#include "recorder.hpp"
#include "stability.hpp"

namespace silo {

World make_world(const Scene& s, const std::function<void(WorldConfig&)>& adjust) {
  Particles p;
  p.spatial = s.quasi2d();
  for (std::size_t k = 0; k < s.particles.size(); ++k) {
    const auto& ps = s.particles[k];
    const double r = 0.5 * ps.diameter;
    p.add(std::uint32_t(k), ps.position3(), ps.velocity3(), ps.omega3(), r,
          sphere_mass(r, s.material.density));
  }
  WorldConfig c;
  c.pair_law = mix(s.material, s.material);
  c.pair_law.limit_force = s.limit_force;
  c.pair_law.tangential_damping = s.tangential_damping;
  c.pair_law.keep_shear_until_rebuild = s.keep_shear_until_rebuild;
  c.wall_law = c.pair_law; // walls are of the particles' material
  c.gravity = s.gravity;
  c.dt = s.dt;
  c.skin = s.resolved_skin();
  c.rebuild_every_step = s.rebuild_every_step;
  c.simd = s.simd;
  pair_order_named(s.pair_order, c.pair_order); // a name parse_scene() has checked
  c.max_overlap_ratio =
      s.max_overlap_ratio > 0.0 ? s.max_overlap_ratio : assess(s, fastest_speed(s)).overlap_limit;
  if (adjust) adjust(c);
  return World(std::move(p), s.all_walls(), c);
}

RunResult run_scene(const Scene& scene, const RunHooks& hooks) {
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<std::chrono::steady_clock::time_point> t_steps; // the first step's start
  RunResult res;
  const Stability stability = assess(scene, fastest_speed(scene));
  check_time_step(scene, stability); // throws when refused (silo_run warns before)
  World world = make_world(scene);
  TrajectoryHeader h;
  h.model = scene.model;
  h.particles = std::uint32_t(scene.particles.size());
  h.dt = scene.dt;
  h.scene_toml = scene.resolved_toml();
  h.recordings = {{"all", true}};
  double dmax = 0.0;
  for (const auto& p : scene.particles) {
    h.radius.push_back(0.5 * p.diameter);
    dmax = std::max(dmax, p.diameter);
  }
  h.precision = storage_precision(scene, dmax);
  TrajectoryWriter file(scene.trajectory, h);
  CheckedWriter out(file);
  RunChecks checks(scene, stability);
  auto finish = [&](int code, std::string msg) {
    if (code == exit_numerical_failure)
      out.drop();
    else
      out.release();
    file.close();
    res.exit_code = code;
    res.message = std::move(msg);
    res.steps = world.step_count();
    res.frames = out.frames();
    res.energy_worst = checks.worst();
    const auto t1 = std::chrono::steady_clock::now();
    res.wall_seconds = std::chrono::duration<double>(t1 - t0).count();
    res.step_seconds = t_steps ? std::chrono::duration<double>(t1 - *t_steps).count() : 0.0;
    return res;
  };
  if (auto f = world.setup_forces(); f.failed)
    return finish(exit_numerical_failure, checks.explain(f.what));
  checks.start(world);
  out.write(capture(world));
  out.release();
  // The loop of steps, as World::steps() runs it: before() and after() say whether step k
  // follows; where the run ends otherwise, ended holds its exit code and message.
  std::uint64_t k = 1;
  std::optional<std::pair<int, std::string>> ended;
  auto before = [&] {
    if (k > scene.steps) return false;
    if (hooks.stop && hooks.stop->load()) {
      if (auto what = checks.check(world); !what.empty())
        ended.emplace(exit_numerical_failure, what);
      else
        ended.emplace(exit_interrupted, "interrupted by a signal");
      return false;
    }
    if (hooks.before_step) hooks.before_step(world);
    if (scene.sort_every && k % scene.sort_every == 0) world.sort_by_cells();
    return true;
  };
  auto after = [&] {
    if (k % scene.every_steps == 0) out.write(capture(world));
    if (checks.due(world) || k == scene.steps || out.full()) {
      if (auto what = checks.check(world); !what.empty())
        return ended.emplace(exit_numerical_failure, what), false;
      out.release();
    }
    ++k;
    return before();
  };
  t_steps = std::chrono::steady_clock::now();
  if (before())
    if (auto f = world.steps(after); f.failed)
      return finish(exit_numerical_failure, checks.explain(f.what));
  if (ended) return finish(ended->first, std::move(ended->second));
  return finish(exit_ok, "");
}

} // namespace silo
