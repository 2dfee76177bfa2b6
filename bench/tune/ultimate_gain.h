#pragma once
/// The ultimate-gain experiment of `loopbench tune pid`: K_u and T_u of one loop of a scenario,
/// measured on the simulated plant by a P-only gain search to sustained oscillation or by a
/// relay experiment (the `relay` controller). Experiment, classification, search and accuracy:
/// bench/tune/README.md.

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "bench/scenario/scenario.h"

namespace lb {

/// Options of FindUltimateGain: `--tune key=value` and a study's pid `options` (ParseTuneOptions);
/// messages name them `tune.<key>`.
struct UltimateGainOptions {
  /// "gain_search" (P-only gain search, the default) | "relay" (relay feedback).
  std::string method = "gain_search";

  // Gain search.
  double k_min = 0.1;        ///< First (smallest) P gain tried (command unit per output unit).
  double k_max = 1000;       ///< Search limit: no growing response up to here = no finite K_u.
  double k_factor = 2;       ///< Geometric expansion factor from k_min until a growing response.
  double rel_tol = 1e-3;     ///< Bisection stops when (k_hi - k_lo) <= rel_tol * k_lo.
  int max_experiments = 60;  ///< Limit on closed-loop runs (a ConfigError beyond).
  double sustained_band = 0.01;  ///< |decay ratio - 1| below this is labelled "sustained".

  // Every experiment.
  int periods = 10;            ///< Oscillation periods analysed after the transient.
  int transient_periods = 3;   ///< Periods skipped at the start of each response.
  double duration = 0;         ///< s, first experiment's length; 0 = the scenario's duration.
  double max_duration = 1000;  ///< s, longest experiment (durations adapt to the period).
  /// Reference step of the gain search (reference unit); 0 = the step of the scenario's
  /// reference (final - initial) if it is a step, else 1.
  double step = 0;
  /// Absolute hysteresis of the peak detector (error unit): a peak counts once the signal
  /// has moved this far back from it. 0 = 1e-7 of the response's range; raise it above the
  /// noise when the plant has measurement noise.
  double peak_threshold = 0;

  // The loop; empty = defaults from the scenario: the first reference r/E/q that has a
  // measurement y/E/q, that measurement, and the command of element E (or the only command).
  std::string reference;    ///< r/E/q
  std::string measurement;  ///< y/E/q
  std::string command;      ///< u/E/*
  /// Decentralized ("independent joint") tuning: comma-separated elements, e.g.
  /// "joint1,joint2"; each loop E (the first reference r/E/q with a measurement y/E/q, and the
  /// command of E) gets its own experiments, the other commands 0, and its own rule. "" = one
  /// loop (reference, measurement, command). Not combined with those three.
  std::string loops;

  // Relay method (the `relay` controller): u = bias ± d, switching when the error leaves the
  // band ±hysteresis.
  double relay_amplitude = 1;   ///< d (command unit).
  double relay_hysteresis = 0;  ///< ε (error unit), half-width of the hysteresis band.
  double relay_bias = 0;        ///< u0 (command unit), the command the relay switches about.

  // FOPTD rules (zn_step, chr, cohen_coon, imc, ist2e, gpm): the model k e^{-Ls}/(Ts + 1)
  // they are computed from (bench/tune/foptd.h). The ultimate-gain options above are not used.
  /// "auto" (moments for an `lti` plant, else step) | "moments" | "step" | "given".
  std::string foptd = "auto";
  double foptd_k = 0;     ///< given: static gain k (measurement unit per command unit); 0 = unset.
  double foptd_t = 0;     ///< given: time constant T (s); 0 = unset.
  double foptd_l = 0;     ///< given: dead time L (s); 0 = unset.
  double foptd_step = 1;  ///< step: the command step from 0 (command unit).
  /// step: the response counts as settled when its last quarter moves at most this fraction
  /// of the output's change (-); raise it above the noise for plants with measurement noise.
  double foptd_band = 1e-6;
  /// step: damping D of an inner rate loop closed during the experiment, u = step - D dy/dt
  /// (backward difference at the controller period), for a plant that is a free inertia (a
  /// double integrator: its open-loop step neither settles nor ramps). The model is that of
  /// the damped plant, and D is folded into the tuned PID's derivative (T_d + D/K: the same
  /// law, the derivative acting on the measurement). 0 = no inner loop.
  double foptd_damping = 0;

  template <class A>
  void Serialize(A* a) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    a->VisitEnum("method", &method, {"gain_search", "relay"},
                 "gain_search (P-only gain search to sustained oscillation) or relay (relay "
                 "feedback, describing function)");
    a->Visit("k_min", &k_min, "u/y", "first P gain of the gain search", Positive());
    a->Visit("k_max", &k_max, "u/y",
             "search limit: a loop still decaying here has no finite K_u (> k_min)", Positive());
    a->Visit("k_factor", &k_factor, "-", "geometric expansion factor of the gain",
             Bounds{1, kInf, true, true});
    a->Visit("rel_tol", &rel_tol, "-", "bisection stops at (k_hi - k_lo) <= rel_tol k_lo",
             Bounds{0, 0.5, true, false});
    a->Visit("max_experiments", &max_experiments, "-", "limit on closed-loop runs",
             Bounds{2, kInf});
    a->Visit("sustained_band", &sustained_band, "-",
             "|decay ratio - 1| labelled sustained (a label only)", Bounds{0, 1, true, true});
    a->Visit("periods", &periods, "-", "oscillation periods analysed after the transient",
             Bounds{2, kInf});
    a->Visit("transient_periods", &transient_periods, "-",
             "periods skipped at the start of each response", Bounds{0, kInf});
    a->Visit("duration", &duration, "s", "first experiment's length; 0 = the scenario's",
             NonNegative());
    a->Visit("max_duration", &max_duration, "s",
             "longest experiment (durations adapt to the period seen)", Positive());
    a->Visit("step", &step, "r",
             "reference step of the gain search; 0 = the scenario's step, else 1");
    a->Visit("peak_threshold", &peak_threshold, "y",
             "hysteresis of the peak detector; 0 = 1e-7 of the response's range (raise it "
             "above the measurement noise)",
             NonNegative());
    a->Visit("reference", &reference, "-",
             "the loop's reference r/E/q; \"\" = the reference of tune.measurement's element "
             "and quantity, else the first reference with a measurement y/E/q");
    a->Visit("measurement", &measurement, "-", "the loop's measurement; \"\" = y/E/q");
    a->Visit("command", &command, "-", "the loop's command; \"\" = the command of element E");
    a->Visit("loops", &loops, "-",
             "several loops, tuned one after the other: comma-separated elements, e.g. "
             "joint1,joint2 (each its own experiments, the other commands 0); \"\" = one loop");
    a->Visit("relay_amplitude", &relay_amplitude, "u", "relay amplitude d", Positive());
    a->Visit("relay_hysteresis", &relay_hysteresis, "y",
             "half-width eps of the relay's hysteresis band", NonNegative());
    a->Visit("relay_bias", &relay_bias, "u", "command u0 the relay switches about");
    a->VisitEnum("foptd", &foptd, {"auto", "moments", "step", "given"},
                 "FOPTD rules: how the model k e^(-Ls)/(Ts+1) is found: moments (of an lti "
                 "plant's transfer function, eqs. 9-12 of Li et al. 2012), step (moments of a "
                 "simulated open-loop step response), given (foptd_k, foptd_t, foptd_l), auto "
                 "(moments for an lti plant, else step)");
    a->Visit("foptd_k", &foptd_k, "y/u", "foptd=given: static gain k (!= 0); 0 = not given",
             Finite());
    a->Visit("foptd_t", &foptd_t, "s", "foptd=given: time constant T (> 0); 0 = not given",
             NonNegative());
    a->Visit("foptd_l", &foptd_l, "s", "foptd=given: dead time L (> 0); 0 = not given",
             NonNegative());
    a->Visit("foptd_step", &foptd_step, "u",
             "foptd=step: height of the command step from 0 (inside the command's range)",
             Finite());
    a->Visit("foptd_band", &foptd_band, "-",
             "foptd=step: settled when the last quarter of the response moves at most this "
             "fraction of the output's change (raise it above the measurement noise)",
             Bounds{0, 0.5, true, false});
    a->Visit("foptd_damping", &foptd_damping, "u*s/y",
             "foptd=step: damping D of an inner rate loop during the experiment (u = step - D "
             "dy/dt), folded into the tuned derivative (T_d + D/K); for a free inertia (a "
             "double integrator); 0 = none",
             NonNegative());
  }
  /// Cross-field checks: k_max > k_min, finite step and bias. Throws ConfigError naming
  /// `tune.<key>` and its value.
  void Validate() const;
};

/// Bounds, allowed values and cross-field checks of options built in code (CheckTuneOptions).
void ValidateUltimateGainOptions(const UltimateGainOptions& options);

/// The loops `tune.loops` may name on `base`: every element E with a reference r/E/q whose
/// measurement y/E/q exists and exactly one command u/E/* (sorted). Throws ConfigError for a
/// model that cannot be built.
std::vector<std::string> TunableLoops(const Scenario& base);

/// One options struct per loop to tune: `options` itself when `loops` is empty; else, per
/// element of `loops` in its order, a copy with `loops` cleared and `reference` set to the
/// element's first reference r/E/q with a measurement y/E/q. Throws ConfigError naming
/// `tune.loops`, the value and the loops allowed (TunableLoops) for an unknown or repeated
/// element or an empty list entry.
std::vector<UltimateGainOptions> PerLoopOptions(const Scenario& base,
                                                const UltimateGainOptions& options);

/// One closed-loop experiment of the search.
struct UltimateGainExperiment {
  double k = 0;  ///< P gain (gain search) or relay amplitude d (relay).
  /// decaying | sustained | growing | saturated (an oscillation held by the command's limit
  /// after the transient: counted as growing) | limit_cycle (relay).
  std::string classification;
  /// Amplitude ratio of successive peaks of the error over one period, fitted over the peaks
  /// after the transient; < 1 decaying, > 1 growing. NaN when fewer than 3 peaks, 0 when the
  /// response settled before a ratio could be measured, inf when it diverged that early.
  double decay_ratio = 0;
  double period = 0;      ///< s, mean period between successive peaks; NaN if unmeasured.
  double amplitude = 0;   ///< Half peak-to-peak of the error over the analysed peaks.
  int peaks = 0;          ///< Extrema (maxima and minima) found, transient included.
  double duration = 0;    ///< s simulated (after any extension of the run).
  bool diverged = false;  ///< The runner stopped the run at the divergence limit.
};

/// What FindUltimateGain measured.
struct UltimateGainResult {
  double ku = 0;              ///< Ultimate gain K_u (command unit per measurement unit).
  double tu = 0;              ///< Ultimate period T_u (s).
  int experiments = 0;        ///< Closed-loop runs (the entries of `log`).
  std::string method;         ///< gain_search | relay
  double k_lo = 0, k_hi = 0;  ///< Final bracket: last decaying and first growing gain.
  std::string reference, measurement, command;  ///< The loop tuned.
  bool multi_loop = false;  ///< The model has more than one command (write explicit loops).
  /// Caveat of the result, e.g. for a relay with hysteresis the phase of the Nyquist point the
  /// limit cycle identifies (not -180 degrees); empty if none.
  std::string note;
  std::vector<UltimateGainExperiment> log;
};

/// Called after each experiment (for printing the search as it runs).
using UltimateGainProgress = std::function<void(const UltimateGainExperiment&)>;

/// Finds K_u and T_u of the loop of `base` (its model, physics, controller period and latency,
/// disturbances; the controller is replaced), every experiment an ordinary RunScenario:
///  - gain_search: P-only `pid` loops (k = K, ti = 0, td = 0, b = 1) on a reference step,
///    each error response classified from its peaks after the transient (bench/report
///    oscillation.h); K expands geometrically from k_min until a growing response, then bisects
///    between the last decaying and the first growing gain to rel_tol; K_u interpolates
///    log(decay ratio) = 0 in the final bracket, T_u the periods at K_u.
///  - relay: one run of the `relay` controller, K_u = 4d/(π √(a² − ε²)) (describing function,
///    controllers/relay/README.md), T_u = the limit-cycle period; approximate.
/// Throws ConfigError with the quantity and its value when no finite ultimate gain exists up
/// to k_max, the loop is unstable at k_min, an experiment neither settles nor oscillates
/// within max_duration, or max_experiments is reached.
UltimateGainResult FindUltimateGain(const Scenario& base, const UltimateGainOptions& options,
                                    const UltimateGainProgress& progress = nullptr);

}  // namespace lb
