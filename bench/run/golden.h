#pragma once
/// Golden trajectories (README "Regression"): stored reference runs of a scenario per engine,
/// `bench/references/<scenario>/<engine>.csv` (the recorder's CSV, decimated) with a sidecar
/// `<engine>.json`, and the comparison of a new run with them by the csv-compare tube
/// (bench/report/tube.h).

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {

/// The decimation limit of a stored reference: every k-th recorded row is kept,
/// k = ceil(rows / kMaxReferenceRows), and the last row always, so a reference holds at most
/// kMaxReferenceRows + 1 rows (the + 1 when rows is a multiple of k, k >= 2: rows 0, k, ...,
/// rows - k, then the last row, rows - 1). Chosen for the repository's
/// size (bench/references/README.md: every shipped scenario on every engine, all channels, in
/// about 10 MB): the tight tube's half-width of 0.002 x the time range is then 0.6 x the row
/// spacing, so the tube still follows the stored points; a feature shorter than k recording
/// periods falls between stored rows and is compared by neither side.
inline constexpr std::size_t kMaxReferenceRows = 300;

/// The sidecar `<engine>.json` of a stored reference.
struct ReferenceInfo {
  std::string loopbench_version;   ///< LoopbenchVersion() of the bless.
  std::string scenario;            ///< Scenario name.
  std::string engine;              ///< bullet | ode | reference.
  std::string engine_description;  ///< RunResult::engine_description (version, precision).
  std::string build_type;          ///< CMAKE_BUILD_TYPE of the blessing binary.
  std::string scenario_hash;       ///< ScenarioHash() of the blessed scenario.
  std::string date;                ///< UTC, ISO 8601.
  double tolerance = 0.002;        ///< [report] regression_tolerance at the bless (-).
  std::size_t recorded_rows = 0;   ///< Rows of the run.
  std::size_t stored_rows = 0;     ///< Rows in the CSV.
  std::size_t decimation = 1;      ///< Every k-th recorded row is stored (plus the last).
  std::size_t max_rows = kMaxReferenceRows;  ///< The decimation limit (DecimateRows: at most
                                             ///< max_rows + 1 rows stored).
  std::string csv_hash;            ///< Fnv1a64Hex of the CSV file's bytes.
};

/// A stored reference as read.
struct StoredReference {
  ReferenceInfo info;
  Recording recording;  ///< Names only (the CSV has no units).
  std::string csv_path, json_path;
};

/// 64-bit FNV-1a of `bytes`, as 16 lower-case hex digits.
std::string Fnv1a64Hex(const std::string& bytes);

/// The hash of the trajectory-relevant scenario: Fnv1a64Hex of the effective scenario TOML
/// (ScenarioToToml, as a run folder's scenario.toml holds it) for `engine`, without [render]
/// (rendering does not change a trajectory).
std::string ScenarioHash(const Scenario& scenario, const std::string& engine);

/// The references folder: $LOOPBENCH_REFERENCES if set, else `references` beside ScenarioDir()
/// (the source tree's bench/references for the binary in its build folder, the install's
/// share/loopbench/references otherwise).
std::string DefaultReferenceDir(const std::string& scenario_dir);

/// `<dir>/<scenario>/<engine>.csv` and `.json`.
std::string ReferenceCsvPath(const std::string& dir, const std::string& scenario,
                             const std::string& engine);
std::string ReferenceJsonPath(const std::string& dir, const std::string& scenario,
                              const std::string& engine);

/// Every kth row of `rec` (k = ceil(rows / max_rows)) and the last; `*k` receives k. The result
/// has at most max_rows + 1 rows (max_rows + 1 exactly when rows = k x max_rows, k >= 2).
Recording DecimateRows(const Recording& rec, std::size_t max_rows, std::size_t* k);

/// Reads `<dir>/<scenario>/<engine>.{csv,json}`. Throws ConfigError naming the file and what is
/// wrong: missing, unreadable JSON, a missing or mistyped field, a CSV whose hash or row count
/// is not the sidecar's (a corrupt or half-replaced pair), a CSV that does not parse.
StoredReference ReadReference(const std::string& dir, const std::string& scenario,
                              const std::string& engine);

/// The engines with a stored reference of `scenario` in `dir` (sorted; empty if none).
std::vector<std::string> StoredEngines(const std::string& dir, const std::string& scenario);

/// One channel's difference between an earlier and a new reference (what `bless` prints).
struct ChannelChange {
  std::string channel;
  std::string unit;     ///< The channel's unit (the run's), "" if it has none.
  std::string status;   ///< new | changed | unchanged | added | removed.
  double max_abs_difference = 0;  ///< Channel unit; the new reference linearly interpolated
                                  ///< at the old one's times.
  double at_time = 0;   ///< s.
};

/// A reference ready to be written (PrepareReference), and what it changes.
struct PreparedReference {
  std::string csv_path, json_path;
  ReferenceInfo info;  ///< csv_hash is set by CommitReference.
  Recording stored;    ///< The decimated recording (DecimateRows), with the run's units.
  bool had_previous = false;            ///< A sidecar existed before.
  std::string previous_error;           ///< Why the previous reference did not read ("" = it
                                        ///< read, or there was none).
  std::string previous_scenario_hash;   ///< The previous bless's scenario_hash ("" if none read).
  std::string previous_date;            ///< The previous bless's date ("" if none read).
  /// Per channel against the previous reference ("new" for all when there was none or it did
  /// not read: previous_error says which).
  std::vector<ChannelChange> changes;
};

/// Prepares the reference of `run` for `scenario` in `dir` without writing anything: decimates
/// it, reads the previous reference (if any) and computes the per-channel change. Throws
/// ConfigError for a run that diverged (a diverged run is not blessed).
PreparedReference PrepareReference(const std::string& dir, const Scenario& scenario,
                                   const RunResult& run);

/// Writes a prepared reference, replacing an earlier one: both files are written beside their
/// targets and renamed when complete, the CSV first, so an interrupted bless leaves the earlier
/// pair or a pair whose CSV hash no longer matches (ReadReference says so), never a half-written
/// file.
void CommitReference(PreparedReference* prepared);

/// PrepareReference then CommitReference; returns the per-channel change.
std::vector<ChannelChange> WriteReference(const std::string& dir, const Scenario& scenario,
                                          const RunResult& run);

/// One channel of a regression check.
struct ChannelRegression {
  std::string channel;
  std::string unit;
  double tolerance = 0;      ///< Relative tube half-size used (-).
  std::string tolerance_reason;  ///< The channel rule's reason, when a rule gave `tolerance`.
  double max_excursion = 0;  ///< Largest distance of the run outside the tube (unit); 0 inside.
  double at_time = 0;        ///< s, where (NaN if inside everywhere).
  double max_abs_difference = 0;  ///< max |run - reference| (unit), reference interpolated.
  double max_difference_at = 0;   ///< s.
  double delta_x = 0, delta_y = 0;  ///< Tube half-width (s) and half-height (unit).
  bool passed = false;
};

/// The check of one engine's run against its stored reference.
struct EngineRegression {
  std::string engine;
  bool passed = true;
  bool diverged = false;   ///< The run diverged (a failure whatever its channels).
  double diverged_at = 0;  ///< s.
  std::vector<ChannelRegression> channels;
  std::vector<std::string> warnings;  ///< e.g. a scenario hash that differs from the bless.
  ReferenceInfo reference;
  std::string reference_csv;
  Recording compared;  ///< The run's rows at the reference's times: what was compared.
  /// Non-null for a check against an external CSV (bench/run/external_reference.h) rather than
  /// a stored reference: its description (file, hash, map, offset, interpolation, ranges),
  /// written as regression.json's "external" in place of "reference_info".
  nlohmann::ordered_json external;
  std::string external_markdown;  ///< The same for regression.md (one paragraph).
};

/// The regression tube size of each channel: `overall` (the scenario's
/// [report] regression_tolerance, or check --tolerance) unless one of `rules` names the channel
/// (the first rule whose pattern matches, fnmatch-style '*').
struct RegressionTolerance {
  double overall = 0.002;
  std::vector<RegressionChannelTolerance> rules;
  /// The tolerance of `channel`, and the index of the rule that gave it (-1: overall).
  std::pair<double, int> For(const std::string& channel) const;
  /// "0.002" or "0.002; u/*, y/*/rate: 0.5" for messages.
  std::string Describe() const;
};

/// Compares every channel of `ref` with `run` by the csv-compare tube (tolerance per channel
/// from `tolerance`), the run taken at the reference's row times (its own rows there: the stored
/// rows are every k-th of the same recording grid; a grid without them is bad input). Between
/// stored rows nothing is compared. Details: by the csv-compare tube (tolerance
/// `tolerance`, bench/report/tube.h). Throws ConfigError (bad input, exit 2) naming the
/// reference file when a reference channel is not recorded by the run, a recorded channel is
/// missing from the reference, or the time ranges differ (a run that diverged is a failure,
/// not a range error), and when a pattern of `tolerance.rules` matches no stored channel (a
/// typo would otherwise leave the channel it meant on the tight tube unnoticed). A scenario
/// hash or overall tolerance that differs from the bless is a warning.
EngineRegression CompareWithStored(const StoredReference& ref, const RunResult& run,
                                   const std::string& scenario_hash,
                                   const RegressionTolerance& tolerance);

/// Writes regression.json and regression.md into `dir`, and per failing channel a plot
/// (`plots/<engine>__<channel>.png|svg`: the reference, its tube and the run; and
/// `<engine>__<channel>__difference.png|svg`: the run and the tube minus the reference). Returns the plot
/// files written; a plot that cannot be drawn is noted in regression.md, not thrown.
std::vector<std::string> WriteRegression(const std::vector<EngineRegression>& results,
                                         const std::vector<const RunResult*>& runs,
                                         const std::vector<const StoredReference*>& refs,
                                         const std::string& scenario_name,
                                         const std::string& dir);

}  // namespace lb
