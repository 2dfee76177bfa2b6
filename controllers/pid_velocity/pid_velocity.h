#pragma once
/// `pid_velocity`: decentralized incremental (velocity-form) PID of Lee (2008) eq. (4), with the
/// sign of the derivative term corrected (the paper prints +). Law and parameters:
/// controllers/pid_velocity/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"
#include "controllers/incremental.h"
#include "controllers/loops.h"

namespace lb {

/// Parameters of `pid_velocity`. Every numeric key is one value for every loop or an array
/// with one value per loop.
struct PidVelocityParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  std::vector<double> k{1.0};        ///< Gain K (command unit per measurement unit).
  std::vector<double> ti{0.0};       ///< Integral time T_I (s); 0 = no integral action.
  std::vector<double> td{0.0};       ///< Derivative time T_D (s); 0 = no derivative action.
  std::vector<double> u_min{-kInf};  ///< Lower output limit (command unit).
  std::vector<double> u_max{kInf};   ///< Upper output limit (command unit).
  std::vector<double> u0{0.0};       ///< Held command before the first sample, u(-1).
  std::vector<LoopChannels> loops;   ///< Explicit loops; empty = auto-pairing (loops.h).

  template <class A>
  void Serialize(A* a) {
    a->Visit("k", &k, "u/y", "gain K (command unit per measurement unit)");
    a->Visit("ti", &ti, "s", "integral time T_I; 0 = no integral action", NonNegative());
    a->Visit("td", &td, "s", "derivative time T_D (on the measurement only); 0 = none",
             NonNegative());
    a->Visit("u_min", &u_min, "u",
             "lower output limit (also the command channel's min); the "
             "held u(k-1) is the saturated value, so no other anti-windup is needed");
    a->Visit("u_max", &u_max, "u", "upper output limit (also the command channel's max)");
    a->Visit("u0", &u0, "u", "command u(-1) held before the first sample");
    a->Visit("loops", &loops, "-",
             "explicit loops {measurement, reference, command}; empty = "
             "one loop per command, paired by element");
  }
};

/// Incremental PID, for each loop with e = r - y and T_s the controller period:
///   u(k) = sat( u(k-1) + K{ (r(k)-r(k-1)) - (y(k)-y(k-1)) + (T_s/T_I) e(k)
///                           - (T_D/T_s)(y(k) - 2y(k-1) + y(k-2)) } ),
/// u(k-1) being the saturated command. At the first sample past r and y equal the current ones
/// and u(-1) = u0.
class PidVelocity : public Controller {
 public:
  explicit PidVelocity(PidVelocityParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

 private:
  PidVelocityParams params_;
  IncrementalLaw law_;  // k_r = K, k_e = K T_s/T_I, k_1 = K, k_2 = K T_D/T_s
};

}  // namespace lb
