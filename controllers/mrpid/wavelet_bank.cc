#include "controllers/mrpid/wavelet_bank.h"

#include <fmt/format.h>

#include <algorithm>

#include "bench/core/error.h"

namespace lb {
namespace {

/// Half length (samples) of the level-j approximation's symmetric impulse
/// response for a low-pass of `length` taps: (length - 1)(2^j - 1).
int HalfLength(int length, int level) {
  return (length - 1) * ((1 << level) - 1);
}

/// Symmetric (zero-phase) impulse responses, index m + half for lag m in
/// [-half, half].
struct Symmetric {
  int half = 0;
  std::vector<double> c{1.0};
  double at(int m) const { return (m < -half || m > half) ? 0.0 : c[m + half]; }
};

} // namespace

std::vector<double> WaveletBank::DaubechiesLowPass(int order) {
  // Scaling filters of Daubechies, "Ten lectures on wavelets" (SIAM, 1992),
  // ch. 6, to double precision; the unit test checks them against GSL's
  // gsl_wavelet_daubechies (and gsl_wavelet_haar for db1).
  switch (order) {
  case 1:
    return {0.70710678118654752, 0.70710678118654752};
  case 2:
    return {0.48296291314453414, 0.83651630373780791, 0.22414386804201338,
            -0.12940952255126038};
  case 3:
    return {0.33267055295008262,  0.80689150931109258,  0.45987750211849157,
            -0.13501102001025459, -0.08544127388202666, 0.03522629188570954};
  case 4:
    return {0.23037781330889650,  0.71484657055291565,  0.63088076792985891,
            -0.02798376941685985, -0.18703481171909308, 0.03084138183556076,
            0.03288301166688520,  -0.01059740178506903};
  default:
    throw ConfigError(fmt::format("wavelet db{} is not "
                                  "tabulated; allowed: db1, db2, db3, db4",
                                  order));
  }
}

int WaveletBank::BankDelay(int order, int level) {
  return HalfLength(2 * order, level);
}

std::vector<std::vector<double>> WaveletBank::BandTaps(int order, int level) {
  const std::vector<double> h = DaubechiesLowPass(order);
  const int length = static_cast<int>(h.size());
  // Product filter P(z) = H(z) H(1/z) / 2: analysis by h, synthesis by the
  // time-reversed h (the undecimated reconstruction of one level); zero phase,
  // DC gain 1, half-band, and 1 - P(z) = G(z) G(1/z) / 2 with the high-pass g_n
  // = (-1)^n h_(L-1-n).
  Symmetric p;
  p.half = length - 1;
  p.c.assign(2 * p.half + 1, 0.0);
  for (int m = -p.half; m <= p.half; ++m) {
    double s = 0;
    for (int n = 0; n < length; ++n) {
      if (n + m >= 0 && n + m < length)
        s += h[n] * h[n + m];
    }
    p.c[m + p.half] = s / 2;
  }
  // A_0 = delta; A_j = A_(j-1) * P(z^(2^(j-1))) (a trous: the filter dilated by
  // holes); D_j = A_(j-1) - A_j.
  std::vector<Symmetric> approx(level + 1);
  for (int j = 1; j <= level; ++j) {
    const Symmetric &prev = approx[j - 1];
    const int step = 1 << (j - 1);
    Symmetric &a = approx[j];
    a.half = prev.half + p.half * step;
    a.c.assign(2 * a.half + 1, 0.0);
    for (int m = -prev.half; m <= prev.half; ++m) {
      for (int q = -p.half; q <= p.half; ++q) {
        a.c[m + q * step + a.half] += prev.at(m) * p.at(q);
      }
    }
  }
  const int delay = approx[level].half;
  std::vector<std::vector<double>> taps(
      level + 1, std::vector<double>(2 * delay + 1, 0.0));
  // Causal: lag n holds the zero-phase coefficient at m = n - delay.
  for (int n = 0; n <= 2 * delay; ++n) {
    const int m = n - delay;
    taps[0][n] = approx[level].at(m);
    for (int j = level; j >= 1; --j) {
      taps[level + 1 - j][n] = approx[j - 1].at(m) - approx[j].at(m);
    }
  }
  return taps;
}

void WaveletBank::Configure(int order, int level) {
  if (order < 1 || order > kMaxOrder) {
    throw ConfigError(fmt::format("wavelet db{} is not tabulated; allowed: db1, db2, db3, db4",
                                  order));
  }
  if (level < 1 || level > kMaxLevel) {
    throw ConfigError(
        fmt::format("level {} is outside the allowed range 1 to {}", level, kMaxLevel));
  }
  bands_ = level + 1;
  const std::vector<std::vector<double>> taps = BandTaps(order, level);
  delay_ = BankDelay(order, level);
  taps_ = 2 * delay_ + 1;
  taps_flat_.assign(static_cast<size_t>(bands_) * taps_, 0.0);
  first_.assign(bands_, 0);
  last_.assign(bands_, taps_ - 1);
  const int length = 2 * order;
  for (int b = 0; b < bands_; ++b) {
    for (int n = 0; n < taps_; ++n) taps_flat_[static_cast<size_t>(b) * taps_ + n] = taps[b][n];
    if (b > 0) {  // D_j is zero outside the support of A_j.
      const int half = HalfLength(length, level + 1 - b);
      first_[b] = delay_ - half;
      last_[b] = delay_ + half;
    }
  }
  history_.assign(2 * static_cast<size_t>(taps_), 0.0);
  band_.assign(bands_, 0.0);
  Reset();
}

void WaveletBank::Reset() {
  std::fill(history_.begin(), history_.end(), 0.0);
  std::fill(band_.begin(), band_.end(), 0.0);
  write_ = 0;
}

const std::vector<double>& WaveletBank::Push(double e) {
  write_ = write_ + 1 == taps_ ? 0 : write_ + 1;
  // Each sample is stored at write_ and write_ + taps_, so e(k - n) = newest[-n] for
  // n = 0 .. taps_ - 1 without wrapping.
  history_[write_] = e;
  history_[write_ + taps_] = e;
  const double* newest = history_.data() + write_ + taps_;
  for (int b = 0; b < bands_; ++b) {
    const double* tap = taps_flat_.data() + static_cast<size_t>(b) * taps_;
    double s = 0;
    for (int n = first_[b]; n <= last_[b]; ++n) s += tap[n] * newest[-n];
    band_[b] = s;
  }
  return band_;
}

}  // namespace lb
