#include "stats.hpp"

#include <algorithm>
#include <cmath>

namespace silo {

Estimate block_average(std::span<const double> s, std::size_t block) {
  Estimate e;
  e.samples = s.size();
  e.block = std::max<std::size_t>(1, block);
  e.blocks = s.size() / e.block;
  // Undefined, not zero: no mean without samples, no error from fewer than two blocks.
  e.mean = e.stderr_ = NAN;
  if (s.empty()) return e;
  double total = 0;
  for (double v : s) total += v;
  e.mean = total / double(s.size());
  if (e.blocks < 2) return e;
  std::vector<double> m(e.blocks, 0.0);
  for (std::size_t b = 0; b < e.blocks; ++b) {
    double sum = 0;
    for (std::size_t k = 0; k < e.block; ++k) sum += s[b * e.block + k];
    m[b] = sum / double(e.block);
  }
  double mb = 0, var = 0;
  for (double v : m) mb += v;
  mb /= double(e.blocks);
  for (double v : m) var += (v - mb) * (v - mb);
  var /= double(e.blocks - 1);
  e.stderr_ = std::sqrt(var / double(e.blocks));
  return e;
}

namespace {
// The Flyvbjerg-Petersen choice among block lengths 1, 2, 4, ... (at least 16 blocks).
template <class At> Estimate choose_level(std::size_t n, At at) {
  std::vector<Estimate> levels;
  for (std::size_t b = 1; n / b >= 16; b *= 2) levels.push_back(at(b));
  if (levels.empty()) return at(1);
  // The plateau: the first level whose estimate the next two levels confirm, each within the
  // larger level's own uncertainty (an error estimate from B blocks is uncertain by about
  // err / sqrt(2 (B - 1))); two confirmations keep a chance agreement of noisy levels from
  // ending the search early.
  auto u = [&](std::size_t k) {
    return levels[k].stderr_ / std::sqrt(2.0 * double(levels[k].blocks - 1));
  };
  for (std::size_t k = 1; k + 2 < levels.size(); ++k) {
    const double err = levels[k].stderr_;
    if (std::fabs(levels[k + 1].stderr_ - err) <= u(k + 1) &&
        std::fabs(levels[k + 2].stderr_ - err) <= u(k + 2))
      return levels[k];
  }
  return *std::max_element(levels.begin(), levels.end(),
                           [](auto& a, auto& b) { return a.stderr_ < b.stderr_; });
}
} // namespace

Estimate block_average(std::span<const double> s) {
  return choose_level(s.size(), [&](std::size_t b) { return block_average(s, b); });
}

Estimate block_ratio(std::span<const double> num, std::span<const double> den) {
  double sn = 0, sd = 0;
  for (double v : num) sn += v;
  for (double v : den) sd += v;
  const double R = sd > 0 ? sn / sd : NAN; // no events: no mean
  auto at = [&](std::size_t block) {
    Estimate e;
    e.mean = R;
    e.stderr_ = NAN; // unless two blocks of events give one
    e.samples = std::size_t(sd);
    e.block = block;
    e.blocks = num.size() / block;
    if (e.blocks < 2 || sd <= 0) return e;
    double ss = 0, dsum = 0;
    for (std::size_t b = 0; b < e.blocks; ++b) {
      double nb = 0, db = 0;
      for (std::size_t k = 0; k < block; ++k) nb += num[b * block + k], db += den[b * block + k];
      ss += (nb - R * db) * (nb - R * db);
      dsum += db;
    }
    const double dmean = dsum / double(e.blocks);
    e.stderr_ = dmean > 0 ? std::sqrt(ss / (double(e.blocks) * double(e.blocks - 1))) / dmean : NAN;
    return e;
  };
  return choose_level(num.size(), at);
}

Moments moments(std::span<const double> v) {
  Moments m;
  m.n = double(v.size());
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= m.n;
  double m2 = 0, m3 = 0, m4 = 0;
  for (double x : v) {
    const double d = x - m.mean, d2 = d * d;
    m2 += d2, m3 += d2 * d, m4 += d2 * d2;
  }
  m2 /= m.n, m3 /= m.n, m4 /= m.n;
  m.sd = std::sqrt(m2);
  if (m2 > 0) {
    m.skewness = m3 / (m2 * m.sd);
    m.kurtosis = m4 / (m2 * m2) - 3.0;
  }
  return m;
}

MomentErrors moment_errors(std::span<const double> v, std::size_t batches) {
  MomentErrors e;
  if (v.size() < 2 * batches || batches < 2) return e;
  e.batches = batches;
  const std::size_t len = v.size() / batches;
  std::vector<Moments> m;
  for (std::size_t b = 0; b < batches; ++b) m.push_back(moments(v.subspan(b * len, len)));
  auto err = [&](auto get) {
    double mean = 0, var = 0;
    for (auto& x : m) mean += get(x);
    mean /= double(batches);
    for (auto& x : m) var += (get(x) - mean) * (get(x) - mean);
    return std::sqrt(var / double(batches - 1) / double(batches));
  };
  e.skewness = err([](const Moments& x) { return x.skewness; });
  e.kurtosis = err([](const Moments& x) { return x.kurtosis; });
  e.sd = err([](const Moments& x) { return x.sd; });
  return e;
}

namespace {
Histogram finish(std::vector<double> edges, std::span<const double> v, bool log) {
  Histogram h;
  h.edges = std::move(edges);
  const std::size_t bins = h.edges.size() - 1;
  h.counts.assign(bins, 0.0);
  const double lo = h.edges.front(), hi = h.edges.back();
  for (double x : v) {
    ++h.total;
    if (!(x >= lo && x < hi)) {
      ++h.outside;
      continue;
    }
    std::size_t b;
    if (log)
      b = std::size_t(std::log(x / lo) / std::log(hi / lo) * double(bins));
    else
      b = std::size_t((x - lo) / (hi - lo) * double(bins));
    b = std::min(b, bins - 1);
    // Rounding at an edge: move to the bin whose edges hold x.
    while (b > 0 && x < h.edges[b]) --b;
    while (b + 1 < bins && x >= h.edges[b + 1]) ++b;
    h.counts[b] += 1;
  }
  h.density.resize(bins);
  for (std::size_t b = 0; b < bins; ++b)
    h.density[b] = h.total ? h.counts[b] / (double(h.total) * (h.edges[b + 1] - h.edges[b])) : 0.0;
  return h;
}
} // namespace

Histogram histogram(std::span<const double> v, double lo, double hi, std::size_t bins) {
  std::vector<double> e(bins + 1);
  for (std::size_t b = 0; b <= bins; ++b) e[b] = lo + (hi - lo) * double(b) / double(bins);
  return finish(std::move(e), v, false);
}

Histogram log_histogram(std::span<const double> v, double lo, double hi, std::size_t per_decade) {
  const std::size_t bins =
      std::max<std::size_t>(1, std::size_t(std::ceil(std::log10(hi / lo) * double(per_decade))));
  std::vector<double> e(bins + 1);
  for (std::size_t b = 0; b <= bins; ++b)
    e[b] = lo * std::pow(10.0, double(b) / double(per_decade));
  return finish(std::move(e), v, true);
}

} // namespace silo
