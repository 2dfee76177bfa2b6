// The 1-DOF haptic handle (models/haptic_1dof) under the sampled virtual wall
// (controllers/virtual_wall), against the passivity analysis of Colgate & Schenkel ("Passivity
// of a class of sampled-data systems: application to haptic interfaces", J. Robotic Systems
// 14(1), 1997), on the analytic reference and on Bullet:
//  (a) the energy a velocity-source user puts in per cycle is (b - K T / 2) * integral of v^2
//      (K = 0 ... 3000 N/m positive, 6000 N/m negative: the sign flips at K = 2 b / T);
//  (b) with a d-sample delay the flip moves to b = (2 d + 1) K T / 2;
//  (c) a wall damper B shifts it by B (negative B: the bound b > K T / 2 + |B|);
//  (d) free bounce, the handle pressed into the wall by a constant force: stable below
//      K_crit = 2 (b + B) / T, growing above;
//  (e) encoder quantisation and Coulomb friction change the energy (Coulomb: + 4 F_c A).
// The scenario is bench/scenarios/haptic_1dof_wall_energy.toml with overrides.

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "bench/report/ride_metrics.h"
#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

const std::string kScenario =
    std::string(LB_SOURCE_DIR) + "/bench/scenarios/haptic_1dof_wall_energy.toml";
constexpr double kB = 2.0;   // N*s/m, device damping b
constexpr double kT = 1e-3;  // s, wall period
constexpr double kV = 0.05;  // m/s, user velocity amplitude
constexpr double kF = 2.0;   // Hz, user frequency
constexpr double kPi = std::numbers::pi;

std::span<const double> Column(const Recording& rec, const std::string& name) {
  const int i = rec.Find(name);
  REQUIRE(i >= 0);
  return rec.columns[i];
}

struct Energy {
  double w = 0;       // J per cycle put in by the user (x/user/load * x/handle/velocity)
  double v2 = 0;      // m^2/s, integral of v^2 per cycle over the same cycles
  double metric = 0;  // user.energy_per_cycle of the summary
};

Energy Measure(const std::string& engine, std::vector<std::string> overrides) {
  const Scenario s = LoadScenario(kScenario, overrides);
  const RunResult run = RunScenario(s, engine);
  REQUIRE_FALSE(run.diverged);
  const Recording& rec = run.recording;
  const std::span<const double> t(rec.time);
  const auto v = Column(rec, "x/handle/velocity");
  const auto w = Column(rec, "w/user/displacement");
  Energy e;
  e.w = EnergyPerCycle(t, Column(rec, "x/user/load"), v, w, 0.0);
  e.v2 = EnergyPerCycle(t, v, v, w, 0.0);
  e.metric = Evaluate(s, run).metrics.at("user.energy_per_cycle");
  return e;
}

std::string K(double k) { return fmt::format("controller.params.stiffness={:.17g}", k); }

/// Overrides of the energy scenario: the record at 1e-5 s (the physics step) so the energy
/// integral resolves the 1 kHz force steps and the grip transients (at the scenario's 1e-4 s the
/// trapezoid error is about 1.5 % of W at K = 3000 N/m), plus `extra`.
std::vector<std::string> Fine(std::vector<std::string> extra) {
  extra.insert(extra.begin(), "record.period=1e-5");
  return extra;
}

/// |a - b| <= tol |b|, with the figures in the message.
void CheckRelative(double a, double b, double tol) {
  INFO("measured " << a << ", predicted " << b << ", relative error " << (a - b) / std::abs(b));
  CHECK(std::abs(a - b) <= tol * std::abs(b));
}

TEST_CASE("haptic_1dof: energy per cycle = (b - K T / 2) * integral of v^2", "[haptic_1dof]") {
  // Reference: exact to the O((omega T)^2) smoothness term (measured within 5e-5 relative).
  for (double k : {0.0, 1000.0, 2000.0, 3000.0, 6000.0}) {
    INFO("reference, K = " << k);
    const Energy e = Measure("reference", Fine({K(k)}));
    // The user's velocity is what the stiff grip imposes: integral of v^2 = V^2 / (2 f).
    CheckRelative(e.v2, kV * kV / (2 * kF), 0.02);
    CheckRelative(e.w, (kB - k * kT / 2) * e.v2, 0.01);
    CHECK(e.metric == Approx(e.w).epsilon(1e-12));  // the summary's figure is this integral
    CHECK((e.w > 0) == (k < 2 * kB / kT));
  }
  // Bullet: semi-implicit Euler adds a first-order term K h * integral of v^2 (measured: 6.0 %
  // of W at K = 3000 N/m with h = 1e-5 s, 0.59 % with h = 1e-6 s), so the 1 % check runs at
  // h = 1e-6 s; the sign above the bound at the scenario's h = 1e-5 s.
  for (double k : {0.0, 1000.0, 2000.0, 3000.0}) {
    INFO("bullet, h = 1e-6 s, K = " << k);
    const Energy e = Measure("bullet", Fine({K(k), "physics.step=1e-6"}));
    CheckRelative(e.w, (kB - k * kT / 2) * e.v2, 0.01);
    CHECK(e.w > 0);
  }
  const Energy above = Measure("bullet", Fine({K(6000)}));
  INFO("bullet, K = 6000: W = " << above.w);
  CHECK(above.w < 0);
  CheckRelative(above.w, (kB - 6000 * kT / 2) * above.v2, 0.08);
}

TEST_CASE("haptic_1dof: a d-sample delay moves the bound to b = (2 d + 1) K T / 2",
          "[haptic_1dof]") {
  const double bound = 2 * kB / (3 * kT);  // d = 1: 1333 N/m
  for (double k : {0.94 * bound, 1.06 * bound}) {
    INFO("d = 1, K = " << k);
    const Energy e = Measure("reference", Fine({K(k), "controller.params.delay_samples=1"}));
    CheckRelative(e.w, (kB - 3 * k * kT / 2) * e.v2, 0.01);
    CHECK((e.w > 0) == (k < bound));
  }
  // Without the delay both stiffnesses are far inside the bound 2 b / T = 4000 N/m.
  CHECK(Measure("reference", Fine({K(1.06 * bound)})).w > 0);
}

TEST_CASE("haptic_1dof: a wall damper B adds B * integral of v^2, the bound b > K T / 2 + |B|",
          "[haptic_1dof]") {
  // The backward difference B (p_k - p_{k-1}) / T takes B * sum dx_k dx_{k-1} / T ~ B * integral
  // of v^2 per cycle at the user's low frequency: W = (b + B - K T / 2) * integral of v^2. A
  // negative B moves the flip to K = 2 (b - |B|) / T (the bound's |B|); a positive one helps at
  // this frequency (the |B| of the bound is the worst case, near the Nyquist frequency).
  const std::string negative = "controller.params.damping=-0.5";
  for (double k : {2800.0, 3200.0}) {
    INFO("B = -0.5, K = " << k);
    const Energy e = Measure("reference", Fine({K(k), negative}));
    CheckRelative(e.w, (kB - 0.5 - k * kT / 2) * e.v2, 0.01);
    CHECK((e.w > 0) == (k < 2 * (kB - 0.5) / kT));
  }
  INFO("B = +0.5, K = 4500");
  const Energy e = Measure("reference", Fine({K(4500), "controller.params.damping=0.5"}));
  CheckRelative(e.w, (kB + 0.5 - 4500 * kT / 2) * e.v2, 0.01);
  CHECK(e.w > 0);  // B = 0 would give (2 - 2.25) * integral of v^2 < 0
}

/// Free bounce: no user, the handle pressed into the wall by a constant 10 N (w/handle/force)
/// and started 0.3 mm off its equilibrium p* = 10 N / K inside. Returns the ratio of the
/// oscillation amplitude late (1.5-1.8 s) to early (0.05-0.35 s).
double BounceGrowth(const std::string& engine, double k, double b_wall) {
  const double push = 10.0, x_eq = push / k;
  const std::string text = fmt::format(R"(
duration = 1.8
seed = 1
[physics]
engine = "reference"
step = 1e-5
[model]
type = "haptic_1dof"
[model.params]
initial_position = {:.17g}
[controller]
type = "virtual_wall"
period = 1e-3
[controller.params]
position = ["y/handle/position"]
normal = [-1.0]
point = [0.0]
stiffness = {:.17g}
damping = {:.17g}
jacobian = ""
[disturbances."w/handle/force"]
type = "constant"
value = {:.17g}
[record]
period = 1e-4
)",
                                       x_eq + 3e-4, k, b_wall, push);
  const Scenario s = ParseScenario(text, "free_bounce.toml");
  const RunResult run = RunScenario(s, engine);
  REQUIRE_FALSE(run.diverged);
  const auto x = Column(run.recording, "x/handle/position");
  double early = 0, late = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double t = run.recording.time[i], e = std::abs(x[i] - x_eq);
    REQUIRE(x[i] > 0);  // still inside the wall: the linear analysis applies
    if (t >= 0.05 && t <= 0.35) early = std::max(early, e);
    if (t >= 1.5) late = std::max(late, e);
  }
  return late / early;
}

TEST_CASE("haptic_1dof: free bounce stable below K_crit = 2 (b + B) / T, growing above",
          "[haptic_1dof]") {
  // The discrete closed loop's exact limits (roots of the ZOH characteristic polynomial) are
  // 4007 N/m (B = 0) and 4996 N/m (B = 0.5): within 0.2 % of 2 (b + B) / T.
  for (const char* engine : {"reference", "bullet"}) {
    for (double b_wall : {0.0, 0.5}) {
      const double k_crit = 2 * (kB + b_wall) / kT;
      const double below = BounceGrowth(engine, 0.9 * k_crit, b_wall);
      const double above = BounceGrowth(engine, 1.1 * k_crit, b_wall);
      INFO(engine << ", B = " << b_wall << ": amplitude ratio late/early " << below << " at 0.9 "
                  << "K_crit, " << above << " at 1.1 K_crit");
      // Predicted envelope exp(-(b + B - K T / 2) t / (2 m)) over 1.45 s: 0.48 / 2.1 (B = 0),
      // 0.40 / 2.5 (B = 0.5).
      CHECK(below < 0.7);
      CHECK(above > 1.5);
    }
  }
}

TEST_CASE("haptic_1dof: Coulomb friction adds 4 F_c A per cycle, quantisation shifts W slightly",
          "[haptic_1dof]") {
  // Coulomb friction (engines only: the reference is linear), same h, so the engine's own
  // first-order term cancels in the difference.
  const double fc = 0.05, amplitude = kV / (2 * kPi * kF);
  const Energy smooth = Measure("bullet", Fine({K(2000)}));
  const Energy dry =
      Measure("bullet", Fine({K(2000), fmt::format("model.params.coulomb_friction={}", fc)}));
  INFO("W " << smooth.w << " J without, " << dry.w << " J with F_c = " << fc << " N");
  CHECK(dry.w > smooth.w);  // dissipation
  CheckRelative(dry.w - smooth.w, 4 * fc * amplitude, 0.03);
  REQUIRE_THROWS_WITH(Measure("reference", {"model.params.coulomb_friction=0.05"}),
                      Catch::Contains("coulomb_friction"));

  // Encoder quantisation (floor, 1e4 and 1e5 counts/m) on the wall's position: a change that
  // shrinks with the resolution and whose sign depends on how the motion meets the grid
  // (measured: -0.26 % of W at K = 2000 N/m and +1.9 % at 6000 N/m with 1e4 counts/m); the
  // passivity verdict (the sign of W) is unchanged.
  for (double k : {2000.0, 6000.0}) {
    const double exact = Measure("reference", Fine({K(k)})).w;
    const double coarse = Measure("reference", Fine({K(k), "model.params.encoder_counts=10000"})).w;
    const double fine = Measure("reference", Fine({K(k), "model.params.encoder_counts=100000"})).w;
    INFO("K = " << k << ": W exact " << exact << ", 1e4 counts/m " << coarse << ", 1e5 " << fine);
    CHECK(coarse != exact);
    CHECK(std::abs(fine - exact) < std::abs(coarse - exact));
    CHECK(std::abs(coarse - exact) < 0.05 * std::abs(exact));
    CHECK((coarse > 0) == (exact > 0));
  }
}

TEST_CASE("haptic_1dof: the shipped scenario passes its check on the reference and Bullet",
          "[haptic_1dof]") {
  const Scenario s = LoadScenario(kScenario);
  for (const char* engine : {"reference", "bullet"}) {
    INFO(engine);
    const RunResult run = RunScenario(s, engine);
    REQUIRE_FALSE(run.diverged);
    const Summary sum = Evaluate(s, run);
    const double w = sum.metrics.at("user.energy_per_cycle");
    // 6.25e-4 J expected; the 1e-4 s record and Bullet's first-order term each move it ~2 %.
    CHECK(w == Approx(6.25e-4).epsilon(0.04));
    CHECK(sum.metric_units.at("user.energy_per_cycle") == "J");
    for (const auto& c : sum.checks) CHECK(c.passed);
  }
}

}  // namespace
}  // namespace lb
