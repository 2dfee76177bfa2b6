#pragma once
/// Parameter sweeps: the grid of --vary values, run in parallel, one folder per point.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "bench/run/exit_codes.h"

namespace lb {

/// Calls fn(i) once for every i in [0, count) on min(jobs, count) threads (jobs <= 0: one per
/// core), in no particular order; returns when all have run. An exception escaping fn is kept
/// and, once every index has run, the one of the lowest index is rethrown. Shared by `sweep`
/// and `study`; results written to per-index slots are therefore independent of `jobs`.
void ParallelFor(size_t count, int jobs, const std::function<void(size_t)>& fn);

/// `s` as one path component: letters, digits and . - _ = kept, everything else '_'.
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
  std::vector<std::string> engines;    ///< Empty = the scenario's engine.
  std::string out_dir = "out";
  int jobs = 0;                        ///< 0 = all cores.
  bool quiet = false;
};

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
