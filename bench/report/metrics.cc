#include "bench/report/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace lb {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Relative tolerance with which |u| is compared with the saturation limit.
constexpr double kSaturationRelTol = 1e-9;

[[noreturn]] void Fail(const char* fn, const std::string& what) {
  throw std::invalid_argument(std::string(fn) + ": " + what);
}

// Times must be non-empty, finite and non-decreasing; x must have as many samples as t.
void CheckRecord(const char* fn, std::span<const double> t, std::span<const double> x) {
  if (t.empty()) Fail(fn, "empty record");
  if (x.size() != t.size()) {
    Fail(fn, "signal has " + std::to_string(x.size()) + " samples, time has " +
                 std::to_string(t.size()));
  }
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t[k])) Fail(fn, "time " + std::to_string(k) + " is not finite");
    if (k > 0 && t[k] < t[k - 1]) Fail(fn, "time decreases at sample " + std::to_string(k));
  }
}

void CheckWindow(const char* fn, const TimeWindow& w) {
  if (std::isnan(w.t0) || std::isnan(w.t1) || w.t1 < w.t0) Fail(fn, "invalid window");
}

// Value at tau in [t[k], t[k+1]] of the linear interpolant of the samples sig(k).
template <typename Sig>
double InterpolateOnSegment(std::span<const double> t, const Sig& sig, std::size_t k, double tau) {
  const double xa = sig(k);
  const double xb = sig(k + 1);
  if (tau <= t[k]) return xa;
  if (tau >= t[k + 1]) return xb;
  return xa + (xb - xa) * ((tau - t[k]) / (t[k + 1] - t[k]));
}

// Value at tau (clamped to the record) of the linear interpolant of x.
double InterpolateAt(std::span<const double> t, std::span<const double> x, double tau) {
  if (tau <= t.front()) return x.front();
  if (tau >= t.back()) return x.back();
  const auto it = std::upper_bound(t.begin(), t.end(), tau);
  const std::size_t k = static_cast<std::size_t>(it - t.begin()) - 1;
  return InterpolateOnSegment(
      t, [&](std::size_t i) { return x[i]; }, k, tau);
}

// Trapezoidal rule, on the recorded grid clipped to the window, of g(tau, x(tau)) where x is
// the linear interpolant of the samples sig(k). Over the whole record this is exactly
// Σ (g_k + g_{k+1}) / 2 · (t_{k+1} - t_k).
template <typename Sig, typename G>
double Integrate(std::span<const double> t, const Sig& sig, const TimeWindow& w, const G& g) {
  double sum = 0;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    const double ta = std::max(t[k], w.t0);
    const double tb = std::min(t[k + 1], w.t1);
    if (!(tb > ta)) continue;
    const double xa = InterpolateOnSegment(t, sig, k, ta);
    const double xb = InterpolateOnSegment(t, sig, k, tb);
    sum += 0.5 * (g(ta, xa) + g(tb, xb)) * (tb - ta);
  }
  return sum;
}

// Length [s] of the overlap of the window with the record, 0 if they do not overlap.
double OverlapLength(std::span<const double> t, const TimeWindow& w) {
  return std::max(0.0, std::min(t.back(), w.t1) - std::max(t.front(), w.t0));
}

void CheckStepOptions(const StepInfoOptions& o) {
  constexpr const char* kFn = "ComputeStepInfo";
  if (!(o.rise_low >= 0 && o.rise_low < o.rise_high && o.rise_high <= 1)) {
    Fail(kFn, "rise limits must satisfy 0 <= rise_low < rise_high <= 1");
  }
  if (!(o.settling_threshold > 0) || !std::isfinite(o.settling_threshold)) {
    Fail(kFn, "settling_threshold must be positive and finite");
  }
  if (!std::isfinite(o.step_time)) Fail(kFn, "step_time must be finite");
}

// Time [s] between samples (ta, fa) and (tb, fb) at which the linear interpolant of f reaches
// level (assumed to lie between fa and fb).
double CrossingTime(double ta, double fa, double tb, double fb, double level) {
  if (fb == fa) return tb;
  const double frac = std::clamp((level - fa) / (fb - fa), 0.0, 1.0);
  return ta + frac * (tb - ta);
}

// MATLAB settling time: first time after which |y - yf| <= band for the rest of the record,
// interpolating the exit from the band; relative to t_ref. NaN if the last sample is outside.
double SettleTime(const std::vector<double>& tt, const std::vector<double>& yy, double yf,
                  double band, double t_ref) {
  const std::size_t n = tt.size();
  std::size_t last_out = n;
  for (std::size_t k = n; k-- > 0;) {
    if (std::abs(yy[k] - yf) > band) {
      last_out = k;
      break;
    }
  }
  if (last_out == n) return tt.front() - t_ref;  // Inside the band from the first sample on.
  if (last_out == n - 1) return kNaN;            // Still outside at the end: never settles.
  const double ea = yy[last_out] - yf;
  const double eb = yy[last_out + 1] - yf;
  const double level = ea > 0 ? band : -band;
  return CrossingTime(tt[last_out], ea, tt[last_out + 1], eb, level) - t_ref;
}

StepInfo StepInfoMatlab(std::span<const double> t, std::span<const double> y,
                        const StepInfoOptions& o) {
  const double ts = o.step_time;
  if (ts > t.back()) Fail("ComputeStepInfo", "step_time is after the last sample");

  // The record from the step time on, with an interpolated sample at the step time.
  std::vector<double> tt;
  std::vector<double> yy;
  const std::size_t i0 =
      static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), ts) - t.begin());
  tt.reserve(t.size() - i0 + 1);
  yy.reserve(t.size() - i0 + 1);
  if (i0 > 0 && t[i0] > ts) {
    tt.push_back(ts);
    yy.push_back(InterpolateAt(t, y, ts));
  }
  tt.insert(tt.end(), t.begin() + static_cast<std::ptrdiff_t>(i0), t.end());
  yy.insert(yy.end(), y.begin() + static_cast<std::ptrdiff_t>(i0), y.end());
  const std::size_t n = tt.size();

  const double yi = o.y_init.value_or(yy.front());
  const double yf = o.y_final.value_or(y.back());
  if (!std::isfinite(yi) || !std::isfinite(yf)) {
    Fail("ComputeStepInfo", "y_init and y_final must be finite");
  }

  StepInfo info;
  info.y_init = yi;
  info.y_final = yf;

  // Peak of |y - yinit| and its first time.
  std::size_t k_peak = 0;
  double peak = -1;
  double peak_error = 0;  // max |y - yfinal|
  for (std::size_t k = 0; k < n; ++k) {
    const double d = std::abs(yy[k] - yi);
    if (d > peak) {
      peak = d;
      k_peak = k;
    }
    peak_error = std::max(peak_error, std::abs(yy[k] - yf));
  }
  info.peak = peak;
  info.peak_time = tt[k_peak] - ts;
  info.transient_time = SettleTime(tt, yy, yf, o.settling_threshold * peak_error, ts);

  const double amplitude = yf - yi;
  if (amplitude == 0) return info;  // Normalised response undefined.
  const auto yn = [&](std::size_t k) { return (yy[k] - yi) / amplitude; };

  double yn_max = -kInf;
  double yn_min = kInf;
  for (std::size_t k = 0; k < n; ++k) {
    yn_max = std::max(yn_max, yn(k));
    yn_min = std::min(yn_min, yn(k));
  }
  info.overshoot = std::max(0.0, 100.0 * (yn_max - 1.0));
  info.undershoot = std::max(0.0, -100.0 * yn_min);
  info.settling_time = SettleTime(tt, yy, yf, o.settling_threshold * std::abs(amplitude), ts);

  // Rise: first crossing of rise_high, and the last crossing of rise_low before it.
  std::size_t h = 0;
  while (h < n && !(yn(h) >= o.rise_high)) ++h;
  if (h == n) return info;  // Never rises.
  const double t_high =
      h == 0 ? tt[0] : CrossingTime(tt[h - 1], yn(h - 1), tt[h], yn(h), o.rise_high);
  double t_low = tt[0];  // Already above rise_low at the step time.
  for (std::size_t l = h; l-- > 0;) {
    if (yn(l) < o.rise_low) {
      t_low = CrossingTime(tt[l], yn(l), tt[l + 1], yn(l + 1), o.rise_low);
      break;
    }
  }
  info.rise_time = t_high - t_low;
  const auto [lo, hi] = std::minmax_element(yy.begin() + static_cast<std::ptrdiff_t>(h), yy.end());
  info.settling_min = *lo;
  info.settling_max = *hi;
  return info;
}

// Mirrors control.step_info (python-control 0.10, control/timeresp.py) on response data:
//   InfValue = yfinal if given and nonzero (python tests `if yfinal:`), else y[-1]; sgn its sign;
//   RiseTime = T[hi] - T[lo], lo/hi the first samples with sgn·(y - limit·InfValue) >= 0;
//   SettlingTime = T[k + 1], k the last sample with |y/InfValue - 1| >= threshold (T[0] if
//   none, NaN if k is the last sample); SettlingMin/Max = min/max(y[hi:], InfValue);
//   Overshoot = |100·(|max(sgn·y)| - |InfValue|) / InfValue| if positive, else 0;
//   Undershoot = -100·y_us/InfValue if sgn·y_us < 0 (y_us at argmin sgn·y), else 0;
//   Peak = max|y|, PeakTime = T at its first occurrence. No yinit, times as recorded.
// Where python-control has no answer we report NaN: rise limits never reached (python raises
// IndexError), InfValue == 0 (python divides by zero; Peak is still reported). A non-finite
// InfValue gives Peak = PeakTime = inf as in python-control. TransientTime is not computed.
StepInfo StepInfoPython(std::span<const double> t, std::span<const double> y,
                        const StepInfoOptions& o) {
  const std::size_t n = t.size();
  const double inf_value = (o.y_final.has_value() && *o.y_final != 0.0) ? *o.y_final : y.back();
  StepInfo info;
  info.y_init = 0;
  info.y_final = inf_value;
  if (!std::isfinite(inf_value)) {
    info.peak = kInf;
    info.peak_time = kInf;
    return info;
  }

  std::size_t k_peak = 0;
  for (std::size_t k = 1; k < n; ++k) {
    if (std::abs(y[k]) > std::abs(y[k_peak])) k_peak = k;
  }
  info.peak = std::abs(y[k_peak]);
  info.peak_time = t[k_peak];
  if (inf_value == 0) return info;
  const double sgn = inf_value > 0 ? 1.0 : -1.0;

  std::size_t lo = 0;
  while (lo < n && !(sgn * (y[lo] - o.rise_low * inf_value) >= 0)) ++lo;
  std::size_t hi = 0;
  while (hi < n && !(sgn * (y[hi] - o.rise_high * inf_value) >= 0)) ++hi;
  if (hi < n) {
    info.rise_time = t[hi] - t[lo];
    double mn = inf_value;
    double mx = inf_value;
    for (std::size_t k = hi; k < n; ++k) {
      mn = std::min(mn, y[k]);
      mx = std::max(mx, y[k]);
    }
    info.settling_min = mn;
    info.settling_max = mx;
  }

  std::size_t settled = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (std::abs(y[k] / inf_value - 1.0) >= o.settling_threshold) settled = k + 1;
  }
  if (settled < n) info.settling_time = t[settled];

  double y_os = -kInf;
  std::size_t k_us = 0;
  for (std::size_t k = 0; k < n; ++k) {
    y_os = std::max(y_os, sgn * y[k]);
    if (sgn * y[k] < sgn * y[k_us]) k_us = k;
  }
  const double dy_os = std::abs(y_os) - std::abs(inf_value);
  info.overshoot = dy_os > 0 ? std::abs(100.0 * dy_os / inf_value) : 0.0;
  const double y_us = y[k_us];
  info.undershoot = sgn * y_us < 0 ? -100.0 * y_us / inf_value : 0.0;
  return info;
}

}  // namespace

StepInfo ComputeStepInfo(std::span<const double> t, std::span<const double> y,
                         const StepInfoOptions& options) {
  CheckRecord("ComputeStepInfo", t, y);
  if (t.size() < 2) Fail("ComputeStepInfo", "need at least 2 samples");
  CheckStepOptions(options);
  for (const double v : y) {
    if (!std::isfinite(v)) return StepInfo{};
  }
  return options.python_control_compat ? StepInfoPython(t, y, options)
                                       : StepInfoMatlab(t, y, options);
}

double Iae(std::span<const double> t, std::span<const double> e, const TimeWindow& window) {
  CheckRecord("Iae", t, e);
  CheckWindow("Iae", window);
  return Integrate(
      t, [&](std::size_t k) { return e[k]; }, window, [](double, double x) { return std::abs(x); });
}

double Ise(std::span<const double> t, std::span<const double> e, const TimeWindow& window) {
  CheckRecord("Ise", t, e);
  CheckWindow("Ise", window);
  return Integrate(
      t, [&](std::size_t k) { return e[k]; }, window, [](double, double x) { return x * x; });
}

double Itae(std::span<const double> t, std::span<const double> e, const TimeWindow& window) {
  CheckRecord("Itae", t, e);
  CheckWindow("Itae", window);
  const double t_start = std::max(window.t0, t.front());
  return Integrate(
      t, [&](std::size_t k) { return e[k]; }, window,
      [t_start](double tau, double x) { return (tau - t_start) * std::abs(x); });
}

double TotalVariation(std::span<const double> u) {
  double tv = 0;
  for (std::size_t k = 0; k + 1 < u.size(); ++k) tv += std::abs(u[k + 1] - u[k]);
  return tv;
}

double PeakAbs(std::span<const double> u) {
  if (u.empty()) Fail("PeakAbs", "empty record");
  double peak = 0;
  for (const double v : u) {
    if (std::isnan(v)) return kNaN;
    peak = std::max(peak, std::abs(v));
  }
  return peak;
}

double PeakAbs(std::span<const double> t, std::span<const double> u, const TimeWindow& window) {
  CheckRecord("PeakAbs", t, u);
  CheckWindow("PeakAbs", window);
  const double a = std::max(window.t0, t.front());
  const double b = std::min(window.t1, t.back());
  if (a > b) return kNaN;
  double peak = std::max(std::abs(InterpolateAt(t, u, a)), std::abs(InterpolateAt(t, u, b)));
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < a || t[k] > b) continue;
    if (std::isnan(u[k])) return kNaN;
    peak = std::max(peak, std::abs(u[k]));
  }
  return std::isnan(peak) ? kNaN : peak;
}

double Rms(std::span<const double> t, std::span<const double> u, const TimeWindow& window) {
  CheckRecord("Rms", t, u);
  CheckWindow("Rms", window);
  const double length = OverlapLength(t, window);
  if (!(length > 0)) return kNaN;
  const double integral = Integrate(
      t, [&](std::size_t k) { return u[k]; }, window, [](double, double x) { return x * x; });
  return std::sqrt(integral / length);
}

double SaturationFraction(std::span<const double> t, std::span<const double> u, double limit,
                          const TimeWindow& window) {
  CheckRecord("SaturationFraction", t, u);
  CheckWindow("SaturationFraction", window);
  if (!(limit >= 0) || !std::isfinite(limit)) {
    Fail("SaturationFraction", "limit must be finite and >= 0");
  }
  const double length = OverlapLength(t, window);
  if (!(length > 0)) return kNaN;
  const double threshold = limit * (1.0 - kSaturationRelTol);
  const double saturated_time = Integrate(
      t, [&](std::size_t k) { return u[k]; }, window,
      [threshold](double, double x) { return std::abs(x) >= threshold ? 1.0 : 0.0; });
  return saturated_time / length;
}

double SteadyStateError(std::span<const double> t, std::span<const double> e, double window_s) {
  CheckRecord("SteadyStateError", t, e);
  if (!(window_s >= 0) || !std::isfinite(window_s)) {
    Fail("SteadyStateError", "window_s must be finite and >= 0");
  }
  const TimeWindow window{t.back() - window_s, t.back()};
  const double length = OverlapLength(t, window);
  if (!(length > 0)) return e.back();
  return Integrate(
             t, [&](std::size_t k) { return e[k]; }, window, [](double, double x) { return x; }) /
         length;
}

double ModelFollowingError(std::span<const double> t, std::span<const double> y,
                           std::span<const double> y_m, const TimeWindow& window) {
  CheckRecord("ModelFollowingError", t, y);
  CheckRecord("ModelFollowingError", t, y_m);
  CheckWindow("ModelFollowingError", window);
  return Integrate(
      t, [&](std::size_t k) { return y[k] - y_m[k]; }, window,
      [](double, double x) { return std::abs(x); });
}

double EstimateResolution(const std::vector<double>& v) {
  std::vector<double> d;
  for (double x : v) {
    if (std::isfinite(x)) d.push_back(x);
  }
  std::sort(d.begin(), d.end());
  d.erase(std::unique(d.begin(), d.end()), d.end());
  if (d.size() < 3) return 0;
  double q = std::numeric_limits<double>::infinity();
  for (size_t i = 1; i < d.size(); ++i) q = std::min(q, d[i] - d[i - 1]);
  if (!(q > 0)) return 0;
  // Every difference a whole multiple of q (up to rounding of the stored values).
  const double tol = 1e-3;
  for (size_t i = 1; i < d.size(); ++i) {
    const double r = (d[i] - d[i - 1]) / q;
    if (std::abs(r - std::round(r)) > tol) return 0;
  }
  return q;
}

}  // namespace lb
