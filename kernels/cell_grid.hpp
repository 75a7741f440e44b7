#pragma once
// A uniform cell grid over the particles' bounding box, built by a counting sort, and the
// candidate-pair search over it. Cells are at least as large as the interaction range, so a
// particle's partners lie in its own cell or the eight around it.
#include <cstdint>
#include <span>
#include <vector>

namespace silo {

// The search of a band of cell rows as the SIMD kernel takes it (CandidateKernel,
// kernels/pair_kernel_simd.hpp): the grid's arrays in cell order, each readable a batch (8
// values) past its end.
struct CandidateArgs {
  const double *xs, *zs, *rs;
  const std::uint32_t* ids;
  const std::uint32_t* shells; // five per cell with particles (first, last, own_end, up_begin,
  std::size_t cells;           // up_end: candidate_pairs()' runs), for this many cells
  double skin;
  std::uint64_t* out; // room for every key the runs can hold, and a batch beyond
};

class CellGrid {
public:
  // Bins the particles (memory indices) into cells of side >= cell_size, and keeps their
  // positions, radii and stable ids in cell order for the candidate search. The grid never
  // has more than max_cells cells: a spread-out (for example exploding) system gets larger
  // cells.
  void build(std::span<const double> x, std::span<const double> z, std::span<const double> radius,
             std::span<const std::uint32_t> id, double cell_size,
             std::size_t max_cells = std::size_t(1) << 22);

  // The same grid built in parts (threads each take some; build() is the one-part form): the
  // particles split into parts, ranges [b, e) in ascending order; frame() from the bounds of
  // them all (bounds() of each range, merged), then count() of every part, then offsets() of
  // every range of cells (the first slot of each range: the particles in the cells before,
  // count_cells()), then place() of every part. Each step's calls may run at once (on other
  // threads), each step after the one before has ended.
  struct Bounds {
    double xmin = 0.0, xmax = 0.0, zmin = 0.0, zmax = 0.0;
    bool empty = true;
    void merge(const Bounds& o);
  };
  static Bounds bounds(std::span<const double> x, std::span<const double> z, std::size_t b,
                       std::size_t e);
  void frame(const Bounds& all, std::size_t n, double cell_size, std::size_t parts,
             std::size_t max_cells = std::size_t(1) << 22);
  void count(std::size_t part, std::span<const double> x, std::span<const double> z, std::size_t b,
             std::size_t e);
  std::size_t cells() const { return start_.size() - 1; }
  std::uint32_t count_cells(std::size_t c0, std::size_t c1) const;
  void offsets(std::size_t c0, std::size_t c1, std::uint32_t first);
  void place(std::size_t part, std::span<const double> x, std::span<const double> z,
             std::span<const double> radius, std::span<const std::uint32_t> id, std::size_t b,
             std::size_t e);

  // Appends the pairs of the particles binned by build() whose centre distance is below
  // R_i + R_j + skin, each as the key (lo << 32) | hi of their stable ids lo < hi. The keys
  // come unsorted.
  void candidate_pairs(double skin, std::vector<std::uint64_t>& keys) const;
  // The same for the cells of rows [row_begin, row_end) only (threads split the rows).
  void candidate_pairs(double skin, std::vector<std::uint64_t>& keys, std::int64_t row_begin,
                       std::int64_t row_end) const;
  // The same keys in the same order by the SIMD search, on the best instruction set
  // (candidate_pairs_simd(), kernels/pair_kernel_simd.hpp).
  void candidate_pairs_simd(double skin, std::vector<std::uint64_t>& keys, std::int64_t row_begin,
                            std::int64_t row_end) const;
  // The SIMD search's arguments for rows [row_begin, row_end) (out unset): shells receives the
  // runs of their cells, room the most keys they can hold.
  CandidateArgs candidate_args(double skin, std::int64_t row_begin, std::int64_t row_end,
                               std::vector<std::uint32_t>& shells, std::size_t& room) const;
  std::int64_t rows() const { return nz_; }

  // Memory indices in cell order (within a cell, in memory order): a permutation that puts
  // spatial neighbours near each other in memory.
  std::span<const std::uint32_t> cell_order() const { return order_; }

private:
  static constexpr std::size_t pad = 8; // CandidateArgs' batch beyond the ends
  struct Shell;
  Shell shell(std::int64_t cx, std::int64_t cz) const;
  double x0_ = 0.0, z0_ = 0.0, inv_cell_ = 1.0;
  std::int64_t nx_ = 1, nz_ = 1;
  std::vector<std::uint32_t> start_; // nx*nz + 1 offsets into order_
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> cell_of_;
  std::size_t parts_ = 1;
  std::vector<std::uint32_t> counts_; // by part and cell (part-major); offsets(): first slots
  std::vector<double> xs_, zs_, rs_;  // in cell order (order_), and pad zeros
  std::vector<std::uint32_t> ids_;
};

// Whether two particles at offset (dx, dz) with radii ri, rj are a candidate pair: within
// R_i + R_j + skin (the cell search's test, and the placed particles' list update's).
inline bool candidate(double dx, double dz, double ri, double rj, double skin) {
  const double cut = ri + rj + skin;
  return dx * dx + dz * dz < cut * cut;
}

inline std::uint64_t pair_key(std::uint32_t id_a, std::uint32_t id_b) {
  return id_a < id_b ? (std::uint64_t(id_a) << 32) | id_b : (std::uint64_t(id_b) << 32) | id_a;
}

} // namespace silo
