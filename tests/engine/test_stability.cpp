// Stability exactly where the method fails (docs/speed-vs-accuracy.md, "Stability"): the
// Hertz bounds against the contact ODE, and each run-time check at its boundary: just
// inside runs clean, just outside is caught, and the trajectory then ends at the last frame
// that passed every check.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "collide.hpp"
#include "contact_ode.hpp"
#include "protocol.hpp"
#include "scratch.hpp"
#include "stability.hpp"
#include "support.hpp"
#include "trajectory.hpp"

using namespace silo;

namespace {

const double R = 0.5e-3;

std::string temp(const std::string& name) {
  return (silo::test::scratch("stability") / (name + ".bin")).string();
}

// A head-on pair collision as a scene that runs until well after the spheres separate.
Scene pair_run(double v, double dt, double e, double gap, const std::string& name) {
  Scene s = test::collision_scene(false, v, dt, e, 0.0, gap);
  s.steps = std::uint64_t(std::ceil(4e-4 / dt)) + 20;
  s.energy_every_steps = 1000000; // one check, at the end
  s.trajectory = temp(name);
  return s;
}

// The last frame of a trajectory (and how many there are).
std::uint64_t last_step(const std::string& path, std::uint64_t& frames) {
  TrajectoryReader in(path);
  Frame f;
  std::uint64_t last = 0;
  frames = 0;
  while (in.next(f)) {
    ++frames, last = f.step;
    for (std::size_t k = 0; k < f.size(); ++k) REQUIRE(std::isfinite(f.x[k] + f.vx[k]));
  }
  return last;
}

} // namespace

TEST_CASE("the Hertz bounds match the elastic contact ODE", "[stability]") {
  // The undamped ODE (e = 1) integrates Hertz's impact; its peak overlap and contact time are
  // the closed forms of engine/stability.cpp, to the ODE's resolution (1e-5 of the time).
  const Material mat;
  const ContactLaw law = mix(mat, mat);
  const double m = sphere_mass(R, mat.density);
  for (double v : {0.1, 1.0, 3.0}) {
    const auto o = test::contact_ode(1.0, v, 0.5 * R, 0.5 * m, law.y_star);
    CHECK(hertz_peak_overlap(law, 0.5 * R, 0.5 * m, v) == Approx(o.max_overlap).epsilon(1e-4));
    CHECK(hertz_time(law, 0.5 * R, 0.5 * m, v) == Approx(o.contact_time).epsilon(1e-4));
    // Damping (e = 0.3) only lowers the peak and lengthens the contact: the elastic values
    // bound the damped ones.
    const auto d = test::contact_ode(0.3, v, 0.5 * R, 0.5 * m, law.y_star);
    CHECK(d.max_overlap < o.max_overlap);
    CHECK(d.contact_time > o.contact_time);
  }
  // A static load: the overlap whose Hertz force (4/3 Y* sqrt(R*) delta^1.5) is that load.
  const double delta = static_overlap(law, R, 1e-3);
  CHECK(4.0 / 3.0 * law.y_star * std::sqrt(R) * std::pow(delta, 1.5) ==
        Approx(1e-3).epsilon(1e-12));
}

TEST_CASE("the overlap limit of the reference silo lies between legitimate and failed impacts",
          "[stability]") {
  // The quick reference silo: fastest speed from free fall over H = 100 d at the largest
  // insertion speed; the limit is the elastic peak of a pair impact at twice that speed.
  Scene s;
  s.is_silo = true;
  const double v = fastest_speed(s);
  CHECK(v == Approx(std::sqrt(0.05 * 0.05 + 0.55 * 0.55 + 2 * 9.81 * 0.1)).epsilon(1e-12));
  const Stability b = assess(s, v);
  const Material mat;
  const double m = sphere_mass(R, mat.density);
  CHECK(b.overlap_limit ==
        Approx(hertz_peak_overlap(mix(mat, mat), 0.5 * R, 0.5 * m, 2 * v) / R).epsilon(1e-12));
  // That impact at the production step reaches 0.69 of the limit (damping); at dt = 0.6 of
  // the Hertz time the spheres run past it (perf/stability_scan).
  const auto ok = test::collide(test::collision_scene(false, 2 * v, 1e-5, 0.3, 0.5));
  CHECK(ok.max_overlap / R < 0.75 * b.overlap_limit);
  double worst = 0.0; // over 16 phases of the first contact within a step
  for (int k = 0; k < 16; ++k)
    worst = std::max(worst, test::collide(test::collision_scene(false, 2 * v, 0.6 * b.t_hertz, 0.3,
                                                                0.5, 1.0 + k / 16.0))
                                .max_overlap);
  CHECK(worst / R > b.overlap_limit);
  // The time-step bounds of that scene: 1e-5 s draws no warning, the refusal lies above.
  CHECK(check_time_step(s, b).empty());
  CHECK(b.dt_safe > 1e-5);
  CHECK(b.dt_refuse > 3 * b.dt_safe);
}

TEST_CASE("the overlap check at its boundary", "[stability][failure]") {
  // The peak overlap of a collision, measured; a limit just above it runs clean, just below
  // it stops the run at the step that first exceeds it, not written.
  Scene s = pair_run(1.0, 1e-5, 0.3, 1.5, "overlap");
  const auto c = test::collide(s);
  const double peak = c.max_overlap / R;
  s.max_overlap_ratio = peak * (1 + 1e-9);
  CHECK(run_scene(s).exit_code == exit_ok);
  s.max_overlap_ratio = peak * (1 - 1e-9);
  const auto r = run_scene(s);
  CHECK(r.exit_code == exit_numerical_failure);
  CHECK(r.message.find("overlap") != std::string::npos);
  std::uint64_t frames = 0;
  CHECK(last_step(s.trajectory, frames) < r.steps);
  CHECK(frames == r.frames);
}

TEST_CASE("the energy balance at its boundary", "[stability][failure]") {
  // An elastic (e = 1) collision at a time step where it gains energy (dt = 0.39 of the
  // Hertz time, at the phase of the first contact that gains most: perf/stability_scan). The
  // balance allows margin * (active energy before + after) = margin K0 (1 + e^2); the rise is K0
  // (e^2 - 1). A margin just above the measured rise runs clean, just below is caught; the
  // collision's frames are not written. The phase of the first contact that gains most, of 16.
  double e2 = 0.0, gap = 0.0;
  for (int k = 0; k < 16; ++k) {
    const auto c = test::collide(pair_run(1.0, 5e-5, 1.0, 1.0 + k / 16.0, "energy"));
    REQUIRE(c.ended);
    if (c.ke_after / c.ke_before > e2) e2 = c.ke_after / c.ke_before, gap = 1.0 + k / 16.0;
  }
  Scene s = pair_run(1.0, 5e-5, 1.0, gap, "energy");
  s.force_dt = true;
  s.max_overlap_ratio = 1.0; // this test is about the energy alone
  REQUIRE(e2 > 1.05);
  const double boundary = (e2 - 1) / (e2 + 1);
  s.energy_margin = boundary * (1 + 1e-6);
  CHECK(run_scene(s).exit_code == exit_ok);
  s.energy_margin = boundary * (1 - 1e-6);
  const auto r = run_scene(s);
  INFO("e^2 " << e2 << ", margin " << s.energy_margin << ", worst " << r.energy_worst);
  CHECK(r.exit_code == exit_numerical_failure);
  CHECK(r.message.find("energy balance") != std::string::npos);
  CHECK(r.message.find("safe") != std::string::npos); // names a safe time step
  std::uint64_t frames = 0;
  CHECK(last_step(s.trajectory, frames) == 0); // only the start passed a check
  CHECK(frames == r.frames);
}

TEST_CASE("the time step is refused exactly above the bound, and a forced one is caught",
          "[stability][failure]") {
  // A 3 m/s head-on impact (the reference silo's fastest): dt just below the refusal bound
  // runs (with a warning), just above it is refused before the first step, naming the key
  // and a safe step; forced, the run-time checks stop every phase of the impact that gains
  // energy beyond the margin or passes the overlap limit, and the other phases run clean.
  Scene s = pair_run(3.0, 1e-5, 0.3, 1.5, "refuse");
  const Stability b = assess(s, fastest_speed(s));
  s.dt = b.dt_refuse * (1 - 1e-9);
  CHECK(!check_time_step(s, b).empty());
  s.dt = b.dt_refuse * (1 + 1e-9);
  try {
    check_time_step(s, b);
    FAIL("not refused");
  } catch (const SceneError& e) {
    CHECK(std::string(e.what()).find("time.dt") != std::string::npos);
    CHECK(std::string(e.what()).find("force_dt") != std::string::npos);
  }
  CHECK_THROWS_AS(run_scene(s), SceneError);
  s.force_dt = true;
  const double margin = std::sqrt((1 + s.energy_margin) / (1 - s.energy_margin));
  int caught = 0, clean = 0;
  for (int k = 0; k < 16; ++k) {
    Scene p = pair_run(3.0, s.dt, 0.3, 1.0 + k / 16.0, "refuse");
    p.force_dt = true;
    const auto c = test::collide(p);
    const auto r = run_scene(p);
    INFO("phase " << k << ": e_eff " << c.e_eff << ", overlap " << c.max_overlap / R);
    if (c.e_eff > margin || c.max_overlap / R > b.overlap_limit) {
      CHECK(r.exit_code == exit_numerical_failure);
      ++caught;
    } else {
      CHECK(r.exit_code == exit_ok); // just inside: runs clean
      ++clean;
    }
  }
  CHECK(caught > 0);
  CHECK(clean > 0);
}

TEST_CASE("a silo run at a forced, exploding time step stops with a readable trajectory",
          "[stability][failure][silo]") {
  // A small silo at 1.2 x its refusal bound: the fill's impacts gain energy, the checks stop
  // the run with exit 3 and advice, and the trajectory reads back to its last checked frame.
  Scene s;
  s.is_silo = true;
  s.silo.width_d = 20, s.silo.height_d = 40, s.silo.particles = 200, s.silo.fill_batches = 2;
  s.silo.outlet_d = 5;
  const Stability b = assess(s, fastest_speed(s));
  s.dt = 1.2 * b.dt_refuse;
  s.force_dt = true;
  s.out_dir = silo::test::scratch("stability_silo").string();
  std::filesystem::remove_all(s.out_dir);
  SiloOptions quiet;
  quiet.quiet = true;
  const auto r = run_silo(s, quiet);
  CHECK(r.exit_code == exit_numerical_failure);
  CHECK(r.message.find("safe") != std::string::npos);
  TrajectoryReader in(s.out_dir + "/traj.bin");
  CHECK(in.truncation().empty()); // closed cleanly
  Frame f;
  Event e;
  while (int k = in.next(f, e))
    if (k == 1)
      for (std::size_t j = 0; j < f.size(); ++j) CHECK(std::isfinite(f.x[j] + f.z[j]));
}

TEST_CASE("a scene at rest, without gravity, that starts in contact runs", "[stability]") {
  // Nothing moves and nothing falls (v_max = 0), yet the initial overlap (0.8 % of R, within
  // checks.initial_overlap_max) is legitimate: the derived limit is at least that.
  Scene s = test::collision_scene(false, 0.0, 1e-5, 0.3, 0.5, 0.0);
  s.particles[1].position.x = s.particles[0].position.x + 2 * R - 0.004 * R;
  s.max_overlap_ratio = 0.0; // "auto"
  s.steps = 2000;
  s.trajectory = temp("at_rest");
  const auto r = run_scene(s);
  INFO(r.message);
  CHECK(r.exit_code == exit_ok);
  CHECK(assess(s, fastest_speed(s)).overlap_limit == s.initial_overlap_max);
}

TEST_CASE("a spinning sphere's energy counts in the fastest speed", "[stability][quasi2d]") {
  // The quasi-2D face-hit reference (vy = -0.2 m/s, spin (300, 50, -400) rad/s) cut to 20
  // steps: with the spin's energy left out of v_max, the derived overlap limit (0.0142 R) sat
  // below the face impact's legitimate peak (0.0152 R at step 7) and stopped the run.
  Scene s = load_scene(test::reference_dir() + "/cases/q3d_face_hits.toml");
  s.steps = 20;
  s.trajectory = temp("face_hits_short");
  const double r = 0.5 * s.particles[0].diameter;
  const Vec3 v = s.particles[0].velocity3(), w = s.particles[0].omega3();
  CHECK(fastest_speed(s) ==
        std::sqrt(dot(v, v) + 0.4 * r * r * dot(w, w)) + 9.81 * 20 * s.dt); // g along -z
  const auto res = run_scene(s);
  INFO(res.message);
  CHECK(res.exit_code == exit_ok);
}
