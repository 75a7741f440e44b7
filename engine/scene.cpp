#include "scene.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>

#include <toml++/toml.h>

#include "cell_grid.hpp"
#include "wall_geometry.hpp"
#include "world.hpp"

namespace silo {

std::string shortest(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string integer_range(std::uint64_t min, std::uint64_t max) {
  return max == std::uint64_t(INT64_MAX)
             ? "an integer >= " + std::to_string(min)
             : "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
}

namespace {

// The same as a TOML float (which needs a '.' or an exponent to stay a float).
std::string fmt(double v) {
  std::string s = shortest(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

// An allowed interval, printed the way the messages state it.
struct Range {
  double lo = -INFINITY, hi = INFINITY;
  bool lo_closed = true, hi_closed = true;
  bool contains(double v) const {
    return (lo_closed ? v >= lo : v > lo) && (hi_closed ? v <= hi : v < hi);
  }
  std::string text() const {
    if (lo == -INFINITY && hi == INFINITY) return "finite";
    if (hi == INFINITY) return (lo_closed ? ">= " : "> ") + shortest(lo);
    if (lo == -INFINITY) return (hi_closed ? "<= " : "< ") + shortest(hi);
    return std::string(lo_closed ? "[" : "(") + shortest(lo) + ", " + shortest(hi) +
           (hi_closed ? "]" : ")");
  }
};
const Range positive{0.0, INFINITY, false, true};
const Range non_negative{0.0, INFINITY, true, true};
const Range any_real{};

class Parser {
public:
  explicit Parser(std::string name) : name_(std::move(name)) {}

  [[noreturn]] void fail(const toml::node* node, const std::string& key, const std::string& value,
                         const std::string& allowed) const {
    std::ostringstream os;
    os << name_;
    if (node && node->source().begin.line > 0) os << ":" << node->source().begin.line;
    os << ": " << key;
    if (!value.empty()) os << " = " << value;
    os << ": " << allowed;
    throw SceneError(os.str());
  }

  static std::string text(const toml::node& node) {
    if (node.is_floating_point()) return fmt(node.value<double>().value());
    std::ostringstream os;
    node.visit([&](auto&& v) { os << v; });
    return os.str();
  }

  void keys(const toml::table& t, const std::string& path, std::initializer_list<const char*> ok) {
    for (auto&& [k, v] : t) {
      bool known = false;
      for (const char* name : ok) known = known || k.str() == name;
      if (!known) {
        std::string list;
        for (const char* name : ok) list += std::string(list.empty() ? "" : ", ") + name;
        fail(&v, join(path, k.str()), text(v), "unknown key; allowed here: " + list);
      }
    }
  }

  static std::string join(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }

  const toml::table* table(const toml::table& t, const std::string& path, const char* key) {
    const toml::node* n = t.get(key);
    if (!n) return nullptr;
    if (!n->is_table())
      fail(n, join(path, key), text(*n), "must be a table [" + join(path, key) + "]");
    return n->as_table();
  }

  double number(const toml::table& t, const std::string& path, const char* key, double def,
                const Range& range) {
    const toml::node* n = t.get(key);
    if (!n) return def;
    auto finite = [&] { // (made only for a message)
      return range.lo == -INFINITY && range.hi == INFINITY ? std::string("a finite number")
                                                           : "a finite number " + range.text();
    };
    if (!n->is_number()) fail(n, join(path, key), text(*n), "must be " + finite());
    const double v = n->value<double>().value();
    if (!std::isfinite(v)) fail(n, join(path, key), text(*n), "must be " + finite());
    if (!range.contains(v)) fail(n, join(path, key), text(*n), "must be " + range.text());
    return v;
  }

  // An integer in [min, max] (max: the field's own limit, where it is narrower than TOML's).
  std::uint64_t count(const toml::table& t, const std::string& path, const char* key,
                      std::uint64_t def, std::uint64_t min,
                      std::uint64_t max = std::uint64_t(INT64_MAX)) {
    const toml::node* n = t.get(key);
    if (!n) return def;
    if (!n->is_integer()) fail(n, join(path, key), text(*n), "must be " + integer_range(min, max));
    const std::int64_t v = n->value<std::int64_t>().value();
    if (v < std::int64_t(min) || std::uint64_t(v) > max)
      fail(n, join(path, key), text(*n), "must be " + integer_range(min, max));
    return std::uint64_t(v);
  }

  bool boolean(const toml::table& t, const std::string& path, const char* key, bool def) {
    const toml::node* n = t.get(key);
    if (!n) return def;
    if (!n->is_boolean()) fail(n, join(path, key), text(*n), "must be true or false");
    return n->value<bool>().value();
  }

  std::string string(const toml::table& t, const std::string& path, const char* key,
                     const std::string& def) {
    const toml::node* n = t.get(key);
    if (!n) return def;
    if (!n->is_string()) fail(n, join(path, key), text(*n), "must be a string");
    return n->value<std::string>().value();
  }

  Vec2 vec2(const toml::table& t, const std::string& path, const char* key, Vec2 def,
            bool required = false) {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) fail(&t, join(path, key), "", "missing; required: [x, z] in m");
      return def;
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number())
      fail(n, join(path, key), text(*n), "must be an array of two numbers [x, z]");
    Vec2 v{(*a)[0].value<double>().value(), (*a)[1].value<double>().value()};
    if (!std::isfinite(v.x) || !std::isfinite(v.z))
      fail(n, join(path, key), text(*n), "must be finite");
    return v;
  }

  // [x, y, z] (the quasi-2D model's vectors).
  Vec3 vec3(const toml::table& t, const std::string& path, const char* key, Vec3 def,
            bool required = false) {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) fail(&t, join(path, key), "", "missing; required: [x, y, z] (model quasi2d)");
      return def;
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3 || !(*a)[0].is_number() || !(*a)[1].is_number() ||
        !(*a)[2].is_number())
      fail(n, join(path, key), text(*n),
           "must be an array of three numbers [x, y, z] (model = \"quasi2d\")");
    Vec3 v{(*a)[0].value<double>().value(), (*a)[1].value<double>().value(),
           (*a)[2].value<double>().value()};
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      fail(n, join(path, key), text(*n), "must be finite");
    return v;
  }

  const std::string& name() const { return name_; }

private:
  std::string name_;
};

void parse_silo(Parser& p, const toml::table& root, Scene& s) {
  const toml::table* t = p.table(root, "", "silo");
  for (const char* key : {"protocol", "record"})
    if (!t && root.get(key))
      p.fail(root.get(key), key, "",
             std::string("needs a [silo] table: [") + key + "] belongs to a silo scene");
  if (!t) return;
  if (root.get("particles") || root.get("walls"))
    p.fail(root.get("particles") ? root.get("particles") : root.get("walls"), "particles", "",
           "a [silo] scene makes its own particles and walls: remove [[particles]] and "
           "[[walls]], or remove [silo]");
  s.is_silo = true;
  SiloSpec& o = s.silo;
  p.keys(*t, "silo",
         {"diameter", "polydispersity", "width_d", "height_d", "outlet_d", "particles"});
  o.diameter = p.number(*t, "silo", "diameter", o.diameter, positive);
  o.polydispersity =
      p.number(*t, "silo", "polydispersity", o.polydispersity, Range{0.0, 0.5, true, false});
  o.width_d = p.number(*t, "silo", "width_d", o.width_d, Range{2.0, 1e6, true, true});
  o.height_d = p.number(*t, "silo", "height_d", o.height_d, Range{2.0, 1e6, true, true});
  o.outlet_d = p.number(*t, "silo", "outlet_d", o.outlet_d, positive);
  o.particles = std::uint32_t(p.count(*t, "silo", "particles", o.particles, 1, max_particles));
  if (const toml::table* q = p.table(root, "", "protocol")) {
    const std::string P = "protocol";
    p.keys(*q, P,
           {"fill_batches", "settle_energy", "max_settle_steps", "reinsert_drop_d",
            "insert_velocity", "insert_noise", "warmup_steps", "clog_energy", "arch_wait",
            "arch_max_layers", "seed", "log_every_steps"});
    o.fill_batches =
        std::uint32_t(p.count(*q, P, "fill_batches", o.fill_batches, 1, max_particles));
    o.settle_energy = p.number(*q, P, "settle_energy", o.settle_energy, positive);
    o.max_settle_steps = p.count(*q, P, "max_settle_steps", o.max_settle_steps, 1);
    o.reinsert_drop_d =
        p.number(*q, P, "reinsert_drop_d", o.reinsert_drop_d, Range{1.0, 1e6, true, true});
    o.insert_velocity = p.vec2(*q, P, "insert_velocity", o.insert_velocity);
    o.insert_noise = p.number(*q, P, "insert_noise", o.insert_noise, non_negative);
    o.warmup_steps = p.count(*q, P, "warmup_steps", o.warmup_steps, 0);
    o.clog_energy = p.number(*q, P, "clog_energy", o.clog_energy, positive);
    o.arch_wait = p.number(*q, P, "arch_wait", o.arch_wait, positive);
    o.arch_max_layers =
        std::uint32_t(p.count(*q, P, "arch_max_layers", o.arch_max_layers, 1, UINT32_MAX));
    o.seed = p.count(*q, P, "seed", o.seed, 0);
    o.log_every_steps = p.count(*q, P, "log_every_steps", o.log_every_steps, 1);
  }
  if (const toml::table* r = p.table(root, "", "record")) {
    const std::string R = "record";
    p.keys(*r, R,
           {"consecutive_frames", "stride_steps", "window_d", "roi_margin_d", "average_frames",
            "average_every_steps", "janssen_every_steps", "count_collisions"});
    o.consecutive_frames = p.count(*r, R, "consecutive_frames", o.consecutive_frames, 0);
    o.stride_steps = p.count(*r, R, "stride_steps", o.stride_steps, 1);
    o.window_d = p.number(*r, R, "window_d", o.window_d, non_negative);
    o.roi_margin_d = p.number(*r, R, "roi_margin_d", o.roi_margin_d, non_negative);
    o.average_frames = p.count(*r, R, "average_frames", o.average_frames, 0);
    o.average_every_steps = p.count(*r, R, "average_every_steps", o.average_every_steps, 1);
    o.janssen_every_steps = p.count(*r, R, "janssen_every_steps", o.janssen_every_steps, 1);
    o.count_collisions = p.boolean(*r, R, "count_collisions", o.count_collisions);
  }
}

} // namespace

Scene parse_scene(const std::string& text, const std::string& name) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << name << ":" << e.source().begin.line << ": not valid TOML: " << e.description();
    throw SceneError(os.str());
  }
  Parser p(name);
  Scene s;
  s.file = name;
  p.keys(root, "",
         {"model", "depth_d", "material", "contact", "time", "gravity", "output", "neighbour",
          "kernels", "checks", "particles", "walls", "silo", "protocol", "record"});
  // Silo scenes reproduce the reference set-up (spheres between front and back walls);
  // explicit scenes are planar unless they say otherwise.
  s.model = p.string(root, "", "model", root.get("silo") ? "quasi2d" : s.model);
  if (s.model != "planar" && s.model != "quasi2d")
    p.fail(root.get("model"), "model", "\"" + s.model + "\"", "must be \"planar\" or \"quasi2d\"");
  s.depth_d = p.number(root, "", "depth_d", s.depth_d, Range{1.0, 1e6});
  if (root.get("depth_d") && !s.quasi2d())
    p.fail(root.get("depth_d"), "depth_d", Parser::text(*root.get("depth_d")),
           "only with model = \"quasi2d\" (the planar model has no front and back walls)");

  if (auto* m = p.table(root, "", "material")) {
    p.keys(*m, "material",
           {"density", "youngs_modulus", "poisson_ratio", "restitution", "friction"});
    auto& mat = s.material;
    mat.density = p.number(*m, "material", "density", mat.density, positive);
    // The model's validity range, as LIGGGHTS enforces it: Y >= 5e6 Pa, nu in [0, 0.5],
    // e in (0.05, 1].
    mat.youngs_modulus = p.number(*m, "material", "youngs_modulus", mat.youngs_modulus,
                                  Range{5e6, INFINITY, true, true});
    mat.poisson_ratio =
        p.number(*m, "material", "poisson_ratio", mat.poisson_ratio, Range{0.0, 0.5, true, true});
    mat.restitution =
        p.number(*m, "material", "restitution", mat.restitution, Range{0.05, 1.0, false, true});
    mat.friction = p.number(*m, "material", "friction", mat.friction, non_negative);
  }
  if (auto* c = p.table(root, "", "contact")) {
    p.keys(*c, "contact", {"limit_force", "tangential_damping", "separated_shear"});
    const std::string mode = p.string(*c, "contact", "separated_shear", "forget");
    if (mode != "forget" && mode != "keep_until_rebuild")
      p.fail(c->get("separated_shear"), "contact.separated_shear", "\"" + mode + "\"",
             "must be \"forget\" (the specification) or \"keep_until_rebuild\" (LIGGGHTS 3.8 "
             "default behaviour)");
    s.keep_shear_until_rebuild = mode == "keep_until_rebuild";
    s.limit_force = p.boolean(*c, "contact", "limit_force", s.limit_force);
    s.tangential_damping = p.boolean(*c, "contact", "tangential_damping", s.tangential_damping);
  }
  if (auto* t = p.table(root, "", "time")) {
    p.keys(*t, "time", {"dt", "steps"});
    s.dt = p.number(*t, "time", "dt", s.dt, positive);
    s.steps = p.count(*t, "time", "steps", s.steps, 0);
  }
  if (auto* g = p.table(root, "", "gravity")) {
    p.keys(*g, "gravity", {"g"});
    s.gravity = p.vec2(*g, "gravity", "g", s.gravity);
  }
  if (auto* o = p.table(root, "", "output")) {
    p.keys(*o, "output",
           {"trajectory", "every_steps", "dir", "precision", "quantum_position_d",
            "quantum_velocity", "quantum_omega", "quantum_force", "quantum_torque",
            "consecutive_forces"});
    s.precision = p.string(*o, "output", "precision", s.precision);
    if (s.precision != "" && s.precision != "lossless" && s.precision != "quantized")
      p.fail(o->get("precision"), "output.precision", "\"" + s.precision + "\"",
             "must be \"lossless\" or \"quantized\"");
    s.quantum_position_d =
        p.number(*o, "output", "quantum_position_d", s.quantum_position_d, positive);
    s.quantum_velocity = p.number(*o, "output", "quantum_velocity", s.quantum_velocity, positive);
    s.quantum_omega = p.number(*o, "output", "quantum_omega", s.quantum_omega, positive);
    s.quantum_force = p.number(*o, "output", "quantum_force", s.quantum_force, positive);
    s.quantum_torque = p.number(*o, "output", "quantum_torque", s.quantum_torque, positive);
    s.consecutive_forces = p.boolean(*o, "output", "consecutive_forces", s.consecutive_forces);
    s.trajectory = p.string(*o, "output", "trajectory", s.trajectory);
    s.out_dir = p.string(*o, "output", "dir", s.out_dir);
    s.every_steps = p.count(*o, "output", "every_steps", s.every_steps, 1);
  }
  if (auto* nb = p.table(root, "", "neighbour")) {
    p.keys(*nb, "neighbour", {"skin", "rebuild_every_step", "sort_every", "pair_order"});
    s.skin = p.number(*nb, "neighbour", "skin", s.skin, non_negative);
    s.rebuild_every_step = p.boolean(*nb, "neighbour", "rebuild_every_step", s.rebuild_every_step);
    s.sort_every = p.count(*nb, "neighbour", "sort_every", s.sort_every, 0);
    s.pair_order = p.string(*nb, "neighbour", "pair_order", s.pair_order);
    WorldConfig::PairOrder order;
    if (!pair_order_named(s.pair_order, order))
      p.fail(nb->get("pair_order"), "neighbour.pair_order", "\"" + s.pair_order + "\"",
             "must be \"auto\", \"list\" or \"memory\"");
  }
  if (auto* kt = p.table(root, "", "kernels")) {
    p.keys(*kt, "kernels", {"simd"});
    s.simd = p.boolean(*kt, "kernels", "simd", s.simd);
  }
  if (auto* ck = p.table(root, "", "checks")) {
    p.keys(
        *ck, "checks",
        {"initial_overlap_max", "max_overlap", "energy_margin", "energy_every_steps", "force_dt"});
    s.initial_overlap_max = p.number(*ck, "checks", "initial_overlap_max", s.initial_overlap_max,
                                     Range{0.0, 0.5, true, true});
    const toml::node* mo = ck->get("max_overlap");
    if (mo && mo->is_string()) {
      if (mo->value<std::string>().value() != "auto")
        p.fail(mo, "checks.max_overlap", Parser::text(*mo),
               "must be \"auto\" or a number in (0, 1]");
      s.max_overlap_ratio = 0.0;
    } else {
      s.max_overlap_ratio =
          p.number(*ck, "checks", "max_overlap", s.max_overlap_ratio, Range{0.0, 1.0, false, true});
    }
    s.energy_margin =
        p.number(*ck, "checks", "energy_margin", s.energy_margin, Range{0.0, 10.0, false, true});
    s.energy_every_steps = p.count(*ck, "checks", "energy_every_steps", s.energy_every_steps, 1);
    s.force_dt = p.boolean(*ck, "checks", "force_dt", s.force_dt);
  }
  if (const toml::node* n = root.get("particles")) {
    const toml::array* a = n->as_array();
    if (!a || !a->is_array_of_tables())
      p.fail(n, "particles", Parser::text(*n), "must be an array of tables [[particles]]");
    for (std::size_t k = 0; k < a->size(); ++k) {
      const toml::table& t = *(*a)[k].as_table();
      const std::string path = "particles[" + std::to_string(k) + "]";
      p.keys(t, path, {"diameter", "position", "velocity", "omega"});
      ParticleSpec ps;
      if (!t.get("diameter")) p.fail(&t, path + ".diameter", "", "missing; required: > 0 (m)");
      ps.diameter = p.number(t, path, "diameter", 0.0, positive);
      if (s.quasi2d()) {
        const Vec3 x = p.vec3(t, path, "position", {}, true);
        const Vec3 v = p.vec3(t, path, "velocity", {});
        const Vec3 w = p.vec3(t, path, "omega", {});
        ps.position = {x.x, x.z}, ps.y = x.y;
        ps.velocity = {v.x, v.z}, ps.vy = v.y;
        ps.omega = w.y, ps.omega_x = w.x, ps.omega_z = w.z;
      } else {
        ps.position = p.vec2(t, path, "position", {}, true);
        ps.velocity = p.vec2(t, path, "velocity", {});
        ps.omega = p.number(t, path, "omega", 0.0, any_real);
      }
      s.particles.push_back(ps);
    }
  }
  if (const toml::node* n = root.get("walls")) {
    const toml::array* a = n->as_array();
    if (!a || !a->is_array_of_tables())
      p.fail(n, "walls", Parser::text(*n), "must be an array of tables [[walls]]");
    for (std::size_t k = 0; k < a->size(); ++k) {
      const toml::table& t = *(*a)[k].as_table();
      const std::string path = "walls[" + std::to_string(k) + "]";
      const std::string type = p.string(t, path, "type", "");
      Wall w;
      if (type == "plane") {
        p.keys(t, path, {"type", "point", "normal"});
        w.kind = Wall::Kind::plane;
        w.p = p.vec2(t, path, "point", {}, true);
        w.n = p.vec2(t, path, "normal", {}, true);
        const double len = std::sqrt(dot(w.n, w.n));
        // A unit normal to 1e-9: the force direction is the normal itself, not a
        // renormalised one, so that axis-aligned walls are exact.
        if (!(std::fabs(len - 1.0) <= 1e-9))
          p.fail(t.get("normal"), path + ".normal", Parser::text(*t.get("normal")),
                 "must be a unit vector (length 1 within 1e-9; this one has length " +
                     shortest(len) + ")");
      } else if (type == "segment") {
        p.keys(t, path, {"type", "from", "to"});
        w.kind = Wall::Kind::segment;
        w.a = p.vec2(t, path, "from", {}, true);
        w.b = p.vec2(t, path, "to", {}, true);
        if (w.a.x == w.b.x && w.a.z == w.b.z)
          p.fail(t.get("to"), path + ".to", Parser::text(*t.get("to")),
                 "must differ from 'from' (a segment of zero length)");
      } else {
        p.fail(t.get("type") ? t.get("type") : &t, path + ".type",
               t.get("type") ? Parser::text(*t.get("type")) : "",
               "must be \"plane\" or \"segment\"");
      }
      s.walls.push_back(w);
    }
  }
  parse_silo(p, root, s);
  // The output keys that the scene's kind does not use (the resolved scene writes the silo's
  // defaults for the first two).
  if (const toml::table* o = root.get_as<toml::table>("output")) {
    if (s.is_silo && s.trajectory != "traj.bin")
      p.fail(o->get("trajectory"), "output.trajectory", Parser::text(*o->get("trajectory")),
             "not for a silo scene, which writes traj.bin, log.csv and summary.json in "
             "output.dir (or --out)");
    if (s.is_silo && s.every_steps != 1)
      p.fail(o->get("every_steps"), "output.every_steps", Parser::text(*o->get("every_steps")),
             "not for a silo scene, which records as [record] says");
    if (!s.is_silo && o->get("dir"))
      p.fail(o->get("dir"), "output.dir", Parser::text(*o->get("dir")),
             "only for a silo scene; an explicit scene writes one file, output.trajectory (or "
             "--out)");
  }
  validate(s);
  return s;
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path + ": cannot open the scene file");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_scene(os.str(), path);
}

void validate_silo(const Scene& s) {
  const SiloSpec& o = s.silo;
  auto fail = [&](const std::string& what) { throw SceneError(s.file + ": " + what); };
  if (!(o.outlet_d > 0.0 && o.outlet_d < o.width_d))
    fail("silo.outlet_d = " + shortest(o.outlet_d) + ": must be > 0 and < silo.width_d = " +
         shortest(o.width_d) + " (the outlet must be narrower than the silo)");
  if (o.particles < 1) fail("silo.particles = 0: must be an integer >= 1");
  // Mean cross-section with diameters uniform in d (1 +- p): pi/4 d^2 (1 + p^2/3).
  const double each = std::numbers::pi / 4 * (1 + o.polydispersity * o.polydispersity / 3);
  const double area = o.particles * each, capacity = 0.8 * o.width_d * o.height_d;
  if (area > capacity)
    fail("silo.particles = " + std::to_string(o.particles) + ": their cross-section " +
         shortest(area) + " d^2 exceeds 0.8 W H = " + shortest(capacity) +
         " d^2; this silo takes at most " + std::to_string(std::uint64_t(capacity / each)) +
         " particles");
  if (s.quasi2d() && s.depth_d < 1.0 + o.polydispersity)
    fail("depth_d = " + shortest(s.depth_d) +
         ": must be at least 1 + silo.polydispersity = " + shortest(1.0 + o.polydispersity) +
         " (the largest sphere must fit between the front and "
         "back walls)");
  if (o.fill_batches > o.particles)
    fail("protocol.fill_batches = " + std::to_string(o.fill_batches) +
         ": must be at most silo.particles = " + std::to_string(o.particles));
  const double half = 0.5 * o.window() + o.roi_margin_d;
  const std::string window = "record.window_d = " + shortest(o.window()) +
                             (o.window_d > 0.0 ? "" : " (its default: the outlet width)") +
                             " with record.roi_margin_d = " + shortest(o.roi_margin_d);
  if (half > 0.5 * o.width_d)
    fail(window + ": the region of interest (" + shortest(2 * half) +
         " d wide) must fit in the silo width (" + shortest(o.width_d) +
         " d); narrow the window or the margin");
  if (o.window() + o.roi_margin_d > o.height_d)
    fail(window + ": the region of interest must fit below the silo height (" +
         shortest(o.height_d) + " d)");
}

void validate(const Scene& s) {
  auto fail = [&](const std::string& what) { throw SceneError(s.file + ": " + what); };
  if (!(s.dt > 0.0) || !std::isfinite(s.dt)) fail("time.dt = " + shortest(s.dt) + ": must be > 0");
  if (s.every_steps < 1) fail("output.every_steps = 0: must be an integer >= 1");
  if (s.quasi2d() && !(s.depth_d >= 1.0 && s.depth_d <= 1e6))
    fail("depth_d = " + shortest(s.depth_d) + ": must be in [1, 1e6] (diameters)");
  if (s.is_silo) validate_silo(s);
  if (!s.is_silo && s.particles.empty())
    fail("no particles: an explicit scene lists them as [[particles]] tables, a silo scene has "
         "a [silo] table (docs/scene-format.md)");
  if (s.particles.empty()) return;
  // Initial overlaps: pairs (through the cell grid, in x-z: candidates for the 3-D distance)
  // and walls (quasi2d: the front and back walls too).
  std::vector<double> x, y, z, r;
  std::vector<std::uint32_t> id;
  for (std::size_t k = 0; k < s.particles.size(); ++k) {
    x.push_back(s.particles[k].position.x);
    y.push_back(s.particles[k].y);
    z.push_back(s.particles[k].position.z);
    r.push_back(0.5 * s.particles[k].diameter);
    id.push_back(std::uint32_t(k));
  }
  double rmax = 0.0;
  for (double v : r) rmax = std::max(rmax, v);
  CellGrid grid;
  grid.build(x, z, r, id, 2.0 * rmax);
  std::vector<std::uint64_t> keys;
  grid.candidate_pairs(0.0, keys);
  std::sort(keys.begin(), keys.end());
  for (auto key : keys) {
    const auto i = std::size_t(key >> 32), j = std::size_t(key & 0xffffffffu);
    const double dy = y[i] - y[j];
    const double dist =
        std::sqrt((x[i] - x[j]) * (x[i] - x[j]) + dy * dy + (z[i] - z[j]) * (z[i] - z[j]));
    const double overlap = r[i] + r[j] - dist;
    const double ratio = overlap / std::min(r[i], r[j]);
    if (ratio > s.initial_overlap_max)
      fail("particles[" + std::to_string(i) + "] and particles[" + std::to_string(j) +
           "] overlap by " + shortest(overlap) + " m = " + shortest(ratio) +
           " of the smaller radius: allowed at most checks.initial_overlap_max = " +
           shortest(s.initial_overlap_max));
  }
  const std::vector<Wall> walls = s.all_walls();
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const Wall& wall = walls[w];
    const std::string name =
        w < s.walls.size() ? "walls[" + std::to_string(w) + "]"
        : w == s.walls.size()
            ? "the front wall (y = -depth/2 = " + shortest(-0.5 * s.depth()) + " m)"
            : "the back wall (y = depth/2 = " + shortest(0.5 * s.depth()) + " m)";
    for (std::size_t k = 0; k < x.size(); ++k) {
      const double dist = wall_contact(wall, Vec3{x[k], y[k], z[k]}).r;
      const double ratio = (r[k] - dist) / r[k];
      if (ratio > s.initial_overlap_max)
        fail("particles[" + std::to_string(k) + "] overlaps " + name + " by " +
             shortest(r[k] - dist) + " m = " + shortest(ratio) +
             " of its radius: allowed at most checks.initial_overlap_max = " +
             shortest(s.initial_overlap_max) +
             (dist <= 0.0 ? " (its centre is behind the wall)" : ""));
    }
  }
}

double Scene::depth() const {
  if (is_silo) return depth_d * silo.diameter;
  double dmax = 0.0;
  for (const auto& p : particles) dmax = std::max(dmax, p.diameter);
  return depth_d * dmax;
}

std::vector<Wall> Scene::all_walls() const {
  std::vector<Wall> w = walls;
  if (quasi2d()) w.push_back(front_wall(depth())), w.push_back(back_wall(depth()));
  return w;
}

double Scene::resolved_skin() const {
  if (skin >= 0.0) return skin;
  // Silo: 0.4 d, the fastest measured in discharge (docs/speed-vs-accuracy.md: +17 % over
  // 0.1 d, the rebuilds being triggered by the re-inserted particles falling at up to 1.6 m/s).
  if (is_silo) return 0.4 * silo.diameter * (1 + silo.polydispersity);
  double dmax = 0.0;
  for (const auto& p : particles) dmax = std::max(dmax, p.diameter);
  return 0.1 * dmax;
}

std::string Scene::resolved_toml() const {
  std::ostringstream o;
  auto v2 = [](Vec2 v) {
    std::string s = "[";
    s.append(fmt(v.x)).append(", ").append(fmt(v.z)).append("]");
    return s;
  };
  auto v3 = [](Vec3 v) {
    std::string s = "[";
    s.append(fmt(v.x)).append(", ").append(fmt(v.y)).append(", ").append(fmt(v.z)).append("]");
    return s;
  };
  o << "model = \"" << model << "\"\n";
  if (quasi2d()) o << "depth_d = " << fmt(depth_d) << "\n";
  o << "[material]\ndensity = " << fmt(material.density)
    << "\nyoungs_modulus = " << fmt(material.youngs_modulus)
    << "\npoisson_ratio = " << fmt(material.poisson_ratio)
    << "\nrestitution = " << fmt(material.restitution) << "\nfriction = " << fmt(material.friction)
    << "\n";
  o << "[contact]\nlimit_force = " << (limit_force ? "true" : "false")
    << "\ntangential_damping = " << (tangential_damping ? "true" : "false")
    << "\nseparated_shear = \"" << (keep_shear_until_rebuild ? "keep_until_rebuild" : "forget")
    << "\"\n";
  o << "[time]\ndt = " << fmt(dt) << "\nsteps = " << steps << "\n";
  o << "[gravity]\ng = " << v2(gravity) << "\n";
  o << "[output]\ntrajectory = \"" << trajectory << "\"\nevery_steps = " << every_steps;
  if (is_silo) o << "\ndir = \"" << out_dir << "\"";
  o << "\nprecision = \"" << (lossless() ? "lossless" : "quantized") << "\"";
  if (!lossless())
    o << "\nquantum_position_d = " << fmt(quantum_position_d)
      << "\nquantum_velocity = " << fmt(quantum_velocity)
      << "\nquantum_omega = " << fmt(quantum_omega) << "\nquantum_force = " << fmt(quantum_force)
      << "\nquantum_torque = " << fmt(quantum_torque);
  if (is_silo) o << "\nconsecutive_forces = " << (consecutive_forces ? "true" : "false");
  o << "\n";
  o << "[neighbour]\nskin = " << fmt(resolved_skin())
    << "\nrebuild_every_step = " << (rebuild_every_step ? "true" : "false")
    << "\nsort_every = " << sort_every << "\npair_order = \"" << pair_order << "\"\n";
  o << "[kernels]\nsimd = " << (simd ? "true" : "false") << "\n";
  o << "[checks]\ninitial_overlap_max = " << fmt(initial_overlap_max)
    << "\nmax_overlap = " << (max_overlap_ratio > 0 ? fmt(max_overlap_ratio) : "\"auto\"")
    << "\nenergy_margin = " << fmt(energy_margin) << "\nenergy_every_steps = " << energy_every_steps
    << "\nforce_dt = " << (force_dt ? "true" : "false") << "\n";
  if (is_silo) {
    const SiloSpec& q = silo;
    o << "[silo]\ndiameter = " << fmt(q.diameter) << "\npolydispersity = " << fmt(q.polydispersity)
      << "\nwidth_d = " << fmt(q.width_d) << "\nheight_d = " << fmt(q.height_d)
      << "\noutlet_d = " << fmt(q.outlet_d) << "\nparticles = " << q.particles << "\n";
    o << "[protocol]\nfill_batches = " << q.fill_batches
      << "\nsettle_energy = " << fmt(q.settle_energy)
      << "\nmax_settle_steps = " << q.max_settle_steps
      << "\nreinsert_drop_d = " << fmt(q.reinsert_drop_d)
      << "\ninsert_velocity = " << v2(q.insert_velocity)
      << "\ninsert_noise = " << fmt(q.insert_noise) << "\nwarmup_steps = " << q.warmup_steps
      << "\nclog_energy = " << fmt(q.clog_energy) << "\narch_wait = " << fmt(q.arch_wait)
      << "\narch_max_layers = " << q.arch_max_layers << "\nseed = " << q.seed
      << "\nlog_every_steps = " << q.log_every_steps << "\n";
    o << "[record]\nconsecutive_frames = " << q.consecutive_frames
      << "\nstride_steps = " << q.stride_steps << "\nwindow_d = " << fmt(q.window())
      << "\nroi_margin_d = " << fmt(q.roi_margin_d) << "\naverage_frames = " << q.average_frames
      << "\naverage_every_steps = " << q.average_every_steps
      << "\njanssen_every_steps = " << q.janssen_every_steps
      << "\ncount_collisions = " << (q.count_collisions ? "true" : "false") << "\n";
  }
  for (const auto& p : particles) {
    if (quasi2d())
      o << "[[particles]]\ndiameter = " << fmt(p.diameter) << "\nposition = " << v3(p.position3())
        << "\nvelocity = " << v3(p.velocity3()) << "\nomega = " << v3(p.omega3()) << "\n";
    else
      o << "[[particles]]\ndiameter = " << fmt(p.diameter) << "\nposition = " << v2(p.position)
        << "\nvelocity = " << v2(p.velocity) << "\nomega = " << fmt(p.omega) << "\n";
  }
  for (const auto& w : walls) {
    if (w.kind == Wall::Kind::plane)
      o << "[[walls]]\ntype = \"plane\"\npoint = " << v2(w.p) << "\nnormal = " << v2(w.n) << "\n";
    else
      o << "[[walls]]\ntype = \"segment\"\nfrom = " << v2(w.a) << "\nto = " << v2(w.b) << "\n";
  }
  return o.str();
}

} // namespace silo
