#pragma once
/// External references (README "Regression", "External references"): a trajectory from outside
/// loopbench (a MATLAB/Simulink export, a hardware log) as a CSV file, compared with a run by
/// the same csv-compare tube as a stored reference (bench/run/golden.h, bench/report/tube.h).
///
/// The file: one header line of column names, then one line per sample; the separator is the
/// first of ',' ';' TAB that occurs outside double quotes in the header line; names and cells
/// may be double-quoted; '.' is the decimal point. A UTF-8 byte-order mark, CR-LF line ends,
/// blank lines and lines starting with '#' are ignored. Only the time column and the mapped
/// columns are read as numbers: each of their cells must be a finite number (no empty cell, no
/// NaN or Inf), the time non-decreasing (a repeated time is a discontinuity, as in the tube).
///
/// Time alignment: run time [s] = time cell x time scale + time offset. The run's trace is
/// interpolated, linearly between its recorded rows, at the external sample times that lie in
/// the run's recorded range; nothing is extrapolated, and the external file is never
/// interpolated. Tube and verdict are those of a stored reference, with the external samples as
/// the reference.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "bench/run/golden.h"
#include "bench/run/runner.h"

namespace lb {

/// One `--map CHANNEL=COLUMN[*SCALE]`: the run's channel `channel` is compared with
/// `scale` x the external column `column` (the scale converts the file's unit into the
/// channel's, e.g. 0.017453292519943295 for degrees into radians).
struct ChannelMap {
  std::string text;     ///< As given, for messages.
  std::string channel;  ///< A channel the run records, e.g. y/joint1/angle.
  std::string column;   ///< A column of the external file.
  double scale = 1;     ///< Channel unit per file unit (finite, non-zero).
};

/// Parses `CHANNEL=COLUMN[*SCALE]`. COLUMN is taken whole when the file has a column of that
/// exact name (`columns`), else split at its last '*' into a column name and a number. Throws
/// ConfigError naming `--map TEXT`, what is wrong and the form allowed.
ChannelMap ParseChannelMap(const std::string& text, const std::vector<std::string>& columns);

/// What the user gives on the command line.
struct ExternalOptions {
  std::string file;               ///< The CSV file.
  std::vector<std::string> maps;  ///< Each CHANNEL=COLUMN[*SCALE]; at least one.
  std::string time_column;        ///< NAME[*SCALE] (scale into seconds); "" = `time`, else
                                  ///< `Time`, else `t`.
  double time_offset = 0;         ///< s, added to the (scaled) external time; finite.
  bool allow_partial = false;     ///< Compare over the overlap of the two time ranges only.
};

/// The external file as read: the time column and the mapped columns, scaled.
struct ExternalReference {
  ExternalOptions options;
  std::string csv_hash;  ///< Fnv1a64Hex of the file's bytes.
  char separator = ',';
  std::vector<std::string> columns;  ///< Every header name, in file order.
  std::string time_column;           ///< The time column's name.
  double time_scale = 1;             ///< s per time-column unit.
  std::vector<ChannelMap> maps;
  std::vector<double> time;                 ///< File time x time_scale (s), without the offset.
  std::vector<std::vector<double>> values;  ///< values[m][row] = scale_m x column_m (channel
                                            ///< unit).
  std::vector<std::size_t> lines;           ///< The file's (1-based) line of each row.
};

/// Reads `options.file` and parses `options.maps` against its header. Throws ConfigError naming
/// the file (and line and column where there is one), what was found, what was expected and
/// what is allowed: a missing or unreadable file, no header, a time column not found (the
/// message lists the columns), a mapped column not found, a column named twice in the header,
/// a row with another number of cells than the header, an empty, non-numeric or non-finite
/// cell in the time or a mapped column, a time that goes back, fewer than 2 rows, a bad
/// --time-column scale, no --map, a channel mapped twice.
ExternalReference ReadExternalReference(const ExternalOptions& options);

/// The comparison of one run with an external reference.
struct ExternalComparison {
  EngineRegression regression;  ///< As for a stored reference; `external` set.
  /// The external samples compared, in run time, as a reference the report plots (channels
  /// named by the run's channels, with the run's units).
  StoredReference reference;
};

/// Compares `run` with `ext` (time shifted by `ext.options.time_offset`) by the csv-compare tube
/// of relative size `tolerance`, at the external samples within the run's recorded range (the
/// compared window; the tube is built on those samples only). Throws ConfigError (exit 2)
/// naming the file when a mapped channel is not recorded by the run (listing those it records),
/// when the run's time is not increasing, when the window holds fewer than 2 external samples,
/// and, unless `allow_partial`, when the external range does not cover the run's recorded range
/// to within one external sample interval (the median) at either end (naming both ranges).
/// `run.diverged` makes every channel fail, as for a stored reference.
ExternalComparison CompareWithExternal(const ExternalReference& ext, const RunResult& run,
                                       double tolerance);

}  // namespace lb
