#pragma once
/// A metric a model declares for its runs (ModelEntry::metrics, models/registry.h): computed by
/// the report code (bench/run/evaluate.cc) from one recorded channel (two for a product, plus the
/// cycle channel of energy_per_cycle) and written into summary.json as `name` with `unit`,
/// beside the generic tracking and command metrics. Plain data. A metric whose channel is not recorded is left out of summary.json.

#include <string>

namespace lb {

struct ModelMetric {
  std::string name;         ///< "<element>.<metric>", e.g. "body.peak_acceleration".
  /// peak_abs    max |x - offset| * scale
  /// max, min    max or min of (x - offset) * scale
  /// rms         sqrt(time mean of (x - offset)^2) * scale (trapezoidal)
  /// wk_rms      RMS of x filtered by the ISO 2631-1 W_k weighting (x in m/s^2), * scale
  /// time_above  total time (s) during which x > threshold
  /// time_below  total time (s) during which x < threshold
  /// hits_abs    number of times |x| reaches threshold after having been below it
  /// settling    last time (s, from `start`) at which |x - offset| > threshold; 0 if never;
  ///             undefined if the record ends less than `hold` after it
  /// mean_abs    time mean of |x - offset| * scale (trapezoidal)
  /// mean_abs_product  time mean of |x * x2| * scale (x2 = `channel2`), e.g. a power
  /// energy_per_cycle  integral of x (times x2 = `channel2` if given) * scale over each whole
  ///             cycle of the `cycle` channel (cycles delimited by its upward crossings of
  ///             `offset`, instants by linear interpolation; a record starting on `offset` and rising
  ///             starts a cycle at t[0]), the first whole cycle dropped,
  ///             the mean over the rest (e.g. J per cycle of a power); undefined with fewer
  ///             than two whole cycles
  std::string kind;
  std::string channel;      ///< Recorded channel, e.g. "x/body/acceleration".
  std::string channel2;     ///< mean_abs_product, energy_per_cycle: the second factor.
  std::string cycle;        ///< energy_per_cycle: the channel whose crossings delimit cycles.
  double threshold = 0;     ///< time_above, time_below, hits_abs, settling: the level.
  /// Subtracted from x before peak/max/min/rms/settling; energy_per_cycle: the level of the
  /// `cycle` channel whose upward crossings delimit the cycles.
  double offset = 0;
  double scale = 1;         ///< Multiplies the result (e.g. 1 / static load).
  double start = 0;         ///< s: settling is measured from this time.
  /// s: settling is undefined unless the record goes on for at least this long inside the band
  /// after the settling instant (a run that ends mid-oscillation, passing through the band,
  /// has not shown that it settled).
  double hold = 0;
  std::string unit;         ///< Unit of the result, for metric_units.
  std::string description;  ///< One line: what it is (README tables, describe).
};

}  // namespace lb
