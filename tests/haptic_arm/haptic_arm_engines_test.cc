// Bullet and ODE close the parallelogram and follow the closed-form reference on the open-loop
// scenario (bench/scenarios/haptic_arm_open_loop.toml): first order in h, inside a tube scaled
// to h, with the closure gap bounded. The motors' reflected rotor inertia (armature on joints
// 1-3) is on: the engines fold it into the base, upper arm and rear crank exactly
// (models/engines.h), the reference adds it to M.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

struct Errors {
  double angle = 0;  ///< rad, worst |theta_engine - theta_reference| over joints 1..3
  double gap = 0;    ///< m, worst x/parallelogram/gap of the engine
};

Errors MaxError(const std::string& engine, const std::string& h) {
  const Scenario s =
      LoadScenario(std::string(LB_SOURCE_DIR) + "/bench/scenarios/haptic_arm_open_loop.toml",
                   {"physics.step=" + h});
  const RunResult e = RunScenario(s, engine);
  const RunResult r = RunScenario(s, "reference");
  REQUIRE_FALSE(e.diverged);
  REQUIRE_FALSE(r.diverged);
  REQUIRE(e.recording.rows() == r.recording.rows());
  Errors out;
  for (const char* channel : {"x/joint1/angle", "x/joint2/angle", "x/joint3/angle"}) {
    const int ei = e.recording.Find(channel), ri = r.recording.Find(channel);
    REQUIRE(ei >= 0);
    REQUIRE(ri >= 0);
    for (size_t k = 0; k < e.recording.rows(); ++k) {
      out.angle =
          std::max(out.angle, std::abs(e.recording.columns[ei][k] - r.recording.columns[ri][k]));
    }
  }
  const int gi = e.recording.Find("x/parallelogram/gap");
  REQUIRE(gi >= 0);
  for (double g : e.recording.columns[gi]) out.gap = std::max(out.gap, g);
  return out;
}

TEST_CASE("haptic_arm: Bullet and ODE follow the reference at first order in h, the loop closed",
          "[haptic_arm][engines]") {
  for (const char* engine : {"bullet", "ode"}) {
    const Errors coarse = MaxError(engine, "2e-4");
    const Errors fine = MaxError(engine, "1e-4");
    INFO(engine << ": angle error " << coarse.angle << " rad at 2e-4 s, " << fine.angle
                << " rad at 1e-4 s; closure gap " << coarse.gap << " m, " << fine.gap << " m");
    // First order: halving h halves the error.
    CHECK(coarse.angle / fine.angle == Approx(2).margin(0.3));
    // The tube: the joint rates reach ~1 rad/s; a first-order step errs by ~v h per unit time
    // of the 3 s run (measured: Bullet 7.1e-5, ODE 4.6e-5 rad at 1e-4 s).
    CHECK(fine.angle < 1.0 * 1e-4 * 3.0);
    // The loop stays closed: the constraint drift is bounded (Bullet ~2e-9, ODE ~2e-10 m).
    CHECK(fine.gap < 1e-7);
    CHECK(fine.gap > 0);  // a real constraint solve, not the reference's exact manifold
  }
}

}  // namespace
}  // namespace lb
