#pragma once
/// `loopbench tune pid`: a closed-loop ultimate-gain experiment on the simulated plant of a
/// scenario (P-only gain search to sustained oscillation, or a relay experiment) and the
/// Ziegler–Nichols / Tyreus–Luyben rules that turn K_u, T_u into PID settings.
/// Experiment, classification, bisection, rules and sources: bench/tune/README.md.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/scenario/scenario.h"

namespace lb {

/// Options of FindUltimateGain. Every field can be set from the command line as
/// `--tune key=value` (SetUltimateGainOption); messages name them `tune.<key>`.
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

  // Relay method (Åström–Hägglund relay feedback): u = bias ± d, switching when the error
  // leaves the band ±hysteresis.
  double relay_amplitude = 1;   ///< d (command unit).
  double relay_hysteresis = 0;  ///< ε (error unit), half-width of the hysteresis band.
  double relay_bias = 0;        ///< u0 (command unit), the command the relay switches about.
};

/// Sets one option from "key=value" (a leading "tune." is accepted). Throws ConfigError naming
/// the key and listing the keys that exist, or naming the value that does not parse.
void SetUltimateGainOption(UltimateGainOptions* options, const std::string& assignment);

/// Checks ranges (k_min > 0, k_max > k_min, ...). Throws ConfigError naming `tune.<key>` and
/// its value.
void ValidateUltimateGainOptions(const UltimateGainOptions& options);

/// One closed-loop experiment of the search.
struct UltimateGainExperiment {
  double k = 0;                ///< P gain (gain search) or relay amplitude d (relay).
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
/// disturbances; the controller is replaced):
///  - gain_search: runs P-only `pid` loops (k = K, ti = 0, td = 0, b = 1) on a reference
///    step, classifies each error response from its peaks after the transient, expands K
///    geometrically from k_min until a growing response, then bisects between the last
///    decaying and the first growing gain to rel_tol; K_u interpolates log(decay ratio) = 0
///    in the final bracket, T_u the periods at K_u.
///  - relay: one relay-feedback run, K_u = 4d/(π √(a² − ε²)) (describing function, seed 001
///    ch. 6 eq. 3), T_u = the limit-cycle period; approximate (README).
/// Throws ConfigError with the quantity and its value when no finite ultimate gain exists up
/// to k_max, the loop is unstable at k_min, an experiment neither settles nor oscillates
/// within max_duration, or max_experiments is reached.
UltimateGainResult FindUltimateGain(const Scenario& base, const UltimateGainOptions& options,
                                    const UltimateGainProgress& progress = nullptr);

/// Oscillation of a sampled signal (exposed for tests).
struct OscillationAnalysis {
  std::vector<double> peak_times;   ///< s, extrema (alternating maxima and minima),
  std::vector<double> peak_values;  ///< parabolically interpolated between samples.
  double decay_ratio = 0;  ///< Per period, over the peaks from `skip` on; NaN if < 3 peaks.
  double period = 0;       ///< s, twice the mean spacing of those peaks; NaN if < 2.
  double amplitude = 0;    ///< Half the mean peak-to-peak swing of those peaks; 0 if none.
  bool settled = false;    ///< The last quarter of the signal moves less than 10 thresholds.
};

/// Finds the extrema of `v(t)` (uniform sampling) with a hysteresis of `threshold` (a peak
/// counts once the signal has moved `threshold` back from it; the first sample is never a
/// peak) and fits the decay ratio of successive swings |v_{i+1} − v_i| (log-linear least
/// squares) over the peaks from index `skip` on (fewer skipped if fewer than 3 remain).
OscillationAnalysis AnalyseOscillation(const std::vector<double>& t, const std::vector<double>& v,
                                       double threshold, int skip);

/// A tuning rule from (K_u, T_u): K = k_factor K_u, T_i = ti_factor T_u, T_d = td_factor T_u
/// (standard/ISA form, as `pid` implements it); ti_factor = 0 means no integral action.
struct PidRule {
  std::string name;       ///< e.g. "zn", "zn_pi", "tl_classic".
  std::string structure;  ///< "PID" | "PI" | "P".
  std::string formula;    ///< As published, e.g. "K = K_u/1.7, T_i = T_u/2, T_d = T_u/8".
  double k_factor = 0, ti_factor = 0, td_factor = 0;
  std::string source;  ///< Where the numbers are published.
};

/// The rule table: zn, zn_pi, zn_p (seed 001 ch. 8 Table 2 form, Luyben's ZN table),
/// tl, tl_pi (ch. 8 Table 2 form), zn_classic, zn_classic_pi, zn_classic_p (Ziegler & Nichols
/// 1942), tl_classic, tl_classic_pi (Tyreus & Luyben 1992).
const std::vector<PidRule>& PidRules();
/// The rule called `name`; throws ConfigError listing the names that exist.
const PidRule& FindPidRule(const std::string& name);

/// Settings of the `pid` controller.
struct PidGains {
  double k = 0;   ///< K
  double ti = 0;  ///< T_i (s); 0 = no integral action.
  double td = 0;  ///< T_d (s).
  double b = 1;   ///< Set-point weight of the proportional term.
  double c = 0;   ///< Set-point weight of the derivative term (derivative on y only).
  double n = 10;  ///< Derivative filter T_d/N.
};

/// The rule's settings for K_u > 0, T_u > 0 (ConfigError otherwise).
PidGains PidGainsFromRule(const PidRule& rule, double ku, double tu);
PidGains PidGainsFromRule(const std::string& rule, double ku, double tu);

/// A ready `[controller]` TOML block (type "pid", the scenario's period and latency, params
/// k, ti, td, b, c, n, and the loop when the model has several commands), preceded by a
/// comment with K_u, T_u, the method, the rule and its source.
std::string PidControllerToml(const Scenario& base, const UltimateGainResult& result,
                              const PidRule& rule, const PidGains& gains);

/// tune.json of `loopbench tune pid` without the verification: scenario, file, method, loop,
/// ku, tu, bracket, note, rule, gains, experiments (the log).
nlohmann::ordered_json PidTuneJson(const Scenario& base, const UltimateGainResult& result,
                                   const PidRule& rule, const PidGains& gains);

/// `base` with its [controller] replaced by the `[controller]` table of `controller_toml`,
/// re-read and validated as a scenario. Throws ConfigError.
Scenario WithController(const Scenario& base, const std::string& controller_toml);

/// The CLI entry of `loopbench tune pid`: loads the scenario (with `--set` overrides), finds
/// K_u and T_u (one line per experiment: K, classification, decay ratio), applies `rule`,
/// writes OUT/<scenario>/tune_pid/{controller.toml, tune.json} and a verification run of the
/// tuned controller to OUT/<scenario>/tune_pid/verify/. Returns 0, or 1 if the verification
/// run diverges or fails a check of the scenario; ConfigError propagates (the CLI exits 2).
int RunTunePid(const std::string& scenario_path, const std::vector<std::string>& overrides,
               const std::string& rule, const UltimateGainOptions& options,
               const std::string& out_dir);

}  // namespace lb
