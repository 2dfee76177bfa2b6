// The P-only gain search of FindUltimateGain (bench/tune/ultimate_gain.h): geometric expansion
// of K until a growing response, bisection to rel_tol, K_u where log(decay ratio) crosses 0.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "bench/core/error.h"
#include "bench/tune/tune_error.h"
#include "bench/tune/ultimate_gain_steps.h"
#include "controllers/pid/pid.h"

namespace lb {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A P-only `pid` on the loop: k = K, ti = 0, td = 0, b = 1, c = 0, an explicit loop.
PidParams POnly(const TuneLoop& loop, double k) {
  PidParams p;
  p.k = {k};
  p.ti = {0.0};
  p.td = {0.0};
  p.b = {1.0};
  p.c = {0.0};
  p.loops = {LoopChannels{loop.y, loop.r, loop.u}};
  return p;
}

/// The gain search's bookkeeping: the log, the bracket and the running experiment length.
class Search {
 public:
  Search(const Scenario& base, const TuneLoop& loop, const UltimateGainOptions& o,
         const UltimateGainProgress& progress)
      : base_(base), loop_(loop), o_(o), progress_(progress) {
    res_.method = "gain_search";
    first_ = o.duration > 0 ? o.duration : base.duration;
    duration_ = std::min(first_, o.max_duration);
  }

  /// One experiment at gain k: true if the response grows (or is held by saturation).
  bool Experiment(double k);
  UltimateGainResult& result() { return res_; }

 private:
  const Scenario& base_;
  const TuneLoop& loop_;
  const UltimateGainOptions& o_;
  const UltimateGainProgress& progress_;
  UltimateGainResult res_;
  double first_ = 0, duration_ = 0;
};

bool Search::Experiment(double k) {
  if (static_cast<int>(res_.log.size()) >= o_.max_experiments) {
    const std::string where =
        res_.k_hi > 0
            ? fmt::format("bracket k in [{:g}, {:g}], relative width {:.3g} > tune.rel_tol = {:g}",
                          res_.k_lo, res_.k_hi, (res_.k_hi - res_.k_lo) / res_.k_lo, o_.rel_tol)
            : fmt::format("still expanding, last k = {:g} decaying", res_.k_lo);
    throw NoDesignError(
        fmt::format("tune pid: tune.max_experiments = {} reached ({}); give a larger "
                    "tune.max_experiments, a larger tune.rel_tol or tune.k_factor",
                    o_.max_experiments, where));
  }
  const std::string what = fmt::format("experiment (k = {:g})", k);
  const auto run_at = [&](double d) {
    return RunResponse(ExperimentScenario(base_, loop_, StepSource(loop_.r0, loop_.r0 + loop_.step),
                                          d, "pid", POnly(loop_, k), what),
                       loop_);
  };
  const Analysed r = RunUntilAnalysable(run_at, &duration_, o_, fmt::format("k = {:g}", k));
  UltimateGainExperiment x = ExperimentRecord(k, r);
  if (x.diverged && !(x.decay_ratio > 1)) x.decay_ratio = kInf;
  if (!x.diverged && std::isnan(x.decay_ratio)) x.decay_ratio = 0;  // settled
  x.classification = DecayClassName(ClassifyDecay(x.decay_ratio, x.diverged, o_.sustained_band));
  // An oscillation whose command sits at the actuator limit after the transient is held by
  // the saturation, not by the loop: the linear loop grows (a saturated limit cycle has a
  // decay ratio of 1 at every gain above K_u).
  const size_t skip = static_cast<size_t>(2 * o_.transient_periods);
  if (!x.diverged && r.a.peak_times.size() > skip &&
      r.response.last_saturated_t >= r.a.peak_times[skip]) {
    x.classification = "saturated";
  }
  res_.log.push_back(x);
  if (progress_) progress_(x);
  if (x.diverged && x.peaks < 2) {
    throw NoDesignError(fmt::format(
        "tune pid: the P-only loop diverges without oscillating at k = {:g} (at t = {:g} s): "
        "there is no ultimate gain of the Ziegler–Nichols kind; check the sign of the plant "
        "gain (the search uses k > 0 with e = r - y) or give a smaller tune.k_min",
        k, x.duration));
  }
  // A response that settled early says nothing about the length the next one needs.
  if (!r.a.settled || x.diverged) duration_ = NextDuration(r.a, first_, o_);
  return x.diverged || x.decay_ratio >= 1 || x.classification == "saturated";
}

/// K_u and T_u from the final bracket experiments.
void Interpolate(const UltimateGainExperiment& xl, const UltimateGainExperiment& xh,
                 UltimateGainResult* res) {
  // K_u where log(decay ratio) crosses 0, linear in k within the bracket; else the midpoint.
  double f = 0.5;
  const double ll =
      xl.decay_ratio > 0 && std::isfinite(xl.decay_ratio) ? std::log(xl.decay_ratio) : kNaN;
  const double lh =
      xh.decay_ratio > 0 && std::isfinite(xh.decay_ratio) ? std::log(xh.decay_ratio) : kNaN;
  if (std::isfinite(ll) && std::isfinite(lh) && lh > ll) {
    f = std::clamp(-ll / (lh - ll), 0.0, 1.0);
  }
  res->ku = res->k_lo + f * (res->k_hi - res->k_lo);
  if (std::isfinite(xl.period) && std::isfinite(xh.period)) {
    res->tu = xl.period + f * (xh.period - xl.period);
  } else if (std::isfinite(xh.period)) {
    res->tu = xh.period;
  } else if (std::isfinite(xl.period)) {
    res->tu = xl.period;
  } else {
    throw NoDesignError(fmt::format(
        "tune pid: no oscillation period measured at k = {:g} or {:g} (bracket of K_u); give a "
        "larger tune.max_duration or a smaller tune.peak_threshold",
        res->k_lo, res->k_hi));
  }
}

}  // namespace

UltimateGainResult GainSearch(const Scenario& base, const TuneLoop& loop,
                              const UltimateGainOptions& o, const UltimateGainProgress& progress) {
  Search search(base, loop, o, progress);
  UltimateGainResult& res = search.result();
  // Expansion: k_min, k_min f, ... until a growing response or k_max.
  double k = o.k_min;
  bool have_lo = false;
  for (;;) {
    if (search.Experiment(k)) {
      if (!have_lo) {
        const UltimateGainExperiment& x = res.log.back();
        throw NoDesignError(fmt::format(
            "tune pid: the P-only loop is already unstable at tune.k_min = {:g} (decay ratio "
            "{:.4g} per period): give a smaller tune.k_min{}",
            k, x.decay_ratio,
            x.classification == "sustained"
                ? "; it barely grows, as a plant with two integrators (an undamped inertia) "
                  "does at every gain (then there is no ultimate gain to find), or it is a "
                  "limit cycle of a nonlinearity such as sensor quantisation that no gain "
                  "removes"
                : x.classification == "saturated"
                    ? "; the oscillation is held at the command's limit"
                    : ""));
      }
      res.k_hi = k;
      break;
    }
    have_lo = true;
    res.k_lo = k;
    if (k >= o.k_max) {
      throw NoDesignError(fmt::format(
          "tune pid: no finite ultimate gain up to tune.k_max = {:g}: the loop stays stable (the "
          "last experiment, k = {:g}, decays with ratio {:.4g} per period; e.g. a plant of "
          "relative degree <= 2 without delay) — give a larger tune.k_max or use another rule",
          o.k_max, k, res.log.back().decay_ratio));
    }
    k = std::min(k * o.k_factor, o.k_max);
  }
  // Bisection between the last decaying and the first growing gain.
  size_t i_lo = res.log.size() - 2, i_hi = res.log.size() - 1;
  while (res.k_hi - res.k_lo > o.rel_tol * res.k_lo) {
    const double mid = 0.5 * (res.k_lo + res.k_hi);
    if (search.Experiment(mid)) {
      res.k_hi = mid;
      i_hi = res.log.size() - 1;
    } else {
      res.k_lo = mid;
      i_lo = res.log.size() - 1;
    }
  }
  Interpolate(res.log[i_lo], res.log[i_hi], &res);
  res.experiments = static_cast<int>(res.log.size());
  return std::move(res);
}

}  // namespace lb
