// The SIMD pair kernel against the scalar one, which stays the specification: on random
// contacts (overlapping and apart, sticking and sliding, with and without shear update,
// every contact-law option), for every instruction set this machine has, forces, torques,
// shear and statistics must agree bit for bit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "contact_kernels.hpp"
#include "integrate.hpp"
#include "material.hpp"
#include "pair_kernel_simd.hpp"
#include "wall_geometry.hpp"

using namespace silo;

namespace {

struct Case {
  std::vector<double> x, z, vx, vz, w, r, m, fx, fz, t, sx, sz;
  std::vector<std::uint32_t> i, j;
};

// The reference material's law with the options the tests' variants switch: the force
// limited, no tangential damping, e = 1 (beta = 0: zero damping coefficients), the shear of
// pairs apart kept until a rebuild.
ContactLaw variant_law(bool limit_force, bool no_damping, bool elastic, bool keep_shear) {
  Material mat;
  if (elastic) mat.restitution = 1.0;
  ContactLaw law = mix(mat, mat);
  law.limit_force = limit_force;
  law.tangential_damping = !no_damping;
  law.keep_shear_until_rebuild = keep_shear;
  return law;
}

// Pairs (2k, 2k+1) at random distances around touching, plus random far pairs; random
// velocities, spins and shear (some springs beyond the Coulomb limit, some zero).
Case make_case(std::size_t pairs, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Case c;
  const std::size_t n = 2 * pairs;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = 0.5e-3 * (0.9 + 0.2 * u(g));
    c.r.push_back(r);
    c.m.push_back(sphere_mass(r, 2500.0));
    c.vx.push_back(2 * u(g) - 1), c.vz.push_back(2 * u(g) - 1), c.w.push_back(1000 * (u(g) - 0.5));
    c.fx.push_back(0.0), c.fz.push_back(0.0), c.t.push_back(0.0); // as after the engine's fill
  }
  for (std::size_t p = 0; p < pairs; ++p) {
    const std::size_t a = 2 * p, b = a + 1;
    const double x0 = 0.01 * double(p), z0 = 0.0;
    const double angle = 6.283185307179586 * u(g), dist = (c.r[a] + c.r[b]) * (0.9 + 0.15 * u(g));
    c.x.push_back(x0), c.z.push_back(z0);
    c.x.push_back(x0 + dist * std::cos(angle)), c.z.push_back(z0 + dist * std::sin(angle));
    c.i.push_back(std::uint32_t(a)), c.j.push_back(std::uint32_t(b));
    const double s = u(g) < 0.2 ? 0.0 : 2e-5 * u(g) * u(g);
    c.sx.push_back(s * std::cos(3 * angle)), c.sz.push_back(s * std::sin(3 * angle));
  }
  for (std::size_t p = 0; p < pairs / 4; ++p) { // far pairs: never in contact
    c.i.push_back(std::uint32_t(g() % n)), c.j.push_back(std::uint32_t(g() % n));
    if (c.i.back() == c.j.back() || (c.i.back() ^ 1u) == c.j.back()) c.j.back() = c.i.back() ^ 2u;
    if (c.j.back() >= n) c.j.back() = 0;
    c.sx.push_back(1e-6), c.sz.push_back(-1e-6);
  }
  return c;
}

// The list of c reordered (each pair with its shear): layout 1 shuffles it, so that pairs apart
// and in contact alternate at random; layout 2 puts 300 far pairs first, more than the kernel
// tests in one chunk, none of them in contact.
void relayout(Case& c, int layout, std::uint64_t seed) {
  if (layout == 0) return;
  std::mt19937_64 g(seed);
  std::vector<std::size_t> order(c.i.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  if (layout == 1) std::shuffle(order.begin(), order.end(), g);
  Case o = c;
  o.i.clear(), o.j.clear(), o.sx.clear(), o.sz.clear();
  if (layout == 2)
    for (int p = 0; p < 300; ++p) {
      const std::uint32_t a = std::uint32_t(g() % c.x.size());
      o.i.push_back(a), o.j.push_back((a ^ 2u) < c.x.size() ? (a ^ 2u) : 0u);
      o.sx.push_back(1e-6), o.sz.push_back(-1e-6);
    }
  for (const std::size_t k : order)
    o.i.push_back(c.i[k]), o.j.push_back(c.j[k]), o.sx.push_back(c.sx[k]), o.sz.push_back(c.sz[k]);
  c = o;
}

// Every particle of radius 0.5 mm and its mass: a monodisperse scene, whose kernels take the
// common radius and mass as constants (ParticleState::common_radius).
void one_size(std::vector<double>& r, std::vector<double>& m) {
  for (std::size_t k = 0; k < r.size(); ++k) r[k] = 0.5e-3, m[k] = sphere_mass(0.5e-3, 2500.0);
}

bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

template <class Arch>
ContactStats run_arch(const ContactLaw& law, Case& c, double dt, bool upd, bool dense, bool one) {
  // The batches, then the last pairs (fewer than a batch) by the scalar code, in list order.
  const std::size_t n = c.i.size();
  const std::size_t width = Arch::alignment() / sizeof(double);
  const std::size_t full = n - n % width;
  PairBatchArgs args{};
  args.x = c.x.data(), args.z = c.z.data(), args.vx = c.vx.data(), args.vz = c.vz.data();
  args.w = c.w.data(), args.radius = c.r.data(), args.mass = c.m.data();
  args.i = c.i.data(), args.j = c.j.data(), args.sx = c.sx.data(), args.sz = c.sz.data();
  args.fx = c.fx.data(), args.fz = c.fz.data(), args.t = c.t.data();
  args.begin = 0, args.pairs = full, args.dt = dt, args.update_shear = upd;
  args.dense = dense; // the law in place on every lane, or on the contacts gathered first
  if (one) take_common_sizes(args, c.r[0], c.m[0]); // one size for all: told to the kernel
  ContactStats st = PairKernel{}(Arch{}, law, args);
  const PairListView list{c.i, c.j, c.sx, c.sz};
  merge(st, pair_forces(law, ParticleState{c.x, c.z, c.vx, c.vz, c.w, c.r, c.m},
                        list.subrange(full, n), ParticleForces{c.fx, c.fz, c.t}, dt, upd));
  return st;
}

// A state and its forces over 17 arrays: x z vx vz w r m fx fz t (y vy wx wz fy tx tz when
// spatial).
std::pair<ParticleState, ParticleForces> integration_views(std::vector<std::vector<double>>& a,
                                                           bool spatial) {
  ParticleState s{a[0], a[1], a[2], a[3], a[4], a[5], a[6]};
  ParticleForces f{a[7], a[8], a[9]};
  if (spatial) {
    s.y = a[10], s.vy = a[11], s.wx = a[12], s.wz = a[13];
    f.fy = a[14], f.tx = a[15], f.tz = a[16];
  }
  return {s, f};
}

} // namespace

TEST_CASE("SIMD pair kernel equals the scalar kernel bit for bit", "[kernels][simd]") {
  const auto avail = xsimd::available_architectures();
  INFO("dispatched: " << simd_arch());
  int checked = 0;
  // A tail of 3 (and 1) pairs after the batches, and none; the list in three layouts; every
  // particle of one size (one_size(), told to the kernel), or sizes that differ.
  for (std::size_t pairs : {203u, 64u})
    for (int pass = 0; pass < 192; ++pass) {
      const int variant = pass % 96, layout = variant / 32;
      const bool one = pass >= 96;
      const ContactLaw law = variant_law(variant & 1, variant & 2, variant & 16, variant & 4);
      const bool update = !(variant & 8);
      const double dt = 1e-5;
      Case base = make_case(pairs, 100 + std::uint64_t(variant % 32));
      relayout(base, layout, 7 + std::uint64_t(variant));
      if (one) one_size(base.r, base.m);
      Case ref = base;
      const ContactStats rs =
          pair_forces(law, ParticleState{ref.x, ref.z, ref.vx, ref.vz, ref.w, ref.r, ref.m},
                      PairListView{ref.i, ref.j, ref.sx, ref.sz},
                      ParticleForces{ref.fx, ref.fz, ref.t}, dt, update);
      REQUIRE(rs.contacts > pairs / 3); // both sides of touching are represented
      auto check = [&](const char* name, auto run) {
        Case c = base;
        const ContactStats st = run(c);
        INFO(name << ", variant " << variant % 32 << ", layout " << layout << ", " << pairs
                  << " pairs" << (one ? ", one size" : ""));
        CHECK(same(c.fx, ref.fx));
        CHECK(same(c.fz, ref.fz));
        CHECK(same(c.t, ref.t));
        for (std::size_t k = 0; k < c.sx.size(); ++k)
          if (std::memcmp(&c.sx[k], &ref.sx[k], 8) != 0 && std::getenv("SILO_DEBUG"))
            std::printf("%s pair %zu: sx %.17g vs %.17g, sz %.17g vs %.17g\n", name, k, c.sx[k],
                        ref.sx[k], c.sz[k], ref.sz[k]);
        CHECK(same(c.sx, ref.sx));
        CHECK(same(c.sz, ref.sz));
        CHECK(st.contacts == rs.contacts);
        CHECK(std::memcmp(&st.max_overlap_ratio, &rs.max_overlap_ratio, sizeof(double)) == 0);
        ++checked;
      };
      for (const bool dense : {false, true}) {
        INFO((dense ? "in place" : "contacts gathered"));
        check("sse2",
              [&](Case& c) { return run_arch<xsimd::sse2>(law, c, dt, update, dense, one); });
        if (avail.avx2)
          check("avx2",
                [&](Case& c) { return run_arch<xsimd::avx2>(law, c, dt, update, dense, one); });
        if (avail.avx512f)
          check("avx512f",
                [&](Case& c) { return run_arch<xsimd::avx512f>(law, c, dt, update, dense, one); });
        check("dispatched", [&](Case& c) {
          // In two calls, the first ending inside a batch: the sums do not depend on it.
          ParticleState s{c.x, c.z, c.vx, c.vz, c.w, c.r, c.m};
          if (one) s.common_radius = c.r[0], s.common_mass = c.m[0];
          const ParticleForces f{c.fx, c.fz, c.t};
          const PairListView l{c.i, c.j, c.sx, c.sz};
          ContactStats st = pair_forces_simd(law, s, l, f, 0, 37, dt, update, {}, dense);
          merge(st, pair_forces_simd(law, s, l, f, 37, l.i.size(), dt, update, {}, dense));
          return st;
        });
      }
    }
  CHECK(checked >= 1536);
}

TEST_CASE("the random contacts both stick and slide", "[kernels][simd]") {
  // The bitwise test above is only as good as its coverage of the Coulomb branch.
  const ContactLaw law = mix(Material{}, Material{});
  Case c = make_case(2000, 7);
  int slide = 0, stick = 0;
  for (std::size_t k = 0; k < 2000; ++k) {
    const std::uint32_t a = c.i[k], b = c.j[k];
    const double dx = c.x[a] - c.x[b], dz = c.z[a] - c.z[b], rs = c.r[a] + c.r[b];
    if (dx * dx + dz * dz >= rs * rs) continue;
    const double delta = rs - std::sqrt(dx * dx + dz * dz);
    const double rstar = c.r[a] * c.r[b] / rs, an = std::sqrt(rstar * delta);
    const double kt = 8 * law.g_star * an, fn_el = 4. / 3. * law.y_star * an * delta;
    const double shear = std::hypot(c.sx[k], c.sz[k]);
    (kt * shear > law.mu * fn_el ? slide : stick)++;
  }
  CHECK(slide > 100);
  CHECK(stick > 100);
}

namespace {

// The quasi-2D model: random pairs around touching with lines of centres in every direction,
// 3-D velocities, spins and shear; and particles near a front wall, touching and not, a few
// with the centre behind it.
struct Case3 {
  std::vector<double> x, y, z, vx, vy, vz, wx, w, wz, r, m, fx, fy, fz, tx, t, tz;
  std::vector<double> sx, sy, sz;    // pair shear
  std::vector<double> wsx, wsy, wsz; // face shear, by particle
  std::vector<double> ofx, ofz;      // the face's force per particle (when asked for)
  std::vector<std::uint32_t> i, j, near;
  bool one = false; // every particle of one size (one_size()), told to the kernels
  ParticleState state() {
    ParticleState s{x, z, vx, vz, w, r, m, y, vy, wx, wz};
    if (one) s.common_radius = r[0], s.common_mass = m[0];
    return s;
  }
  ParticleForces forces() { return {fx, fz, t, fy, tx, tz}; }
};

// gaps: some particles left out of the face's near list (batches that are not runs); mixed:
// far pairs among the pairs around touching, in a shuffled list.
Case3 make_case3(std::size_t pairs, std::uint64_t seed, bool gaps = false, bool mixed = false) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Case3 c;
  const std::size_t n = 2 * pairs;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = 0.5e-3 * (0.9 + 0.2 * u(g));
    c.r.push_back(r), c.m.push_back(sphere_mass(r, 2500.0));
    for (auto* v : {&c.vx, &c.vy, &c.vz}) v->push_back(2 * u(g) - 1);
    for (auto* v : {&c.wx, &c.w, &c.wz}) v->push_back(1000 * (u(g) - 0.5));
    for (auto* v : {&c.fx, &c.fy, &c.fz, &c.tx, &c.t, &c.tz}) v->push_back(0.0);
    const double s = u(g) < 0.2 ? 0.0 : 2e-5 * u(g);
    c.wsx.push_back(s * (u(g) - 0.5)), c.wsy.push_back(s * (u(g) - 0.5)),
        c.wsz.push_back(s * (u(g) - 0.5));
    if (!gaps || k % 11 != 5) c.near.push_back(std::uint32_t(k));
    c.ofx.push_back(7.0), c.ofz.push_back(7.0); // stale
  }
  for (std::size_t p = 0; p < pairs; ++p) {
    const std::size_t a = 2 * p, b = a + 1;
    const double th = 3.141592653589793 * u(g), ph = 6.283185307179586 * u(g);
    const double dist = (c.r[a] + c.r[b]) * (0.9 + 0.15 * u(g));
    // Particle a near the face y = -0.55e-3 (normal +y): within its radius or just beyond.
    const double ya = -0.55e-3 + c.r[a] * (u(g) < 0.05 ? -0.01 : 0.8 + 0.3 * u(g));
    c.x.push_back(0.01 * double(p)), c.y.push_back(ya), c.z.push_back(0.0);
    c.x.push_back(c.x[a] + dist * std::sin(th) * std::cos(ph));
    c.y.push_back(ya + dist * std::cos(th));
    c.z.push_back(dist * std::sin(th) * std::sin(ph));
    c.i.push_back(std::uint32_t(a)), c.j.push_back(std::uint32_t(b));
    const double s = u(g) < 0.2 ? 0.0 : 2e-5 * u(g) * u(g);
    c.sx.push_back(s * (u(g) - 0.5)), c.sy.push_back(s * (u(g) - 0.5)),
        c.sz.push_back(s * (u(g) - 0.5));
  }
  if (mixed) { // far pairs, never in contact, then the list shuffled (each pair with its shear)
    for (std::size_t p = 0; p < pairs / 2; ++p) {
      const std::uint32_t a = std::uint32_t(g() % n);
      c.i.push_back(a), c.j.push_back((a ^ 2u) < n ? (a ^ 2u) : 0u);
      c.sx.push_back(1e-6), c.sy.push_back(2e-6), c.sz.push_back(-1e-6);
    }
    std::vector<std::size_t> order(c.i.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::shuffle(order.begin(), order.end(), g);
    const Case3 o = c;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const std::size_t q = order[k];
      c.i[k] = o.i[q], c.j[k] = o.j[q], c.sx[k] = o.sx[q], c.sy[k] = o.sy[q], c.sz[k] = o.sz[q];
    }
  }
  return c;
}

bool same3(Case3& a, Case3& b) {
  bool ok = true;
  for (auto m :
       {&Case3::fx, &Case3::fy, &Case3::fz, &Case3::tx, &Case3::t, &Case3::tz, &Case3::sx,
        &Case3::sy, &Case3::sz, &Case3::wsx, &Case3::wsy, &Case3::wsz, &Case3::ofx, &Case3::ofz})
    ok = ok && same(a.*m, b.*m);
  return ok;
}

} // namespace

TEST_CASE("quasi-2D: SIMD pair and face-wall kernels equal the scalar ones bit for bit",
          "[kernels][simd][quasi2d]") {
  const auto avail = xsimd::available_architectures();
  int checked = 0;
  for (std::size_t pairs : {203u, 64u})
    for (int pass = 0; pass < 256; ++pass) {
      const int variant = pass % 128;
      const bool one = pass >= 128; // every particle of one size (one_size()), told to the kernels
      // Bits: 1 limit_force, 2 no tangential damping, 4 no shear update, 8 e = 1, 16 gaps in
      // the face's near list, 32 the face's force per particle asked for, 64 far pairs in a
      // shuffled list, with the shear of pairs apart kept.
      const ContactLaw law = variant_law(variant & 1, variant & 2, variant & 8, variant & 64);
      const bool update = !(variant & 4);
      const double dt = 1e-5;
      const Wall face = front_wall(1.1e-3);
      Case3 base = make_case3(pairs, 300 + std::uint64_t(variant), variant & 16, variant & 64);
      if (one) one_size(base.r, base.m), base.one = true;
      const bool outs = variant & 32;
      auto out_x = [&](Case3& c) { return outs ? std::span<double>(c.ofx) : std::span<double>{}; };
      auto out_z = [&](Case3& c) { return outs ? std::span<double>(c.ofz) : std::span<double>{}; };
      Case3 ref = base;
      const ContactStats rp = pair_forces(law, ref.state(), {ref.i, ref.j, ref.sx, ref.sz, ref.sy},
                                          ref.forces(), dt, update);
      const ContactStats rw =
          wall_forces(law, face, ref.state(), ref.near, {ref.wsx, ref.wsz, ref.wsy}, ref.forces(),
                      dt, update, out_x(ref), out_z(ref));
      REQUIRE(rp.contacts > pairs / 3);
      REQUIRE(rw.contacts > pairs / 2);
      REQUIRE(rw.max_overlap_ratio == INFINITY); // a centre behind the face is reported
      auto check = [&](const char* name, auto pair_pass, auto face_pass) {
        Case3 c = base;
        const ContactStats sp = pair_pass(c);
        const ContactStats sw = face_pass(c, face);
        INFO(name << ", variant " << variant << ", " << pairs << " pairs"
                  << (one ? ", one size" : ""));
        CHECK(same3(c, ref));
        CHECK(sp.contacts == rp.contacts);
        CHECK(std::memcmp(&sp.max_overlap_ratio, &rp.max_overlap_ratio, 8) == 0);
        CHECK(sw.contacts == rw.contacts);
        CHECK(std::memcmp(&sw.max_overlap_ratio, &rw.max_overlap_ratio, 8) == 0);
        ++checked;
      };
      bool dense = false; // the law in place on every lane, or on the contacts gathered first
      auto arch = [&](auto a) {
        using Arch = decltype(a);
        const std::size_t width = Arch::alignment() / sizeof(double);
        return [&, width](const char* name) {
          check(
              name,
              [&](Case3& c) {
                const std::size_t n = c.i.size(), full = n - n % width;
                PairBatchArgs args{};
                args.x = c.x.data(), args.z = c.z.data(), args.vx = c.vx.data();
                args.vz = c.vz.data(), args.w = c.w.data(), args.radius = c.r.data();
                args.mass = c.m.data(), args.i = c.i.data(), args.j = c.j.data();
                args.sx = c.sx.data(), args.sz = c.sz.data();
                args.begin = 0, args.pairs = full, args.dt = dt, args.update_shear = update;
                args.y = c.y.data(), args.vy = c.vy.data(), args.wx = c.wx.data();
                args.wz = c.wz.data(), args.sy = c.sy.data();
                args.fx = c.fx.data(), args.fz = c.fz.data(), args.t = c.t.data();
                args.fy = c.fy.data(), args.tx = c.tx.data(), args.tz = c.tz.data();
                args.dense = dense;
                if (c.one) take_common_sizes(args, c.r[0], c.m[0]);
                ContactStats st = PairKernel{}(Arch{}, law, args);
                const PairListView list{c.i, c.j, c.sx, c.sz, c.sy};
                merge(st,
                      pair_forces(law, c.state(), list.subrange(full, n), c.forces(), dt, update));
                return st;
              },
              [&](Case3& c, const Wall& wall) {
                const std::size_t n = c.near.size(), full = n - n % width;
                WallBatchArgs args = wall_args(wall, c.state(), c.near, {c.wsx, c.wsz, c.wsy},
                                               c.forces(), dt, update, out_x(c), out_z(c));
                args.count = full;
                ContactStats st = WallKernel{}(Arch{}, law, args);
                merge(st, wall_forces(law, wall, c.state(), std::span(c.near).subspan(full),
                                      {c.wsx, c.wsz, c.wsy}, c.forces(), dt, update, out_x(c),
                                      out_z(c)));
                return st;
              });
        };
      };
      for (const bool in_place : {false, true}) {
        dense = in_place;
        INFO((dense ? "in place" : "contacts gathered"));
        arch(xsimd::sse2{})("sse2");
        if (avail.avx2) arch(xsimd::avx2{})("avx2");
        if (avail.avx512f) arch(xsimd::avx512f{})("avx512f");
      }
      check(
          "dispatched",
          [&](Case3& c) {
            const PairListView list{c.i, c.j, c.sx, c.sz, c.sy};
            ContactStats st = pair_forces_simd(law, c.state(), list, c.forces(), 0, 37, dt, update);
            merge(st,
                  pair_forces_simd(law, c.state(), list, c.forces(), 37, c.i.size(), dt, update));
            return st;
          },
          [&](Case3& c, const Wall& wall) {
            return wall_forces_simd(law, wall, c.state(), c.near, {c.wsx, c.wsz, c.wsy}, c.forces(),
                                    dt, update, out_x(c), out_z(c));
          });
    }
  CHECK(checked >= 768);
}

namespace {
// Particles about a plane or a segment (both models): centres along it (a segment's from before
// one end to past the other, so that the caps are hit too) at distances around touching, some
// behind a plane; random velocities, spins, shear (some springs beyond the Coulomb limit, some
// zero) and forces already summed. gaps: every fourth particle left out of the near list;
// failures: centres on the wall (a plane's point, a segment's end) or behind a plane, which are
// reported and add nothing, and a NaN centre, which is apart.
struct WallCase {
  std::vector<double> x, y, z, vx, vy, vz, wx, w, wz, r, m, fx, fy, fz, tx, t, tz;
  std::vector<double> sx, sy, sz, ofx, ofz;
  std::vector<std::uint32_t> near;
  bool spatial = false;
  ParticleState state() {
    return spatial ? ParticleState{x, z, vx, vz, w, r, m, y, vy, wx, wz}
                   : ParticleState{x, z, vx, vz, w, r, m};
  }
  ParticleForces forces() {
    return spatial ? ParticleForces{fx, fz, t, fy, tx, tz} : ParticleForces{fx, fz, t};
  }
  ShearView shear() { return spatial ? ShearView{sx, sz, sy} : ShearView{sx, sz}; }
  bool operator==(const WallCase& o) const {
    for (auto f : {&WallCase::x,  &WallCase::y,  &WallCase::z,  &WallCase::vx,  &WallCase::vy,
                   &WallCase::vz, &WallCase::wx, &WallCase::w,  &WallCase::wz,  &WallCase::fx,
                   &WallCase::fy, &WallCase::fz, &WallCase::tx, &WallCase::t,   &WallCase::tz,
                   &WallCase::sx, &WallCase::sy, &WallCase::sz, &WallCase::ofx, &WallCase::ofz})
      if (!same(this->*f, o.*f)) return false;
    return true;
  }
};

WallCase make_wall_case(const Wall& wall, std::size_t n, bool spatial, bool gaps, bool failures,
                        std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  WallCase c;
  c.spatial = spatial;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = 0.5e-3 * (0.9 + 0.2 * u(g));
    c.r.push_back(r), c.m.push_back(sphere_mass(r, 2500.0));
    for (auto* v : {&c.vx, &c.vy, &c.vz}) v->push_back(2 * u(g) - 1);
    for (auto* v : {&c.wx, &c.w, &c.wz}) v->push_back(1000 * (u(g) - 0.5));
    for (auto* v : {&c.fx, &c.fy, &c.fz}) v->push_back(1e-3 * (u(g) - 0.5));
    for (auto* v : {&c.tx, &c.t, &c.tz}) v->push_back(1e-7 * (u(g) - 0.5));
    const double s = u(g) < 0.2 ? 0.0 : 2e-5 * u(g) * u(g);
    for (auto* v : {&c.sx, &c.sy, &c.sz}) v->push_back(s * (u(g) - 0.5));
    c.ofx.push_back(7.0), c.ofz.push_back(7.0); // stale
    const double behind = u(g), dist = r * (failures && behind < 0.05 ? -0.01 : 0.8 + 0.3 * u(g));
    Vec2 at;
    if (wall.kind == Wall::Kind::plane) {
      const Vec2 along{wall.n.z, -wall.n.x};
      at = wall.p + (0.02 * (u(g) - 0.5)) * along + dist * wall.n;
      if (failures && k % 29 == 3) at = wall.p;
    } else {
      const double f = 1.6 * u(g) - 0.3, a = 6.283185307179586 * u(g);
      at = wall.a + f * (wall.b - wall.a) + dist * Vec2{std::cos(a), std::sin(a)};
      if (failures && k % 29 == 3) at = wall.a;
    }
    if (failures && k % 31 == 7) at.x = std::numeric_limits<double>::quiet_NaN();
    c.x.push_back(at.x), c.z.push_back(at.z), c.y.push_back(spatial ? 1e-4 * (u(g) - 0.5) : 0.0);
    if (!gaps || k % 4 != 1) c.near.push_back(std::uint32_t(k));
  }
  return c;
}
} // namespace

TEST_CASE("SIMD plane and segment wall kernels equal the scalar one bit for bit",
          "[kernels][simd][walls]") {
  const auto avail = xsimd::available_architectures();
  const double dt = 1e-5;
  const double c = 0.3 / std::sqrt(0.3 * 0.3 + 0.95 * 0.95),
               s = 0.95 / std::sqrt(0.3 * 0.3 + 0.95 * 0.95);
  const std::vector<Wall> walls{
      {Wall::Kind::plane, {1e-3, 5e-4}, {c, s}, {}, {}},         // a tilted plane
      {Wall::Kind::plane, {0.0, 0.0}, {1.0, 0.0}, {}, {}},       // a side wall
      {Wall::Kind::segment, {}, {}, {0.0, 0.0}, {0.02, -0.005}}, // a sloped segment
      {Wall::Kind::segment, {}, {}, {-0.01, 0.0}, {0.0, 0.0}}};  // a level one
  int checked = 0;
  for (const bool spatial : {false, true})
    for (std::size_t w = 0; w < walls.size(); ++w)
      for (int variant = 0; variant < 128; ++variant) {
        // Bits: 1 limit_force, 2 no tangential damping, 4 no shear update, 8 e = 1, 16 gaps in
        // the near list, 32 the wall's force per particle asked for, 64 failures.
        const ContactLaw law = variant_law(variant & 1, variant & 2, variant & 8, false);
        const bool update = !(variant & 4), outs = variant & 32;
        const Wall& wall = walls[w];
        const WallCase base = make_wall_case(wall, 203, spatial, variant & 16, variant & 64,
                                             900 + std::uint64_t(variant) + 128 * w);
        auto out_x = [&](WallCase& k) {
          return outs ? std::span<double>(k.ofx) : std::span<double>{};
        };
        auto out_z = [&](WallCase& k) {
          return outs ? std::span<double>(k.ofz) : std::span<double>{};
        };
        WallCase ref = base;
        const ContactStats rs = wall_forces(law, wall, ref.state(), ref.near, ref.shear(),
                                            ref.forces(), dt, update, out_x(ref), out_z(ref));
        INFO((spatial ? "quasi-2D" : "planar") << ", wall " << w << ", variant " << variant);
        REQUIRE(rs.contacts > ref.near.size() / 4);
        REQUIRE(rs.contacts < ref.near.size());
        REQUIRE((rs.max_overlap_ratio == INFINITY) == bool(variant & 64));
        auto check = [&](const char* name, auto pass) {
          WallCase k = base;
          const ContactStats st = pass(k);
          INFO(name);
          CHECK(k == ref);
          CHECK(st.contacts == rs.contacts);
          CHECK(std::memcmp(&st.max_overlap_ratio, &rs.max_overlap_ratio, 8) == 0);
          ++checked;
        };
        auto arch = [&](auto a, const char* name) {
          using Arch = decltype(a);
          check(name, [&](WallCase& k) {
            const std::size_t n = k.near.size(), full = n - n % (Arch::alignment() / 8);
            WallBatchArgs args = wall_args(wall, k.state(), k.near, k.shear(), k.forces(), dt,
                                           update, out_x(k), out_z(k));
            args.count = full;
            ContactStats st = WallKernel{}(Arch{}, law, args);
            merge(st, wall_forces(law, wall, k.state(), std::span(k.near).subspan(full), k.shear(),
                                  k.forces(), dt, update, out_x(k), out_z(k)));
            return st;
          });
        };
        arch(xsimd::sse2{}, "sse2");
        if (avail.avx2) arch(xsimd::avx2{}, "avx2");
        if (avail.avx512f) arch(xsimd::avx512f{}, "avx512f");
        check("dispatched", [&](WallCase& k) {
          return wall_forces_simd(law, wall, k.state(), k.near, k.shear(), k.forces(), dt, update,
                                  out_x(k), out_z(k));
        });
      }
  CHECK(checked >= 2 * 4 * 128 * 2);
}

TEST_CASE("SIMD integration equals the scalar kick and drift bit for bit", "[kernels][simd]") {
  const auto avail = xsimd::available_architectures();
  int checked = 0;
  for (const int pass : {0, 1, 2, 3})
    for (const std::size_t n : {203u, 64u, 5u}) {
      // one: every particle of one size (one_size()), told to the kernel.
      const bool spatial = pass & 1, one = pass & 2;
      std::mt19937_64 g(900 + n + spatial);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      // The 17 arrays of a state and its forces: x z vx vz w r m fx fz t (y vy wx wz fy tx tz).
      std::vector<std::vector<double>> base(17, std::vector<double>(n));
      for (std::size_t i = 0; i < n; ++i) {
        for (int q = 0; q < 17; ++q) base[q][i] = u(g);
        base[5][i] = 0.5e-3 * (1.0 + 0.2 * u(g)); // radius
        base[6][i] = sphere_mass(base[5][i], 2500.0);
        for (int q : {7, 8, 14}) base[q][i] *= 1e-4;  // forces, N
        for (int q : {9, 15, 16}) base[q][i] *= 1e-8; // torques, N m
      }
      if (one) one_size(base[5], base[6]);
      auto views = [&](std::vector<std::vector<double>>& a) {
        auto v = integration_views(a, spatial);
        if (one) v.first.common_radius = a[5][0], v.first.common_mass = a[6][0];
        return v;
      };
      const Vec2 gravity{0.0, -9.81};
      const double dt = 1e-5;
      for (const auto& mode : {std::pair{false, 1u}, std::pair{true, 1u}, std::pair{true, 2u}}) {
        const bool drift_too = mode.first;
        const unsigned kicks = mode.second; // 2: the last step's final kick and this one's first
        auto ref = base;
        auto [rs, rf] = views(ref);
        for (unsigned k = 0; k < kicks; ++k) kick(rs, rf, gravity, dt);
        if (drift_too) drift(rs, dt);
        auto check = [&](const char* name, auto run) {
          auto c = base;
          auto [s, f] = views(c);
          run(s, f);
          INFO(name << ", " << n << " particles, spatial " << spatial << ", drift " << drift_too
                    << ", kicks " << kicks << (one ? ", one size" : ""));
          for (int q = 0; q < 17; ++q)
            CHECK(std::memcmp(c[q].data(), ref[q].data(), n * sizeof(double)) == 0);
          ++checked;
        };
        auto arch = [&](auto a, const char* name) {
          using Arch = decltype(a);
          const std::size_t width = Arch::alignment() / sizeof(double);
          check(name, [&](const ParticleState& s, const ParticleForces& f) {
            const std::size_t full = n - n % width;
            IntegrateArgs args = integrate_args(s, f, gravity, dt, drift_too);
            args.count = full;
            args.kicks = kicks;
            IntegrateKernel{}(Arch{}, args);
            for (unsigned k = 0; k < kicks; ++k) // the tail, as integrate_simd
              kick(s.sub(full, n), f.sub(full, n), gravity, dt);
            if (drift_too) drift(s.sub(full, n), dt);
          });
        };
        arch(xsimd::sse2{}, "sse2");
        if (avail.avx2) arch(xsimd::avx2{}, "avx2");
        if (avail.avx512f) arch(xsimd::avx512f{}, "avx512f");
        check("dispatched", [&](const ParticleState& s, const ParticleForces& f) {
          integrate_simd(s, f, gravity, dt, drift_too, {}, kicks);
        });
      }
    }
  CHECK(checked >= 72);
}

TEST_CASE("SIMD integration scans the drifted state as scan_state does", "[kernels][simd]") {
  // After the drift the kernel reports a value that is not finite (NaN or an infinity, in any
  // array, in a full batch or in the scalar tail) and a particle farther than the limit from
  // its anchor (or at NaN), as scan_state() of the same state does.
  const auto avail = xsimd::available_architectures();
  int checked = 0;
  for (const bool spatial : {false, true}) {
    const std::size_t n = 37; // full batches and a tail on every width
    std::mt19937_64 g(77 + spatial);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<std::vector<double>> base(17, std::vector<double>(n));
    for (std::size_t i = 0; i < n; ++i) {
      for (int q = 0; q < 17; ++q) base[q][i] = 1e-3 * u(g);
      base[5][i] = 0.5e-3, base[6][i] = sphere_mass(0.5e-3, 2500.0);
    }
    // The anchors: the positions a drift will reach, give or take 1e-6 m.
    std::vector<double> ax(n), ay(n), az(n);
    for (std::size_t i = 0; i < n; ++i)
      ax[i] = base[0][i] + 1e-6 * u(g), ay[i] = base[10][i] + 1e-6 * u(g),
      az[i] = base[1][i] + 1e-6 * u(g);
    struct Spoil {
      int array;      // -1: none; else the array given a special value
      std::size_t at; // the particle
      double value;   // the value
      bool far;       // the anchor of particle `at` moved 1 mm away
    };
    const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
    std::vector<Spoil> spoils{{-1, 0, 0.0, false}, {-1, 3, 0.0, true},  {-1, 36, 0.0, true},
                              {0, 5, nan, false},  {1, 35, inf, false}, {2, 9, -inf, false},
                              {3, 17, nan, false}, {4, 0, inf, false},  {0, 33, 1e308, false}};
    if (spatial)
      for (int q : {10, 11, 12, 13}) spoils.push_back({q, std::size_t(q) + 20, nan, false});
    for (const Spoil& sp : spoils)
      for (const double limit : {4e-12, 1e-6}) { // (2 um)^2: most stay; (1 mm)^2: all stay
        auto c = base;
        if (sp.array >= 0) c[sp.array][sp.at] = sp.value;
        auto anchor_x = ax;
        if (sp.far) anchor_x[sp.at] += 1e-3;
        auto views = [&](std::vector<std::vector<double>>& a) {
          return integration_views(a, spatial);
        };
        const Anchors anchors{
            anchor_x, az, spatial ? std::span<const double>(ay) : std::span<const double>{}, limit};
        for (const bool with_anchors : {false, true}) {
          const Anchors at = with_anchors ? anchors : Anchors{};
          auto ref = c;
          auto [rs, rf] = views(ref);
          kick(rs, rf, {0.0, -9.81}, 1e-5);
          drift(rs, 1e-5);
          const StateScan want = scan_state(rs, at);
          auto check = [&](const char* name, StateScan got) {
            INFO(name << ", spatial " << spatial << ", array " << sp.array << " at " << sp.at
                      << ", far " << sp.far << ", limit " << limit << ", anchors " << with_anchors);
            CHECK(got.bad == want.bad);
            CHECK(got.moved == want.moved);
            ++checked;
          };
          auto arch = [&](auto a, const char* name) {
            using Arch = decltype(a);
            const std::size_t width = Arch::alignment() / sizeof(double);
            auto cc = c;
            auto [s, f] = views(cc);
            const std::size_t full = n - n % width;
            IntegrateArgs args = integrate_args(s, f, {0.0, -9.81}, 1e-5, true, at);
            args.count = full;
            StateScan got = IntegrateKernel{}(Arch{}, args);
            kick(s.sub(full, n), f.sub(full, n), {0.0, -9.81}, 1e-5);
            drift(s.sub(full, n), 1e-5);
            merge(got, scan_state(s.sub(full, n), at.sub(full, n)));
            check(name, got);
          };
          arch(xsimd::sse2{}, "sse2");
          if (avail.avx2) arch(xsimd::avx2{}, "avx2");
          if (avail.avx512f) arch(xsimd::avx512f{}, "avx512f");
          auto cc = c;
          auto [s, f] = views(cc);
          check("dispatched", integrate_simd(s, f, {0.0, -9.81}, 1e-5, true, at));
        }
      }
  }
  CHECK(checked >= 100);
}

TEST_CASE("quasi-2D: both faces in one pass equal the face walls one after the other",
          "[kernels][simd][quasi2d]") {
  // Spheres between the faces of a box 1.1 d deep: pressed into the front face or the back
  // one, apart from both, or (a few) with the centre behind a face; the reference is
  // wall_forces() of the front face and then of the back face over every particle.
  const auto avail = xsimd::available_architectures();
  int checked = 0;
  const double d = 1e-3, depth = 1.1e-3, dt = 1e-5;
  const Wall front = front_wall(depth), back = back_wall(depth);
  for (const std::size_t n : {203u, 64u, 5u})
    for (int pass = 0; pass < 16; ++pass) {
      const int variant = pass % 8;
      const bool one = pass >= 8; // every sphere of one size, told to the kernel
      Material mat;
      ContactLaw law = mix(mat, mat);
      law.limit_force = variant & 1;
      law.tangential_damping = !(variant & 2);
      const bool update = !(variant & 4);
      std::mt19937_64 g(500 + n + std::uint64_t(variant));
      std::uniform_real_distribution<double> u(0.0, 1.0);
      // 0..16: y vy vz vx wx w wz r m fx fy fz tx t tz (unused), then the shear of each face
      // (17..22) and each face's force output (23, 24).
      std::vector<std::vector<double>> base(25, std::vector<double>(n));
      for (std::size_t i = 0; i < n; ++i) {
        const double r = one ? 0.5 * d : 0.5 * d * (0.95 + 0.05 * u(g));
        const double pick = u(g);
        const double into = r * (0.002 * u(g));
        double y = (u(g) - 0.5) * (depth - 2 * r) * 0.9; // apart from both
        if (pick < 0.3) y = -0.5 * depth + r - into;     // pressed into the front face
        if (pick > 0.7) y = 0.5 * depth - r + into;      // pressed into the back face
        if (u(g) < 0.02) y = (pick < 0.5 ? -1.0 : 1.0) * (0.5 * depth + 0.1 * r); // behind
        base[0][i] = y;
        for (int q : {1, 2, 3}) base[q][i] = 2 * u(g) - 1;
        for (int q : {4, 5, 6}) base[q][i] = 1000 * (u(g) - 0.5);
        base[7][i] = r, base[8][i] = sphere_mass(r, 2500.0);
        for (int q = 9; q < 15; ++q) base[q][i] = 1e-4 * (u(g) - 0.5); // earlier forces
        for (int q = 17; q < 23; ++q) base[q][i] = u(g) < 0.3 ? 0.0 : 2e-5 * (u(g) - 0.5);
        base[23][i] = base[24][i] = 7.0; // stale
      }
      const bool outs = variant & 1;
      struct Views {
        ParticleState p;
        ParticleForces f;
        ShearView s0, s1;
        std::span<double> o0, o1;
      };
      auto views = [&](std::vector<std::vector<double>>& a) {
        // x and z are not read by a face; y is.
        ParticleState p{a[15], a[16], a[3], a[2], a[5], a[7], a[8], a[0], a[1], a[4], a[6]};
        if (one) p.common_radius = a[7][0], p.common_mass = a[8][0];
        ParticleForces f{a[9], a[11], a[13], a[10], a[12], a[14]};
        return Views{p,
                     f,
                     {a[17], a[19], a[18]},
                     {a[20], a[22], a[21]},
                     outs ? std::span<double>(a[23]) : std::span<double>{},
                     outs ? std::span<double>(a[24]) : std::span<double>{}};
      };
      auto ref = base;
      auto rv = views(ref);
      std::vector<std::uint32_t> all(n);
      for (std::size_t i = 0; i < n; ++i) all[i] = std::uint32_t(i);
      ContactStats rs = wall_forces(law, front, rv.p, all, rv.s0, rv.f, dt, update, rv.o0);
      merge(rs, wall_forces(law, back, rv.p, all, rv.s1, rv.f, dt, update, rv.o1));
      auto check = [&](const char* name, auto run) {
        auto c = base;
        auto v = views(c);
        const ContactStats st = run(v);
        INFO(name << ", " << n << " particles, variant " << variant << (one ? ", one size" : ""));
        for (int q = 0; q < 25; ++q)
          CHECK(std::memcmp(c[q].data(), ref[q].data(), n * sizeof(double)) == 0);
        CHECK(st.contacts == rs.contacts);
        CHECK(std::memcmp(&st.max_overlap_ratio, &rs.max_overlap_ratio, 8) == 0);
        ++checked;
      };
      auto arch = [&](auto a, const char* name) {
        using Arch = decltype(a);
        const std::size_t width = Arch::alignment() / sizeof(double);
        check(name, [&](Views& v) {
          const std::size_t full = n - n % width;
          FacesBatchArgs args =
              faces_args(front, back, v.p, v.s0, v.s1, v.f, dt, update, v.o0, v.o1);
          args.count = full;
          ContactStats st = FacesKernel{}(Arch{}, law, args);
          const std::span<const std::uint32_t> tail = std::span(all).subspan(full);
          merge(st, wall_forces(law, front, v.p, tail, v.s0, v.f, dt, update, v.o0));
          merge(st, wall_forces(law, back, v.p, tail, v.s1, v.f, dt, update, v.o1));
          return st;
        });
      };
      arch(xsimd::sse2{}, "sse2");
      if (avail.avx2) arch(xsimd::avx2{}, "avx2");
      if (avail.avx512f) arch(xsimd::avx512f{}, "avx512f");
      check("dispatched", [&](Views& v) {
        return faces_forces_simd(law, front, back, v.p, v.s0, v.s1, v.f, dt, update, v.o0, v.o1);
      });
      if (n > 100) REQUIRE(rs.contacts > n / 3);
    }
  CHECK(checked >= 3 * 16 * 2);
}
