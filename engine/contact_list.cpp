#include "contact_list.hpp"

#include <stdexcept>

#include "state_io.hpp"

namespace silo {

void ContactList::rebuild(const std::vector<std::uint64_t>& new_keys,
                          std::span<const std::uint32_t> index_of_id, bool spatial) {
  std::vector<double> sx(new_keys.size(), 0.0), sz(new_keys.size(), 0.0);
  std::vector<double> sy(spatial ? new_keys.size() : 0, 0.0);
  // Both key lists are sorted: one merge pass carries the history over.
  std::size_t a = 0;
  for (std::size_t b = 0; b < new_keys.size(); ++b) {
    while (a < key_.size() && key_[a] < new_keys[b]) ++a;
    if (a < key_.size() && key_[a] == new_keys[b]) {
      sx[b] = sx_[a], sz[b] = sz_[a];
      if (spatial) sy[b] = sy_[a];
    }
  }
  key_ = new_keys;
  sx_.swap(sx);
  sz_.swap(sz);
  sy_.swap(sy);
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
  for (std::size_t k = 0; k < key_.size(); ++k) {
    i_[k] = index_of_id[key_[k] >> 32];
    j_[k] = index_of_id[key_[k] & 0xffffffffu];
  }
}

} // namespace silo
