#include "bench/report/ride_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "bench/report/iso2631.h"
#include "bench/report/metrics.h"

namespace lb {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void CheckSizes(std::span<const double> t, std::span<const double> x, const char* what) {
  if (t.size() != x.size()) {
    throw std::invalid_argument(std::string(what) + ": time and signal sizes differ");
  }
  if (t.empty()) throw std::invalid_argument(std::string(what) + ": empty record");
}

/// Time during which the linear interpolant of s·(x − threshold) is > 0 (s = +1 above, −1
/// below).
double TimeBeyond(std::span<const double> t, std::span<const double> x, double threshold,
                  double sign, const char* what) {
  CheckSizes(t, x, what);
  double total = 0.0;
  for (size_t k = 1; k < t.size(); ++k) {
    const double dt = t[k] - t[k - 1];
    const double d0 = sign * (x[k - 1] - threshold);
    const double d1 = sign * (x[k] - threshold);
    if (d0 > 0 && d1 > 0) {
      total += dt;
    } else if (d0 > 0) {  // d1 <= 0: out of the region at the crossing.
      total += dt * d0 / (d0 - d1);
    } else if (d1 > 0) {  // d0 <= 0: into the region at the crossing.
      total += dt * d1 / (d1 - d0);
    }
  }
  return total;
}

}  // namespace

std::vector<std::string> ModelMetricKinds() {
  return {"peak_abs", "max",      "min",      "rms",     "wk_rms",
          "time_above", "time_below", "hits_abs", "settling", "mean_abs", "mean_abs_product",
          "energy_per_cycle"};
}

double TimeAbove(std::span<const double> t, std::span<const double> x, double threshold) {
  return TimeBeyond(t, x, threshold, 1.0, "TimeAbove");
}

double TimeBelow(std::span<const double> t, std::span<const double> x, double threshold) {
  return TimeBeyond(t, x, threshold, -1.0, "TimeBelow");
}

int CountHitsAbs(std::span<const double> x, double threshold) {
  if (!(threshold > 0)) throw std::invalid_argument("CountHitsAbs: threshold must be > 0");
  int hits = 0;
  bool below = false;  // A hit needs a sample below the level first.
  for (double v : x) {
    if (std::abs(v) < threshold) {
      below = true;
    } else if (std::abs(v) >= threshold && below) {
      ++hits;
      below = false;
    }
  }
  return hits;
}

double SettlingTime(std::span<const double> t, std::span<const double> x, double offset,
                    double threshold, double start, double hold) {
  CheckSizes(t, x, "SettlingTime");
  if (t.back() < start) return kNaN;
  const auto outside = [&](size_t k) { return std::abs(x[k] - offset) > threshold; };
  if (outside(t.size() - 1)) return kNaN;
  // The last sample outside the band (before start too: the interpolant may leave the band
  // after start).
  size_t last = t.size();
  for (size_t k = t.size(); k-- > 0;) {
    if (outside(k)) {
      last = k;
      break;
    }
  }
  if (last == t.size()) return 0.0;
  // Exit between samples last (outside) and last + 1 (inside): where |x − offset| = threshold
  // on the segment, by linear interpolation of x − offset towards the edge it crosses.
  const double d0 = x[last] - offset, d1 = x[last + 1] - offset;
  const double edge = d0 > 0 ? threshold : -threshold;
  const double fraction = (d0 - edge) / (d0 - d1);
  const double exit = t[last] + fraction * (t[last + 1] - t[last]);
  if (t.back() - exit < hold) return kNaN;
  return std::max(0.0, exit - start);
}

double MeanAbsProduct(std::span<const double> t, std::span<const double> x,
                      std::span<const double> y) {
  CheckSizes(t, x, "MeanAbsProduct");
  CheckSizes(t, y, "MeanAbsProduct");
  std::vector<double> p(x.size());
  for (size_t k = 0; k < x.size(); ++k) p[k] = std::abs(x[k] * y[k]);
  const double length = t.back() - t.front();
  if (!(length > 0)) return p.back();
  return Iae(t, p) / length;
}

double EnergyPerCycle(std::span<const double> t, std::span<const double> x,
                      std::span<const double> y, std::span<const double> c, double level) {
  CheckSizes(t, x, "EnergyPerCycle");
  CheckSizes(t, c, "EnergyPerCycle");
  if (!y.empty()) CheckSizes(t, y, "EnergyPerCycle");
  const size_t n = t.size();
  std::vector<double> p(n);
  for (size_t k = 0; k < n; ++k) {
    p[k] = x[k] * (y.empty() ? 1.0 : y[k]);
    if (!std::isfinite(p[k]) || !std::isfinite(c[k])) return kNaN;
  }
  // q[k] = integral of the interpolant of p from t[0] to t[k] (trapezoidal).
  std::vector<double> q(n, 0.0);
  for (size_t k = 1; k < n; ++k) q[k] = q[k - 1] + 0.5 * (t[k] - t[k - 1]) * (p[k - 1] + p[k]);
  // The integral from t[0] to each upward crossing of the level, located on its step.
  std::vector<double> at_crossing;
  // A record that starts on the level and rises (a sine from t = 0) starts a cycle there.
  if (n >= 2 && c[0] == level && c[1] > level) at_crossing.push_back(0.0);
  for (size_t k = 0; k + 1 < n; ++k) {
    if (c[k] < level && c[k + 1] >= level) {
      const double f = (level - c[k]) / (c[k + 1] - c[k]);
      const double dt = f * (t[k + 1] - t[k]);
      const double pc = p[k] + f * (p[k + 1] - p[k]);
      at_crossing.push_back(q[k] + 0.5 * dt * (p[k] + pc));
    }
  }
  // Whole cycles: crossing i to i + 1. Drop the first; at least one must remain.
  if (at_crossing.size() < 3) return kNaN;
  const size_t cycles = at_crossing.size() - 1;
  return (at_crossing.back() - at_crossing[1]) / static_cast<double>(cycles - 1);
}

double ComputeModelMetric(const ModelMetric& m, std::span<const double> t,
                          std::span<const double> x, std::span<const double> y,
                          std::span<const double> c) {
  CheckSizes(t, x, "ComputeModelMetric");
  for (double v : x) {
    if (!std::isfinite(v)) return kNaN;
  }
  const auto shifted = [&]() {
    std::vector<double> s(x.size());
    for (size_t k = 0; k < x.size(); ++k) s[k] = x[k] - m.offset;
    return s;
  };
  const std::string& kind = m.kind;
  if (kind == "peak_abs") return PeakAbs(shifted()) * m.scale;
  if (kind == "max" || kind == "min") {
    double best = kind == "max" ? -std::numeric_limits<double>::infinity()
                                : std::numeric_limits<double>::infinity();
    for (double v : x) {
      const double s = (v - m.offset) * m.scale;
      best = kind == "max" ? std::max(best, s) : std::min(best, s);
    }
    return best;
  }
  if (kind == "rms") return Rms(t, shifted()) * m.scale;
  if (kind == "wk_rms") {
    try {
      return WkRms(t, x) * m.scale;
    } catch (const std::invalid_argument&) {
      return kNaN;  // Not uniformly sampled, or too slowly for the weighting.
    }
  }
  if (kind == "time_above") return TimeAbove(t, x, m.threshold);
  if (kind == "time_below") return TimeBelow(t, x, m.threshold);
  if (kind == "hits_abs") return CountHitsAbs(x, m.threshold);
  if (kind == "settling") return SettlingTime(t, x, m.offset, m.threshold, m.start, m.hold);
  if (kind == "mean_abs") {
    return MeanAbsProduct(t, shifted(), std::vector<double>(x.size(), 1.0)) * m.scale;
  }
  if (kind == "mean_abs_product") {
    for (double v : y) {
      if (!std::isfinite(v)) return kNaN;
    }
    return MeanAbsProduct(t, x, y) * m.scale;
  }
  if (kind == "energy_per_cycle") {
    if (c.empty()) return kNaN;  // No cycle channel.
    return EnergyPerCycle(t, x, y, c, m.offset) * m.scale;
  }
  std::string kinds;
  for (const std::string& k : ModelMetricKinds()) kinds += (kinds.empty() ? "" : ", ") + k;
  throw std::invalid_argument("metric '" + m.name + "': unknown kind '" + kind +
                              "'; kinds: " + kinds);
}

}  // namespace lb
