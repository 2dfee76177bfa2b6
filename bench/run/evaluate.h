#pragma once
/// Metrics, checks, the run folder (scenario.toml, signals.csv, summary.json) and the verdicts
/// of a run.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/core/model_metric.h"
#include "bench/run/exit_codes.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {

/// The schema of every JSON file loopbench writes (summary.json, parity.json, sweep.json,
/// study.json, tune.json), recorded in each as "schema_version": raised when a field is removed
/// or changes its meaning (adding a field keeps it).
inline constexpr int kJsonSchemaVersion = 1;

/// {"loopbench_version": LoopbenchVersion(), "schema_version": kJsonSchemaVersion}: the first
/// two fields of every JSON file loopbench writes.
nlohmann::ordered_json JsonVersionFields();

struct CheckResult {
  std::string name;   ///< "<metric> in [min, max]".
  std::string metric;
  double value = 0;   ///< NaN when the metric is missing or undefined.
  double min = 0, max = 0;
  bool passed = false;
};

/// What summary.json holds.
struct Summary {
  std::string status;  ///< ok | diverged | failed_checks
  RunResult const* run = nullptr;
  std::map<std::string, double> metrics;  ///< NaN = undefined (null in JSON).
  /// The unit of every metric (MetricUnit of its channel's unit), e.g. "rad*s" for an IAE.
  std::map<std::string, std::string> metric_units;
  std::vector<CheckResult> checks;
  double real_time_factor = 0;  ///< simulated seconds per wall second.
  std::map<std::string, std::string> units;  ///< channel -> unit, for the CSV columns.
  /// What rendering produced: video (ok | skipped | failed), video_message, poster and frames
  /// (paths relative to the run folder), frame_count and plots (numbers); null when the run
  /// was not rendered. Written as "render" in summary.json.
  nlohmann::ordered_json render;
};

/// The unit of the metric `metric` (the part after "<element>.", e.g. "iae") of a channel in
/// `unit`: overshoot and undershoot %, times s, iae unit*s, ise unit^2*s, itae unit*s^2,
/// saturation_fraction "-", the others the channel's unit. A compound unit is parenthesised
/// ("(N*m)^2*s"); a dimensionless channel ("-") leaves s alone.
std::string MetricUnit(const std::string& metric, const std::string& unit);

/// Metrics per tracked pair (step info, IAE/ISE/ITAE, max, RMS and final error, steady-state
/// and model-following error) and per command (TV, peak, RMS, saturation fraction), named "<element>.<metric>";
/// then the model's own metrics (ModelEntry::metrics of scenario.model.type for the
/// expanded scenario.model.params, AddModelMetrics); then the scenario's checks. A diverged
/// run fails every check.
Summary Evaluate(const Scenario& scenario, const RunResult& run);

/// Adds each of `metrics` (bench/core/model_metric.h) computed from `recording` (the finite
/// part of a run's record) to sum->metrics, with its unit in sum->metric_units. A metric whose
/// channel (or channel2, for a product, or the cycle channel of energy_per_cycle) is not
/// recorded is left out; one that is undefined on
/// the record (ComputeModelMetric gives NaN) is written as null.
void AddModelMetrics(const std::vector<ModelMetric>& metrics, const Recording& recording,
                     Summary* sum);

/// A JSON number, or null for NaN and infinities (JSON has neither): how every summary, tune
/// and study file writes an undefined figure.
nlohmann::ordered_json JsonNumber(double v);

/// summary.json text.
std::string SummaryJson(const Summary& summary);

/// Writes DIR/{scenario.toml, signals.csv, summary.json}, each through a temporary name.
void WriteRunFolder(const Scenario& scenario, const Summary& summary, const std::string& dir);

/// One line for the terminal: engine, status, key metrics, wall time, real-time factor.
std::string OneLineResult(const Summary& summary);

/// The verdicts of one run, named `where` (e.g. "scara_tdc_step/bullet"): it did not diverge
/// (whether checks are declared or not) and passed every declared check; and, when it was
/// rendered, its video and plots did not fail (a video skipped for want of ffmpeg, or of
/// bodies to show, is not a failure).
void JudgeRun(const Summary& summary, const std::string& where, Verdicts* verdicts);

}  // namespace lb
