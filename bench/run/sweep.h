#pragma once
/// Parameter sweeps: the grid of --vary values, run in parallel, one folder per point.

#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "bench/run/exit_codes.h"
#include "bench/scenario/scenario.h"

namespace lb {

/// The cores this process may use: SLURM_CPUS_PER_TASK when it is set to a positive integer
/// (inside a Slurm allocation), else the CPUs of its affinity mask (sched_getaffinity: a
/// cpuset, taskset or container limit), else std::thread::hardware_concurrency(), at least 1.
int AvailableCores();

/// Calls fn(i) once for every i in [0, count) on min(jobs, count) threads (jobs <= 0:
/// AvailableCores()), in no particular order; returns when all have run. An exception escaping fn
/// is kept and, once every index has run, the one of the lowest index is rethrown. Shared by
/// `sweep` and `study`; results written to per-index slots are therefore independent of `jobs`.
void ParallelFor(size_t count, int jobs, const std::function<void(size_t)>& fn);

/// `s` as one path component: letters, digits and . - _ = kept, "<" -> "_lt_", ">" -> "_gt_"
/// (so "L<T" and "L>T" stay apart), everything else '_'.
std::string PathComponent(const std::string& s);

/// A CSV cell: `s` as is, or double-quoted (quotes doubled) if it holds a comma, quote or
/// newline.
std::string CsvCell(const std::string& s);

/// One --vary key with its values (as TOML text).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

/// Parses "a.b=v1,v2,..." (commas inside [...] are kept). Throws ConfigError.
SweepAxis ParseVary(const std::string& text);

struct SweepOptions {
  std::string scenario_path;
  std::vector<std::string> overrides;  ///< --set, applied before the varied keys.
  std::vector<SweepAxis> axes;
  std::vector<std::string> engines;  ///< Empty = the scenario's engine.
  std::string out_dir = "out";
  int jobs = 0;  ///< 0 = AvailableCores().
  bool quiet = false;
};

/// One run of a sweep: a grid point on one engine.
struct SweepItem {
  size_t point = 0;                 ///< Index of the grid point (first axis slowest).
  std::vector<std::string> values;  ///< The point's value of every axis (TOML text).
  std::string engine;
};

/// What a sweep runs, before anything runs: the grid expanded into items (points x engines,
/// point-major). The same plan runs locally (RunSweep) or as shards of a cluster plan
/// (bench/cluster): both go through RunSweepItem and WriteSweepOutputs, so their outputs are
/// the same bytes.
struct SweepPlan {
  std::string scenario_path;           ///< The file the items are loaded from.
  std::string file_shown;              ///< The file as given (sweep.json "file").
  std::vector<std::string> overrides;  ///< --set, applied before the varied keys.
  std::vector<SweepAxis> axes;
  std::vector<SweepItem> items;
  std::string name;  ///< The scenario's name (OUT/<name>/sweep/).
  /// The loaded scenario of every point (PlanSweep fills it; empty in a plan read back from a
  /// file, whose items load their scenario when they run).
  std::vector<Scenario> scenarios;

  /// "controller.params.bhat=10, seed=2" ("base" without axes).
  std::string PointText(size_t item) const;
  /// The point's folder name: "bhat=10_seed=2" ("base" without axes).
  std::string PointLabel(size_t item) const;
  /// The overrides of item `item`: --set, then the point's key=value.
  std::vector<std::string> ItemOverrides(size_t item) const;
};

/// The plan of `options`: every point loaded (a configuration error of any point is thrown
/// before anything runs, naming the point) and expanded over the engines.
SweepPlan PlanSweep(const SweepOptions& options);

/// Runs item `item` of `plan` into SWEEP_DIR/<point>/<engine>/ and returns its row: one line
/// of text (JSON) holding everything its rows of sweep.csv, sweep.md and sweep.json and its
/// verdicts are made of (numbers as their shortest round-trip text, so the row read back
/// gives the same bytes). An error while loading, running or writing the item is kept in the
/// row. `line` (if not null) receives its progress line.
std::string RunSweepItem(const SweepPlan& plan, size_t item, const std::string& sweep_dir,
                         std::string* line = nullptr);

/// Writes SWEEP_DIR/sweep.csv, sweep.md and sweep.json (each through a temporary name) from
/// every item's row (in item order) and returns the verdicts. Throws ConfigError for a row
/// that is not one of RunSweepItem's.
Verdicts WriteSweepOutputs(const SweepPlan& plan, const std::vector<std::string>& rows,
                           const std::string& sweep_dir);

/// Runs the grid into OUT/<scenario>/sweep/ (built beside it and swapped in when complete):
/// <point>/<engine>/... per point, sweep.csv, sweep.md and sweep.json, a row for every point
/// with its status (ok | diverged | failed_checks | error: <message>). A point that cannot run
/// (an error while building or writing it) is kept as such and the others still run. Returns
/// the verdicts: every point's run (JudgeRun), named by its keys and values; an error is a
/// failed verdict, an internal error (not a ConfigError) recorded as such (exit 3).
/// Configuration errors of any point (loading it) are thrown before anything runs, naming the
/// point.
Verdicts RunSweep(const SweepOptions& options);

}  // namespace lb
