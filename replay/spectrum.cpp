#include "spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fftw3.h>

namespace silo {

Spectrum welch_psd(std::span<const double> x, double dt, std::size_t segment) {
  Spectrum s;
  const std::size_t n = x.size();
  if (segment == 0) segment = 2 * n / 9; // 8 segments overlapping by half
  segment = std::min(segment, n);
  if (segment < 4) return s;
  const std::size_t hop = segment / 2;
  const std::size_t nseg = 1 + (n - segment) / hop;
  std::vector<double> w(segment);
  double w2 = 0;
  for (std::size_t k = 0; k < segment; ++k) {
    w[k] = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * double(k) / double(segment)); // periodic
    w2 += w[k] * w[k];
  }
  const std::size_t nf = segment / 2 + 1;
  std::vector<double> in(segment);
  fftw_complex* out = fftw_alloc_complex(nf);
  fftw_plan plan = fftw_plan_dft_r2c_1d(int(segment), in.data(), out, FFTW_ESTIMATE);
  s.psd.assign(nf, 0.0);
  for (std::size_t g = 0; g < nseg; ++g) {
    const auto seg = x.subspan(g * hop, segment);
    double mean = 0;
    for (double v : seg) mean += v;
    mean /= double(segment);
    double ms = 0;
    for (std::size_t k = 0; k < segment; ++k) {
      in[k] = (seg[k] - mean) * w[k];
      ms += in[k] * in[k];
    }
    s.parseval += ms / w2 / double(nseg);
    fftw_execute(plan);
    for (std::size_t k = 0; k < nf; ++k) {
      const double p = out[k][0] * out[k][0] + out[k][1] * out[k][1];
      // One-sided: every bin but DC and (even length) Nyquist carries its negative twin.
      const bool twin = k != 0 && !(segment % 2 == 0 && k == segment / 2);
      s.psd[k] += (twin ? 2.0 : 1.0) * p * dt / w2 / double(nseg);
    }
  }
  fftw_destroy_plan(plan);
  fftw_free(out);
  s.segment = segment, s.segments = nseg;
  s.df = 1.0 / (double(segment) * dt);
  s.frequency.resize(nf);
  for (std::size_t k = 0; k < nf; ++k) s.frequency[k] = double(k) * s.df;
  return s;
}

namespace {
// Quantile of chi-square with nu degrees of freedom (Wilson-Hilferty), at standard normal z.
double chi2_quantile(double nu, double z) {
  const double a = 2.0 / (9.0 * nu);
  const double c = 1.0 - a + z * std::sqrt(a);
  return nu * c * c * c;
}
// Standard normal quantile for an upper tail p (Acklam's rational approximation's tail part is
// enough here: p is small).
double normal_upper(double p) {
  const double t = std::sqrt(-2.0 * std::log(p));
  return t - (2.515517 + 0.802853 * t + 0.010328 * t * t) /
                 (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t);
}
} // namespace

Peak characteristic_frequency(const Spectrum& s) {
  Peak pk;
  const std::size_t nf = s.psd.size();
  if (nf < 8 || s.segments == 0) return pk;
  // Each Welch bin is about chi-square with 2 K degrees of freedom over 2 K (K segments; the
  // half overlap of Hann windows costs little), so a 3-sigma one-sided tail over the bins
  // tested gives the threshold on psd / background.
  const double nu = 2.0 * double(s.segments);
  const double tail = 0.00135 / double(nf);
  pk.threshold = chi2_quantile(nu, normal_upper(tail)) / nu;
  // The background at bin k: a straight line in log-log through the neighbours within a factor
  // 2 in frequency (k and its two adjacent bins left out), so a steep power-law spectrum is
  // not mistaken for a peak; exp(mean log) of a chi-square/nu variable lies about 1/nu below
  // its mean, which the factor exp(1/nu) puts back.
  for (std::size_t k = 2; k + 1 < nf; ++k) {
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t j = std::max<std::size_t>(1, k / 2); j < std::min(nf, 2 * k + 1); ++j) {
      if ((j + 1 >= k && j <= k + 1) || s.psd[j] <= 0) continue;
      const double lx = std::log(s.frequency[j]), ly = std::log(s.psd[j]);
      n += 1, sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
    }
    if (n < 4) continue;
    const double den = n * sxx - sx * sx;
    const double slope = den > 0 ? (n * sxy - sx * sy) / den : 0.0;
    const double icpt = (sy - slope * sx) / n;
    const double bg = std::exp(icpt + slope * std::log(s.frequency[k]) + 1.0 / nu);
    const double r = s.psd[k] / bg;
    if (r > pk.ratio) pk.ratio = r, pk.frequency = s.frequency[k];
  }
  pk.found = pk.ratio > pk.threshold;
  return pk;
}

} // namespace silo
