#pragma once
/// Metrics a model declares (bench/core/model_metric.h, ModelEntry::metrics): level-crossing
/// times, hit counts, settling, a mean product and their dispatch by ModelMetric::kind. Inputs
/// are a record's time t [s] (non-decreasing) and samples in the channel's unit; the signal is
/// taken as the linear interpolant of its samples (as the trapezoidal integrals of
/// bench/report/metrics.h do). Every function throws std::invalid_argument on sizes that
/// differ or an empty record.

#include <span>
#include <string>
#include <vector>

#include "bench/core/model_metric.h"

namespace lb {

/// The ModelMetric kinds ComputeModelMetric knows: peak_abs, max, min, rms, wk_rms, time_above,
/// time_below, hits_abs, settling, mean_abs, mean_abs_product, energy_per_cycle.
std::vector<std::string> ModelMetricKinds();

/// Total time [s] during which the linear interpolant of x is strictly above `threshold`
/// (crossings located by interpolation within each step, so unequal steps are weighted by
/// their length).
double TimeAbove(std::span<const double> t, std::span<const double> x, double threshold);

/// Total time [s] during which the linear interpolant of x is strictly below `threshold`.
double TimeBelow(std::span<const double> t, std::span<const double> x, double threshold);

/// Number of times |x| reaches `threshold` (>= threshold, threshold > 0) at a sample after a
/// sample with |x| < threshold: a sample already at the level at the start of the record is
/// not a hit, a signal that stays at the level counts once. Excursions shorter than a
/// sample period between two samples below the level are not seen.
int CountHitsAbs(std::span<const double> x, double threshold);

/// Settling time [s, measured from `start`]: the last time at which the linear interpolant
/// has |x − offset| > threshold (its final exit from the band, located on the step where it
/// happens), minus `start`; 0 if that is before `start` or x never leaves the band; NaN if the
/// last sample is still outside (not settled within the record), the record ends before
/// `start`, or it ends less than `hold` [s] after the final exit (the last samples may only be
/// a pass through the band of a signal still oscillating).
double SettlingTime(std::span<const double> t, std::span<const double> x, double offset,
                    double threshold, double start, double hold = 0);

/// Time mean (trapezoidal) of |x·y| over the record [unit of x·y], e.g. the mean absolute
/// power of force × velocity. 0-length record: the single sample's |x·y|.
double MeanAbsProduct(std::span<const double> t, std::span<const double> x,
                      std::span<const double> y);

/// Energy per cycle [unit of x·y·s]: the integral of the linear interpolant of the samples
/// x·y (y empty: x alone) over each whole cycle of c, a cycle running from one upward crossing
/// of `level` by the linear interpolant of c (c[k] < level <= c[k+1], the instant
/// interpolated) to the next; the first whole cycle is dropped (start-up transient) and the
/// rest are averaged. NaN with fewer than two whole cycles or a non-finite sample of x, y or c.
double EnergyPerCycle(std::span<const double> t, std::span<const double> x,
                      std::span<const double> y, std::span<const double> c, double level);

/// The value of `metric` (its kind's definition in bench/core/model_metric.h) from the samples
/// x of `metric.channel` and, for mean_abs_product and energy_per_cycle, y of
/// `metric.channel2` (ignored otherwise; energy_per_cycle: empty = no second factor), and for
/// energy_per_cycle c of `metric.cycle`.
/// NaN where undefined (e.g. a wk_rms of a record that is not uniformly sampled above 200 Hz,
/// an RMS over a zero-length record, a non-finite sample). Throws std::invalid_argument for an
/// unknown kind (listing the kinds).
double ComputeModelMetric(const ModelMetric& metric, std::span<const double> t,
                          std::span<const double> x, std::span<const double> y = {},
                          std::span<const double> c = {});

}  // namespace lb
