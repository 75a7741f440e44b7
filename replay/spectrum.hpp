#pragma once
// Power spectral density by Welch's method (FFTW): Hann-windowed segments overlapping by half,
// each with its mean removed, one-sided, normalised so that the sum of psd * df over the
// frequencies equals the mean square of the windowed segments divided by the window's mean
// square (Parseval; for a stationary signal, its variance).
#include <cstddef>
#include <span>
#include <vector>

namespace silo {

struct Spectrum {
  std::vector<double> frequency; // Hz, k / (L dt) for k = 0 .. L/2
  std::vector<double> psd;       // (unit)^2 / Hz
  double df = 0.0;               // Hz: the resolution
  std::size_t segment = 0, segments = 0;
  double parseval = 0.0; // the windowed mean square that sum psd * df reproduces
};

// `segment` samples per segment (0: the largest that gives 8 half-overlapping segments).
Spectrum welch_psd(std::span<const double> x, double dt, std::size_t segment = 0);

// A peak standing out of the spectrum: the largest ratio of psd to the median of its
// neighbours within a factor 2 in frequency, and whether it exceeds the 3-sigma quantile of
// the Welch estimate's chi-square distribution after a Bonferroni correction over the bins.
struct Peak {
  bool found = false;
  double frequency = 0.0, ratio = 0.0, threshold = 0.0;
};
Peak characteristic_frequency(const Spectrum& s);

} // namespace silo
