// The FOPTD step identification on the shipped multibody plants that are not self-regulating
// (bench/tune/foptd.h): the two-mass stage (integrating: voltage -> load angle) against the
// closed form of its linear model, the frictionless SCARA (a free inertia, identified inside an
// inner rate loop) against its closed-form inertia matrix, and the quarter car's suspension
// travel (self-regulating) across the engines; each on every engine.

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "bench/scenario/scenario.h"
#include "bench/tune/foptd.h"
#include "bench/tune/tune_options.h"
#include "bench/tune/ultimate_gain.h"
#include "models/scara/scara.h"
#include "models/two_mass/two_mass.h"

namespace lb {
namespace {

using Catch::Matchers::Contains;

UltimateGainOptions Options(const std::vector<std::string>& assignments) {
  return ParseTuneOptions<UltimateGainOptions>(assignments);
}

std::string Shipped(const std::string& name) {
  return std::string(LB_SOURCE_DIR) + "/bench/scenarios/" + name + ".toml";
}

TEST_CASE("foptd models: the two-mass stage is integrating, k and L those of its linear model",
          "[tune][foptd]") {
  // Without friction the stage is linear; states [i, w_m, theta_m - theta_l, w_l]:
  //   L di/dt = V - R i - K_b w_m,
  //   J_m dw_m/dt = K_t i - B_m w_m - K_s d - B_s (w_m - w_l),   dd/dt = w_m - w_l,
  //   J_l dw_l/dt = K_s d + B_s (w_m - w_l) - B_l w_l.
  // The load rate's transfer function G(s) = c (sI - A)^{-1} b: k = G(0) = -c A^{-1} b and the
  // ramp's dead time L = -G'(0)/G(0) = -c A^{-2} b / (c A^{-1} b).
  const TwoMassParams p;
  const double jl = p.load_inertia * p.load_inertia_scale;
  Eigen::Matrix4d a;
  a << -p.resistance / p.inductance, -p.back_emf_constant / p.inductance, 0, 0,  //
      p.torque_constant / p.motor_inertia, -(p.motor_viscous + p.shaft_damping) / p.motor_inertia,
      -p.shaft_stiffness / p.motor_inertia, p.shaft_damping / p.motor_inertia,  //
      0, 1, 0, -1,                                                              //
      0, p.shaft_damping / jl, p.shaft_stiffness / jl, -(p.shaft_damping + p.load_viscous) / jl;
  const Eigen::Vector4d b(1 / p.inductance, 0, 0, 0);
  const Eigen::RowVector4d c(0, 0, 0, 1);
  const Eigen::Matrix4d inv = a.inverse();
  const double k = -(c * inv * b)(0);
  const double l = -(c * inv * inv * b)(0) / (c * inv * b)(0);
  INFO("closed form: k = " << k << " /s per V, L = " << l << " s");
  CHECK(k == Approx(23.13).epsilon(1e-3));  // K_t/(R (B_m + B_l) + K_t K_b)
  for (const char* engine : {"reference", "bullet", "ode"}) {
    INFO(engine);
    const Scenario s =
        LoadScenario(Shipped("two_mass_nctf_step"),
                     {std::string("physics.engine=") + engine, "model.params.friction=none",
                      "model.params.load_encoder_counts=0"});
    const FoptdIdentification id = IdentifyFoptd(s, Options({"foptd_step=2"})).front();
    CHECK(id.method == "step");
    CHECK(id.model.integrating);
    CHECK(id.command == "u/motor/voltage");
    // The step is held from t = 0 and sampled every 1 ms. The analytic engine is exact; the
    // engines lag by about one physics step (measured: Bullet 1.0e-4 s short).
    CHECK(id.model.k == Approx(k).epsilon(1e-5));
    const double h = s.physics.step;
    CHECK(std::abs(id.model.l - l) < (std::string(engine) == "reference" ? 1e-5 : 1.5 * h));
  }
  // With the shipped LuGre friction and encoder: the Coulomb level takes its share of the
  // torque, k = (K_t/R - F_c)/(B_m + B_l + K_t K_b/R) per volt of a 1 V step.
  const FoptdIdentification shipped =
      IdentifyFoptd(LoadScenario(Shipped("two_mass_nctf_step"), {}), Options({})).front();
  CHECK(shipped.model.integrating);
  const double kf =
      (p.torque_constant / p.resistance - p.load_coulomb) /
      (p.motor_viscous + p.load_viscous + p.torque_constant * p.back_emf_constant / p.resistance);
  CHECK(shipped.model.k == Approx(kf).epsilon(1e-4));
}

TEST_CASE("foptd models: the frictionless SCARA is identified inside an inner rate loop",
          "[tune][foptd]") {
  // Each joint damped by D: M q'' + D q' = tau. A torque step on joint j gives the rate
  // R_j(s) = e_j^T (M s + D e^{-tau s})^{-1} e_j, the damping sampled and held at the controller
  // period T_s (a backward difference, tau = T_s/2, held, another T_s/2: tau = T_s): k = 1/D and
  // L = -R_j'(0)/R_j(0) = M_jj(q0)/D - T_s. The small step keeps the pose, and so M, nearly
  // constant over the ramp (the Coriolis terms are of second order in the slow rate).
  const ScaraParams p = ScaraParameterSet("lee_2008");
  const Eigen::Matrix2d m = ScaraMassMatrix(p, 0.0);
  const double d = 10;
  for (const char* engine : {"reference", "bullet", "ode"}) {
    INFO(engine);
    const Scenario s =
        LoadScenario(Shipped("scara_tdc_step"), {std::string("physics.engine=") + engine});
    // Without the inner loop: refused, saying what to do.
    if (std::string(engine) == "bullet") {
      CHECK_THROWS_WITH(IdentifyFoptd(s, Options({"foptd=step", "max_duration=20"})),
                        Contains("double integrator") && Contains("tune.foptd_damping"));
    }
    const std::vector<FoptdIdentification> ids =
        IdentifyFoptd(s, Options({"foptd_damping=10", "loops=joint1,joint2", "foptd_step=0.1"}));
    REQUIRE(ids.size() == 2);
    const double ts = s.controller.period;
    for (int j = 0; j < 2; ++j) {
      INFO("joint " << j + 1);
      CHECK(ids[j].model.integrating);
      CHECK(ids[j].damping == d);
      CHECK(ids[j].model.k == Approx(1 / d).epsilon(1e-4));
      // Measured: joint 1 to 2e-5, joint 2 to 1.2e-3 (its pose moves 0.01 rad/s x 25 s).
      CHECK(ids[j].model.l == Approx(m(j, j) / d - ts).epsilon(2e-3));
    }
  }
}

TEST_CASE("foptd models: the quarter car's suspension travel has a FOPTD model on every engine",
          "[tune][foptd]") {
  // The body acceleration the shipped loop measures has static gain 0 (refused, pointing at the
  // other measurements); the travel does not. The road is flattened: the bump would be read
  // as part of the response.
  // The travel's reference r/suspension/position (a source the scenario lacks) held at 0.
  const std::vector<std::string> flat = {"disturbances.\"w/road/height\".amplitude=0",
                                         "references.\"r/suspension/position\".type=constant"};
  const Scenario base = LoadScenario(Shipped("quarter_car_bump_pid"), flat);
  // A measurement alone takes its own reference, which this scenario has no source for.
  CHECK_THROWS_WITH(
      IdentifyFoptd(LoadScenario(Shipped("quarter_car_bump_pid"), {}),
                    Options({"measurement=y/suspension/position"})),
      Contains("r/suspension/position") && Contains("no source") && Contains("[references"));
  // One run of 200 s (the slow tail of the travel needs ~190 s to settle to 1e-6).
  CHECK_THROWS_WITH(IdentifyFoptd(base, Options({"duration=200"})),
                    Contains("static gain 0") && Contains("y/suspension/position"));
  // The engines hold the oil column's force over a step, which costs them phase at first order
  // in h (the shipped scenario's K_u shows the same): their L converges to the analytic
  // reference's, the error halving with h.
  const auto identify = [&](const std::string& engine, const std::string& step) {
    std::vector<std::string> set = flat;
    set.push_back("physics.engine=" + engine);
    set.push_back("physics.step=" + step);
    const Scenario s = LoadScenario(Shipped("quarter_car_bump_pid"), set);
    const FoptdIdentification id =
        IdentifyFoptd(s, Options({"measurement=y/suspension/position", "duration=200"})).front();
    CHECK_FALSE(id.model.integrating);
    CHECK(id.model.k > 0);
    CHECK(id.model.l > 0);
    return id.model;
  };
  const FoptdModel exact = identify("reference", "1e-4");
  const FoptdModel ode = identify("ode", "1e-4");
  const FoptdModel bullet = identify("bullet", "1e-4");
  const FoptdModel bullet_half = identify("bullet", "5e-5");
  for (const FoptdModel& e : {ode, bullet, bullet_half}) {
    CHECK(e.k == Approx(exact.k).epsilon(1e-6));  // the static gain has no phase to lose
    CHECK(e.t == Approx(exact.t).epsilon(0.01));
    CHECK(e.l == Approx(exact.l).epsilon(0.03));
  }
  CHECK(ode.l == Approx(bullet.l).epsilon(1e-6));  // the two engines' step is the same
  const double ratio = (bullet_half.l - exact.l) / (bullet.l - exact.l);
  INFO("L: reference " << exact.l << ", Bullet " << bullet.l << " (h = 1e-4), " << bullet_half.l
                       << " (h = 5e-5)");
  CHECK(ratio > 0.4);
  CHECK(ratio < 0.6);
}

}  // namespace
}  // namespace lb
