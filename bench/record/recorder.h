#pragma once
/// In-memory column recorder (no I/O in the loop) and the CSV sink/reader.

#include <string>
#include <vector>

#include "bench/core/signal.h"

namespace lb {

/// Recorded signals: a time column and one column per channel, all the same length.
struct Recording {
  std::vector<Channel> channels;
  std::vector<double> time;                 ///< s
  std::vector<std::vector<double>> columns; ///< columns[c][row]

  int Find(const std::string& name) const;
  size_t rows() const { return time.size(); }
};

/// Appends rows into preallocated columns: Append never allocates while rows < capacity.
class Recorder {
 public:
  Recorder(std::vector<Channel> channels, size_t capacity);
  /// Appends one row; `values` has one entry per channel. Beyond the capacity rows are
  /// dropped and `overflowed()` becomes true (the runner sizes capacity exactly).
  void Append(double t, const double* values);
  bool overflowed() const { return overflowed_; }
  const Recording& recording() const { return rec_; }
  Recording Take() { return std::move(rec_); }

 private:
  Recording rec_;
  size_t capacity_;
  bool overflowed_ = false;
};

/// Writes `rec` as CSV (FMI cross-check layout: first column "time", one header line of
/// quoted names, comma separated) to `path` through a temporary file renamed when complete,
/// so an interrupted write never leaves a complete-looking file. Each number is the shortest
/// text that reads back (strtod) to the same double, e.g. 0.1 rather than
/// 0.10000000000000001, 1e-05, 1.5e+300; non-finite values are nan, -nan, inf, -inf.
void WriteCsv(const Recording& rec, const std::string& path);

/// Reads a CSV written by WriteCsv, or by its earlier %.17g form: any number strtod reads,
/// nan and inf included (units are not in the CSV: channels get names only). Throws
/// ConfigError naming the file, line and column on malformed input.
Recording ReadCsv(const std::string& path);

/// Writes `text` to `path` through a temporary file and a rename.
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace lb
