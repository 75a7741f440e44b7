#pragma once
// Statistics of correlated time series: block averaging (Flyvbjerg and Petersen), moments with
// batch-means errors, histograms on linear and logarithmic bins.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace silo {

// A mean with its standard error from blocks of `block` consecutive samples (1: the samples
// were uncorrelated at the resolution of the series). Undefined is NaN, not zero: the mean of
// no samples (or no events), the error from fewer than two blocks (JSON null, CSV nan).
struct Estimate {
  double mean = 0.0, stderr_ = 0.0;
  std::size_t samples = 0, block = 1, blocks = 0;
};

// The mean of the series with the Flyvbjerg-Petersen error: the block length doubles (keeping
// at least 16 blocks) until the error estimate stops growing (the next two levels confirm it
// within their own uncertainty); without such a plateau, the largest estimate seen.
Estimate block_average(std::span<const double> series);

// The mean and its error over blocks of a given length (the last partial block dropped).
Estimate block_average(std::span<const double> series, std::size_t block);

// A ratio of sums, sum(num) / sum(den) (a mean over events counted per frame: den the count,
// num the sum of the values), with the linearised error from blocks of frames,
// sqrt(sum_b (num_b - R den_b)^2 / (B (B - 1))) / mean_b(den_b), the block length chosen as
// in block_average.
Estimate block_ratio(std::span<const double> num, std::span<const double> den);

// Standardised moments of a sample: mean, standard deviation, skewness, excess kurtosis.
struct Moments {
  double n = 0, mean = 0, sd = 0, skewness = 0, kurtosis = 0;
};
Moments moments(std::span<const double> v);

// Standard errors of skewness and excess kurtosis from `batches` contiguous batches of the
// sample (time order), so correlations within a batch do not hide in the error.
struct MomentErrors {
  double skewness = 0, kurtosis = 0, sd = 0;
  std::size_t batches = 0;
};
MomentErrors moment_errors(std::span<const double> v, std::size_t batches = 20);

// A histogram normalised as a probability density over [lo, hi) in `bins` equal bins (values
// outside are counted in `outside` and excluded from the normalisation's bins but included in
// the total, so the density integrates to the fraction inside).
struct Histogram {
  std::vector<double> edges, density, counts;
  std::uint64_t total = 0, outside = 0;
};
Histogram histogram(std::span<const double> v, double lo, double hi, std::size_t bins);
// The same on logarithmic bins from lo to hi (lo > 0), `per_decade` bins per decade.
Histogram log_histogram(std::span<const double> v, double lo, double hi, std::size_t per_decade);

} // namespace silo
