#pragma once
/// Metrics, checks and the run folder (scenario.toml, signals.csv, summary.json).

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {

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
  std::vector<CheckResult> checks;
  double real_time_factor = 0;  ///< simulated seconds per wall second.
  std::map<std::string, std::string> units;  ///< channel -> unit, for the CSV columns.
  /// What rendering produced (video: ok | skipped | failed, message, poster, ...); empty
  /// when the run was not rendered. Written as "render" in summary.json.
  std::map<std::string, std::string> render;
};

/// Metrics per tracked pair (step info, IAE/ISE/ITAE, steady-state and model-following
/// error) and per command (TV, peak, RMS, saturation fraction), named "<element>.<metric>";
/// then the scenario's checks. A diverged run fails every check.
Summary Evaluate(const Scenario& scenario, const RunResult& run);

/// A JSON number, or null for NaN and infinities (JSON has neither): how every summary, tune
/// and study file writes an undefined figure.
nlohmann::ordered_json JsonNumber(double v);

/// summary.json text.
std::string SummaryJson(const Summary& summary);

/// Writes DIR/{scenario.toml, signals.csv, summary.json}, each through a temporary name.
void WriteRunFolder(const Scenario& scenario, const Summary& summary, const std::string& dir);

/// One line for the terminal: engine, status, key metrics, wall time, real-time factor.
std::string OneLineResult(const Summary& summary);

/// Exit code for a set of summaries: 1 if any check failed (a diverged run with checks
/// declared fails), else 0.
int ExitCodeOf(const std::vector<Summary>& summaries);

}  // namespace lb
