#include "bench/tune/foptd.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "bench/core/error.h"
#include "bench/report/oscillation.h"
#include "bench/run/runner.h"
#include "bench/tune/ultimate_gain.h"
#include "bench/tune/ultimate_gain_steps.h"
#include "controllers/open_loop/open_loop.h"
#include "models/lti/lti.h"
#include "models/registry.h"

namespace lb {
namespace {

/// Coefficient of s^i of a polynomial in descending powers (0 beyond its degree).
double Coefficient(const std::vector<double>& p, size_t i) {
  return i < p.size() ? p[p.size() - 1 - i] : 0.0;
}

constexpr const char* kSelfRegulating =
    "the FOPTD rules (zn_step, chr, cohen_coon, imc, ist2e, gpm) need a self-regulating plant "
    "(a finite static gain) or an integrating one (an output that ends in a ramp of constant "
    "slope)";

constexpr const char* kDampingHint =
    "; for a free inertia close an inner rate loop during the experiment, tune.foptd_damping = "
    "D (u = step - D dy/dt, time constant J/D; kept in the tuned derivative), with tune.loops "
    "naming every joint so the ones not stepped are damped too";
constexpr const char* kStrongDampingHint =
    "; with tune.foptd_damping the sampled rate loop itself is unstable when D T_s/J exceeds "
    "about 2 (T_s the controller period, J the inertia): give a smaller tune.foptd_damping";
constexpr const char* kLoopsHint =
    "; with tune.foptd_damping the joints named in tune.loops are damped: a joint left free "
    "swings and moves the stepped one";

/// k, T_ar and G''(0)/G(0) to a model, with the checks of FoptdFromMoments.
FoptdModel FromMoments(double k, double t_ar, double second, const std::string& what) {
  const double t2 = second - t_ar * t_ar;
  if (!(t2 > 0) || !std::isfinite(t2)) {
    throw ConfigError(fmt::format(
        "{}: T^2 = G''(0)/G(0) - T_ar^2 = {:.6g} s^2 <= 0 (T_ar = {:.6g} s): the model is not "
        "FOPTD-like (its response is not a monotone lag: e.g. lightly damped poles or a zero "
        "that overshoots); give tune.foptd = given or use an ultimate-gain rule",
        what, t2, t_ar));
  }
  FoptdModel m;
  m.k = k;
  m.t = std::sqrt(t2);
  m.l = t_ar - m.t;
  // A first-order lag without delay has L = 0 up to rounding.
  if (m.l < 0 && m.l > -1e-12 * std::abs(t_ar)) m.l = 0;
  if (m.l < 0) {
    throw ConfigError(fmt::format(
        "{}: L = T_ar - T = {:.6g} - {:.6g} = {:.6g} s < 0: the model is not FOPTD-like (its "
        "response leads a first-order lag of the same mean time, e.g. a zero that speeds it "
        "up); give tune.foptd = given or use an ultimate-gain rule",
        what, t_ar, m.t, m.l));
  }
  return m;
}

}  // namespace

FoptdModel FoptdFromMoments(const std::vector<double>& num, const std::vector<double>& den,
                            double delay, double gain, const std::string& what) {
  const double n0 = Coefficient(num, 0), n1 = Coefficient(num, 1), n2 = Coefficient(num, 2);
  const double d0 = Coefficient(den, 0), d1 = Coefficient(den, 1), d2 = Coefficient(den, 2);
  if (den.empty() || std::all_of(den.begin(), den.end(), [](double c) { return c == 0; })) {
    throw ConfigError(fmt::format("{}: the denominator D(s) is zero", what));
  }
  if (d0 == 0 && d1 == 0) {
    throw ConfigError(fmt::format(
        "{}: D(0) = D'(0) = 0, two poles at s = 0 (a double integrator: a free inertia): its step "
        "response ramps its rate, neither settling nor ramping at a constant slope; {}",
        what, kSelfRegulating));
  }
  if (n0 == 0 || gain == 0) {
    throw ConfigError(fmt::format(
        "{}: G(0) = 0 (a zero at s = 0 or gain 0): no static gain, no FOPTD model", what));
  }
  if (!(delay >= 0) || !std::isfinite(delay)) {
    throw ConfigError(fmt::format("{}: delay = {:g} s must be >= 0 and finite", what, delay));
  }
  if (d0 == 0) {
    // One pole at s = 0: the rate s G(s) = gain N(s)/(D(s)/s) is self-regulating; its static
    // gain is the ramp's slope and its first moment the ramp's apparent dead time.
    FoptdModel m;
    m.integrating = true;
    m.k = gain * n0 / d1;
    m.l = delay + d2 / d1 - n1 / n0;
    if (m.l < 0) {
      throw ConfigError(fmt::format(
          "{}: one pole at s = 0, and its rate's first moment L = {:.6g} s < 0: the ramp leads "
          "(a zero that speeds it up), no integrating model with a dead time",
          what, m.l));
    }
    return m;
  }
  // ln G = ln gain + ln N(s) - ln D(s) - delay s; at s = 0:
  //   (ln G)'  = n1/n0 - d1/d0 - delay                  = G'/G = -T_ar,
  //   (ln G)'' = 2 n2/n0 - (n1/n0)^2 - 2 d2/d0 + (d1/d0)^2 = G''/G - (G'/G)^2 = T^2.
  const double k = gain * n0 / d0;
  const double t_ar = delay + d1 / d0 - n1 / n0;
  const double t2 = (2 * n2 / n0 - (n1 / n0) * (n1 / n0)) - (2 * d2 / d0 - (d1 / d0) * (d1 / d0));
  return FromMoments(k, t_ar, t2 + t_ar * t_ar, what);
}

RampFit FitRamp(const std::vector<double>& t, const std::vector<double>& y, size_t first,
                size_t last) {
  RampFit f;
  last = std::min({last, t.size(), y.size()});
  if (first + 2 > last) return f;
  // Centred sums (numerically safe for a long, steep ramp).
  const double count = static_cast<double>(last - first);
  double tm = 0, ym = 0;
  for (size_t i = first; i < last; ++i) {
    tm += t[i];
    ym += y[i];
  }
  tm /= count;
  ym /= count;
  double stt = 0, sty = 0;
  for (size_t i = first; i < last; ++i) {
    stt += (t[i] - tm) * (t[i] - tm);
    sty += (t[i] - tm) * (y[i] - ym);
  }
  if (!(stt > 0)) return f;
  f.b = sty / stt;
  f.a = ym - f.b * tm;
  return f;
}

double RampSlopeChange(const std::vector<double>& t, const std::vector<double>& y) {
  const size_t n = std::min(t.size(), y.size());
  const size_t first = n - n / 4, middle = first + (n - first) / 2;
  const double b = FitRamp(t, y, first, n).b;
  if (n < 8 || !(b != 0) || !std::isfinite(b)) return std::numeric_limits<double>::infinity();
  return std::abs(FitRamp(t, y, middle, n).b - FitRamp(t, y, first, middle).b) / std::abs(b);
}

FoptdModel FoptdFromStepResponse(const std::vector<double>& t, const std::vector<double>& y,
                                 double step, const std::string& what, bool integrating,
                                 double* rate_lag_squared) {
  if (t.size() != y.size() || t.size() < 10) {
    throw ConfigError(fmt::format("{}: {} samples: too few for the moments", what, t.size()));
  }
  if (!(step != 0) || !std::isfinite(step)) {
    throw ConfigError(fmt::format("{}: the command step {:g} must be finite and != 0", what, step));
  }
  const size_t n = t.size();
  if (integrating) {
    const RampFit f = FitRamp(t, y, n - n / 4, n);
    if (!(f.b != 0) || !std::isfinite(f.b)) {
      throw ConfigError(fmt::format(
          "{}: the output does not ramp (final slope {:g}): no integrating model", what, f.b));
    }
    FoptdModel m;
    m.integrating = true;
    m.k = f.b / step;
    m.l = (y.front() - f.a) / f.b - t.front();
    if (rate_lag_squared) {
      // (2/b) ∫ (y - asymptote) dt by the trapezoidal rule.
      double area = 0;
      for (size_t i = 1; i < n; ++i) {
        const double e0 = y[i - 1] - (f.a + f.b * t[i - 1]), e1 = y[i] - (f.a + f.b * t[i]);
        area += 0.5 * (t[i] - t[i - 1]) * (e0 + e1);
      }
      *rate_lag_squared = 2 * area / f.b - m.l * m.l;
    }
    return m;
  }
  const size_t tail = std::max<size_t>(1, n / 10);
  double y_inf = 0;
  for (size_t i = n - tail; i < n; ++i) y_inf += y[i];
  y_inf /= static_cast<double>(tail);
  const double y0 = y.front();
  const double dy = y_inf - y0;
  double range = 0;
  for (double v : y) range = std::max(range, std::abs(v - y0));
  if (!(std::abs(dy) > 1e-12 * std::max(range, 1e-300)) || !std::isfinite(dy)) {
    throw ConfigError(fmt::format(
        "{}: the output ends where it started (change {:g}): no static gain to identify", what,
        dy));
  }
  // Trapezoidal moments of f = 1 - s over the samples, time from the step.
  double a1 = 0, a2 = 0;
  double f_prev = 1 - (y[0] - y0) / dy, t_prev = 0;
  for (size_t i = 1; i < n; ++i) {
    const double ti = t[i] - t[0];
    const double fi = 1 - (y[i] - y0) / dy;
    const double h = ti - t_prev;
    a1 += 0.5 * h * (fi + f_prev);
    a2 += 0.5 * h * (ti * fi + t_prev * f_prev);
    f_prev = fi;
    t_prev = ti;
  }
  return FromMoments(dy / step, a1, 2 * a2, what);
}

std::string DescribeFoptdModel(const FoptdModel& m, int digits) {
  if (m.integrating) {
    return fmt::format("integrating k e^(-Ls)/s: k = {:.{}g} /s, L = {:.{}g} s", m.k, digits, m.l,
                       digits);
  }
  return fmt::format(
      "FOPTD k e^(-Ls)/(Ts+1): k = {:.{}g}, T = {:.{}g} s, L = {:.{}g} s (L/T = {:.4g})", m.k,
      digits, m.t, digits, m.l, digits, m.l / m.t);
}

void CheckFoptdModel(const FoptdModel& m, const std::string& what) {
  if (!(m.k != 0) || !std::isfinite(m.k)) {
    throw ConfigError(fmt::format("{}: k = {:g} must be finite and != 0", what, m.k));
  }
  if (!m.integrating && (!(m.t > 0) || !std::isfinite(m.t))) {
    throw ConfigError(fmt::format("{}: T = {:g} s must be > 0 and finite", what, m.t));
  }
  if (!(m.l > 0) || !std::isfinite(m.l)) {
    throw ConfigError(fmt::format(
        "{}: L = {:g} s: the FOPTD rules need a dead time L > 0 (finite); a plant without one "
        "(e.g. a first-order lag{}) divides their gains by zero",
        what, m.l, m.integrating ? ", or a pure integrator" : ""));
  }
}

namespace {

/// The step experiment on one loop (IdentifyFoptd, method "step").
/// "; the experiment keeps the scenario's disturbances (...)": for a step response that is not
/// FOPTD-like, a disturbance acting during the experiment is a likely cause. "" without any.
std::string DisturbanceHint(const Scenario& base) {
  if (base.disturbances.empty()) return "";
  std::vector<std::string> names;
  for (const auto& [name, spec] : base.disturbances) names.push_back(name);
  return fmt::format(
      "; the experiment keeps the scenario's disturbances ({}), and one acting during it is read "
      "as part of the response: zero it for the experiment (e.g. --set "
      "'disturbances.\"{}\".amplitude=0')",
      fmt::join(names, ", "), names.front());
}

/// `all` are every loop tuned (tune.loops, or the one loop): with tune.foptd_damping each of
/// them has its inner rate loop during the experiment, so the loops not stepped stay damped.
FoptdIdentification StepIdentification(const Scenario& base, const TuneLoop& loop,
                                       const std::vector<TuneLoop>& all,
                                       const UltimateGainOptions& o,
                                       const std::function<void(const std::string&)>& progress) {
  const std::string file = ScenarioFile(base);
  const double du = o.foptd_step;
  if (du < loop.u_min || du > loop.u_max || 0 < loop.u_min || 0 > loop.u_max) {
    throw ConfigError(fmt::format(
        "tune pid: FOPTD step experiment: tune.foptd_step = {:g} (from 0) leaves the range "
        "[{:g}, {:g}] of {}: the actuator would clip the step; give another tune.foptd_step",
        du, loop.u_min, loop.u_max, loop.u));
  }
  const std::unique_ptr<Model> model = BaseModel(base);
  FoptdIdentification id;
  id.method = "step";
  id.step = du;
  id.damping = o.foptd_damping;
  id.latency = base.controller.delay_steps * base.physics.step;
  double duration = std::min(o.duration > 0 ? o.duration : base.duration, o.max_duration);
  for (;;) {
    Scenario s = ExperimentBase(base, loop, ConstantSource(loop.r0), duration);
    // open_loop copies r/E/Q to u/E/Q: the loop's command steps, every other command is 0.
    for (const Channel& c : model->commands().channels()) {
      const ChannelName p = SplitChannelName(c.name);
      s.references["r/" + p.element + "/" + p.quantity] =
          c.name == loop.u ? StepSource(0, du) : ConstantSource(0);
    }
    OpenLoopParams open_loop;
    if (o.foptd_damping > 0) {
      // The inner rate loop on the loop's command: u = step - D (y_k - y_{k-1})/T_s.
      open_loop.damping.clear();
      for (const Channel& c : model->commands().channels()) {
        const auto inner =
            std::find_if(all.begin(), all.end(), [&](const TuneLoop& l) { return l.u == c.name; });
        open_loop.damping_measurement.push_back(inner != all.end() ? inner->y : "");
        open_loop.damping.push_back(inner != all.end() ? o.foptd_damping : 0.0);
      }
    }
    try {
      s = WithController(s, "open_loop", open_loop, "tune pid FOPTD step experiment on " + file);
    } catch (const ConfigError& e) {
      throw ConfigError(std::string("tune pid FOPTD step experiment: ") + e.what());
    }
    const RunResult run = RunScenario(s, "");
    ++id.runs;
    const Recording& rec = run.recording;
    const int iy = rec.Find(loop.y);
    if (iy < 0) throw ConfigError(fmt::format("tune pid: {} was not recorded", loop.y));
    std::vector<double> t, y;
    t.reserve(rec.rows());
    y.reserve(rec.rows());
    for (size_t i = 0; i < rec.rows(); ++i) {
      if (!std::isfinite(rec.columns[iy][i])) break;
      t.push_back(rec.time[i]);
      y.push_back(rec.columns[iy][i]);
    }
    id.duration = t.empty() ? 0 : t.back();
    const std::string experiment =
        o.foptd_damping > 0 ? fmt::format("inner-loop (tune.foptd_damping = {:g})", o.foptd_damping)
                            : std::string("open-loop");
    const std::string where =
        fmt::format("{} (model {}): the {} response of {} to a step of {:g} in {}", file,
                    base.model.type, experiment, loop.y, du, loop.u);
    // An integrating plant: the output ends in a ramp, its slope over the last quarter's two
    // halves the same to tune.foptd_band.
    double slope_change = std::numeric_limits<double>::infinity();
    const auto ramp_settled = [&]() {
      if (y.size() < 40) return false;
      slope_change = RampSlopeChange(t, y);
      return slope_change <= o.foptd_band;
    };
    const auto integrating = [&](const std::string& how) {
      double t2 = 0;
      id.model = FoptdFromStepResponse(t, y, du, where, true, &t2);
      const double t_ar = id.model.l;
      const double lag = t2 > 0 ? std::sqrt(t2) : 0.0, rate_delay = t_ar - lag;
      if (o.foptd_damping > 0 && !(t2 > 0)) {
        throw ConfigError(fmt::format(
            "tune pid: {}: the rate oscillates before it settles (its moments give T^2 = {:.4g} "
            "s^2 <= 0): tune.foptd_damping = {:g} is too strong for the plant's dead time or the "
            "controller period (the inner loop J s + D e^(-tau s) rings as D tau/J nears pi/2); "
            "give a smaller tune.foptd_damping",
            where, t2, o.foptd_damping));
      }
      if (o.foptd_damping > 0 && rate_delay > 0.25 * t_ar) {
        id.warning = fmt::format(
            "the inner loop (tune.foptd_damping = {:g}) hides a dead time: the rate's own "
            "moments give a lag {:.4g} s and a dead time {:.4g} s inside the loop, while the "
            "ramp's asymptote gives L = {:.4g} s (= J/D, whatever the dead time); the rules "
            "see less delay than the plant has: a smaller D (J/D well above the dead time) "
            "keeps it small",
            o.foptd_damping, lag, rate_delay, t_ar);
      }
      id.note = fmt::format(
          "integrating (the output ramps): asymptote of the simulated {} step response "
          "{} -> {}, step {:g} at t = 0, {:g} s ({} run{}){}: the slopes over the last "
          "quarter's two halves differ by {:.3g} of the slope (tune.foptd_band = {:g}); slope "
          "{:.6g}/s, crossing the start at t = {:.6g} s{}",
          experiment, loop.u, loop.y, du, id.duration, id.runs, id.runs == 1 ? "" : "s", how,
          slope_change, o.foptd_band, id.model.k * du, id.model.l,
          t2 > 0
              ? fmt::format(" (the rate: a lag {:.4g} s and a dead time {:.4g} s)", lag, rate_delay)
              : std::string(" (the rate rings: no lag of its own)"));
      return id;
    };
    if (run.diverged) {
      if (ramp_settled()) {
        return integrating(fmt::format(" up to the divergence at t = {:g} s ({})", run.diverged_at,
                                       run.diverged_channel));
      }
      throw ConfigError(fmt::format(
          "tune pid: {} diverged at t = {:g} s ({}) before it settled or ramped at a constant "
          "slope: an unstable plant, or a double integrator (a free inertia), has no FOPTD model; "
          "{}{}",
          where, run.diverged_at, run.diverged_channel, kSelfRegulating,
          o.foptd_damping > 0 ? kStrongDampingHint : kDampingHint));
    }
    if (y.size() < 40) {
      throw ConfigError(
          fmt::format("tune pid: {}: {} samples in {:g} s: give a longer tune.duration", where,
                      y.size(), duration));
    }
    std::vector<double> dy(y.size());
    double range = 0;  // the largest excursion from the start
    for (size_t i = 0; i < y.size(); ++i) {
      dy[i] = y[i] - y.front();
      range = std::max(range, std::abs(dy[i]));
    }
    const size_t first = y.size() - y.size() / 4;
    const TrailingMotion motion = MeasureTrailingMotion(dy, first);
    const double change = std::abs(dy.back());
    const double band = o.foptd_band * range;
    const TrailingState state =
        range > 0 ? ClassifyTrailing(motion, band, false) : TrailingState::kOscillating;
    if (state == TrailingState::kSettled && change <= 1e-3 * range) {
      throw ConfigError(fmt::format(
          "tune pid: {} settles back where it started (final change {:.3g}, largest excursion "
          "{:.3g}): static gain 0 (e.g. an acceleration or a rate output), no FOPTD model; {}; "
          "a loop on another measurement of the plant may have one (tune.measurement, with a "
          "tune.reference the scenario gives a source for; the measurements are: {})",
          where, dy.back(), range, kSelfRegulating, model->measurements().Names()));
    }
    if (state == TrailingState::kSettled) {
      try {
        id.model = FoptdFromStepResponse(t, y, du, where);
      } catch (const ConfigError& e) {
        throw ConfigError(e.what() + DisturbanceHint(base));
      }
      // The latency of the loop is in the response already.
      id.note = fmt::format(
          "moments of the simulated {} step response: {} -> {}, step {:g} at t = 0, "
          "{:g} s ({} run{}), settled: the last quarter moves {:.3g} of the largest excursion "
          "(tune.foptd_band = {:g})",
          experiment, loop.u, loop.y, du, id.duration, id.runs, id.runs == 1 ? "" : "s",
          motion.peak_to_peak / range, o.foptd_band);
      return id;
    }
    if (range > 0 && ramp_settled()) return integrating("");
    if (duration >= o.max_duration) {
      throw ConfigError(fmt::format(
          "tune pid: {} {} at t = {:g} s (tune.max_duration): over the last quarter it is {}, "
          "moving by {:.4g} of its largest excursion {:.4g} (settled means at most "
          "tune.foptd_band = {:g}), and its slope over the quarter's two halves differs by {:.4g} "
          "(a ramp of constant slope, an integrating plant, by at most tune.foptd_band); {} "
          "does neither: {}{} (a slow plant: give a larger "
          "tune.max_duration; a noisy or nonlinear one, e.g. a robot whose inertia changes with "
          "its pose: a larger tune.foptd_band)",
          where, range > 0 ? "is still moving" : "has not moved", id.duration,
          range > 0 ? TrailingStateName(state) : "at rest",
          range > 0 ? motion.peak_to_peak / range : 0.0, range, o.foptd_band, slope_change,
          o.foptd_damping > 0 ? "the plant inside the inner rate loop"
                              : "a double integrator (a free inertia)",
          kSelfRegulating,
          o.foptd_damping > 0 ? std::string(kLoopsHint) + kStrongDampingHint : kDampingHint));
    }
    const double next = std::min(4 * duration, o.max_duration);
    if (progress) {
      progress(fmt::format(
          "step run {}: {:g} s, {} -> {} {} (the last quarter moves {:.3g} of the largest "
          "excursion, its slope changes by {:.3g}; tune.foptd_band = {:g}): next {:g} s",
          id.runs, id.duration, loop.u, loop.y, range > 0 ? TrailingStateName(state) : "at rest",
          range > 0 ? motion.peak_to_peak / range : 0.0, slope_change, o.foptd_band, next));
    }
    duration = next;
  }
}

}  // namespace

std::vector<FoptdIdentification> IdentifyFoptd(
    const Scenario& base, const UltimateGainOptions& options,
    const std::function<void(const std::string&)>& progress) {
  ValidateUltimateGainOptions(options);
  const std::string file = ScenarioFile(base);
  std::string method = options.foptd;
  if (method == "auto") {
    method = base.model.type == "lti" && options.foptd_damping == 0 ? "moments" : "step";
  }
  std::vector<FoptdIdentification> out;
  const std::vector<UltimateGainOptions> per_loop = PerLoopOptions(base, options);
  std::vector<TuneLoop> loops;
  for (const UltimateGainOptions& o : per_loop) loops.push_back(ResolveTuneLoop(base, o));
  for (size_t i = 0; i < per_loop.size(); ++i) {
    const UltimateGainOptions& o = per_loop[i];
    const TuneLoop& loop = loops[i];
    FoptdIdentification id;
    if (method == "step") {
      id = StepIdentification(base, loop, loops, o, progress);
    } else if (method == "moments") {
      if (base.model.type != "lti") {
        throw ConfigError(fmt::format(
            "tune.foptd = moments: {} has model '{}', not an `lti` transfer function; use "
            "tune.foptd = step (a simulated step response) or given",
            file, base.model.type));
      }
      LtiParams p = ParamsFromTable<LtiParams>(base.model.params);
      p.Validate();
      const TransferFunction tf = EffectiveTransferFunction(p);
      id.method = "moments";
      id.latency = base.controller.delay_steps * base.physics.step;
      id.model = FoptdFromMoments(tf.num, tf.den, p.delay + id.latency, 1.0,
                                  fmt::format("tune.foptd = moments on {} (lti)", file));
      id.note = fmt::format(
          "method of moments (Li et al. 2012, eqs. 9-12) of the lti plant num [{}] / den [{}], "
          "dead time {:g} s{}{}",
          fmt::join(tf.num, ", "), fmt::join(tf.den, ", "), p.delay,
          id.latency > 0 ? fmt::format(" + controller latency {:g} s", id.latency) : std::string(),
          id.model.integrating ? "; one pole at s = 0: the integrating model k e^(-Ls)/s, k and "
                                 "L the static gain and first moment of the rate s G(s)"
                               : "");
    } else {
      id.method = "given";
      id.model = FoptdModel{o.foptd_k, o.foptd_t, o.foptd_l};
      id.note = "given: tune.foptd_k, tune.foptd_t, tune.foptd_l";
    }
    CheckFoptdModel(id.model, fmt::format("tune pid: {}: {} model of {} -> {} ({})", file,
                                          id.model.integrating ? "integrating" : "FOPTD", loop.u,
                                          loop.y, id.method));
    id.reference = loop.r;
    id.measurement = loop.y;
    id.command = loop.u;
    id.multi_loop = loop.multi;
    out.push_back(std::move(id));
  }
  return out;
}

}  // namespace lb
