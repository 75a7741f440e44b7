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

struct ParticleSpec {
  double diameter = 0.0; // m
  Vec2 position;         // m
  Vec2 velocity;         // m/s
  double omega = 0.0;    // rad/s, y component (LIGGGHTS' omegay)
};

struct Scene {
  std::string file; // where it came from ("" for a built-in scene)
  std::string model = "planar";
  Material material;
  bool limit_force = false;
  bool tangential_damping = true;
  bool keep_shear_until_rebuild = false; // contact.separated_shear = "keep_until_rebuild"
  double dt = 1e-5;
  std::uint64_t steps = 0;
  Vec2 gravity{0.0, -9.81};
  std::string trajectory = "traj.bin";
  std::uint64_t every_steps = 1;
  double skin = -1.0; // m; negative: 0.1 of the largest diameter
  bool rebuild_every_step = false;
  std::uint64_t sort_every = 1000;   // steps between reorderings along the cell grid; 0: never
  double initial_overlap_max = 0.01; // largest initial overlap, fraction of the smaller radius
  double max_overlap_ratio = 0.5;    // overlap / radius that stops a run as a numerical failure
  std::vector<ParticleSpec> particles;
  std::vector<Wall> walls;

  // The scene after defaults and overrides, as TOML text (stored in the trajectory header).
  std::string resolved_toml() const;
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
