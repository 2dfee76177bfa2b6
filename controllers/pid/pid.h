#pragma once
/// `pid`: decentralized PID in standard (ISA) form with set-point weights, a filtered
/// derivative, output limits and anti-windup; one independent SISO loop per channel pair.
/// Law, discretisation and parameters: controllers/pid/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"
#include "controllers/loops.h"

namespace lb {

/// Parameters of `pid`. Every numeric key is one value for every loop or an array with one
/// value per loop. Gains are either the standard form (k, ti, td) or the parallel form
/// (kp, ki, kd); giving any key of one form excludes the other.
struct PidParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  std::vector<double> k{1.0};   ///< Standard form gain K (command unit per measurement unit).
  std::vector<double> ti{0.0};  ///< Integral time T_i (s); 0 = no integral action.
  std::vector<double> td{0.0};  ///< Derivative time T_d (s); 0 = no derivative action.
  std::vector<double> kp;       ///< Parallel proportional gain k_p = K; empty = not given.
  std::vector<double> ki;       ///< Parallel integral gain k_i = K/T_i (1/s); empty = not given.
  std::vector<double> kd;       ///< Parallel derivative gain k_d = K T_d (s); empty = not given.
  std::vector<double> b{1.0};   ///< Set-point weight on the proportional term (-).
  std::vector<double> c{0.0};   ///< Set-point weight on the derivative term (-).
  std::vector<double> n{10.0};  ///< Derivative filter: time constant T_d/N (-).
  std::vector<double> u_min{-kInf};              ///< Lower output limit (command unit).
  std::vector<double> u_max{kInf};               ///< Upper output limit (command unit).
  std::string anti_windup = "back_calculation";  ///< back_calculation | clamping | none.
  std::vector<double> tt{0.0};  ///< Tracking time T_t (s); 0 = sqrt(T_i T_d), or T_i if T_d = 0.
  std::vector<LoopChannels> loops;  ///< Explicit loops; empty = auto-pairing (loops.h).
  /// Feedforward measurement per loop, added to the loop's output before saturation
  /// (command unit, e.g. y/joint1/gravity_torque in N*m); "" = none; empty = none anywhere.
  std::vector<std::string> feedforward;

  /// True if the parallel form (kp, ki, kd) is used.
  bool Parallel() const { return !kp.empty() || !ki.empty() || !kd.empty(); }

  template <class A>
  void Serialize(A* a) {
    constexpr bool kReading = std::is_same_v<A, TomlReader>;
    constexpr bool kWriting = std::is_same_v<A, TomlWriter>;
    bool parallel_given = false;
    if constexpr (kReading) parallel_given = CheckOneForm(*a);
    // The writer writes the gains of the form in use only, so the effective table reads back
    // as the same form; reader and describer see both.
    const bool parallel = Parallel();
    if (!kWriting || !parallel) {
      a->Visit("k", &k, "u/y",
               "standard form: proportional gain K (command unit per "
               "measurement unit)");
      a->Visit("ti", &ti, "s", "standard form: integral time T_i; 0 = no integral action",
               NonNegative());
      a->Visit("td", &td, "s", "standard form: derivative time T_d; 0 = no derivative action",
               NonNegative());
    }
    if (!kWriting || parallel) {
      a->Visit("kp", &kp, "u/y",
               "parallel form: proportional gain k_p (= K); giving any of "
               "kp, ki, kd selects the parallel form, missing ones are 0, and then k, ti, td "
               "must not be given");
      a->Visit("ki", &ki, "u/(y*s)", "parallel form: integral gain k_i (= K/T_i)");
      a->Visit("kd", &kd, "u*s/y",
               "parallel form: derivative gain k_d (= K*T_d); needs "
               "kp != 0 (filter time constant k_d/(k_p N))");
    }
    if constexpr (kReading) {
      if (parallel_given) {
        for (auto [key, v] : {std::pair{"kp", &kp}, std::pair{"ki", &ki}, std::pair{"kd", &kd}}) {
          if (!a->Has(key)) *v = {0.0};
        }
      }
    }
    a->Visit("b", &b, "-",
             "set-point weight of the proportional term: K(b r - y); b = 0 is "
             "I-PD (no proportional kick)");
    a->Visit("c", &c, "-",
             "set-point weight of the derivative term: T_d d(c r - y)/dt; c = 0: "
             "no derivative kick");
    a->Visit("n", &n, "-",
             "derivative filter: first-order low pass with time constant T_d/N; inf = no "
             "filter (the plain backward difference T_d (e_k - e_(k-1))/T)",
             Bounds{0, std::numeric_limits<double>::infinity(), true, false});
    a->Visit("u_min", &u_min, "u", "lower output limit (also the command channel's min)");
    a->Visit("u_max", &u_max, "u", "upper output limit (also the command channel's max)");
    a->VisitEnum("anti_windup", &anti_windup, {"back_calculation", "clamping", "none"},
                 "integrator anti-windup under output saturation: back_calculation (tracking "
                 "time tt), clamping (conditional integration) or none");
    a->Visit("tt", &tt, "s",
             "back-calculation tracking time T_t; 0 = sqrt(T_i T_d), or T_i "
             "if T_d = 0",
             NonNegative());
    a->Visit("loops", &loops, "-",
             "explicit loops {measurement, reference, command}; empty = "
             "one loop per command, paired by element");
    a->Visit("feedforward", &feedforward, "-",
             "feedforward measurement channel per loop (\"\" = none), in the command's unit, "
             "added to the loop's output before saturation: u = sat(PID + y_ff), e.g. "
             "y/joint1/gravity_torque for gravity compensation; a single string for a single "
             "loop, an array with one entry per loop otherwise; [] = none");
  }

 private:
  /// Throws ConfigError if keys of both gain forms are given; returns true for parallel.
  static bool CheckOneForm(const TomlReader& a);
};

/// Decentralized PID: for each loop, with e = r - y,
///   u = K [ (b r - y) + (1/T_i) ∫ e dt + T_d d(c r - y)/dt ],
/// derivative filtered by T_d/N (backward difference), integral by forward Euler at the
/// controller period, plus the optional feedforward measurement y_ff (u = PID + y_ff, so the
/// anti-windup sees the total), output saturated to [u_min, u_max] with anti-windup.
class Pid : public Controller {
 public:
  explicit Pid(PidParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

  /// Integrator state of loop `i` (command unit): the integral term K/T_i ∫e dt.
  double integral(int i) const { return loops_[i].integral; }

 private:
  enum class AntiWindup { kBackCalculation, kClamping, kNone };

  /// Index in y of each loop's feedforward channel (-1 = none); throws ConfigError listing
  /// the measurements for an unknown name or a wrong count.
  std::vector<int> ResolveFeedforward(const ControllerSetup& setup, size_t loops) const;

  /// Coefficients (fixed at Configure) and state (cleared by Reset) of one loop.
  struct Loop {
    LoopIndex index;
    int feedforward = -1;  ///< Index of the feedforward measurement in y; -1 = none.
    double kp = 0;  ///< Proportional gain K.
    double bi = 0;  ///< Integral increment per unit error, K T_s / T_i.
    double br = 0;  ///< Back-calculation gain min(1, T_s / T_t).
    double ad = 0;  ///< Derivative filter pole T_f / (T_f + T_s), T_f = T_d / N.
    double bd = 0;  ///< Derivative filter gain K T_d / (T_f + T_s).
    double b = 1, c = 0, lo = 0, hi = 0;
    double integral = 0, derivative = 0, prev_dy = 0;  ///< prev_dy = c r - y at k-1.
  };

  PidParams params_;
  AntiWindup anti_windup_ = AntiWindup::kBackCalculation;
  std::vector<Loop> loops_;
  bool first_ = true;
};

}  // namespace lb
