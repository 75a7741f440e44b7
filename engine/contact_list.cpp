#include "contact_list.hpp"

#include <algorithm>
#include <stdexcept>

#include "state_io.hpp"

namespace silo {

void ContactList::rebuild(std::vector<std::uint64_t>& new_keys,
                          std::span<const std::uint32_t> index_of_id, bool spatial,
                          bool keep_shear) {
  const std::size_t n = new_keys.size(), blocks = (n + block - 1) / block;
  if (!keep_shear) {
    key_.swap(new_keys);
    sx_.resize(n), sz_.resize(n), sy_.resize(spatial ? n : 0);
    remap(index_of_id);
    return;
  }
  new_sx_.resize(n), new_sz_.resize(n), new_sy_.resize(spatial ? n : 0);
  // Both key lists are sorted: a merge carries the history over, by blocks of the new list in
  // parallel (each block's merge starts where its first key is, or would be, in the old list).
#pragma omp parallel for schedule(static) if (blocks > 1)
  for (std::size_t c = 0; c < blocks; ++c) {
    const std::size_t b0 = c * block, b1 = std::min(n, b0 + block);
    std::size_t a =
        std::size_t(std::lower_bound(key_.begin(), key_.end(), new_keys[b0]) - key_.begin());
    for (std::size_t b = b0; b < b1; ++b) {
      while (a < key_.size() && key_[a] < new_keys[b]) ++a;
      const bool kept = a < key_.size() && key_[a] == new_keys[b];
      new_sx_[b] = kept ? sx_[a] : 0.0, new_sz_[b] = kept ? sz_[a] : 0.0;
      if (spatial) new_sy_[b] = kept ? sy_[a] : 0.0;
    }
  }
  key_.swap(new_keys);
  sx_.swap(new_sx_);
  sz_.swap(new_sz_);
  sy_.swap(new_sy_);
  remap(index_of_id);
}

void ContactList::save(std::FILE* f) const {
  put_vec(f, key_);
  put_vec(f, sx_);
  put_vec(f, sz_);
  put_vec(f, sy_);
}

void ContactList::load(std::FILE* f) {
  get_vec(f, key_);
  get_vec(f, sx_);
  get_vec(f, sz_);
  get_vec(f, sy_);
  if (sx_.size() != key_.size() || sz_.size() != key_.size() ||
      (!sy_.empty() && sy_.size() != key_.size()))
    throw std::runtime_error("the state file is corrupt (contact list)");
}

void ContactList::remap(std::span<const std::uint32_t> index_of_id) {
  i_.resize(key_.size());
  j_.resize(key_.size());
#pragma omp parallel for schedule(static) if (key_.size() > block)
  for (std::size_t k = 0; k < key_.size(); ++k) {
    i_[k] = index_of_id[key_[k] >> 32];
    j_[k] = index_of_id[key_[k] & 0xffffffffu];
  }
}

} // namespace silo
