// The tracking metrics rms_error and final_error of Evaluate on synthetic records with closed
// forms: a sine error over whole periods, a ramp, a signed offset, a diverged record.

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>

#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

constexpr char kScenario[] = R"(
duration = 2.0
[physics]
engine = "reference"
step = 1e-3
[model]
type = "mass_spring"
[controller]
type = "pid"
period = 1e-3
[references."r/cart/position"]
type = "constant"
[record]
period = 1e-3
)";

/// A run whose record holds r/cart/position = r(t) and y/cart/position = y(t) on n + 1 samples
/// of spacing h from t = 0.
template <class R, class Y>
RunResult SyntheticRun(int n, double h, R r, Y y) {
  RunResult run;
  run.engine = "reference";
  Channel r_channel, y_channel;
  r_channel.name = "r/cart/position";
  y_channel.name = "y/cart/position";
  r_channel.unit = y_channel.unit = "m";
  run.recording.channels = {r_channel, y_channel};
  run.recording.columns.resize(2);
  for (int k = 0; k <= n; ++k) {
    const double t = k * h;
    run.recording.time.push_back(t);
    run.recording.columns[0].push_back(r(t));
    run.recording.columns[1].push_back(y(t));
  }
  run.simulated_s = n * h;
  return run;
}

Scenario TrackingScenario() {
  Scenario s = ParseScenario(kScenario, "tracking.toml");
  s.report.tracking = {{"r/cart/position", "y/cart/position", 0}};
  return s;
}

TEST_CASE("tracking metrics: rms_error of a sine error over whole periods is 1/sqrt(2)",
          "[report][evaluate]") {
  const Scenario s = TrackingScenario();
  // e = sin(2 pi t) over 3 periods, 400 samples per period: the trapezoidal sum of sin^2 on a
  // uniform grid over whole periods is exact.
  const double h = 1.0 / 400;
  const RunResult run = SyntheticRun(
      1200, h, [](double t) { return std::sin(2 * std::numbers::pi * t); },
      [](double) { return 0.0; });
  const Summary sum = Evaluate(s, run);
  CHECK(sum.metrics.at("cart.rms_error") == Approx(1 / std::sqrt(2.0)).epsilon(1e-12));
  CHECK(sum.metric_units.at("cart.rms_error") == "m");
  CHECK(sum.metric_units.at("cart.final_error") == "m");
  CHECK(std::abs(sum.metrics.at("cart.final_error")) < 1e-12);  // sin(6 pi)
  // The rms error lies between the mean absolute error and the peak (IAE / T = 2/pi).
  CHECK(sum.metrics.at("cart.iae") / 3.0 == Approx(2 / std::numbers::pi).epsilon(1e-4));
  CHECK(sum.metrics.at("cart.max_abs_error") == Approx(1.0).epsilon(1e-9));
}

TEST_CASE("tracking metrics: a ramp error and a signed final error", "[report][evaluate]") {
  const Scenario s = TrackingScenario();
  const int n = 500;
  const double h = 4e-3, T = n * h;  // 2 s
  // r = 3 t, y = 2 t: e = t. The trapezoidal ∫t² dt on the grid is T³/3 + T h²/6.
  const RunResult run = SyntheticRun(
      n, h, [](double t) { return 3 * t; }, [](double t) { return 2 * t; });
  const Summary sum = Evaluate(s, run);
  CHECK(sum.metrics.at("cart.rms_error") ==
        Approx(std::sqrt(T * T / 3 + h * h / 6)).epsilon(1e-12));
  CHECK(sum.metrics.at("cart.final_error") == Approx(T).epsilon(1e-12));

  // The output ends above the reference: the final error is negative (e = r - y = -0.25).
  const RunResult above = SyntheticRun(
      n, h, [](double) { return 1.0; }, [](double t) { return t < 1 ? 0.0 : 1.25; });
  const Summary a = Evaluate(s, above);
  CHECK(a.metrics.at("cart.final_error") == Approx(-0.25).epsilon(1e-12));
}

TEST_CASE("tracking metrics: a diverged run's final error is of its last finite sample",
          "[report][evaluate]") {
  const Scenario s = TrackingScenario();
  RunResult run = SyntheticRun(
      100, 1e-2, [](double) { return 1.0; }, [](double t) { return 0.5 * t; });
  run.recording.columns[1].back() = std::numeric_limits<double>::quiet_NaN();
  run.diverged = true;
  run.diverged_at = 1.0;
  run.diverged_channel = "y/cart/position";
  const Summary sum = Evaluate(s, run);
  // The last finite sample is t = 0.99: e = 1 - 0.495.
  CHECK(sum.metrics.at("cart.final_error") == Approx(1 - 0.495).epsilon(1e-12));
  CHECK(std::isfinite(sum.metrics.at("cart.rms_error")));
}

}  // namespace
}  // namespace lb
