#pragma once
// Binary read and write of vectors for checkpoints and packings (this build's layout; the
// files are for resuming on the same build, not for archiving).
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace silo {

template <class T> void put_vec(std::FILE* f, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  std::fwrite(&n, sizeof n, 1, f);
  if (n) std::fwrite(v.data(), sizeof(T), v.size(), f); // (an empty vector's data() may be null)
}

template <class T> void get_vec(std::FILE* f, std::vector<T>& v) {
  std::uint64_t n = 0;
  if (std::fread(&n, sizeof n, 1, f) != 1 || n > (std::uint64_t(1) << 36))
    throw std::runtime_error("the state file is truncated or corrupt");
  v.resize(n);
  if (n && std::fread(v.data(), sizeof(T), n, f) != n)
    throw std::runtime_error("the state file is truncated");
}

} // namespace silo
