#pragma once
/// Monte Carlo robustness studies (`loopbench study` with a `[montecarlo]` section): every
/// condition (a `[[cases]]` entry, or the base) has its own nominal plant and its own parameter
/// distributions; every controller is tuned once per condition on that condition's nominal
/// plant and then runs unchanged on N sampled plants, the same N plants for every controller of
/// the condition (common random numbers). The method of D. Li, M. Li, F. Xu, M. Zhang, W. Wang,
/// J. Wang, "Performance Robustness Criterion of PID Controllers", ch. 9 of M. Vagia (ed.), PID
/// Controller Design Approaches, InTech, 2012 (Li et al. (2012)).
///
/// The work is split so that any subset of it can run elsewhere and be merged: a plan
/// (BuildMonteCarloPlan: conditions, tuned controllers, and the items condition x sample x
/// controller, each with its seed and drawn values), RunMonteCarloItem (one item -> one line of
/// samples.csv as text cells) and WriteMonteCarloOutputs (samples.csv, stats.csv, plots and
/// summary.md derived from the row text alone). File format and definitions:
/// bench/study/README.md, "Monte Carlo".

#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/core/rng.h"
#include "bench/scenario/scenario.h"
#include "bench/study/study.h"
#include "bench/study/study_steps.h"

namespace lb {

/// A drawn key split into its scenario key path (NormalizeKeyPath form) and an optional array
/// element index (`model.params.den[0]` -> {"model.params.den", 0}).
struct MonteCarloKey {
  std::string path;  ///< Dot-separated key path (as `--set` takes it).
  int index = -1;    ///< Element of a numeric array; -1 = the key itself is a number.
  /// The samples.csv column name: the path, with "[i]" for an element.
  std::string Column() const;
};
/// Parses a parameter key (TOML dotted-key syntax, optionally ending in [i], i >= 0). Throws
/// ConfigError for a bad key, a bad index or a controller key (the controller is tuned, not
/// drawn).
MonteCarloKey ParseMonteCarloKey(const std::string& key);

/// The nominal (centre) value of a distribution, on which the controllers are tuned: uniform
/// (lo + hi)/2; percent the condition scenario's value; normal its mean (given, else the
/// scenario's value); list the condition scenario's value.
double MonteCarloNominal(const MonteCarloParameter& p, double scenario_value);
/// One draw from `stream`: uniform lo + (hi - lo) U; percent v (1 + (percent/100)(2U - 1));
/// normal mean + std Z (Box-Muller of NoiseStream, not truncated); list values[floor(n U)], with
/// U = NoiseStream::Uniform() on [0, 1) (53 bits of mt19937_64) and v the scenario's value.
double DrawMonteCarloValue(const MonteCarloParameter& p, double scenario_value,
                           NoiseStream* stream);
/// The stream name of sample `sample` of condition `condition`: "montecarlo/<condition>/<i>".
std::string MonteCarloStreamName(const std::string& condition, size_t sample);
/// The values of sample `sample` of a condition: a NoiseStream seeded with
/// DeriveSeed(seed, MonteCarloStreamName(condition, sample)) draws every parameter in order, so
/// the values depend only on (seed, condition label, sample index, the distributions).
std::vector<double> DrawMonteCarloSample(const std::vector<MonteCarloParameter>& parameters,
                                         const std::vector<double>& scenario_values, uint64_t seed,
                                         const std::string& condition, size_t sample);

/// One condition of the plan.
struct MonteCarloCondition {
  std::string label;                            ///< The case label ("base" without cases).
  std::string id;                               ///< PathComponent(label).
  std::string scenario;                         ///< Its base scenario file.
  std::vector<std::string> case_set;            ///< The case's `set`.
  std::vector<MonteCarloParameter> parameters;  ///< [montecarlo] parameters, then the case's.
  std::vector<MonteCarloKey> keys;              ///< Parsed keys, one per parameter.
  std::vector<double> scenario_values;          ///< Each key's value in the condition scenario.
  std::vector<double> nominal;                  ///< MonteCarloNominal of each parameter.
  /// Per indexed key path, the array as the condition scenario has it (the undrawn elements).
  std::vector<std::pair<std::string, std::vector<double>>> arrays;
};

/// The controller of one condition as every sample of it runs it.
struct MonteCarloTuned {
  bool ok = false;
  std::string error;             ///< Why it could not be obtained.
  bool keep_scenario = false;    ///< tune = "scenario": the sample scenario's own [controller].
  ControllerSection controller;  ///< The controller installed (when !keep_scenario).
};

/// One unit of work: sample `sample` of condition `condition` run by controller `controller`.
struct MonteCarloItem {
  size_t condition = 0, sample = 0, controller = 0;
  uint64_t seed = 0;           ///< DeriveSeed(plan seed, stream name) the values were drawn from.
  std::vector<double> values;  ///< Drawn value of each of the condition's parameters.
};

/// Everything RunMonteCarloItem and WriteMonteCarloOutputs need: plain data, no scenario
/// objects (an item loads its scenario from `scenario` and the override lists).
struct MonteCarloPlan {
  std::string study_name;
  uint64_t seed = 0;   ///< The draws' seed ([montecarlo] seed, else the nominal base's).
  size_t samples = 0;  ///< N per condition.
  std::vector<std::string> overrides;  ///< The command line's --set (every item).
  /// How each run is evaluated (step_time and step are taken from each sample's reference).
  StudyMetricOptions metric_options;
  std::vector<MonteCarloCondition> conditions;
  std::vector<std::string> controllers;                   ///< Labels, file order.
  std::vector<std::vector<std::string>> controller_sets;  ///< Each controller's `set`.
  std::vector<std::vector<MonteCarloTuned>> tuned;        ///< [condition][controller].
  std::vector<std::string> columns;  ///< Drawn parameter columns (first appearance order).
  /// Condition-major, then sample, then controller (file order).
  std::vector<MonteCarloItem> items;
};

/// A SISO plant num(s)/den(s) e^(-delay s), descending powers of s, the gain folded into num.
struct LoopPlant {
  std::vector<double> num, den;
  double delay = 0;  ///< s.
};
/// A PID's feedback path in the parallel form kp + ki/s + kd s/(1 + s (kd/kp)/n) (set-point
/// weights do not change the loop; n = inf: no derivative filter).
struct LoopPid {
  double kp = 0, ki = 0, kd = 0;
  double n = std::numeric_limits<double>::infinity();
};
/// Stability margins of the continuous loop L(jw) = C(jw) G(jw) e^(-jw delay). NaN = no such
/// crossover in 1e-7 ... min(1e4, 400 pi/delay) rad/s.
struct LoopMargins {
  double gain_margin = std::numeric_limits<double>::quiet_NaN();      ///< 1/|L| at w_pc (ratio).
  double phase_margin = std::numeric_limits<double>::quiet_NaN();     ///< 180 + arg L at w_gc, deg.
  double phase_crossover = std::numeric_limits<double>::quiet_NaN();  ///< w_pc, rad/s.
  double gain_crossover = std::numeric_limits<double>::quiet_NaN();   ///< w_gc, rad/s.
};
/// The margins as MATLAB `margin` gives them, the minimum over every crossover: the gain margin
/// the smallest 1/|L| where the phase (followed continuously from the lowest frequency) passes
/// -180 deg - m 360 deg, the phase margin the smallest 180 deg + arg L (wrapped into [-180, 180)
/// deg) where |L| passes 1 — with a dead time the phase turns again and again, and a crossing
/// at a higher frequency can be the one that destabilises the loop. Found on a grid of 1 % steps
/// (at most pi/(4 delay)) up to min(1e4, 400 pi/delay) rad/s and refined by bisection.
/// Numerical, of the continuous loop: the controller's sampling is not included.
LoopMargins ComputeLoopMargins(const LoopPlant& plant, const LoopPid& pid);
/// ComputeLoopMargins of a scenario whose model is `lti` and controller a one-loop `pid`
/// (standard or parallel form); all NaN otherwise.
LoopMargins ScenarioLoopMargins(const Scenario& s);

/// The header cells of samples.csv: condition, sample, the parameter columns, controller,
/// status, overshoot, settling_time, e_ss, iae, gain_margin, phase_margin, error.
std::vector<std::string> MonteCarloSampleHeader(const MonteCarloPlan& plan);
/// The `--set` overrides of a sample of condition `c` with `values`: "path=value" per plain
/// key, "path=[...]" per indexed array (its other elements from the condition scenario).
std::vector<std::string> MonteCarloSampleOverrides(const MonteCarloCondition& c,
                                                   const std::vector<double>& values);
/// The items of the plan's conditions, controllers and samples (condition-major, sample, then
/// controller), with their seeds and draws.
std::vector<MonteCarloItem> MonteCarloItems(const MonteCarloPlan& plan);

/// Runs item `index` of the plan: loads the condition scenario with the case's `set`, the
/// controller's `set`, the --set overrides and the sample's values, installs the condition's
/// controller, runs it and evaluates the step response (ComputeStudyMetrics). Returns its
/// samples.csv cells (MonteCarloSampleHeader order): numbers in the shortest text that reads
/// back exactly, empty when undefined; status ok | not settled | unstable | diverged | error |
/// not run. Never throws for a run that fails (status error, the message in `error`).
std::vector<std::string> RunMonteCarloItem(const MonteCarloPlan& plan, size_t index);

/// What WriteMonteCarloOutputs found in the rows.
struct MonteCarloOutputs {
  size_t ran = 0;  ///< Items that ran (any status but error and not run).
  size_t unstable = 0, not_settled = 0, errors = 0;
  /// (where, message) of every item that could not run; `internal` ones are bugs (exit 3).
  std::vector<std::pair<std::string, std::string>> failures, internal;
  std::string plot_error;  ///< The last plot error, "" if none.
  std::string summary_md;  ///< summary.md's text.
};

/// stats.csv from the row text: header condition,controller,metric,min,max,mean,variance,n,
/// samples,unstable,not_settled; one row per condition x controller x metric (overshoot,
/// settling_time, e_ss, iae, gain_margin, phase_margin) over the samples whose status is ok or not
/// settled and whose value is defined (n of them; variance with n - 1 as MATLAB var, 0 for n = 1;
/// empty for n = 0); samples = every row of the pair, unstable = unstable or diverged, not_settled.
std::string MonteCarloStatsCsv(const MonteCarloPlan& plan,
                               const std::vector<std::vector<std::string>>& rows);

/// Writes `dir`/samples.csv (the header and `rows`, rows[i] of item i), stats.csv,
/// plots/<condition id>.{png,svg} (overshoot vs settling time, one marker colour per
/// controller, the unstable and not settled counts in the legend) and summary.md, everything
/// derived from the row text: rows merged from shards give the same bytes as a local run.
MonteCarloOutputs WriteMonteCarloOutputs(const MonteCarloPlan& plan,
                                         const std::vector<std::vector<std::string>>& rows,
                                         const std::string& dir,
                                         const std::function<void(const std::string&)>& say);

/// The plan of a study with [montecarlo]: loads every condition (a key a condition scenario
/// does not have, a bad reference or channel: ConfigError naming the study's file:line and the
/// key), obtains every controller once per condition on its nominal plant (in parallel on
/// `options.jobs` threads; `tuned` receives each tuning's details, [condition][controller]),
/// and lists the items.
MonteCarloPlan BuildMonteCarloPlan(const Study& study, const StudyOptions& options,
                                   const std::function<void(const std::string&)>& say,
                                   std::vector<std::vector<StudyTuned>>* tuned);

/// The plan as JSON, for running its items elsewhere (a shard of the items per job): format
/// "loopbench montecarlo plan", plan_version 1, loopbench_version, and every field of the plan
/// (distributions and controllers as TOML text, numbers exact).
nlohmann::ordered_json MonteCarloPlanJson(const MonteCarloPlan& plan);
/// Reads MonteCarloPlanJson back. Throws ConfigError naming `file` for a file that is not a
/// plan, a plan of another plan_version or another loopbench_version (its items could give other
/// numbers: rebuild the plan), or a field that is missing or of the wrong type.
MonteCarloPlan MonteCarloPlanFromJson(const nlohmann::json& json, const std::string& file);

/// `loopbench study` of a study with [montecarlo]: the plan, every item with ParallelFor,
/// OUT/<name>/{tune/<condition>/<controller>/, samples.csv, stats.csv, plots/, summary.md,
/// study.toml}, built beside OUT/<name>/ and swapped in when complete. Exit code 0 every
/// controller obtained and every item run (unstable samples are results), 1 a controller not
/// obtained, an item that could not run or a plot that failed, 3 an internal error.
StudyResult RunMonteCarloStudy(const Study& study, const StudyOptions& options);

}  // namespace lb
