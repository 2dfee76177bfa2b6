#include "controllers/pid/pid.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bench/core/error.h"
#include "controllers/output_limits.h"

namespace lb {

bool PidParams::CheckOneForm(const TomlReader& a) {
  std::vector<std::string> standard, parallel;
  for (const char* key : {"k", "ti", "td"}) {
    if (a.Has(key)) standard.push_back(a.Path(key));
  }
  for (const char* key : {"kp", "ki", "kd"}) {
    if (a.Has(key)) parallel.push_back(a.Path(key));
  }
  if (!standard.empty() && !parallel.empty()) {
    throw ConfigError(fmt::format(
        "{}: {} and {} given: the standard form (k, ti, td) and the parallel form (kp, ki, kd) "
        "exclude each other; give the keys of one form only",
        a.WhereKey(a.Has("kp")   ? "kp"
                   : a.Has("ki") ? "ki"
                                 : "kd"),
        fmt::join(standard, ", "), fmt::join(parallel, ", ")));
  }
  return !parallel.empty();
}

std::vector<int> Pid::ResolveFeedforward(const ControllerSetup& setup, size_t loops) const {
  return PerLoopMeasurements(setup, params_.feedforward, loops, "feedforward", "loop", "pid");
}

void Pid::Configure(const ControllerSetup& setup) {
  if (!(setup.period > 0)) {
    throw ConfigError(
        fmt::format("controller 'pid': period must be > 0 s (got {:g})", setup.period));
  }
  const std::vector<LoopIndex> index = ResolveLoops(params_.loops, setup, "pid");
  const size_t m = index.size();
  const double h = setup.period;
  const bool parallel = params_.Parallel();
  std::vector<double> k, ti, td, kp, ki, kd;
  if (parallel) {
    kp = PerLoop(params_.kp, m, "kp");
    ki = PerLoop(params_.ki, m, "ki");
    kd = PerLoop(params_.kd, m, "kd");
  } else {
    k = PerLoop(params_.k, m, "k");
    ti = PerLoop(params_.ti, m, "ti");
    td = PerLoop(params_.td, m, "td");
  }
  const std::vector<double> b = PerLoop(params_.b, m, "b");
  const std::vector<double> c = PerLoop(params_.c, m, "c");
  const std::vector<double> n = PerLoop(params_.n, m, "n");
  const std::vector<double> tt = PerLoop(params_.tt, m, "tt");
  std::vector<double> lo, hi;
  ResolveOutputLimits(params_.u_min, params_.u_max, index, setup.commands, &lo, &hi);
  anti_windup_ = params_.anti_windup == "clamping" ? AntiWindup::kClamping
                 : params_.anti_windup == "none"   ? AntiWindup::kNone
                                                   : AntiWindup::kBackCalculation;

  const std::vector<int> feedforward = ResolveFeedforward(setup, m);

  loops_.assign(m, Loop{});
  for (size_t i = 0; i < m; ++i) {
    Loop& l = loops_[i];
    l.index = index[i];
    l.feedforward = feedforward[i];
    // Both forms reduce to gains (K, K/T_i, K T_d) and the times T_i, T_d.
    double gain_p, gain_i, gain_d, t_i, t_d;
    if (parallel) {
      gain_p = kp[i];
      gain_i = ki[i];
      gain_d = kd[i];
      if (gain_d != 0 && gain_p == 0) {
        throw ConfigError(
            fmt::format("controller.params.kd: loop {}: kd = {:g} needs kp != 0 "
                        "(the derivative filter time constant is kd/(kp n))",
                        i, gain_d));
      }
      t_d = gain_p != 0 ? gain_d / gain_p : 0;
      if (t_d < 0) {
        throw ConfigError(
            fmt::format("controller.params.kd: loop {}: kd/kp = {:g} s < 0; kp "
                        "and kd must have the same sign",
                        i, t_d));
      }
      t_i = gain_i != 0 ? gain_p / gain_i : 0;
    } else {
      gain_p = k[i];
      t_i = ti[i];
      t_d = td[i];
      gain_i = t_i > 0 ? k[i] / t_i : 0;
      gain_d = k[i] * t_d;
    }
    // Tracking time for back-calculation: given, or sqrt(T_i T_d), or T_i.
    double t_t = tt[i];
    if (t_t == 0 && gain_i != 0) t_t = t_d > 0 ? std::sqrt(t_i * t_d) : t_i;
    if (anti_windup_ == AntiWindup::kBackCalculation && gain_i != 0 && !(t_t > 0)) {
      throw ConfigError(
          fmt::format("controller.params.tt: loop {}: no default tracking time "
                      "(T_i = kp/ki = {:g} s); give tt > 0",
                      i, t_i));
    }
    const double t_f = t_d / n[i];
    l.kp = gain_p;
    l.bi = gain_i * h;
    l.br = gain_i != 0 ? std::min(1.0, h / t_t) : 0;
    l.ad = t_f / (t_f + h);
    l.bd = gain_d / (t_f + h);
    l.b = b[i];
    l.c = c[i];
    l.lo = lo[i];
    l.hi = hi[i];
  }
  Reset();
}

void Pid::Reset() {
  for (Loop& l : loops_) {
    l.integral = 0;
    l.derivative = 0;
    l.prev_dy = 0;
  }
  first_ = true;
}

void Pid::Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
               const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) {
  // Commands that no explicit loop drives stay at zero.
  u.setZero();
  for (Loop& l : loops_) {
    const double yk = y[l.index.y], rk = r[l.index.r];
    const double e = rk - yk;
    // Derivative of (c r - y), filtered by T_f = T_d/N, backward difference; no kick at the
    // first sample (the past value equals the current one).
    const double dy = l.c * rk - yk;
    if (first_) l.prev_dy = dy;
    l.derivative = l.ad * l.derivative + l.bd * (dy - l.prev_dy);
    l.prev_dy = dy;
    double v = l.kp * (l.b * rk - yk) + l.integral + l.derivative;
    if (l.feedforward >= 0) v += y[l.feedforward];
    const double us = Saturate(v, l.lo, l.hi);
    u[l.index.u] = us;
    // Integral by forward Euler: the term used at k+1 includes e(k).
    const double di = l.bi * e;
    switch (anti_windup_) {
      case AntiWindup::kBackCalculation:
        l.integral += di + l.br * (us - v);
        break;
      case AntiWindup::kClamping:
        // Conditional integration: hold while saturated and e pushes further into it.
        if (!((v > l.hi && di > 0) || (v < l.lo && di < 0))) l.integral += di;
        break;
      case AntiWindup::kNone:
        l.integral += di;
        break;
    }
  }
  first_ = false;
}

}  // namespace lb
