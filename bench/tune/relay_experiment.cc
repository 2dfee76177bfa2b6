// The relay experiment of FindUltimateGain (bench/tune/ultimate_gain.h): one run of the `relay`
// controller (controllers/relay) through RunScenario, K_u and T_u from the limit cycle by the
// describing function.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "bench/core/error.h"
#include "bench/tune/tune_error.h"
#include "bench/tune/ultimate_gain_steps.h"
#include "controllers/relay/relay.h"

namespace lb {

UltimateGainResult RelayExperiment(const Scenario& base, const TuneLoop& loop,
                                   const UltimateGainOptions& o,
                                   const UltimateGainProgress& progress) {
  const double d = o.relay_amplitude, eps = o.relay_hysteresis, bias = o.relay_bias;
  if (bias - d < loop.u_min || bias + d > loop.u_max) {
    throw ConfigError(fmt::format(
        "tune pid: relay experiment: tune.relay_bias +- tune.relay_amplitude = [{:g}, {:g}] "
        "leaves the range [{:g}, {:g}] of {}: the actuator would clip the relay and K_u = "
        "4d/(pi a) would not hold; give a smaller tune.relay_amplitude",
        bias - d, bias + d, loop.u_min, loop.u_max, loop.u));
  }
  RelayParams relay;
  relay.amplitude = {d};
  relay.hysteresis = {eps};
  relay.bias = {bias};
  relay.loops = {LoopChannels{loop.y, loop.r, loop.u}};
  UltimateGainResult res;
  res.method = "relay";
  double duration = std::min(o.duration > 0 ? o.duration : base.duration, o.max_duration);
  const auto run_at = [&](double length) {
    // The reference holds the operating point r0 the relay oscillates about.
    return RunResponse(ExperimentScenario(base, loop, ConstantSource(loop.r0), length, "relay",
                                          relay, "relay experiment"),
                       loop);
  };
  const Analysed r = RunUntilAnalysable(
      run_at, &duration, o, fmt::format("relay, tune.relay_amplitude = {:g}", d));
  UltimateGainExperiment x = ExperimentRecord(d, r);
  x.classification = x.diverged                  ? "growing"
                     : r.a.peak_times.size() < 3 ? "decaying"
                                                 : "limit_cycle";
  res.log.push_back(x);
  res.experiments = 1;
  if (progress) progress(x);
  if (x.classification != "limit_cycle" || !std::isfinite(x.period)) {
    throw NoDesignError(fmt::format(
        "tune pid: relay experiment (tune.relay_amplitude = {:g}, tune.relay_hysteresis = {:g}) "
        "{}: no limit cycle to measure",
        d, eps, x.diverged ? "diverged" : "settled without oscillating"));
  }
  const double ts = base.controller.period;
  if (x.period < 8 * ts) {
    throw NoDesignError(fmt::format(
        "tune pid: the relay limit cycle has the period {:g} s = {:.3g} controller periods: it "
        "chatters at the sampling rate, so the loop's phase never reaches -180 degrees (no "
        "finite ultimate gain, e.g. a plant of relative degree <= 2 without delay) — use "
        "another rule",
        x.period, x.period / ts));
  }
  const double a = x.amplitude;
  if (!(a > eps)) {
    throw NoDesignError(fmt::format(
        "tune pid: relay oscillation amplitude a = {:g} <= tune.relay_hysteresis = {:g}: give a "
        "smaller hysteresis or a larger tune.relay_amplitude",
        a, eps));
  }
  res.ku = 4 * d / (std::numbers::pi * std::sqrt(a * a - eps * eps));
  res.tu = x.period;
  // Describing function of the relay with hysteresis: the cycle sits where
  // G(jw) = -(pi/4d)(sqrt(a^2 - eps^2) + j eps), i.e. at the phase -180 + asin(eps/a) degrees,
  // at a frequency below the phase crossover: T_u comes out long and K_u (= -1/Re G there) is
  // not the gain margin.
  const double lead = std::asin(eps / a) * 180 / std::numbers::pi;
  res.note = fmt::format(
      "relay (describing function): amplitude a = {:.6g}, |G(jw)| = {:.6g} at phase {:.4g} deg "
      "(period {:.6g} s){}",
      a, std::numbers::pi * a / (4 * d), -180 + lead, x.period,
      eps > 0 ? fmt::format("; hysteresis eps/a = {:.3g} moves the cycle {:.3g} deg off the "
                            "critical point: T_u is overestimated and K_u biased (README)",
                            eps / a, lead)
              : std::string());
  res.k_lo = res.k_hi = res.ku;
  return res;
}

}  // namespace lb
