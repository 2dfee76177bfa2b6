#pragma once
/// WaveletBank: the undecimated (a trous), causal, linear-phase Daubechies filter bank of
/// `mrpid` (and of `wavenet_pid`), which splits a signal into an approximation A_N and details
/// D_N..D1 whose sum is the signal delayed by (2M - 1)(2^N - 1) samples for dbM at level N.
/// Design and delay: controllers/mrpid/README.md.

#include <vector>

namespace lb {

/// One signal's filter bank: coefficients fixed by Configure, past samples cleared by Reset.
/// Push neither allocates nor throws.
class WaveletBank {
 public:
  static constexpr int kMaxOrder = 4;  ///< db1..db4 are tabulated.
  static constexpr int kMaxLevel = 8;  ///< Deepest decomposition level offered.

  /// Daubechies low-pass (scaling) filter h_0..h_(2M-1) of dbM, M = 1..4, normalised
  /// sum h = sqrt(2), sum h^2 = 1 (the values of GSL's gsl_wavelet_daubechies). Throws
  /// ConfigError for another order.
  static std::vector<double> DaubechiesLowPass(int order);
  /// Total delay d (samples) of the causal bank of dbM at level N: (2M - 1)(2^N - 1).
  static int BankDelay(int order, int level);
  /// Causal impulse responses of the bands of dbM at level N, order A_N, D_N, ..., D1, each
  /// of length 2 d + 1; they sum to the pure delay z^-d.
  static std::vector<std::vector<double>> BandTaps(int order, int level);

  /// Builds the bank of dbM (`order` M = 1..4) at `level` N = 1..8 and clears it. Throws
  /// ConfigError outside these ranges.
  void Configure(int order, int level);
  /// Past samples to zero (the bank starts from rest).
  void Reset();
  /// Feeds one sample e(k); returns the N + 1 bands at k, order A_N, D_N, ..., D1 (valid until
  /// the next Push).
  const std::vector<double>& Push(double e);

  int delay() const { return delay_; }  ///< Total delay d (samples).
  int bands() const { return bands_; }  ///< Number of bands N + 1.
  /// Band b (0 = A_N, 1 = D_N, ..., N = D1) at the last Push.
  double band(int b) const { return band_[b]; }
  const std::vector<double>& bands_now() const { return band_; }  ///< All bands at the last Push.

 private:
  int delay_ = 0, bands_ = 0, taps_ = 0;  ///< d, N + 1, 2 d + 1.
  std::vector<double> taps_flat_;         ///< bands_ x taps_, band-major, lag 0 first.
  std::vector<int> first_, last_;         ///< Nonzero lag range of each band.
  std::vector<double> history_;           ///< Past samples, stored twice (2 (2d + 1)).
  std::vector<double> band_;              ///< Bands at the last Push.
  int write_ = 0;                         ///< Ring position of the newest sample.
};

}  // namespace lb
