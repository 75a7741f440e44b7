#pragma once
// A scene: everything a run needs, parsed from TOML, validated, then immutable.
// Every key, its unit, default and range: docs/scene-format.md.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "material.hpp"
#include "particle_view.hpp"

namespace silo {

// Invalid input. The message names the file (or option), the key, the value and what is
// allowed; the tools map it to exit code 2.
struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A number as the messages write it: the shortest decimal that reads back to the same double.
std::string shortest(double v);
// The integers from min to max as the messages write them ("an integer >= min" for max =
// INT64_MAX, TOML's largest).
std::string integer_range(std::uint64_t min, std::uint64_t max);

// The most particles a silo scene takes (the pairs' memory order marks a pair's second
// particle in an index's top bit: World::order_pairs()).
inline constexpr std::uint32_t max_particles = (1u << 31) - 1;

struct ParticleSpec {
  double diameter = 0.0; // m
  Vec2 position;         // m
  Vec2 velocity;         // m/s
  double omega = 0.0;    // rad/s, y component (LIGGGHTS' omegay)
  // The quasi-2D model's other components (0 in the planar model).
  double y = 0.0, vy = 0.0, omega_x = 0.0, omega_z = 0.0;
  Vec3 position3() const { return {position.x, y, position.z}; }
  Vec3 velocity3() const { return {velocity.x, vy, velocity.z}; }
  Vec3 omega3() const { return {omega_x, omega, omega_z}; }
};

// The silo of the reference study and its protocol (SPEC sections 1 and 4). Geometry in
// particle diameters (keys ending in _d), everything else in SI units.
struct SiloSpec {
  // [silo]
  double diameter = 1e-3;         // m, mean particle diameter d
  double polydispersity = 0.0;    // diameters uniform in d (1 - p, 1 + p)
  double width_d = 50.0;          // W / d
  double height_d = 100.0;        // H / d
  double outlet_d = 6.0;          // D / d
  std::uint32_t particles = 5000; // N
  // [protocol]
  std::uint32_t fill_batches = 10;
  double settle_energy = 1e-10; // J
  std::uint64_t max_settle_steps = 3000000;
  double reinsert_drop_d = 4.0;    // re-insert a particle whose centre is this far below the outlet
  Vec2 insert_velocity{0.0, -0.5}; // m/s
  double insert_noise = 0.05;      // m/s, uniform +- per component
  std::uint64_t warmup_steps = 20000;
  double clog_energy = 1e-10; // J
  double arch_wait = 0.2;     // s without an exit after an arch removal before the next layer
  std::uint32_t arch_max_layers = 5;
  std::uint64_t seed = 1;
  std::uint64_t log_every_steps = 500;
  // [record]
  std::uint64_t consecutive_frames = 2000;
  std::uint64_t stride_steps = 1;
  double window_d = 0.0; // observation window side / d; 0: the outlet width
  double roi_margin_d = 2.0;
  std::uint64_t average_frames = 100;
  std::uint64_t average_every_steps = 1000;
  std::uint64_t janssen_every_steps = 100;

  bool count_collisions = false; // check mode: the engine counts the window's new contacts
  double window() const { return window_d > 0.0 ? window_d : outlet_d; }
};

struct Scene {
  std::string file;             // where it came from ("" for a built-in scene)
  std::string model = "planar"; // "planar" or "quasi2d" (silo scenes: "quasi2d")
  double depth_d = 1.1;         // quasi2d: the box depth, in d (explicit: the largest diameter)
  Material material;
  bool limit_force = false;
  bool tangential_damping = true;
  bool keep_shear_until_rebuild = false; // contact.separated_shear = "keep_until_rebuild"
  double dt = 1e-5;
  std::uint64_t steps = 0;
  Vec2 gravity{0.0, -9.81};
  std::string trajectory = "traj.bin";
  // Storage precision of the trajectory (docs/trajectory-format.md): "lossless", or the
  // quanta below ("quantized"; default for silo scenes, whose defaults were chosen by
  // measurement, docs/trajectory-size.md). Explicit scenes default to lossless.
  std::string precision = "";       // "" = the default for the kind of scene
  double quantum_position_d = 1e-6; // particle diameters (explicit scenes: of the largest)
  double quantum_velocity = 1e-4;   // m/s
  double quantum_omega = 1e-1;      // rad/s
  double quantum_force = 1e-10;     // N
  double quantum_torque = 1e-14;    // N m
  bool consecutive_forces = false;  // silo: store forces in the consecutive recording too
  std::uint64_t every_steps = 1;
  double skin = -1.0; // m; negative: 0.1 of the largest diameter
  bool rebuild_every_step = false;
  bool simd = true;                  // the SIMD pair kernel (false: the scalar one; same bits)
  std::uint64_t sort_every = 1000;   // steps between reorderings along the cell grid; 0: never
  std::string pair_order = "auto";   // "auto", "list" or "memory" (WorldConfig::PairOrder)
  double initial_overlap_max = 0.01; // largest initial overlap, fraction of the smaller radius
  // overlap / radius that stops a run as a numerical failure; 0: derived from the scene's
  // fastest impact and its weight (engine/stability.hpp)
  double max_overlap_ratio = 0.0;
  double energy_margin = 0.05; // energy-balance allowance, of the kinetic + elastic energy
  std::uint64_t energy_every_steps = 500; // steps between energy-balance checks
  bool force_dt = false;                  // run a time step above the refusal bound anyway
  std::vector<ParticleSpec> particles;
  std::vector<Wall> walls;
  bool is_silo = false; // a [silo] scene: particles and walls come from the protocol
  SiloSpec silo;
  std::string out_dir = "."; // where a silo run writes its outputs

  // The scene after defaults and overrides, as TOML text (stored in the trajectory header).
  std::string resolved_toml() const;
  bool quasi2d() const { return model == "quasi2d"; }
  // quasi2d: the distance between the front and back walls (m).
  double depth() const;
  // The walls of the run: the scene's, then (quasi2d) the front and back walls.
  std::vector<Wall> all_walls() const;
  bool lossless() const { return precision == "lossless" || (precision.empty() && !is_silo); }
  // The neighbour skin in m (the default when none is given).
  double resolved_skin() const;
};

// Reads and validates a scene file. Throws SceneError.
Scene load_scene(const std::string& path);
// Parses scene text; `name` is what error messages call the source.
Scene parse_scene(const std::string& text, const std::string& name);
// Checks the whole scene (ranges and the geometry: overlaps, walls). load_scene calls it;
// call it again after command-line overrides. Throws SceneError.
void validate(const Scene& scene);

} // namespace silo
