#include "contact_list.hpp"

#include <stdexcept>

namespace silo {

void ContactList::rebuild(const std::vector<std::uint64_t>& new_keys,
                          std::span<const std::uint32_t> index_of_id) {
  std::vector<double> sx(new_keys.size(), 0.0), sz(new_keys.size(), 0.0);
  // Both key lists are sorted: one merge pass carries the history over.
  std::size_t a = 0;
  for (std::size_t b = 0; b < new_keys.size(); ++b) {
    while (a < key_.size() && key_[a] < new_keys[b]) ++a;
    if (a < key_.size() && key_[a] == new_keys[b]) sx[b] = sx_[a], sz[b] = sz_[a];
  }
  key_ = new_keys;
  sx_.swap(sx);
  sz_.swap(sz);
  remap(index_of_id);
}

void ContactList::save(std::FILE* f) const {
  const std::uint64_t n = key_.size();
  std::fwrite(&n, sizeof n, 1, f);
  std::fwrite(key_.data(), sizeof(std::uint64_t), n, f);
  std::fwrite(sx_.data(), sizeof(double), n, f);
  std::fwrite(sz_.data(), sizeof(double), n, f);
}

void ContactList::load(std::FILE* f) {
  std::uint64_t n = 0;
  if (std::fread(&n, sizeof n, 1, f) != 1 || n > (std::uint64_t(1) << 36))
    throw std::runtime_error("the state file is truncated or corrupt");
  key_.resize(n), sx_.resize(n), sz_.resize(n);
  if (std::fread(key_.data(), sizeof(std::uint64_t), n, f) != n ||
      std::fread(sx_.data(), sizeof(double), n, f) != n ||
      std::fread(sz_.data(), sizeof(double), n, f) != n)
    throw std::runtime_error("the state file is truncated");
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
