#pragma once
/// First-order-plus-dead-time (FOPTD) models G(s) = k e^{-Ls}/(Ts + 1) for the FOPTD tuning
/// rules of `loopbench tune pid` (zn_step, chr, cohen_coon, imc, ist2e, gpm: bench/tune/
/// pid_rules.h): given, from a transfer function by the method of moments (Li et al. 2012,
/// eqs. 9-12), or from a simulated open-loop step response of any scenario. Methods, accuracy
/// and conventions: bench/tune/README.md ("FOPTD rules").

#include <functional>
#include <string>
#include <vector>

#include "bench/scenario/scenario.h"

namespace lb {

struct UltimateGainOptions;

/// G(s) = k e^{-Ls}/(Ts + 1), or for an integrating plant (`integrating`) the integrator plus
/// dead time G(s) = k e^{-Ls}/s, the limit T -> inf at k/T fixed: the Ziegler-Nichols reaction
/// curve of a plant whose output ramps (its slope k, its asymptote crossing the start at L).
struct FoptdModel {
  /// Static gain G(0) (measurement unit per command unit); integrating: the velocity gain k_v
  /// (measurement unit per command unit per s), the final slope per unit of command step.
  double k = 0;
  double t = 0;  ///< Time constant T (s), > 0; integrating: 0 (unused).
  double l = 0;  ///< Dead time L (s), >= 0; integrating: the apparent dead time of the ramp.
  bool integrating = false;
};

/// "FOPTD k e^(-Ls)/(Ts+1): k = .., T = .. s, L = .. s (L/T = ..)" or "integrating k e^(-Ls)/s:
/// k = .. /s, L = .. s", with `digits` significant digits.
std::string DescribeFoptdModel(const FoptdModel& m, int digits);

/// The FOPTD model with the same first two moments as
/// G(s) = gain * N(s)/D(s) * e^{-delay s} (num, den: coefficients in descending powers of s):
///   k = G(0),  T_ar = -G'(0)/G(0) = L + T,  T^2 = G''(0)/G(0) - T_ar^2,  L = T_ar - T,
/// computed exactly from the three lowest coefficients of N and D (with the delay added to
/// T_ar). 1/(20s+1)^3 gives k = 1, T = 20 sqrt(3) = 34.641 s, L = 60 - 20 sqrt(3) = 25.359 s.
/// `what` names the plant in messages. A plant with one pole at s = 0 (D(0) = 0, D'(0) != 0)
/// gives the integrating model k e^{-Ls}/s of the same moments: k = (sG)(0), L = the first
/// moment T_ar of its rate sG (the ramp's asymptote starts at L). Throws ConfigError for a
/// double integrator (D(0) = D'(0) = 0), a zero at s = 0 (G(0) = 0), T^2 <= 0 or L < 0 (not
/// FOPTD-like), saying why.
FoptdModel FoptdFromMoments(const std::vector<double>& num, const std::vector<double>& den,
                            double delay, double gain, const std::string& what = "the plant");

/// The FOPTD model with the moments of a sampled step response: y(t_i) for a command step of
/// height `step` at t_0 (the samples from the step on, the plant at rest before it; any
/// spacing). y_inf = the mean of the last 10 % of the samples, s = (y - y_0)/(y_inf - y_0),
///   k = (y_inf - y_0)/step,  T_ar = ∫ (1 - s) dt,  G''(0)/G(0) = 2 ∫ t (1 - s) dt,
///   T^2 = G''(0)/G(0) - T_ar^2,  L = T_ar - T   (trapezoidal rule over the samples),
/// the same moments FoptdFromMoments takes from the coefficients. Throws ConfigError as
/// FoptdFromMoments, and when the output did not move.
/// With `integrating`, the response is a ramp: the line y = a + b t fitted (least squares) over
/// the last quarter of the samples is its asymptote; k = b/step, L = T_ar = (y_0 - a)/b - t_0,
/// the first moment of the rate (1 - rate/b integrates to the asymptote's offset). Throws
/// ConfigError for a slope 0.
/// `rate_lag_squared` (integrating; may be null) gets T^2 of the rate's own moments,
/// G''(0)/G(0) - T_ar^2 with G''(0)/G(0) = (2/b) ∫ (y - a - b t) dt: the lag T and dead time
/// T_ar - T of the rate if it is > 0, an oscillating rate if not.
FoptdModel FoptdFromStepResponse(const std::vector<double>& t, const std::vector<double>& y,
                                 double step, const std::string& what = "the step response",
                                 bool integrating = false, double* rate_lag_squared = nullptr);

/// The least-squares line y = a + b t over the samples [first, last).
struct RampFit {
  double a = 0, b = 0;  ///< Intercept (at t = 0 of the samples' clock) and slope.
};
RampFit FitRamp(const std::vector<double>& t, const std::vector<double>& y, size_t first,
                size_t last);

/// How far a response is from a ramp of constant slope over its last quarter: the slopes of
/// the lines fitted over the quarter's two halves differ by this fraction of the quarter's
/// slope (inf when that slope is 0 or not finite).
double RampSlopeChange(const std::vector<double>& t, const std::vector<double>& y);

/// Checks that `m` is a model the rules can use: k finite and != 0, T > 0 and finite (not for
/// an integrating model), L > 0 and finite. `what` names where the model comes from. Throws
/// ConfigError.
void CheckFoptdModel(const FoptdModel& m, const std::string& what);

/// A FOPTD model of one loop of a scenario and how it was found.
struct FoptdIdentification {
  FoptdModel model;
  std::string method;                           ///< "moments" | "step" | "given".
  std::string reference, measurement, command;  ///< The loop.
  bool multi_loop = false;                      ///< The model has more than one command.
  /// How the numbers came about (the transfer function and latency; the step, the run length
  /// and the settling band; "tune.foptd_k/t/l").
  std::string note;
  double latency = 0;  ///< s, the controller's delay_steps added to L (moments; in `step` runs).
  double step = 0;     ///< step: the command step (command unit).
  /// step: damping D of the experiment's inner rate loop (tune.foptd_damping; 0 = none): the
  /// model is the damped plant's, and the tuned PID adds D/K to T_d.
  double damping = 0;
  /// What the identification warns of ("" = nothing), e.g. a dead time the inner loop hides.
  std::string warning;
  double duration = 0;  ///< step: s simulated in the last run.
  int runs = 0;         ///< step: runs made (each longer until the response settled).
};

/// The FOPTD model of each loop `options` names (one, or every element of tune.loops):
///  - foptd = "given": tune.foptd_k, foptd_t, foptd_l (one loop only);
///  - "moments": FoptdFromMoments of the scenario's `lti` plant (gain, num/den or roots,
///    delay), the controller latency delay_steps * physics step added to L;
///  - "step": an ordinary RunScenario of the scenario with its controller replaced by
///    `open_loop` (every command 0 except the loop's, a step of tune.foptd_step at t = 0),
///    model, physics, controller period and latency, disturbances the base's; run for
///    tune.duration (0 = the scenario's), four times longer until the output's last quarter moves
///    at most tune.foptd_band of its change (self-regulating) or its slope changes by at most
///    tune.foptd_band over it (integrating: RampSlopeChange, the rate settled), up to
///    tune.max_duration; then FoptdFromStepResponse;
///  - "auto": moments for an `lti` plant, else step.
/// Throws ConfigError naming the option, the plant and the channel: moments on a non-lti
/// plant, a plant whose output neither settles nor ramps (a double integrator: a free inertia),
/// a step outside the command's range, a model that is not FOPTD-like.
/// `progress` (may be null) gets a line per step run that did not conclude (its length, what
/// the output did, the next run's length).
std::vector<FoptdIdentification> IdentifyFoptd(
    const Scenario& base, const UltimateGainOptions& options,
    const std::function<void(const std::string&)>& progress = nullptr);

}  // namespace lb
