#pragma once
/// `mrpid`: decentralized multiresolution PID. The error of each loop is split
/// by an undecimated (a trous), causal, linear-phase Daubechies filter bank
/// into an approximation A_N and details D_N..D1, and u = sum_b K_b e_b
/// (positional) or its incremental form. Law, filter bank, delay and
/// parameters: controllers/mrpid/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"
#include "controllers/loops.h"
#include "controllers/mrpid/wavelet_bank.h"

namespace lb {

/// Parameters of `mrpid`.
struct MrpidParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  static constexpr int kMaxLevel = 8;

  std::string wavelet = "db2"; ///< Daubechies order: db1 (Haar) .. db4.
  int level = 3;               ///< Decomposition level N (>= 1): N + 1 bands.
  /// Band gains (command unit per measurement unit), order A_N, D_N, ..., D1:
  /// level + 1 values for every loop, or (level + 1) * loops values, loop after
  /// loop; empty = 1 for every band (u = e(k - delay), a delayed proportional
  /// action).
  std::vector<double> gains;
  std::string form = "positional";  ///< positional (eq. 20) | incremental.
  std::vector<double> u_min{-kInf}; ///< Lower output limit (command unit).
  std::vector<double> u_max{kInf};  ///< Upper output limit (command unit).
  std::vector<LoopChannels>
      loops; ///< Explicit loops; empty = auto-pairing (loops.h).

  template <class A> void Serialize(A *a) {
    a->VisitEnum(
        "wavelet", &wavelet, {"db1", "db2", "db3", "db4"},
        "Daubechies wavelet of the filter bank: dbM has 2M taps (db1 = Haar)");
    a->Visit("level", &level, "-",
             "decomposition level N: bands A_N, D_N, ..., D1 (integer 1 to 8)",
             Range(1, kMaxLevel));
    a->Visit("gains", &gains, "u/y",
             "band gains in the order A_N, D_N, ..., D1 (D1 the finest): level "
             "+ 1 values for "
             "every loop, or (level + 1) * loops values, loop after loop; [] = "
             "1 for every band; "
             "finite");
    a->VisitEnum("form", &form, {"positional", "incremental"},
                 "positional: u = sum K_b e_b; incremental: u_k = u_(k-1) + "
                 "sum K_b (e_b,k - "
                 "e_b,(k-1)) from the saturated u_(k-1)");
    a->Visit("u_min", &u_min, "u",
             "lower output limit (also the command channel's min)");
    a->Visit("u_max", &u_max, "u",
             "upper output limit (also the command channel's max)");
    a->Visit("loops", &loops, "-",
             "explicit loops {measurement, reference, command}; empty = "
             "one loop per command, paired by element");
  }
  /// Throws KeyError("gains") if a gain is not finite or the gain count is not
  /// a multiple of level + 1.
  void Validate() const;
};

/// Decentralized MRPID: for each loop, e = r - y is split into N + 1 components
/// whose sum is e(k - d), d = (2M - 1)(2^N - 1) for dbM; u = sat(sum_b K_b e_b)
/// (positional) or u_k = sat(u_(k-1) + sum_b K_b (e_b,k - e_b,(k-1)))
/// (incremental). Starts from rest (past errors zero).
class Mrpid : public Controller {
public:
  explicit Mrpid(MrpidParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup &setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd> &y,
            const Eigen::Ref<const Eigen::VectorXd> &r,
            Eigen::Ref<Eigen::VectorXd> u) override;

  /// The bank's tables (WaveletBank), kept here for callers of mrpid.
  static std::vector<double> DaubechiesLowPass(int order) {
    return WaveletBank::DaubechiesLowPass(order);
  }
  static int BankDelay(int order, int level) { return WaveletBank::BankDelay(order, level); }
  static std::vector<std::vector<double>> BandTaps(int order, int level) {
    return WaveletBank::BandTaps(order, level);
  }

  /// Total delay d of the configured bank (samples).
  int delay() const { return delay_; }
  /// Number of bands N + 1.
  int bands() const { return bands_; }
  /// Component `band` (0 = A_N, 1 = D_N, ..., N = D1) of loop `loop` at the
  /// last Step.
  double component(int loop, int band) const { return loops_[loop].bank.band(band); }

private:
  /// Coefficients (fixed at Configure) and state (cleared by Reset) of one
  /// loop.
  struct Loop {
    LoopIndex index;
    std::vector<double> gain; ///< K_b per band.
    double lo = 0, hi = 0;
    WaveletBank bank;         ///< The error's filter bank.
    double previous_sum = 0;  ///< sum_b K_b e_b at the last step (incremental form).
    double previous_u = 0;    ///< Saturated output at the last step (incremental form).
  };

  MrpidParams params_;
  bool incremental_ = false;
  int delay_ = 0, bands_ = 0; ///< d, N + 1.
  std::vector<Loop> loops_;
};

/// Throws KeyError("level") when the bank delay of dbM at `level`, (2M - 1)(2^N - 1) samples
/// of setup.period, is not shorter than setup.duration (when both are known); the message
/// gives the delay in samples and seconds, the run length and the deepest level allowed.
void CheckBankFitsRun(int order, int level, const ControllerSetup &setup,
                      const std::string &controller);

} // namespace lb
