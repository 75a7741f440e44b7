#pragma once
// Candidate pairs with their tangential history, sorted by the stable-id key (lo << 32 | hi).
// The shear of a pair lives with its key, not with memory positions, so it survives every
// rebuild of the candidate list and every reordering of the particles.
#include <cstdint>
#include <cstdio>
#include <span>
#include <vector>

#include "particle_view.hpp"

namespace silo {

class ContactList {
public:
  // Replaces the candidates by new_keys (sorted, unique), keeping the shear of every key that
  // is in both lists; index_of_id maps a stable id to its memory index. Takes the keys over
  // (new_keys is left with the old ones: no copy). spatial: the quasi-2D model, whose shear has
  // a y component too. keep_shear = false: the shear is left to the caller, who writes every
  // pair's before anything reads it (World's threads carry it over themselves).
  void rebuild(std::vector<std::uint64_t>& new_keys, std::span<const std::uint32_t> index_of_id,
               bool spatial = false, bool keep_shear = true);

  // Updates the memory indices after the particles were permuted.
  void remap(std::span<const std::uint32_t> index_of_id);

  PairListView view() { return {i_, j_, sx_, sz_, sy_}; }
  void save(std::FILE* f) const;
  void load(std::FILE* f); // call remap() afterwards
  std::size_t size() const { return key_.size(); }
  std::span<const std::uint64_t> keys() const { return key_; }
  std::span<const std::uint32_t> first() const { return i_; } // memory indices
  std::span<const std::uint32_t> second() const { return j_; }

private:
  std::vector<std::uint64_t> key_;
  std::vector<std::uint32_t> i_, j_;
  std::vector<double> sx_, sz_, sy_;             // sy_: quasi-2D only (empty when planar)
  std::vector<double> new_sx_, new_sz_, new_sy_; // rebuild()'s
  static constexpr std::size_t block = 4096;     // rebuild()'s and remap()'s parallel blocks
};

} // namespace silo
