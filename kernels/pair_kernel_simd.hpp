#pragma once
// pair_forces() over SIMD batches of candidate pairs: the contact law runs on whole batches
// (kernels/simd.hpp), lane by lane the same IEEE operations as the scalar code, and the lanes
// add their forces in list order, so the forces are bitwise those of pair_forces() (test:
// tests/kernels/test_simd.cpp). Dispatched at run time to the
// best of AVX-512, AVX2 and SSE2 that the machine has; each is compiled in its own file with
// its own target flags (kernels/simd_*.cpp).
#include <cstdint>
#include <string>

#include <xsimd/xsimd.hpp>

#include "cell_grid.hpp"
#include "contact_kernels.hpp"
#include "integrate.hpp"

namespace silo {

// Raw pointers only: the per-instruction-set files must not instantiate any inline function
// that other files instantiate too (std::span's, say), or the linker could keep an AVX-512
// copy for code that runs where AVX-512 is absent.
struct PairBatchArgs {
  const double *x, *z, *vx, *vz, *w, *radius, *mass;
  const std::uint32_t *i, *j; // the pairs begin .. begin + pairs
  double *sx, *sz;            // their shear (same offsets)
  std::size_t begin, pairs;   // pairs: a multiple of the batch width
  double dt;
  bool update_shear;
  // The quasi-2D model (all null when planar): y, vy, the x and z spins, the y shear.
  const double *y = nullptr, *vy = nullptr, *wx = nullptr, *wz = nullptr;
  double* sy = nullptr;
  // The forces and torques each pair's forces are added to, in list order, as pair_forces()
  // adds them.
  double *fx = nullptr, *fz = nullptr, *t = nullptr;
  double *fy = nullptr, *tx = nullptr, *tz = nullptr; // quasi-2D
  // Null, or (AVX-512) the sums gathered by particle in rows (ForceRows): in the quasi-2D model
  // eight doubles, one 64-byte line, fx fz t fy tx tz and two zeros; in the planar model four,
  // fx fz t and a zero. A lane then adds its sums with one vector load, addition and store per
  // particle instead of six (three) scalar ones, the same additions in the same order. The rows
  // are zero on entry; at the end the kernel writes those of the particles rows_begin ..
  // rows_end into fx .. tz (which it sets: zero plus the sums) and zeroes them again.
  double* rows = nullptr;
  std::size_t rows_begin = 0, rows_end = 0;
  // The owned particles (Owned's begin, and end - begin), as pair_forces()' own.
  std::uint32_t own_begin = 0, own_span = UINT32_MAX;
  // How the law runs (the same bits either way): on every lane of each batch that has a
  // contact, in place (dense: best when nearly every candidate is a contact, as in a bed at
  // rest), or on the contacts only, gathered first (best when many candidates are apart).
  bool dense = false;
  // ParticleState::common_radius and common_mass (0: none), with the effective radius and mass
  // of two such particles (R R / (R + R), as the law computes them lane by lane: the same bits).
  double common_radius = 0.0, common_mass = 0.0, common_r_star = 0.0, common_m_star = 0.0;
};

// Sets a's common sizes from a ParticleState's (radius and mass both > 0; else none).
void take_common_sizes(PairBatchArgs& a, double radius, double mass);

// One wall against the particles near it, in batches: wall_forces() lane by lane, bit for bit
// (WallKernel). Any kind: a plane or a segment (in the quasi-2D model a plane along y or a
// strip), or a face of the quasi-2D model. Quasi-2D when vy is set (then y, wx, wz, sy, fy, tx
// and tz too).
struct WallBatchArgs {
  const double *x, *z, *vx, *vz, *w, *radius, *mass;
  const double *y = nullptr, *vy = nullptr, *wx = nullptr, *wz = nullptr;
  const std::uint32_t* near; // the particles near .. near + count (count: batch multiple)
  std::size_t count;
  double *sx, *sz, *sy = nullptr; // the wall's shear, by particle
  double *fx, *fz, *t;            // forces and torques, added to
  double *fy = nullptr, *tx = nullptr, *tz = nullptr;
  double *out_fx = nullptr, *out_fz = nullptr; // null, or this wall's force per particle
  Wall::Kind kind;
  double px, pz, nx, nz;        // a plane: a point on it and its unit normal
  double ax, az, abx, abz, ab2; // a segment: its end a, b - a and |b - a|^2
  double face_y, face_ny;       // a face
  double dt;
  bool update_shear;
};

// The arguments for a wall against the particles of p listed in near (count: all of them; a
// kernel call needs a batch multiple).
WallBatchArgs wall_args(const Wall& wall, const ParticleState& p,
                        std::span<const std::uint32_t> near, const ShearView& s,
                        const ParticleForces& f, double dt, bool update_shear,
                        std::span<double> out_fx = {}, std::span<double> out_fz = {});

// wall_near_list() in batches, the same list, shear and tracked force (NearKernel): the
// particles 0 .. count (a batch multiple) against one wall; the indices within reach are
// written at near (which has room for a batch beyond count), their number returned.
struct NearBatchArgs {
  const double *x, *z, *radius;
  const double* y = nullptr; // a face's only
  std::size_t count;
  std::uint32_t* near;
  double *sx, *sz, *sy = nullptr; // the wall's shear, by particle (sy: quasi-2D)
  double* out_fx = nullptr;       // null, or this wall's force per particle
  Wall::Kind kind;
  double px, pz, nx, nz;        // a plane
  double ax, az, abx, abz, ab2; // a segment, as wall_args()
  double x0, x1, z0, z1;        // its box
  double face_y, face_ny;       // a face
  double reach;
};

struct NearKernel {
  template <class Arch> std::size_t operator()(Arch, const NearBatchArgs& a) const;
};

// The arguments for a wall against every particle of p (count: all of them; a kernel call
// needs a batch multiple), the indices written at near.
NearBatchArgs near_args(const Wall& wall, const ParticleState& p, double reach, std::uint32_t* near,
                        const ShearView& s, std::span<double> out_fx = {});

// wall_near_list() on the best instruction set: the same list, shear and tracked force.
void wall_near_list_simd(const Wall& wall, const ParticleState& p, double reach,
                         std::vector<std::uint32_t>& near, const ShearView& s,
                         std::span<double> out_fx = {});

// The quasi-2D model's two faces (the front then the back wall, consecutive in the walls'
// order) against the particles 0 .. count (a batch multiple) in one pass. A sphere touches
// one face at most (the box is at least as deep as the largest sphere), so the law runs once
// per particle, where the face kernel ran it once per face. Bit for bit the face kernel of the
// first face and then of the second over every particle (a particle outside a face's near
// list, which cannot reach it before the next rebuild, has zero shear and force from it:
// what this pass writes); a batch with a centre on or behind a face takes that path itself.
struct FacesBatchArgs {
  const double *y, *vx, *vy, *vz, *wx, *w, *wz, *radius, *mass;
  std::size_t count;
  double *sx[2], *sy[2], *sz[2];      // each face's shear, by particle
  double *fx, *fy, *fz, *tx, *t, *tz; // forces and torques, added to
  double* out_fx[2];                  // null, or a face's force per particle (x, as
                                      // wall_forces()' out_fx)
  double face_y[2], face_ny[2];
  double dt;
  bool update_shear;
  double common_radius = 0.0, common_mass = 0.0; // ParticleState's (0: none)
};

// The arguments for both faces over every particle of p (count: all of them; a kernel call
// needs a batch multiple).
FacesBatchArgs faces_args(const Wall& first, const Wall& second, const ParticleState& p,
                          const ShearView& s0, const ShearView& s1, const ParticleForces& f,
                          double dt, bool update_shear, std::span<double> out0 = {},
                          std::span<double> out1 = {});

struct FacesKernel {
  template <class Arch>
  ContactStats operator()(Arch, const ContactLaw& law, const FacesBatchArgs& a) const;
};

// kick() and (when drift) drift() on the particles 0 .. count (a batch multiple), lane by lane
// the same IEEE operations as the scalar loops, bit for bit; with drift, scan_state() of the
// new state in the same pass (without drift the scan is empty).
struct IntegrateArgs {
  double *x, *z, *vx, *vz, *w;
  const double *radius, *mass;
  const double *fx, *fz, *t;
  double *y = nullptr, *vy = nullptr, *wx = nullptr, *wz = nullptr; // quasi-2D only
  const double *fy = nullptr, *tx = nullptr, *tz = nullptr;
  std::size_t count;
  double gx, gz, dt;
  unsigned kicks = 1; // half-step kicks with the same forces, one after the other (1 or 2)
  bool drift;         // after the kicks
  // With drift: scan_state() of the new state (x_ref null: no anchors).
  const double *x_ref = nullptr, *z_ref = nullptr, *y_ref = nullptr;
  double limit = 0.0;
  double common_radius = 0.0, common_mass = 0.0; // ParticleState's (0: none)
};

// The arguments for all of p and f (count: every particle; a kernel call needs a batch
// multiple).
IntegrateArgs integrate_args(const ParticleState& p, const ParticleForces& f, Vec2 gravity,
                             double dt, bool drift, const Anchors& anchors = {});

struct IntegrateKernel {
  template <class Arch> StateScan operator()(Arch, const IntegrateArgs& a) const;
};

struct WallKernel {
  template <class Arch>
  ContactStats operator()(Arch, const ContactLaw& law, const WallBatchArgs& a) const;
};

struct CandidateKernel {
  template <class Arch> std::size_t operator()(Arch, const CandidateArgs& a) const;
};

// The pairs of a list with a particle of a range (a thread's share of them): the positions u
// below count where pi[u] or pj[u] lies in [own_begin, own_begin + own_span), in ascending
// order, written at out (room for count and 16 more); their number.
struct OwnedArgs {
  const std::uint32_t *pi, *pj;
  std::size_t count;
  std::uint32_t own_begin, own_span;
  std::uint32_t* out;
};
struct OwnedKernel {
  template <class Arch> std::size_t operator()(Arch, const OwnedArgs& a) const;
};

struct PairKernel {
  template <class Arch>
  ContactStats operator()(Arch, const ContactLaw& law, const PairBatchArgs& a) const;
};

extern template ContactStats PairKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                    const ContactLaw&,
                                                                    const PairBatchArgs&) const;
extern template ContactStats PairKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                                 const PairBatchArgs&) const;
extern template ContactStats PairKernel::operator()<xsimd::sse2>(xsimd::sse2, const ContactLaw&,
                                                                 const PairBatchArgs&) const;

extern template StateScan IntegrateKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                      const IntegrateArgs&) const;
extern template StateScan IntegrateKernel::operator()<xsimd::avx2>(xsimd::avx2,
                                                                   const IntegrateArgs&) const;
extern template StateScan IntegrateKernel::operator()<xsimd::sse2>(xsimd::sse2,
                                                                   const IntegrateArgs&) const;

extern template ContactStats FacesKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                     const ContactLaw&,
                                                                     const FacesBatchArgs&) const;
extern template ContactStats FacesKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                                  const FacesBatchArgs&) const;
extern template ContactStats FacesKernel::operator()<xsimd::sse2>(xsimd::sse2, const ContactLaw&,
                                                                  const FacesBatchArgs&) const;

extern template ContactStats WallKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                    const ContactLaw&,
                                                                    const WallBatchArgs&) const;
extern template ContactStats WallKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                                 const WallBatchArgs&) const;
extern template ContactStats WallKernel::operator()<xsimd::sse2>(xsimd::sse2, const ContactLaw&,
                                                                 const WallBatchArgs&) const;

extern template std::size_t NearKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                   const NearBatchArgs&) const;
extern template std::size_t NearKernel::operator()<xsimd::avx2>(xsimd::avx2,
                                                                const NearBatchArgs&) const;
extern template std::size_t NearKernel::operator()<xsimd::sse2>(xsimd::sse2,
                                                                const NearBatchArgs&) const;

extern template std::size_t CandidateKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                        const CandidateArgs&) const;
extern template std::size_t CandidateKernel::operator()<xsimd::avx2>(xsimd::avx2,
                                                                     const CandidateArgs&) const;
extern template std::size_t CandidateKernel::operator()<xsimd::sse2>(xsimd::sse2,
                                                                     const CandidateArgs&) const;

extern template std::size_t OwnedKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                    const OwnedArgs&) const;
extern template std::size_t OwnedKernel::operator()<xsimd::avx2>(xsimd::avx2,
                                                                 const OwnedArgs&) const;
extern template std::size_t OwnedKernel::operator()<xsimd::sse2>(xsimd::sse2,
                                                                 const OwnedArgs&) const;

// OwnedKernel on the best instruction set.
std::size_t owned_pairs_simd(const OwnedArgs& a);

// CellGrid::candidate_pairs()' search on the best instruction set: the keys written at a.out in
// the scalar search's order; their number.
std::size_t candidates_simd(const CandidateArgs& a);

// wall_forces() on the best instruction set, for every kind of wall (the last particles that do
// not fill a batch by the scalar code; a face in the planar model, which has none, all of them).
ContactStats wall_forces_simd(const ContactLaw& law, const Wall& wall, const ParticleState& p,
                              std::span<const std::uint32_t> near, const ShearView& s,
                              const ParticleForces& f, double dt, bool update_shear,
                              std::span<double> out_fx = {}, std::span<double> out_fz = {});

// wall_forces() of the quasi-2D model's front face (first, s0, out0) and then its back face
// (second, s1, out1) over every particle of p, in one pass on the best instruction set (the
// last particles that do not fill a batch by the scalar code).
ContactStats faces_forces_simd(const ContactLaw& law, const Wall& first, const Wall& second,
                               const ParticleState& p, const ShearView& s0, const ShearView& s1,
                               const ParticleForces& f, double dt, bool update_shear,
                               std::span<double> out0 = {}, std::span<double> out1 = {});

// kick() (kicks times: 2 is the last step's final half-kick and this one's first, both with
// the same forces) then (when drift) drift() and scan_state() on the best instruction set (the
// last particles that do not fill a batch by the scalar loops). Without drift the scan is
// empty.
StateScan integrate_simd(const ParticleState& p, const ParticleForces& f, Vec2 gravity, double dt,
                         bool drift, const Anchors& anchors = {}, unsigned kicks = 1);

// The batch width of each instruction set, in doubles.
std::size_t simd_width();

// pair_forces() on the pairs [begin, end) on the best instruction set: the forces added to f
// in list order (to the owned particles only), bit for bit. dense: PairBatchArgs::dense (the
// same bits, at another speed; dense_pairs() says which is faster).
//
// rows: null (the forces are added to), or a scratch of zeros with the model's rows
// (ForceRows::take(n, ForceRows::width(spatial))), which it leaves zero: then the owned
// particles' forces are set rather than added to, zero plus their pairs' sums (the caller need
// not zero them), through the scratch where the instruction set has a rows form (AVX-512:
// PairBatchArgs::rows).
ContactStats pair_forces_simd(const ContactLaw& law, const ParticleState& p, PairListView list,
                              const ParticleForces& f, std::size_t begin, std::size_t end,
                              double dt, bool update_shear, Owned own = {}, bool dense = false,
                              double* rows = nullptr);

// Whether the law is faster in place on every lane (PairBatchArgs::dense) for a list with that
// many contacts among its candidates (from the last pass): from 80 % of them in contact. (On
// this project's AVX-512 machine, docs/speed.md: in place 12-15 % faster on a lattice bed,
// every candidate a contact; the same speed on the settled bed of the LIGGGHTS comparison, 79 %;
// the contacts only 10-20 % faster in the silo's discharge, 58 %.) Defined out of line, as
// everything here: the per-instruction-set files include this header.
bool dense_pairs(std::size_t contacts, std::size_t candidates, double from);

// The instruction set pair_forces_simd() uses on this machine: "avx512f", "avx2" or "sse2".
std::string simd_arch();

} // namespace silo
