#pragma once
// The simulated world: particles, walls, contact history, neighbour structure, and the step.
// Policy (what to run, when to record) lives in the caller; the arithmetic lives in kernels/.
#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "cell_grid.hpp"
#include "contact_kernels.hpp"
#include "contact_list.hpp"
#include "integrate.hpp"
#include "material.hpp"
#include "particles.hpp"
#include "spin_barrier.hpp"
#include "stability.hpp"

namespace silo {

struct WorldConfig {
  ContactLaw pair_law;
  ContactLaw wall_law;
  Vec2 gravity;                    // m/s^2
  double dt = 1e-5;                // s
  double skin = 0.0;               // m: candidate pairs are those within R_i + R_j + skin
  bool rebuild_every_step = false; // otherwise when a particle moved more than skin/2
  double max_overlap_ratio = 0.5;  // delta / R beyond this is a numerical failure
  bool simd = true;                // the SIMD pair kernel (bitwise equal to the scalar one)
  // The order the pairs run in (no bit depends on it: every particle sums its pairs in the
  // ascending order of its partners' stable ids in both): the list's own (stable-id keys),
  // or an order that follows memory (cell order), so that the gathers stay in cache where
  // the ids have lost their relation to the positions (a silo after re-insertion). automatic:
  // the memory order from memory_order_from particles, and in the quasi-2D model also once the
  // list has lasted memory_order_lasting steps (a bed, a clog: its gathers, twice the planar
  // ones, stay in the first-level cache; 0: not by lasting; the order's cost, at each build
  // of the shares, would not pay off in a flowing silo, which rebuilds every 20-40 steps).
  enum class PairOrder { automatic, list, memory };
  PairOrder pair_order = PairOrder::automatic;
  std::size_t memory_order_from = 32768;
  std::uint64_t memory_order_lasting = 200;
  // Where every particle has the same radius and mass, the SIMD kernels take them as constants
  // (ParticleState::common_radius; no bit depends on it).
  bool common_sizes = true;
  // The share of a list's candidates in contact from which the SIMD law runs in place on every
  // lane rather than on the contacts gathered first (dense_pairs(); the same bits either way).
  double dense_from = 0.8;
  // The SIMD pair pass sums into rows by particle (ForceRows; on AVX-512, where a lane adds
  // its sums with one vector operation instead of one scalar one per component) rather than
  // into the force arrays (the same bits either way).
  bool force_rows = true;
  // At a rebuild on several threads, each thread carries the shear of its own pairs over to
  // its share of the new list (World::carry_shares()) rather than through the list (the same
  // bits either way).
  bool carry_shares = true;
};

// The scene's names of the pair orders: "auto", "list", "memory" (false for any other name).
inline bool pair_order_named(std::string_view name, WorldConfig::PairOrder& out) {
  using O = WorldConfig::PairOrder;
  if (name == "auto") return out = O::automatic, true;
  if (name == "list") return out = O::list, true;
  if (name == "memory") return out = O::memory, true;
  return false;
}

// What went wrong in a step, if anything. The state is left as it was computed.
struct StepFailure {
  bool failed = false;
  std::string what;
};

class World {
public:
  World(Particles particles, std::vector<Wall> walls, const WorldConfig& config);

  // The start-up force evaluation at the initial positions, without shear update (LIGGGHTS'
  // run set-up). Call once before the first step of a new run.
  StepFailure setup_forces();

  // One kick-drift-kick step with a force evaluation at the new positions (steps() with a
  // between() that stops after it).
  StepFailure step();
  // Steps until between() returns false: a step, then between(), which may do whatever a
  // caller may do between two step()s, and so on. The same bits as that loop of step()s; on
  // several threads the ordinary steps (neither a rebuild nor a placement due) run in one
  // parallel region, between() on the calling thread while the others wait (and run its
  // parallel loops with it), instead of a region each (docs/speed.md). An exception from
  // between() leaves the region and goes on to the caller. Returns the failure of the step that
  // failed, if one did (between() is not called after it).
  StepFailure steps(const std::function<bool()>& between);

  // Adds a particle at rest in its history (no contacts yet). Returns its memory index.
  // Positions, velocities and spins are 3-vectors for both models: the planar model keeps
  // x, z of positions and velocities and the y spin (Particles::spatial says which).
  std::size_t add_particle(std::uint32_t id, Vec3 x, Vec3 v, Vec3 w, double radius, double mass);
  // Moves the particle at memory index i (a re-insertion or an arch removal): its pair and
  // wall histories are forgotten, and the candidate list is rebuilt before the next force
  // evaluation.
  void place(std::size_t i, Vec3 x, Vec3 v, Vec3 w);
  // Replaces the walls (opening the outlet); wall histories start afresh.
  void set_walls(std::vector<Wall> walls);
  // The x component of the per-particle force of the walls listed (the k-th of them in
  // wall_force_x(k)), from the last evaluation.
  void track_wall_forces(std::vector<std::size_t> walls);
  std::span<const double> wall_force_x(std::size_t k) const { return wfx_[k]; }
  std::size_t index_of(std::uint32_t id) const { return index_of_id_[id]; }

  // The complete dynamic state, for checkpoints and saved packings (binary, this build's
  // layout). load() replaces the state; the configuration must be the one saved with it.
  void save(std::FILE* f) const;
  void load(std::FILE* f);

  // Puts the particles in the order given (new[k] = old[order[k]]); every per-particle array,
  // including the wall histories, follows. Results do not depend on the order.
  void permute(std::span<const std::uint32_t> order);
  // Sorts the particles along the cell grid for locality.
  void sort_by_cells();

  // The state after the last step (its last kick made first where it is still owed).
  const Particles& particles() const {
    settle();
    return p_;
  }
  // The stable ids and heights (z) by memory index: a step's positions are complete even while
  // its last kick is owed, so these leave it owed (a reader of the whole state: particles()).
  std::span<const std::uint32_t> ids() const { return p_.id; }
  std::span<const double> heights() const { return p_.z; }
  const std::vector<Wall>& walls() const { return walls_; }
  const WorldConfig& config() const { return config_; }
  std::uint64_t step_count() const { return step_; }
  double time() const { return double(step_) * config_.dt; }
  std::uint64_t contacts() const { return contacts_; }
  double max_overlap_ratio() const { return max_overlap_; }
  // Whether the pairs run in memory order now (WorldConfig::pair_order; no bit depends on it).
  bool memory_order() const { return memory_order(built_step_); }
  bool memory_order(std::uint64_t built_step) const; // with the list built at that step
  const ContactList& pairs() const {
    sync_pairs();
    return pairs_;
  }
  // Forgets every tangential history (tests use it to show that the history matters).
  void clear_shear_history();

  double kinetic_energy() const; // translational + rotational, J
  // kinetic_energy() > limit (or NaN), decided by the particles in some alone where their
  // energy is enough (well above the limit: the full sum is never below it), without a sum
  // over every particle.
  bool kinetic_energy_above(double limit, std::span<const std::uint32_t> some) const;
  // The particles (memory indices, ascending) whose centre is below height z.
  void below(double z, std::vector<std::uint32_t>& out) const;
  // A height that below() is asked about after every step: each step then finds those
  // particles in its last parallel pass (NaN: none).
  void watch_below(double z) { watch_z_ = z; }
  // Kinetic, gravitational and elastic energy of the present state (the contacts as of the
  // last force evaluation, at the present positions).
  Energy energy() const;
  // The energy brought in from outside since the start (J): particles added, placed or
  // removed with their energy, walls replaced. What the energy balance subtracts.
  double external_work() const { return external_work_; }
  void set_max_overlap_ratio(double r) { config_.max_overlap_ratio = r; }
  // Rebuilds the candidate list before the next force evaluation (a saved packing reused
  // with another skin: its list was built for the old one).
  void force_rebuild() { force_rebuild_ = true; }
  // The highest centre (z) among the particles that overlap another particle or a wall; 0 if
  // none is above 0.
  double highest_touching() const;

private:
  void rebuild_neighbours();
  void sort_keys();                                    // band_keys_ into keys_, sorted
  void rebuild_wall_lists();                           // the particles within reach of each wall
  std::vector<std::vector<std::uint32_t>> wall_parts_; // per thread and wall
  std::span<double> tracked_force(std::size_t wall);   // wfx_ of a tracked wall, else empty
  // Its particles [b, e) (empty when the wall is not tracked).
  std::span<double> tracked_force(std::size_t wall, std::size_t b, std::size_t e);
  // Kick (kicks times, with the same forces) and drift the particles [b, e) (SIMD or scalar,
  // as config.simd).
  void advance(const ParticleState& s, const ParticleForces& f, std::size_t b, std::size_t e,
               bool drift_too, unsigned kicks = 1);
  // The step's last kick, where it is still owed (kick_owed_): a step ends with its forces,
  // and its last half-kick goes with the next step's first pass (one pass over the particles
  // fewer, and on several threads one barrier fewer), unless something reads or changes the
  // state before: every such member calls settle() first, which kicks every particle then.
  // The same additions in the same order either way, so the same bits.
  void settle() const;
  // Calls f(begin, end) on an even split of [0, n) over the threads (one range when n is
  // small): for loops whose every iteration is independent, so the split changes no bit.
  template <class F> void for_ranges(std::size_t n, F f) const {
    for_ranges_indexed(n, [&](std::size_t, std::size_t b, std::size_t e) { f(b, e); });
  }
  // The same, f(range, begin, end) with the range's index (below range_count()).
  template <class F> void for_ranges_indexed(std::size_t n, F f) const { split(n, n > chunk, f); }
  // The same where parallel, else f(0, 0, n). Inside steps()' between(), the team that waits
  // there runs it (Team); inside another parallel region, one range (a nested region would
  // run on one thread anyway, and libgomp takes 2.7 us to start one).
  template <class F> void split(std::size_t n, bool parallel, F f) const {
#ifdef _OPENMP
    if (parallel && team_ && !team_->busy && omp_get_thread_num() == 0) {
      team_->run([&](std::size_t t, std::size_t nt) { f(t, n * t / nt, n * (t + 1) / nt); });
      return;
    }
    if (parallel && !omp_in_parallel()) {
#pragma omp parallel
      {
        const std::size_t t = std::size_t(omp_get_thread_num()),
                          nt = std::size_t(omp_get_num_threads());
        f(t, n * t / nt, n * (t + 1) / nt);
      }
      return;
    }
#endif
    f(0, 0, n);
  }
  // The team of steps() while its calling thread runs between(): the other threads wait there
  // for the loops that between() splits, and run their ranges of them (run()), until
  // release().
  struct Team {
    SpinBarrier barrier;
    std::size_t threads = 1;
    bool busy = false; // a loop is running (a loop within it runs as one range)
    void (*call)(const void*, std::size_t, std::size_t) = nullptr; // null: released
    const void* job = nullptr;
    // The calling thread: g(t, threads) on every thread t of the team.
    template <class G> void run(const G& g) {
      busy = true;
      call = [](const void* o, std::size_t t, std::size_t nt) {
        (*static_cast<const G*>(o))(t, nt);
      };
      job = &g;
      barrier.wait(); // the others start
      std::exception_ptr error;
      try {
        g(0, threads);
      } catch (...) {
        error = std::current_exception();
      }
      barrier.wait(); // and are done
      busy = false;
      if (error) std::rethrow_exception(error);
    }
    void release() { // the calling thread: between() is over
      call = nullptr;
      barrier.wait();
    }
    void serve(std::size_t t) { // the others: run the loops until released
      for (;;) {
        barrier.wait();
        if (!call) return;
        call(job, t, threads);
        barrier.wait();
      }
    }
  };
  mutable Team* team_ = nullptr; // while steps()' between() runs
  static std::size_t range_count() {
#ifdef _OPENMP
    return std::size_t(omp_get_max_threads());
#else
    return 1;
#endif
  }
  void index_ids(); // index_of_id_ from p_.id
  // Kinetic + gravitational energy of particle i, and with only = i the elastic energy of its
  // contacts (everything else when only is SIZE_MAX).
  double particle_energy(std::size_t i) const;
  double particle_kinetic(std::size_t i) const;
  double particle_gravitational(std::size_t i) const; // -m g.x
  double elastic_energy(std::size_t only = SIZE_MAX) const;
  // The scan of the positions that a force evaluation begins with: a non-finite particle, and
  // one that moved half the skin since the list was built.
  struct Scan {
    std::atomic<bool> bad{false}, moved{false};
  };
  // A rebuild is due whatever the particles moved (asked for, or the lists do not fit).
  bool list_stale() const;
  // scan_state() of the particles [begin, end) against the anchors (none while the lists are
  // stale), recorded in out.
  void scan(std::size_t begin, std::size_t end, Scan& out);
  Anchors anchors() const;
  static void record(const StateScan& s, Scan& out);
  // step_end: the step's last evaluation (steps() only): the particles below the watched height
  // are listed in its pass, and the step's last kick is owed from there (settle()).
  StepFailure compute_forces(bool update_shear, const Scan* scanned = nullptr,
                             bool step_end = false);
  // A step's first pass: the last step's final kick where it is still owed, this step's kick
  // and the drift, and the scan of the new positions (drift_range(), on any split of the
  // particles).
  struct FirstPass {
    ParticleState s;
    ParticleForces f;
    Anchors at;
    unsigned kicks = 1;
  };
  FirstPass first_pass(); // (the owed kick goes with it: kick_owed_ is false after)
  void drift_range(const FirstPass& fp, std::size_t b, std::size_t e, Scan& scanned);
  // Whether a step on threads threads is ordinary, one parallel region from its first pass to
  // its forces: the shares stand, and neither a rebuild nor a placement's update is due.
  bool ordinary_step(std::size_t threads) const {
    return threads > 1 && shares_fit(threads) && placed_.empty() && !list_stale();
  }

  Particles p_;
  std::vector<Wall> walls_;
  WorldConfig config_;
  ContactList pairs_;
  CellGrid grid_;
  void build_grid();                          // grid_ from the positions, on the threads
  std::vector<CellGrid::Bounds> grid_bounds_; // build_grid()'s, by thread
  std::vector<std::uint32_t> grid_firsts_;
  std::vector<std::vector<double>> wsx_, wsz_, wsy_; // wall shear (wsy_: quasi-2D only)
  ShearView wall_shear(std::size_t w) {
    return {wsx_[w], wsz_[w], p_.spatial ? std::span<double>(wsy_[w]) : std::span<double>()};
  }
  std::vector<std::vector<std::uint32_t>> wall_near_; // per wall: particles within reach
  static constexpr std::size_t chunk = 1024;          // fixed: results do not depend on the threads
  // The pairs by owner, when threads share the force evaluation: share t owns the particles
  // [lo, hi) (memory order) and runs, in list order (or in memory order, order_), every pair
  // that has a particle of its own, with its own copy of the pair's shear, adding forces to its
  // own particles only. Each particle thus sums its pairs in list order, as on one thread, with
  // no sums after. A pair across two owners runs in both, from the same values to the same
  // values. In memory order one thread runs a single share of every pair.
  struct Share {
    std::uint32_t lo = 0, hi = 0;
    std::vector<std::uint32_t> i, j, at; // at: the pair's index in pairs_
    std::vector<double> sx, sz, sy;      // sy: quasi-2D only
    bool dense = false;                  // the SIMD law in place (dense_pairs() of the last pass)
    // The pairs of the list before the last rebuild, while carry_shares() takes their shear.
    std::vector<std::uint32_t> old_i, old_j;
    std::vector<double> old_sx, old_sz, old_sy;
    Owned owned() const { return {lo, hi}; }
    PairListView view() { return {i, j, sx, sz, sy}; }
  };
  std::vector<Share> shares_;
  // The SIMD pair pass's scratch (pair_forces_simd()); the scalar pass adds to zeroed forces.
  ForceRows rows_;
  bool uses_rows() const {
    return config_.simd && config_.force_rows;
  }
  bool dense_ = false;                // the one-thread pass's Share::dense
  bool shares_valid_ = false;         // built from pairs_ as it is now
  mutable bool shares_ahead_ = false; // their shear is newer than pairs_'
  mutable bool kick_owed_ = false;    // the last step's final half-kick not yet made (settle())
  std::vector<double> share_pace_;    // seconds per owned particle, by share (averaged)
  void build_shares(std::size_t threads);
  // The positions u of the pairs (pi[u], pj[u]) with a particle in own, ascending, into at;
  // their number.
  std::size_t owned_positions(std::span<const std::uint32_t> pi, std::span<const std::uint32_t> pj,
                              Owned own, std::vector<std::uint32_t>& at) const;
  bool shares_by_memory_ = false; // the shares were built in memory order
  // At a rebuild, where the shares stand for the list being replaced in the list's order (the
  // same number of threads, cut and memory indices): the new list's shares, each carrying the
  // shear of its own old pairs over, so that the list takes no shear from the shares first,
  // nor the shares from the list after (pairs_' shear is written by sync_pairs() when read).
  bool can_carry_shares() const;
  // The shares' ends for nt threads from their paces (build_shares()); a rebuild re-cuts the
  // shares where an end is off by more than recut_from of the particles.
  void paced_ends(std::size_t nt, std::vector<std::uint32_t>& ends) const;
  mutable std::vector<std::uint32_t> share_ends_;
  static constexpr double recut_from = 0.01;
  void carry_shares();
  // The memory order (memory_order() says whether the pairs run in it): every index of pairs_
  // once, each particle's pairs in the list's order (ascending partner id).
  // order_: indices into pairs_; order_i_, order_j_: their particles (first(), second()).
  std::vector<std::uint32_t> order_, order_i_, order_j_, order_next_, order_stack_;
  // Each particle's pairs (incidence_start_ by memory index): the pair's index, and its other
  // particle with the top bit set where that one is the pair's second.
  std::vector<std::uint32_t> incidence_, incidence_other_, incidence_start_;
  void order_pairs();
  bool shares_fit(std::size_t threads) const {
    return shares_valid_ && shares_.size() == threads;
  }
  // The force evaluation's parts: the threads it runs on; the statistics and watch lists set
  // up (returns whether the particles below the watched height are listed); one range's walls;
  // one range's particles below the watched height; the owners' pairs, walls and watch lists
  // (by every thread of a team); the statistics joined and checked.
  std::size_t pass_threads() const;
  bool begin_pass(std::size_t threads, bool step_end);
  void zero_forces(std::size_t b, std::size_t e); // of the particles [b, e)
  void range_walls(std::size_t t, std::size_t b, std::size_t e, bool update_shear);
  void range_watch(std::size_t t, std::size_t b, std::size_t e);
  void owned_forces(bool update_shear, bool watching);
  void share_forces(std::size_t t, bool update_shear, bool watching); // share t's part of it
  StepFailure end_pass(bool watching);
  // Particles placed since the list was built (stable ids): their pairs and wall lists are
  // updated before the next force evaluation instead of a full rebuild (update_placed()).
  std::vector<std::uint32_t> placed_;
  std::vector<std::uint8_t> placed_mark_; // by stable id
  std::vector<std::uint64_t> added_keys_; // update_placed()'s
  void update_placed();
  void sync_pairs() const; // pairs_' shear from the shares, where they are ahead
  std::vector<ContactStats> range_stats_;
  mutable std::vector<double> block_sums_;                      // kinetic_energy()
  mutable std::vector<std::vector<std::uint32_t>> range_lists_; // below()
  // Bumped by every step and every change of the positions: below()'s list from the last step
  // holds while it is unchanged.
  std::uint64_t version_ = 0, watched_version_ = ~std::uint64_t(0);
  double watch_z_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint32_t> watched_;
  std::vector<std::vector<std::uint64_t>> band_keys_;   // candidate keys per band of cell rows
  std::vector<std::uint32_t> sort_count_, sort_before_; // sort_keys()
  std::vector<std::uint64_t> sort_tmp_;                 // sort_keys()' first pass
  std::vector<std::size_t> tracked_;
  std::vector<std::vector<double>> wfx_;
  bool force_rebuild_ = false;
  std::vector<double> x_built_, z_built_, y_built_;
  std::vector<std::uint32_t> index_of_id_;
  std::vector<std::uint64_t> keys_;
  double max_radius_ = 0.0;
  // ParticleState's (0: the sizes differ, or no particle yet); add_particle() keeps them.
  double common_radius_ = 0.0, common_mass_ = 0.0;
  void measure_sizes();         // the three above, from p_
  ParticleState kernel_state(); // p_.state() with the common sizes
  std::uint64_t step_ = 0, contacts_ = 0;
  std::uint64_t built_step_ = 0; // step_ at the last rebuild of the pairs' list
  double max_overlap_ = 0.0;
  double external_work_ = 0.0;
};

} // namespace silo
