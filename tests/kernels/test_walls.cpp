// Segment walls: the interior acts as a plane, an end acts as a point contact (a cap) whose
// normal points from the end point to the centre. A wall contact uses R* = R_i, m* = m_i.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "collide.hpp"
#include "contact_kernels.hpp"
#include "pair_kernel_simd.hpp"
#include "rng.hpp"
#include "wall_geometry.hpp"

using namespace silo;

namespace {

// One force evaluation of a sphere at (x, z) at rest against a wall.
Vec2 wall_force(const Wall& wall, double x, double z, double* torque = nullptr) {
  std::vector<double> px{x}, pz{z}, vx{0.0}, vz{0.0}, w{0.0}, r{0.5e-3},
      m{sphere_mass(0.5e-3, 2500)};
  std::vector<double> fx{0.0}, fz{0.0}, t{0.0}, sx{0.0}, sz{0.0};
  ParticleState s{px, pz, vx, vz, w, r, m};
  ParticleForces f{fx, fz, t};
  std::vector<std::uint32_t> near;
  wall_near_list(wall, s, 1e-4, near, {sx, sz});
  wall_forces(mix(Material{}, Material{}), wall, s, near, {sx, sz}, f, 1e-5, true);
  if (torque) *torque = t[0];
  return {fx[0], fz[0]};
}

} // namespace

TEST_CASE("a segment's interior pushes like a plane", "[walls]") {
  const Wall seg{Wall::Kind::segment, {}, {}, {-0.01, 0.0}, {0.01, 0.0}};
  const Wall plane{Wall::Kind::plane, {0.0, 0.0}, {0.0, 1.0}, {}, {}};
  const Vec2 a = wall_force(seg, 0.003, 0.49e-3), b = wall_force(plane, 0.003, 0.49e-3);
  CHECK(std::fabs(a.x) < 1e-12 * a.z); // the closest point is computed, not exact
  CHECK(a.z > 0.0);
  CHECK(a.z == Approx(b.z).epsilon(1e-14));
  // From below, a segment pushes down (it is two-sided); a plane is one-sided.
  CHECK(wall_force(seg, 0.003, -0.49e-3).z == Approx(-b.z).epsilon(1e-14));
}

TEST_CASE("a segment's end is a point contact along the line to the centre", "[walls]") {
  const Wall seg{Wall::Kind::segment, {}, {}, {-0.01, 0.0}, {0.0, 0.0}};
  // Centre at 45 degrees beyond the end (0, 0), at distance 0.49 mm: the force is along
  // (1, 1)/sqrt(2), with the magnitude of a plane contact at the same overlap.
  const double dist = 0.49e-3, c = dist / std::sqrt(2.0);
  double torque = 1.0;
  const Vec2 f = wall_force(seg, c, c, &torque);
  const Vec2 plane = wall_force({Wall::Kind::plane, {0.0, 0.0}, {0.0, 1.0}, {}, {}}, 0.0, dist);
  CHECK(f.x == Approx(f.z).epsilon(1e-12));
  CHECK(std::hypot(f.x, f.z) == Approx(plane.z).epsilon(1e-12));
  CHECK(torque == 0.0); // at rest: no tangential force
  // Beyond the reach of the end: nothing.
  CHECK(wall_force(seg, 0.36e-3, 0.36e-3).x == 0.0);
}

TEST_CASE("a head-on hit on a segment end has the restitution of a plane wall", "[walls]") {
  // The same collision as the table's wall case (v = 0.5 m/s, dt = 1e-5), once against a
  // plane and once against the end of a segment lying along the direction of motion: the
  // arithmetic is the same, so are the numbers.
  for (double v : {0.1, 0.5}) {
    Scene plane = test::collision_scene(true, v, 1e-5, 0.3, 0.5);
    Scene cap = plane;
    cap.walls = {{Wall::Kind::segment, {}, {}, {-0.01, 0.0}, {0.0, 0.0}}};
    const auto a = test::collide(plane), b = test::collide(cap);
    CHECK(a.steps_in_contact == b.steps_in_contact);
    CHECK(b.e_eff == Approx(a.e_eff).epsilon(1e-12));
  }
}

TEST_CASE("a sphere rolls off a segment end and falls", "[walls]") {
  // Rolling along a ledge and over its end: the contact normal turns around the end point
  // continuously, the sphere tips over and drops below the ledge, no spurious impulse.
  Scene s;
  s.dt = 1e-5;
  s.gravity = {0.0, -9.81};
  s.sort_every = 0;
  s.walls = {{Wall::Kind::segment, {}, {}, {-0.02, 0.0}, {0.0, 0.0}}};
  const double R = 0.5e-3;
  s.particles.push_back({2 * R, {-3e-3, R - 1e-7}, {0.05, 0.0}, 0.05 / R});
  World w = make_world(s);
  w.setup_forces();
  double max_speed = 0;
  for (int k = 0; k < 30000; ++k) {
    w.step();
    const auto& p = w.particles();
    max_speed = std::fmax(max_speed, std::hypot(p.vx[0], p.vz[0]));
  }
  const auto& p = w.particles();
  CHECK(p.z[0] < -2 * R);
  CHECK(p.x[0] > 0.0);
  // Energy bound: it cannot be faster than a free fall from its height plus its speed.
  CHECK(max_speed <= std::sqrt(0.05 * 0.05 + 2 * 9.81 * (R - p.z[0])) * 1.0001);
}

TEST_CASE("a wall's near list is the particles within reach by wall_contact()", "[walls]") {
  // The list's loops by kind against the definition, wall_contact() and within_reach(), on
  // particles scattered around each wall (more than 20 within a reach of the cut, and others
  // about where the segment's box test takes over), centres behind a plane, a NaN, which stays
  // listed, and infinities. The others' shear and tracked force are zeroed, the listed ones'
  // kept. The SIMD list gives the scalar one's results on every instruction set.
  const auto avail = xsimd::available_architectures();
  const double reach = 1e-4;
  const std::vector<Wall> walls{{Wall::Kind::plane, {0.001, 0.002}, {0.6, 0.8}, {}, {}},
                                {Wall::Kind::segment, {}, {}, {-0.002, 0.0}, {0.003, 0.0}},
                                {Wall::Kind::segment, {}, {}, {0.001, -0.002}, {0.001, 0.004}},
                                {Wall::Kind::segment, {}, {}, {0.002, 0.003}, {-0.001, -0.001}},
                                {Wall::Kind::face, {}, {}, {}, {}, -0.55e-3, 1.0},
                                {Wall::Kind::face, {}, {}, {}, {}, 0.55e-3, -1.0}};
  Rng rng(7);
  const std::size_t n = 4000;
  std::vector<double> x(n), z(n), y(n), vx(n, 0.0), vz(n, 0.0), w(n, 0.0), r(n), m(n, 1.0);
  std::vector<double> vy(n, 0.0), wx(n, 0.0), wz(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    r[i] = rng.uniform(0.4e-3, 0.6e-3);
    x[i] = rng.uniform(-0.004, 0.005), z[i] = rng.uniform(-0.003, 0.006);
    y[i] = rng.uniform(-0.3e-3, 0.3e-3);
  }
  x[5] = std::nan("");
  z[6] = std::numeric_limits<double>::infinity(); // (a segment along z: NaN, listed)
  x[7] = -std::numeric_limits<double>::infinity();
  for (const bool spatial : {false, true}) {
    for (const Wall& wall : walls) {
      if (wall.kind == Wall::Kind::face && !spatial) continue;
      ParticleState s{x, z, vx, vz, w, r, m};
      if (spatial) s.y = y, s.vy = vy, s.wx = wx, s.wz = wz;
      std::vector<double> sx(n, 1.0), sz(n, 2.0), sy(n, 3.0), fx(n, 4.0);
      std::vector<std::uint32_t> near;
      wall_near_list(wall, s, reach, near,
                     {sx, sz, spatial ? std::span<double>(sy) : std::span<double>{}}, fx);
      std::vector<std::uint32_t> expect;
      std::size_t close = 0; // particles within a reach of the cut
      for (std::size_t i = 0; i < n; ++i) {
        const double d = spatial ? wall_contact(wall, Vec3{x[i], y[i], z[i]}).r
                                 : wall_contact(wall, Vec2{x[i], z[i]}).r;
        if (within_reach(d, r[i], reach)) expect.push_back(std::uint32_t(i));
        close += std::fabs(d - (r[i] + reach)) < reach;
      }
      CHECK(near == expect);
      CHECK(close > 20);
      if (wall.kind != Wall::Kind::face) CHECK(std::count(near.begin(), near.end(), 5u) == 1);
      std::size_t listed = 0, wrong = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const bool in = listed < near.size() && near[listed] == i;
        listed += in;
        wrong += sx[i] != (in ? 1.0 : 0.0) || sz[i] != (in ? 2.0 : 0.0) ||
                 fx[i] != (in ? 4.0 : 0.0) || (spatial && sy[i] != (in ? 3.0 : 0.0));
      }
      CHECK(wrong == 0);
      // The SIMD list (NearKernel) on every instruction set, and dispatched: the same list,
      // shear and tracked force, bit for bit, on all but 3 of the particles (a tail that
      // fills no batch), with the wall's force tracked and without.
      const std::size_t nt = n - 3;
      const ParticleState st = s.sub(0, nt);
      for (const bool tracked : {true, false}) {
        std::vector<double> rx(nt, 1.0), rz(nt, 2.0), ry(nt, 3.0), rf(nt, 4.0);
        std::vector<std::uint32_t> ref;
        wall_near_list(wall, st, reach, ref,
                       {rx, rz, spatial ? std::span<double>(ry) : std::span<double>{}},
                       tracked ? std::span<double>(rf) : std::span<double>{});
        auto same = [&](const char* name, auto list) {
          std::vector<double> kx(nt, 1.0), kz(nt, 2.0), ky(nt, 3.0), kf(nt, 4.0);
          std::vector<std::uint32_t> got;
          list(got, ShearView{kx, kz, spatial ? std::span<double>(ky) : std::span<double>{}},
               tracked ? std::span<double>(kf) : std::span<double>{});
          INFO(name << (tracked ? ", tracked" : ", untracked"));
          CHECK(got == ref);
          CHECK(std::memcmp(kx.data(), rx.data(), 8 * nt) == 0);
          CHECK(std::memcmp(kz.data(), rz.data(), 8 * nt) == 0);
          CHECK(std::memcmp(ky.data(), ry.data(), 8 * nt) == 0);
          CHECK(std::memcmp(kf.data(), rf.data(), 8 * nt) == 0);
        };
        auto arch = [&](auto a, const char* name) {
          using Arch = decltype(a);
          same(name, [&](std::vector<std::uint32_t>& got, const ShearView& v, std::span<double> f) {
            // The kernel on the batches, the scalar list on the rest (as wall_near_list_simd()).
            const std::size_t full = nt - nt % (Arch::alignment() / 8);
            got.assign(nt + 8, 0u);
            NearBatchArgs k = near_args(wall, st, reach, got.data(), v, f);
            k.count = full;
            std::size_t m = NearKernel{}(Arch{}, k);
            std::vector<std::uint32_t> rest;
            wall_near_list(wall, st.sub(full, nt), reach, rest, v.sub(full, nt),
                           f.empty() ? f : f.subspan(full));
            for (const std::uint32_t i : rest) got[m++] = i + std::uint32_t(full);
            got.resize(m);
          });
        };
        arch(xsimd::sse2{}, "sse2");
        if (avail.avx2) arch(xsimd::avx2{}, "avx2");
        if (avail.avx512f) arch(xsimd::avx512f{}, "avx512f");
        same("dispatched",
             [&](std::vector<std::uint32_t>& got, const ShearView& v, std::span<double> f) {
               wall_near_list_simd(wall, st, reach, got, v, f);
             });
      }
    }
  }
}
