#include "pair_kernel_simd.hpp"

#include <algorithm>

#include "integrate.hpp"

namespace silo {

namespace {
using Archs = xsimd::arch_list<xsimd::avx512f, xsimd::avx2, xsimd::sse2>;

// The width of the instruction set the dispatcher picks.
struct Width {
  template <class Arch> std::size_t operator()(Arch) const {
    return Arch::alignment() / sizeof(double); // the register width (batch<> needs its flags)
  }
};
} // namespace

std::size_t simd_width() {
  static auto w = xsimd::dispatch<Archs>(Width{});
  return w();
}

void take_common_sizes(PairBatchArgs& a, double r, double m) {
  if (!(r > 0.0 && m > 0.0)) {
    a.common_radius = a.common_mass = a.common_r_star = a.common_m_star = 0.0;
    return;
  }
  a.common_radius = r, a.common_mass = m;
  a.common_r_star = r * r / (r + r), a.common_m_star = m * m / (m + m);
}

namespace {
// The state and the list for the kernel, on the pairs begin .. begin + pairs (a batch multiple);
// the caller adds where the results go.
PairBatchArgs pair_args(const ParticleState& p, PairListView list, std::size_t begin,
                        std::size_t pairs, double dt, bool update_shear) {
  PairBatchArgs a{};
  a.x = p.x.data(), a.z = p.z.data(), a.vx = p.vx.data(), a.vz = p.vz.data(), a.w = p.w.data();
  a.radius = p.radius.data(), a.mass = p.mass.data();
  a.i = list.i.data(), a.j = list.j.data(), a.sx = list.sx.data(), a.sz = list.sz.data();
  a.begin = begin, a.pairs = pairs, a.dt = dt, a.update_shear = update_shear;
  take_common_sizes(a, p.common_radius, p.common_mass);
  if (p.spatial()) {
    a.y = p.y.data(), a.vy = p.vy.data(), a.wx = p.wx.data(), a.wz = p.wz.data();
    a.sy = list.sy.data();
  }
  return a;
}
} // namespace

ContactStats pair_forces_simd(const ContactLaw& law, const ParticleState& p, PairListView list,
                              const ParticleForces& f, std::size_t begin, std::size_t end,
                              double dt, bool update_shear, Owned own, bool dense, double* rows) {
  static auto kernel = xsimd::dispatch<Archs>(PairKernel{});
  const std::size_t full = (end - begin) - (end - begin) % simd_width();
  PairBatchArgs args = pair_args(p, list, begin, full, dt, update_shear);
  args.fx = f.fx.data(), args.fz = f.fz.data(), args.t = f.t.data();
  if (p.spatial()) args.fy = f.fy.data(), args.tx = f.tx.data(), args.tz = f.tz.data();
  args.own_begin = own.begin, args.own_span = own.end - own.begin;
  args.dense = dense;
  if (rows) { // the owned particles' forces set: through the rows, or zeroed here first
    const std::size_t n = p.x.size();
    const std::size_t lo = std::min<std::size_t>(own.begin, n),
                      hi = std::min<std::size_t>(own.end, n);
    if (full && simd_width() == 8) { // (AVX-512's form)
      args.rows = rows, args.rows_begin = lo, args.rows_end = hi;
    } else {
      const ParticleForces part = f.sub(lo, std::max(lo, hi));
      for (auto* v : {&part.fx, &part.fz, &part.t, &part.fy, &part.tx, &part.tz})
        std::fill(v->begin(), v->end(), 0.0);
    }
  }
  ContactStats stats = full ? kernel(law, args) : ContactStats{};
  if (begin + full < end)
    merge(stats, pair_forces(law, p, list.subrange(begin + full, end), f, dt, update_shear, own));
  return stats;
}

std::size_t candidates_simd(const CandidateArgs& a) {
  static auto kernel = xsimd::dispatch<Archs>(CandidateKernel{});
  return kernel(a);
}

std::size_t owned_pairs_simd(const OwnedArgs& a) {
  static auto kernel = xsimd::dispatch<Archs>(OwnedKernel{});
  return kernel(a);
}

WallBatchArgs wall_args(const Wall& wall, const ParticleState& p,
                        std::span<const std::uint32_t> near, const ShearView& s,
                        const ParticleForces& f, double dt, bool update_shear,
                        std::span<double> out_fx, std::span<double> out_fz) {
  auto out = [](std::span<double> o) { return o.empty() ? nullptr : o.data(); };
  WallBatchArgs a{};
  a.x = p.x.data(), a.z = p.z.data(), a.vx = p.vx.data(), a.vz = p.vz.data();
  a.w = p.w.data(), a.radius = p.radius.data(), a.mass = p.mass.data();
  a.near = near.data(), a.count = near.size();
  a.sx = s.x.data(), a.sz = s.z.data();
  a.fx = f.fx.data(), a.fz = f.fz.data(), a.t = f.t.data();
  if (p.spatial()) {
    a.y = p.y.data(), a.vy = p.vy.data(), a.wx = p.wx.data(), a.wz = p.wz.data();
    a.sy = s.y.data(), a.fy = f.fy.data(), a.tx = f.tx.data(), a.tz = f.tz.data();
  }
  a.out_fx = out(out_fx), a.out_fz = out(out_fz);
  a.kind = wall.kind;
  a.px = wall.p.x, a.pz = wall.p.z, a.nx = wall.n.x, a.nz = wall.n.z;
  const Vec2 ab = wall.b - wall.a; // as wall_contact() computes them
  a.ax = wall.a.x, a.az = wall.a.z, a.abx = ab.x, a.abz = ab.z, a.ab2 = dot(ab, ab);
  a.face_y = wall.face_y, a.face_ny = wall.face_ny;
  a.dt = dt, a.update_shear = update_shear;
  return a;
}

ContactStats wall_forces_simd(const ContactLaw& law, const Wall& wall, const ParticleState& p,
                              std::span<const std::uint32_t> near, const ShearView& s,
                              const ParticleForces& f, double dt, bool update_shear,
                              std::span<double> out_fx, std::span<double> out_fz) {
  if (wall.kind == Wall::Kind::face && !p.spatial()) // (a face in the planar model: none has)
    return wall_forces(law, wall, p, near, s, f, dt, update_shear, out_fx, out_fz);
  static auto kernel = xsimd::dispatch<Archs>(WallKernel{});
  const std::size_t full = near.size() - near.size() % simd_width();
  ContactStats stats;
  if (full) {
    WallBatchArgs a = wall_args(wall, p, near, s, f, dt, update_shear, out_fx, out_fz);
    a.count = full;
    stats = kernel(law, a);
  }
  if (full < near.size())
    merge(stats,
          wall_forces(law, wall, p, near.subspan(full), s, f, dt, update_shear, out_fx, out_fz));
  return stats;
}

NearBatchArgs near_args(const Wall& wall, const ParticleState& p, double reach, std::uint32_t* near,
                        const ShearView& s, std::span<double> out_fx) {
  NearBatchArgs a{};
  a.x = p.x.data(), a.z = p.z.data(), a.radius = p.radius.data();
  a.y = p.spatial() ? p.y.data() : nullptr;
  a.count = p.x.size();
  a.near = near;
  a.sx = s.x.data(), a.sz = s.z.data(), a.sy = s.y.empty() ? nullptr : s.y.data();
  a.out_fx = out_fx.empty() ? nullptr : out_fx.data();
  a.kind = wall.kind;
  a.px = wall.p.x, a.pz = wall.p.z, a.nx = wall.n.x, a.nz = wall.n.z;
  const Vec2 ab = wall.b - wall.a; // as wall_near_list() computes them
  a.ax = wall.a.x, a.az = wall.a.z, a.abx = ab.x, a.abz = ab.z, a.ab2 = dot(ab, ab);
  a.x0 = std::min(wall.a.x, wall.b.x), a.x1 = std::max(wall.a.x, wall.b.x);
  a.z0 = std::min(wall.a.z, wall.b.z), a.z1 = std::max(wall.a.z, wall.b.z);
  a.face_y = wall.face_y, a.face_ny = wall.face_ny;
  a.reach = reach;
  return a;
}

void wall_near_list_simd(const Wall& wall, const ParticleState& p, double reach,
                         std::vector<std::uint32_t>& near, const ShearView& s,
                         std::span<double> out_fx) {
  static auto kernel = xsimd::dispatch<Archs>(NearKernel{});
  const std::size_t n = p.x.size(), w = simd_width(), full = n - n % w;
  near.resize(n + w); // room for a batch beyond the last index
  NearBatchArgs a = near_args(wall, p, reach, near.data(), s, out_fx);
  a.count = full;
  std::size_t m = full ? kernel(a) : 0;
  if (full < n) { // the last particles by the scalar list
    std::vector<std::uint32_t> rest;
    wall_near_list(wall, p.sub(full, n), reach, rest, s.sub(full, n),
                   out_fx.empty() ? out_fx : out_fx.subspan(full));
    for (const std::uint32_t i : rest) near[m++] = i + std::uint32_t(full);
  }
  near.resize(m);
}

FacesBatchArgs faces_args(const Wall& first, const Wall& second, const ParticleState& p,
                          const ShearView& s0, const ShearView& s1, const ParticleForces& f,
                          double dt, bool update_shear, std::span<double> out0,
                          std::span<double> out1) {
  auto out = [](std::span<double> o) { return o.empty() ? nullptr : o.data(); };
  FacesBatchArgs a{};
  a.y = p.y.data(), a.vx = p.vx.data(), a.vy = p.vy.data(), a.vz = p.vz.data();
  a.wx = p.wx.data(), a.w = p.w.data(), a.wz = p.wz.data();
  a.radius = p.radius.data(), a.mass = p.mass.data(), a.count = p.x.size();
  a.sx[0] = s0.x.data(), a.sy[0] = s0.y.data(), a.sz[0] = s0.z.data();
  a.sx[1] = s1.x.data(), a.sy[1] = s1.y.data(), a.sz[1] = s1.z.data();
  a.fx = f.fx.data(), a.fy = f.fy.data(), a.fz = f.fz.data();
  a.tx = f.tx.data(), a.t = f.t.data(), a.tz = f.tz.data();
  a.out_fx[0] = out(out0), a.out_fx[1] = out(out1);
  a.face_y[0] = first.face_y, a.face_y[1] = second.face_y;
  a.face_ny[0] = first.face_ny, a.face_ny[1] = second.face_ny;
  a.dt = dt, a.update_shear = update_shear;
  if (p.common_radius > 0.0 && p.common_mass > 0.0)
    a.common_radius = p.common_radius, a.common_mass = p.common_mass;
  return a;
}

ContactStats faces_forces_simd(const ContactLaw& law, const Wall& first, const Wall& second,
                               const ParticleState& p, const ShearView& s0, const ShearView& s1,
                               const ParticleForces& f, double dt, bool update_shear,
                               std::span<double> out0, std::span<double> out1) {
  static auto kernel = xsimd::dispatch<Archs>(FacesKernel{});
  const std::size_t n = p.x.size(), full = n - n % simd_width();
  FacesBatchArgs a = faces_args(first, second, p, s0, s1, f, dt, update_shear, out0, out1);
  a.count = full;
  ContactStats stats = full ? kernel(law, a) : ContactStats{};
  if (full == n) return stats;
  // The last particles: the two faces one after the other, by the scalar code.
  std::uint32_t tail[16];
  for (std::size_t i = full; i < n; ++i) tail[i - full] = std::uint32_t(i);
  const std::span<const std::uint32_t> near(tail, n - full);
  merge(stats, wall_forces(law, first, p, near, s0, f, dt, update_shear, out0));
  merge(stats, wall_forces(law, second, p, near, s1, f, dt, update_shear, out1));
  return stats;
}

IntegrateArgs integrate_args(const ParticleState& p, const ParticleForces& f, Vec2 gravity,
                             double dt, bool drift_too, const Anchors& anchors) {
  IntegrateArgs a{};
  a.x = p.x.data(), a.z = p.z.data(), a.vx = p.vx.data(), a.vz = p.vz.data(), a.w = p.w.data();
  a.radius = p.radius.data(), a.mass = p.mass.data();
  a.fx = f.fx.data(), a.fz = f.fz.data(), a.t = f.t.data();
  if (p.spatial()) {
    a.y = p.y.data(), a.vy = p.vy.data(), a.wx = p.wx.data(), a.wz = p.wz.data();
    a.fy = f.fy.data(), a.tx = f.tx.data(), a.tz = f.tz.data();
  }
  a.count = p.x.size(), a.gx = gravity.x, a.gz = gravity.z, a.dt = dt, a.drift = drift_too;
  if (!anchors.x.empty()) {
    a.x_ref = anchors.x.data(), a.z_ref = anchors.z.data(), a.limit = anchors.limit;
    if (p.spatial()) a.y_ref = anchors.y.data();
  }
  if (p.common_radius > 0.0 && p.common_mass > 0.0)
    a.common_radius = p.common_radius, a.common_mass = p.common_mass;
  return a;
}

StateScan integrate_simd(const ParticleState& p, const ParticleForces& f, Vec2 gravity, double dt,
                         bool drift_too, const Anchors& anchors, unsigned kicks) {
  static auto kernel = xsimd::dispatch<Archs>(IntegrateKernel{});
  const std::size_t n = p.x.size(), full = n - n % simd_width();
  IntegrateArgs a = integrate_args(p, f, gravity, dt, drift_too, anchors);
  a.count = full;
  a.kicks = kicks;
  StateScan out = full ? kernel(a) : StateScan{};
  if (full == n) return out;
  // The last particles by the scalar loops.
  for (unsigned k = 0; k < kicks; ++k) kick(p.sub(full, n), f.sub(full, n), gravity, dt);
  if (!drift_too) return out;
  drift(p.sub(full, n), dt);
  merge(out, scan_state(p.sub(full, n), anchors.sub(full, n)));
  return out;
}

bool dense_pairs(std::size_t contacts, std::size_t candidates, double from) {
  return double(contacts) >= from * double(candidates);
}

std::string simd_arch() {
  const auto a = xsimd::available_architectures();
  return a.avx512f ? "avx512f" : a.avx2 ? "avx2" : "sse2";
}

} // namespace silo
