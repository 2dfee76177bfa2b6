#pragma once
/// `tdc`: decentralized discrete time-delay control, Lee (2008) eq. (7) (an I-PD law), MIMO as
/// eq. (19) with B̂ = diag(b̂_i) and the sign of the delayed acceleration as in eq. (6) (eq. 19
/// prints +). Law, parameters and the corrections: controllers/tdc/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"
#include "controllers/incremental.h"
#include "controllers/loops.h"

namespace lb {

/// Parameters of `tdc`. Every numeric key is one value for every loop or an array with one
/// value per loop.
struct TdcParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  std::vector<double> wn{10.0};      ///< Reference-model natural frequency ω_n (rad/s).
  std::vector<double> zeta{1.0};     ///< Reference-model damping ratio ζ (-).
  std::vector<double> bhat{1.0};     ///< Input-gain estimate b̂ (y unit/s² per u unit).
  double bhat_scale = 1.0;           ///< Multiplies every b̂ (sweeps over b̂ = c·b_max).
  std::vector<double> u_min{-kInf};  ///< Lower output limit (command unit).
  std::vector<double> u_max{kInf};   ///< Upper output limit (command unit).
  std::vector<double> u0{0.0};       ///< Held command before the first sample, u(-1).
  std::vector<LoopChannels> loops;   ///< Explicit loops; empty = auto-pairing (loops.h).

  template <class A>
  void Serialize(A* a) {
    a->Visit("wn", &wn, "rad/s", "reference-model natural frequency: K_p = wn^2", Positive());
    a->Visit("zeta", &zeta, "-", "reference-model damping ratio: K_v = 2 zeta wn", Positive());
    a->Visit("bhat", &bhat, "y/(s^2*u)",
             "estimate b̂ of the input gain b in y'' = ... + b u; "
             "PID gain K = 2 zeta wn/(bhat T_s)",
             Positive());
    a->Visit("bhat_scale", &bhat_scale, "-",
             "multiplier c on every bhat: the loop uses c*bhat (sweep b-hat as a multiple of a "
             "plant bound)",
             Positive());
    a->Visit("u_min", &u_min, "u",
             "lower output limit (also the command channel's min); the "
             "held u(k-1) is the saturated value");
    a->Visit("u_max", &u_max, "u", "upper output limit (also the command channel's max)");
    a->Visit("u0", &u0, "u", "command u(-1) held before the first sample");
    a->Visit("loops", &loops, "-",
             "explicit loops {measurement, reference, command}; empty = "
             "one loop per command, paired by element");
  }
};

/// Standard-form PID gains (Lee (2008) Table 1, corrected: controllers/tdc/README.md).
struct TdcPidGains {
  double k = 0;   ///< Gain K (command unit per measurement unit).
  double ti = 0;  ///< Integral time T_I (s).
  double td = 0;  ///< Derivative time T_D (s).
};

/// PID gains equivalent to TDC with ω_n (rad/s), ζ, b̂ and L = T_s = `ts` (s), eqs. (8)-(11):
/// K = 2ζω_n/(b̂ T_s), T_I = 2ζ/ω_n, T_D = 1/(2ζω_n). With these, `pid_velocity` and `tdc`
/// give identical commands while r is constant.
TdcPidGains TdcToPid(double wn, double zeta, double bhat, double ts);

/// Discrete TDC, for each loop with e = r - y, K_p = ω_n², K_v = 2ζω_n, L = T_s the period:
///   u(k) = sat( u(k-1) + (1/b̂){ K_p e(k) - K_v (y(k)-y(k-1))/T_s
///                               - (y(k) - 2y(k-1) + y(k-2))/T_s² } ),
/// u(k-1) being the saturated command. At the first sample past y equal the current one and
/// u(-1) = u0.
class Tdc : public Controller {
 public:
  explicit Tdc(TdcParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

 private:
  TdcParams params_;
  IncrementalLaw law_;  // k_r = 0 (I-PD), k_e = K_p/b̂, k_1 = K_v/(b̂T_s), k_2 = 1/(b̂T_s²)
};

}  // namespace lb
