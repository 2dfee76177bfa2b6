// Model-declared metrics (bench/core/model_metric.h) on synthetic signals.

#include "bench/report/ride_metrics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "bench/report/iso2631.h"

namespace lb {
namespace {

using Catch::Matchers::Contains;
constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> Grid(double t1, double dt) {
  std::vector<double> t;
  const long n = std::lround(t1 / dt);
  for (long k = 0; k <= n; ++k) t.push_back(k * dt);
  return t;
}

ModelMetric Metric(const std::string& kind) {
  ModelMetric m;
  m.name = "thing." + kind;
  m.kind = kind;
  m.channel = "x/thing/value";
  return m;
}

TEST_CASE("time above / below: crossings interpolated on unequal steps", "[report][ride]") {
  // Steps of 1, 0.5 and 2.5 s; x rises through 1 at t = 0.5 and falls through it at
  // t = 1.5 + 2.5/3.
  const std::vector<double> t = {0.0, 1.0, 1.5, 4.0};
  const std::vector<double> x = {0.0, 2.0, 2.0, -1.0};
  const double down = 1.5 + 2.5 / 3.0;
  CHECK(TimeAbove(t, x, 1.0) == Approx(down - 0.5).epsilon(1e-14));
  CHECK(TimeBelow(t, x, 1.0) == Approx(0.5 + (4.0 - down)).epsilon(1e-14));
  CHECK(TimeAbove(t, x, 1.0) + TimeBelow(t, x, 1.0) == Approx(4.0).epsilon(1e-14));
  // Below 0: only the last step's tail from t = 1.5 + 2.5*2/3.
  CHECK(TimeBelow(t, x, 0.0) == Approx(4.0 - (1.5 + 2.5 * 2.0 / 3.0)).epsilon(1e-14));
  // Strict: samples exactly at the level are neither above nor below (a tyre load that is
  // exactly 0 while the wheel is off the road needs a level just above 0 to count).
  const std::vector<double> flat = {0.0, 0.0, 0.0};
  const std::vector<double> tf = {0.0, 0.2, 1.0};
  CHECK(TimeBelow(tf, flat, 0.0) == 0.0);
  CHECK(TimeAbove(tf, flat, 0.0) == 0.0);
  CHECK(TimeBelow(tf, flat, 1e-9) == Approx(1.0).epsilon(1e-15));
  // Non-uniform steps weigh by length: a sample-count rule would give 2/3 here, not 0.2.
  const std::vector<double> spike = {1.0, -1.0, 1.0};
  CHECK(TimeBelow(std::vector<double>{0.0, 0.1, 0.2}, spike, 0.0) == Approx(0.1).epsilon(1e-14));
  CHECK(TimeBelow(std::vector<double>{0.0, 0.1, 1.1}, spike, 0.0) ==
        Approx(0.05 + 0.5).epsilon(1e-14));
  // A sine: above A/2 for 1/3 of each period (crossings of the linear interpolant: an error
  // of order (2 pi dt)^2 / 8 tan(30 deg) per crossing, 2.4e-6 relative here).
  const std::vector<double> ts = Grid(10.0, 1e-3);
  std::vector<double> xs;
  for (double v : ts) xs.push_back(2.0 * std::sin(2 * kPi * v));
  CHECK(TimeAbove(ts, xs, 1.0) == Approx(10.0 / 3.0).epsilon(5e-6));
  CHECK(TimeBelow(ts, xs, -1.0) == Approx(10.0 / 3.0).epsilon(5e-6));
  CHECK_THROWS_AS(TimeAbove(std::vector<double>{0.0}, std::vector<double>{}, 0.0),
                  std::invalid_argument);
}

TEST_CASE("hits: each arrival at |x| >= level after being below it", "[report][ride]") {
  const std::vector<double> x = {0.0, 0.09, 0.1, 0.12, 0.05, -0.1, -0.2, 0.0, 0.1};
  CHECK(CountHitsAbs(x, 0.1) == 3);
  CHECK(CountHitsAbs(x, 0.15) == 1);  // Only -0.2.
  CHECK(CountHitsAbs(x, 0.5) == 0);
  // Starting at the level is not a hit; staying there counts once.
  CHECK(CountHitsAbs(std::vector<double>{0.2, 0.2, 0.0, 0.2, 0.3, 0.2}, 0.1) == 1);
  CHECK(CountHitsAbs(std::vector<double>{0.0, 0.3, 0.3, 0.3}, 0.1) == 1);
  CHECK(CountHitsAbs(std::vector<double>{}, 0.1) == 0);
  CHECK_THROWS_AS(CountHitsAbs(x, 0.0), std::invalid_argument);
}

TEST_CASE("settling: last exit from the band, from start", "[report][ride]") {
  // x = e^(-2 (t - 1)) cos(...) envelope: a decaying exponential from t = 1 leaves the band
  // 0.05 for good at t = 1 + ln(20)/2.
  const std::vector<double> t = Grid(6.0, 1e-3);
  std::vector<double> x;
  for (double v : t) x.push_back(v < 1.0 ? 0.0 : 1.0 + std::exp(-2.0 * (v - 1.0)));
  // offset 1: before t = 1, |x - 1| = 1 > 0.05 too, but the last exit is the decay's.
  CHECK(SettlingTime(t, x, 1.0, 0.05, 1.0) == Approx(std::log(20.0) / 2.0).epsilon(1e-6));
  CHECK(SettlingTime(t, x, 1.0, 0.05, 0.0) == Approx(1.0 + std::log(20.0) / 2.0).epsilon(1e-6));
  // Settled before start: 0. Never leaves: 0. Still outside at the end: NaN.
  CHECK(SettlingTime(t, x, 1.0, 0.05, 5.0) == 0.0);
  CHECK(SettlingTime(t, std::vector<double>(t.size(), 0.01), 0.0, 0.05, 0.0) == 0.0);
  CHECK(std::isnan(SettlingTime(t, std::vector<double>(t.size(), 0.2), 0.0, 0.05, 0.0)));
  CHECK(std::isnan(SettlingTime(t, x, 1.0, 0.05, 7.0)));  // The record ends before start.
  // The record must go on for `hold` inside the band after the exit (at 1 + ln 20 / 2 s).
  CHECK(SettlingTime(t, x, 1.0, 0.05, 0.0, t.back() - 2.5) ==
        Approx(1.0 + std::log(20.0) / 2.0).epsilon(1e-6));
  CHECK(std::isnan(SettlingTime(t, x, 1.0, 0.05, 0.0, t.back() - 2.45)));
  // A negative excursion exits through the lower edge: linear between (0, -1) and (1, 0).
  CHECK(SettlingTime(std::vector<double>{0.0, 1.0, 2.0}, std::vector<double>{-1.0, 0.0, 0.0},
                     0.0, 0.25, 0.0) == Approx(0.75).epsilon(1e-14));
}

TEST_CASE("mean |x y| and the dispatch by kind", "[report][ride]") {
  const std::vector<double> t = Grid(3.0, 1e-4);
  std::vector<double> s, c;
  for (double v : t) {
    s.push_back(std::sin(2 * kPi * v));
    c.push_back(3.0 * std::cos(2 * kPi * v));
  }
  // mean |sin cos| = 1/pi.
  CHECK(MeanAbsProduct(t, s, c) == Approx(3.0 / kPi).epsilon(1e-6));

  ModelMetric m = Metric("mean_abs_product");
  m.channel2 = "x/thing/other";
  m.scale = 0.5;
  CHECK(ComputeModelMetric(m, t, s, c) == Approx(1.5 / kPi).epsilon(1e-6));
  // mean |3 cos| over whole periods = 3 * 2/pi; with an offset and a scale.
  m = Metric("mean_abs");
  CHECK(ComputeModelMetric(m, t, c) == Approx(6.0 / kPi).epsilon(1e-6));
  std::vector<double> shifted_c;
  for (double v : c) shifted_c.push_back(v + 1.0);
  m.offset = 1.0;
  m.scale = 2.0;
  CHECK(ComputeModelMetric(m, t, shifted_c) == Approx(12.0 / kPi).epsilon(1e-6));

  // x = 2 + 0.5 sin, plus 0.25 for t > 2.9 (where 0.5 sin + 0.25 stays within [-0.05, 0.25]).
  std::vector<double> x;
  for (double v : t) x.push_back(2.0 + 0.5 * std::sin(2 * kPi * v) + (v > 2.9 ? 0.25 : 0.0));
  m = Metric("peak_abs");
  m.offset = 2.0;
  m.scale = 10.0;
  CHECK(ComputeModelMetric(m, t, x) == Approx(5.0).epsilon(1e-6));  // 10 |0.5 sin| at crests.
  m = Metric("max");
  m.offset = 2.0;
  CHECK(ComputeModelMetric(m, t, x) == Approx(0.5).epsilon(1e-6));  // sin peaks at t = 0.25.
  m = Metric("min");
  m.offset = 2.0;
  CHECK(ComputeModelMetric(m, t, x) == Approx(-0.5).epsilon(1e-6));
  m.scale = -1.0;  // min of (x - offset) * scale: minus the maximum.
  CHECK(ComputeModelMetric(m, t, x) == Approx(-0.5).epsilon(1e-6));
  m = Metric("rms");
  m.offset = 2.0;
  std::vector<double> pure;
  for (double v : t) pure.push_back(2.0 + 0.5 * std::sin(2 * kPi * v));
  CHECK(ComputeModelMetric(m, t, pure) == Approx(0.5 / std::sqrt(2.0)).epsilon(1e-6));
  m = Metric("time_above");
  m.threshold = 2.25;
  CHECK(ComputeModelMetric(m, t, pure) == Approx(1.0).epsilon(1e-5));  // 1/3 of 3 periods.
  m = Metric("time_below");
  m.threshold = 1.75;
  CHECK(ComputeModelMetric(m, t, pure) == Approx(1.0).epsilon(1e-5));
  m = Metric("hits_abs");
  m.threshold = 2.45;
  CHECK(ComputeModelMetric(m, t, pure) == 3.0);  // Once per period near the crest.
  m = Metric("settling");
  m.offset = 2.0;
  m.threshold = 0.6;
  CHECK(ComputeModelMetric(m, t, pure) == 0.0);

  // wk_rms of a sine: |W_k(f)| A / sqrt 2 (60 s, the start-up transient included: 1.5 %).
  const std::vector<double> tw = Grid(60.0, 1e-3);
  std::vector<double> a;
  for (double v : tw) a.push_back(1.5 * std::sin(2 * kPi * 5.0 * v));
  m = Metric("wk_rms");
  CHECK(ComputeModelMetric(m, tw, a) ==
        Approx(WkMagnitude(5.0) * 1.5 / std::sqrt(2.0)).epsilon(0.015));
  // Not uniformly sampled or too slow for the weighting: undefined.
  CHECK(std::isnan(ComputeModelMetric(m, std::vector<double>{0, 0.001, 0.003},
                                      std::vector<double>{0, 1, 0})));
  CHECK(std::isnan(ComputeModelMetric(m, Grid(1.0, 0.01), std::vector<double>(101, 0.0))));

  // A non-finite sample makes any metric undefined; an unknown kind is an error.
  m = Metric("rms");
  CHECK(std::isnan(ComputeModelMetric(m, std::vector<double>{0, 1},
                                      std::vector<double>{0, kNaN})));
  m = Metric("median");
  CHECK_THROWS_WITH(ComputeModelMetric(m, std::vector<double>{0, 1}, std::vector<double>{0, 1}),
                    Contains("'median'") && Contains("peak_abs") && Contains("mean_abs_product"));
  CHECK(ModelMetricKinds().size() == 12);
}

TEST_CASE("energy per cycle: a sine power over whole cycles of a sine", "[report][ride]") {
  // f = 2 Hz, sampled at 1e-4 s from t0 = 0.0123 s so no crossing falls on a sample. Force
  // 3 sin + 0.5 times velocity 2 sin: power 6 sin^2 + sin, whose integral over a cycle is
  // 6 Tp / 2 = 1.5 J. The cycle channel is sin(2 pi f t + 0.4), crossing 0 upward between
  // samples.
  const double f = 2.0, tp = 1.0 / f, t0 = 0.0123;
  std::vector<double> t, force, velocity, cycle;
  for (double v : Grid(2.6, 1e-4)) {
    const double s = std::sin(2 * kPi * f * (v + t0));
    t.push_back(v + t0);
    force.push_back(3.0 * s + 0.5);
    velocity.push_back(2.0 * s);
    cycle.push_back(std::sin(2 * kPi * f * (v + t0) + 0.4));
  }
  // Trapezoid and crossing-interpolation errors are O(dt^2): 1e-6 relative is ample and tight.
  CHECK(EnergyPerCycle(t, force, velocity, cycle, 0.0) == Approx(3.0 * tp).epsilon(1e-6));
  // Without the second factor: the force alone integrates to 0.5 Tp per cycle.
  CHECK(EnergyPerCycle(t, force, {}, cycle, 0.0) == Approx(0.5 * tp).epsilon(1e-6));
  ModelMetric m = Metric("energy_per_cycle");
  m.channel2 = "x/thing/velocity";
  m.cycle = "w/thing/displacement";
  m.scale = 2.0;
  CHECK(ComputeModelMetric(m, t, force, velocity, cycle) == Approx(6.0 * tp).epsilon(1e-6));
  // No cycle channel, or a non-finite sample: undefined.
  CHECK(std::isnan(ComputeModelMetric(m, t, force, velocity)));
  std::vector<double> broken = cycle;
  broken[5000] = kNaN;
  CHECK(std::isnan(ComputeModelMetric(m, t, force, velocity, broken)));
}

TEST_CASE("energy per cycle: offset, interpolated crossings, the first cycle dropped",
          "[report][ride]") {
  // A triangle wave (exact under linear interpolation) of period 1 s: -1 at t = n, +1 at
  // n + 0.5, sampled every 0.1 s. It rises through the offset 0.3 at t = n + 1.3/4 = n + 0.325,
  // between samples. x = t (also exact), so the integral over [a, b] is (b^2 - a^2)/2 and the
  // result checks each crossing instant to rounding.
  const auto triangle = [](double v) {
    const double phase = v - std::floor(v);
    return phase < 0.5 ? -1.0 + 4.0 * phase : 3.0 - 4.0 * phase;
  };
  const auto record = [&](double t1, std::vector<double>* t, std::vector<double>* c) {
    *t = Grid(t1, 0.1);
    c->clear();
    for (double v : *t) c->push_back(triangle(v));
  };
  const auto cycle_integral = [](double a, double b) { return 0.5 * (b * b - a * a); };
  std::vector<double> t, c;
  record(4.0, &t, &c);  // crossings 0.325, 1.325, 2.325, 3.325: three whole cycles
  const double expected = 0.5 * (cycle_integral(1.325, 2.325) + cycle_integral(2.325, 3.325));
  CHECK(EnergyPerCycle(t, t, {}, c, 0.3) == Approx(expected).epsilon(1e-12));
  // Offset 0: crossings at n + 0.25, also between samples.
  const double at_zero = 0.5 * (cycle_integral(1.25, 2.25) + cycle_integral(2.25, 3.25));
  CHECK(EnergyPerCycle(t, t, {}, c, 0.0) == Approx(at_zero).epsilon(1e-12));
  // Two whole cycles: the second alone.
  record(2.4, &t, &c);
  CHECK(EnergyPerCycle(t, t, {}, c, 0.3) == Approx(cycle_integral(1.325, 2.325)).epsilon(1e-12));
  // One whole cycle (crossings 0.325 and 1.325) is not enough: undefined.
  record(2.0, &t, &c);
  CHECK(std::isnan(EnergyPerCycle(t, t, {}, c, 0.3)));
  // A level the cycle channel never crosses: undefined.
  record(4.0, &t, &c);
  CHECK(std::isnan(EnergyPerCycle(t, t, {}, c, 1.5)));
}

}  // namespace
}  // namespace lb
