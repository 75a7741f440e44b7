// silo_run: runs a scene (see docs/scene-format.md) and writes its trajectory.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <iterator>
#include <optional>
#include <unistd.h>

#include <CLI/CLI.hpp>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "protocol.hpp"
#include "run.hpp"
#include "stability.hpp"
#include "trajectory.hpp"

namespace {

std::atomic<bool> stop_requested{false};
extern "C" void on_signal(int) {
  stop_requested.store(true);
}

// The embedded default: the quick version of the reference scene (D = 6 d, mu = 0.5, same
// physics as scenes/reference.toml, a shorter warm-up and recording).
silo::Scene default_scene() {
  silo::Scene s;
  s.file = "(built-in quick reference scene)";
  s.is_silo = true;
  s.model = "quasi2d"; // the reference set-up: spheres between front and back walls
  s.out_dir = "runs/quick";
  return s;
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "silo_run: a planar and quasi-2D Hertz-Mindlin DEM engine and the silo discharge protocol.\n"
      "Without a scene it runs the quick reference silo (D = 6 d, mu = 0.5) into "
      "runs/quick. See README.md and docs/scene-format.md."};
  std::string scene_file;
  // Signed, so that a negative count is refused rather than wrapped.
  std::optional<std::int64_t> steps, every, particles, seed, checkpoint_every, interrupt_at;
  std::optional<double> dt, outlet, friction;
  std::optional<std::string> out, resume, save_packing, from_packing, model;
  std::optional<double> depth;
  bool quiet = false;
  app.add_option("scene", scene_file, "scene file (TOML, docs/scene-format.md); none: built-in");
  app.add_option("--dt", dt, "time step in s (overrides time.dt)");
  app.add_option("--out", out,
                 "silo scenes: output folder (overrides output.dir); explicit scenes: trajectory "
                 "path (overrides output.trajectory)");
  app.add_option("--steps", steps, "explicit scenes: number of steps (overrides time.steps)");
  app.add_option("--every", every, "explicit scenes: record every N steps (output.every_steps)");
  app.add_option("--model", model,
                 "planar or quasi2d (overrides model; silo scenes default to quasi2d)");
  app.add_option("--depth", depth, "quasi2d: box depth in diameters (overrides depth_d)");
  app.add_option("--outlet", outlet, "silo: outlet width D in particle diameters (silo.outlet_d)");
  app.add_option("--friction", friction, "friction coefficient mu (material.friction)");
  app.add_option("--particles", particles, "silo: number of particles N (silo.particles)");
  app.add_option("--seed", seed, "silo: random seed (protocol.seed)");
  app.add_option("--checkpoint-every", checkpoint_every,
                 "silo: write a checkpoint every N steps (0: none)");
  app.add_option("--resume", resume, "silo: continue the run whose checkpoint is in this folder");
  app.add_option("--save-packing", save_packing, "silo: save the settled packing to this file");
  app.add_option("--from-packing", from_packing,
                 "silo: start from a saved packing (skips fill and settle; outlet, friction, "
                 "seed, time step and recording may differ)");
  app.add_option("--interrupt-at-step", interrupt_at,
                 "testing: act as if SIGINT arrived at this step")
      ->group("");
  app.add_flag("--quiet", quiet, "no progress lines");
  bool force_dt = false;
  app.add_flag("--force-dt", force_dt,
               "run a time step above the refusal bound anyway (checks.force_dt); the run-time "
               "checks still stop it when it fails");
  int threads = 0;
  app.add_option("--threads", threads,
                 "threads for the engine's loops (default: OMP_NUM_THREADS, else every core); "
                 "results do not depend on it")
      ->check(CLI::Range(1, 1024));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? silo::exit_ok : silo::exit_invalid_input;
  }
#ifdef _OPENMP
  if (threads > 0) omp_set_num_threads(threads);
#endif
  try {
    silo::Scene scene = resume ? silo::scene_of_state_file(*resume + "/checkpoint.bin")
                        : scene_file.empty() ? default_scene()
                                             : silo::load_scene(scene_file);
    if (resume) scene.out_dir = *resume;
    auto check = [](bool ok, const std::string& what) {
      if (!ok) throw silo::SceneError(what);
    };
    const auto num = silo::shortest;
    auto count = [&](const std::optional<std::int64_t>& v, const char* name, std::int64_t min,
                     std::int64_t max = INT64_MAX) {
      if (!v) return;
      check(*v >= min && *v <= max,
            std::string(name) + " = " + std::to_string(*v) + ": must be " +
                silo::integer_range(std::uint64_t(min), std::uint64_t(max)));
    };
    // The options that apply to one kind of scene only.
    const char* silo_only[] = {"--outlet",           "--particles",    "--seed",
                               "--checkpoint-every", "--save-packing", "--from-packing"};
    const bool silo_given[] = {bool(outlet),           bool(particles),    bool(seed),
                               bool(checkpoint_every), bool(save_packing), bool(from_packing)};
    for (std::size_t k = 0; k < std::size(silo_only); ++k)
      check(scene.is_silo || !silo_given[k], std::string(silo_only[k]) +
                                                 ": only for a silo scene (this one, " +
                                                 scene.file + ", lists its particles)");
    check(!scene.is_silo || (!steps && !every),
          std::string(steps ? "--steps" : "--every") +
              ": only for an explicit scene (a silo scene runs its protocol: [protocol] and "
              "[record])");
    count(steps, "--steps", 0);
    count(every, "--every", 1);
    count(particles, "--particles", 1, silo::max_particles);
    count(seed, "--seed", 0);
    count(checkpoint_every, "--checkpoint-every", 0);
    count(interrupt_at, "--interrupt-at-step", 0);
    // The values the command line set, named in a message about the scene's values.
    std::string given;
    auto note = [&](const std::string& what) { given += (given.empty() ? "" : ", ") + what; };
    if (steps) scene.steps = std::uint64_t(*steps);
    if (model) {
      check(*model == "planar" || *model == "quasi2d",
            "--model = " + *model + ": must be planar or quasi2d");
      check(scene.particles.empty() || *model == scene.model,
            "--model = " + *model + ": an explicit scene's particles are given for model = " +
                scene.model + "; change the scene file instead");
      scene.model = *model;
      note("--model " + *model);
    }
    if (depth) {
      check(scene.quasi2d(), "--depth: only with the quasi2d model (--model quasi2d)");
      scene.depth_d = *depth;
      note("--depth " + num(*depth));
    }
    if (outlet) {
      check(*outlet > 0 && std::isfinite(*outlet),
            "--outlet = " + num(*outlet) + ": must be a finite number > 0 (diameters)");
      scene.silo.outlet_d = *outlet;
      note("--outlet " + num(*outlet));
    }
    if (friction) {
      check(*friction >= 0 && std::isfinite(*friction),
            "--friction = " + num(*friction) + ": must be a finite number >= 0");
      scene.material.friction = *friction;
      note("--friction " + num(*friction));
    }
    if (particles) {
      scene.silo.particles = std::uint32_t(*particles);
      note("--particles " + std::to_string(*particles));
    }
    if (seed) scene.silo.seed = std::uint64_t(*seed);
    if (dt) {
      check(*dt > 0.0 && std::isfinite(*dt),
            "--dt = " + num(*dt) + ": must be a finite number > 0");
      scene.dt = *dt;
      note("--dt " + num(*dt));
    }
    if (force_dt) scene.force_dt = true;
    if (every) scene.every_steps = std::uint64_t(*every);
    if (out) (scene.is_silo ? scene.out_dir : scene.trajectory) = *out;
    try {
      silo::validate(scene);
      // The time step against the scene's fastest impact: refused (exit 2) or warned about.
      for (const auto& w :
           silo::check_time_step(scene, silo::assess(scene, silo::fastest_speed(scene))))
        std::fprintf(stderr, "silo_run: warning: %s\n", w.c_str());
    } catch (const silo::SceneError& e) {
      if (given.empty()) throw;
      throw silo::SceneError(std::string(e.what()) + " (the command line set " + given + ")");
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    if (scene.is_silo) {
      const auto& q = scene.silo;
      char depth_buf[64] = "";
      if (scene.quasi2d())
        std::snprintf(depth_buf, sizeof depth_buf, " (depth %g d)", scene.depth_d);
      const std::string depth_text = depth_buf;
      std::printf(
          "silo_run: %s\n  model %s%s, silo W = %g d, H = %g d, outlet D = %g d, N = %u, d = %g m, "
          "mu = %g, e = %g, dt = %g s, seed = %llu\n  warm-up %llu steps, %llu consecutive "
          "frames (stride %llu), %llu average frames every %llu steps -> %s/\n",
          scene.file.c_str(), scene.model.c_str(), depth_text.c_str(), q.width_d, q.height_d,
          q.outlet_d, q.particles, q.diameter, scene.material.friction, scene.material.restitution,
          scene.dt, (unsigned long long)q.seed, (unsigned long long)q.warmup_steps,
          (unsigned long long)q.consecutive_frames, (unsigned long long)q.stride_steps,
          (unsigned long long)q.average_frames, (unsigned long long)q.average_every_steps,
          scene.out_dir.c_str());
      std::fflush(stdout);
      silo::SiloOptions o;
      o.stop = &stop_requested;
      o.progress_tty = isatty(2);
      o.quiet = quiet;
      if (checkpoint_every) o.checkpoint_every = std::uint64_t(*checkpoint_every);
      if (interrupt_at) o.interrupt_at_step = std::uint64_t(*interrupt_at);
      if (resume) o.resume_dir = *resume;
      if (save_packing) o.save_packing = *save_packing;
      if (from_packing) o.from_packing = *from_packing;
      const auto r = silo::run_silo(scene, o);
      std::printf("silo_run: %llu steps in %.1f s; outputs in %s/ (traj.bin, log.csv, "
                  "summary.json)\n",
                  (unsigned long long)r.steps, r.wall_seconds, scene.out_dir.c_str());
      if (!r.report.empty()) std::printf("%s\n", r.report.c_str());
      if (!r.message.empty()) std::fprintf(stderr, "silo_run: %s\n", r.message.c_str());
      if (r.exit_code == silo::exit_ok)
        std::printf("next: silo_replay %s/traj.bin (collisions, packing, velocity statistics, "
                    "spectra, time lags, plots), or read %s/summary.json\n",
                    scene.out_dir.c_str(), scene.out_dir.c_str());
      return r.exit_code;
    }
    std::printf("silo_run: %s, model %s, %zu particles, %zu walls, dt = %g s, %llu steps\n",
                scene.file.c_str(), scene.model.c_str(), scene.particles.size(), scene.walls.size(),
                scene.dt, (unsigned long long)scene.steps);
    silo::RunHooks hooks;
    hooks.stop = &stop_requested;
    const auto r = silo::run_scene(scene, hooks);
    // The rate of the steps alone, as LIGGGHTS reports its loop's (perf/liggghts_compare.py).
    const double rate = r.step_seconds > 0
                            ? double(r.steps) * double(scene.particles.size()) / r.step_seconds
                            : 0.0;
    std::printf("silo_run: %llu steps, %llu frames -> %s (%.4g s, of which the steps %.4g s: "
                "%.3g particle-steps/s)\n",
                (unsigned long long)r.steps, (unsigned long long)r.frames, scene.trajectory.c_str(),
                r.wall_seconds, r.step_seconds, rate);
    if (r.exit_code != silo::exit_ok)
      std::fprintf(stderr, "silo_run: %s; the trajectory holds the %llu frames before it\n",
                   r.message.c_str(), (unsigned long long)r.frames);
    else
      std::printf("next: silo_replay %s --export csv\n", scene.trajectory.c_str());
    return r.exit_code;
  } catch (const silo::SceneError& e) {
    std::fprintf(stderr, "silo_run: invalid input: %s\n", e.what());
    return silo::exit_invalid_input;
  } catch (const silo::TrajectoryError& e) {
    std::fprintf(stderr, "silo_run: %s\n", e.what());
    return silo::exit_invalid_input;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "silo_run: unexpected failure: %s\n", e.what());
    return silo::exit_unexpected;
  }
}
