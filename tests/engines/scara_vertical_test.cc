// The SCARA in its vertical plane (plane = "vertical", parameter_set
// "vertical_lab_arm", models/scara/README.md): the closed-form gravity torque
// G(q) against the spec's gravity gradient, an arm held by exactly G(q) stays
// put on every realisation (and one held by 98 % of it does not), the engines'
// acceleration at rest is -M^-1 G, and the horizontal default is unchanged (no
// gravity torque, gravity along the joint axes).

#include <catch2/catch.hpp>
#include <cmath>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/kinematics.h"
#include "models/model.h"
#include "models/registry.h"
#include "models/scara/scara.h"

namespace lb {
namespace {

toml::table Expand(const std::string &text) {
  const toml::table given = toml::parse(text);
  return FindModel("scara").expand(&given, "model.params", "test");
}

const char *kVertical = "parameter_set = \"vertical_lab_arm\"\npayload_mass = 0.05\n";

std::unique_ptr<Model> Make(const toml::table &params, const std::string &engine, double h) {
  ModelBuild b;
  b.engine = engine;
  b.step = h;
  return MakeModel(FindModel("scara"), params, b);
}

/// Poses (rad) away from every equilibrium: link 1 raised, link 2 folded either
/// way.
const Eigen::Vector2d kPoses[] = {{0.3, 0.9}, {-0.8, -1.2}, {2.0, 0.4}, {-1.2, 2.5}};

TEST_CASE("vertical SCARA: the closed-form G(q) is the spec's gravity gradient", "[scara]") {
  const ScaraParams p = ParamsFromTable<ScaraParams>(Expand(kVertical));
  const ModelSpec spec = BuildScaraSpec(p);
  CHECK(spec.gravity.isApprox(Eigen::Vector3d(0, -kScaraGravity, 0)));
  std::vector<Pose> poses(spec.bodies.size());
  Eigen::VectorXd gradient(2);
  for (const Eigen::Vector2d &q : kPoses) {
    INFO("q = " << q.transpose());
    ForwardKinematicsInto(spec, q, &poses);
    GravityGradientInto(spec, poses, gradient);
    const Eigen::Vector2d g = ScaraGravityTorque(p, q);
    CHECK(std::abs(g[0]) > 0.05);  // a pose with a real gravity torque
    CHECK((gradient - g).norm() < 1e-12 * (1 + g.norm()));
  }
  // The hanging pose is the stable equilibrium: no gravity torque.
  CHECK(ScaraGravityTorque(p, Eigen::Vector2d(-M_PI / 2, 0)).norm() < 1e-15);
}

TEST_CASE(
    "vertical SCARA: held by exactly G(q) the arm stays put on every "
    "realisation",
    "[scara]") {
  const toml::table params = Expand(kVertical);
  const ScaraParams p = ParamsFromTable<ScaraParams>(params);
  constexpr double h = 1e-3, duration = 0.2;
  for (const std::string &engine : ModelEngines(FindModel("scara"))) {
    for (const Eigen::Vector2d &q0 : kPoses) {
      INFO(engine << " at q = " << q0.transpose());
      const Eigen::Vector2d g = ScaraGravityTorque(p, q0);
      // Drift of the arm after `duration` with u = fraction * G(q0) held from
      // rest.
      const auto drift = [&](double fraction) {
        std::unique_ptr<Model> model = Make(params, engine, h);
        auto *mb = dynamic_cast<MultibodyModel *>(model.get());
        REQUIRE(mb != nullptr);
        Dynamics &d = mb->dynamics();
        d.Reset(q0, Eigen::Vector2d::Zero());
        const Eigen::VectorXd u = fraction * g;
        const Eigen::VectorXd w = Eigen::VectorXd::Zero(mb->disturbances().size());
        for (int k = 0; k < static_cast<int>(std::round(duration / h)); ++k) d.Step(u, w, w);
        Eigen::VectorXd q(2), v(2);
        d.GetJointState(q, v);
        return (q - q0).norm();
      };
      CHECK(drift(1.0) < 1e-8);
      // 2 % less torque: the arm sags visibly (0.5 |M^-1 0.02 G| t^2 is ~1e-3
      // rad here).
      CHECK(drift(0.98) > 1e-4);
    }
  }
}

TEST_CASE(
    "vertical SCARA: the acceleration from rest is -M^-1 G(q) on every "
    "realisation",
    "[scara]") {
  const toml::table params = Expand(kVertical);
  const ScaraParams p = ParamsFromTable<ScaraParams>(params);
  constexpr double h = 1e-5;  // one step: the acceleration of the state at the step's start
  for (const std::string &engine : ModelEngines(FindModel("scara"))) {
    for (const Eigen::Vector2d &q0 : kPoses) {
      INFO(engine << " at q = " << q0.transpose());
      std::unique_ptr<Model> model = Make(params, engine, h);
      auto *mb = dynamic_cast<MultibodyModel *>(model.get());
      REQUIRE(mb != nullptr);
      Dynamics &d = mb->dynamics();
      d.Reset(q0, Eigen::Vector2d::Zero());
      const Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
      const Eigen::VectorXd w = Eigen::VectorXd::Zero(mb->disturbances().size());
      d.Step(u, w, w);
      Eigen::VectorXd q(2), v(2);
      d.GetJointState(q, v);
      // The rate after one step from rest, v = h qdd(q0) + O(h^2).
      const Eigen::Vector2d expected =
          -ScaraMassMatrix(p, q0[1]).inverse() * ScaraGravityTorque(p, q0);
      CHECK(expected.norm() > 1.0);  // rad/s^2: gravity dominates
      CHECK((v / h - expected).norm() < 1e-3 * expected.norm());
    }
  }
}

TEST_CASE(
    "horizontal SCARA default: Lee (2008), gravity along the joint axes, "
    "no G(q)",
    "[scara]") {
  const ScaraParams p = ParamsFromTable<ScaraParams>(Expand(""));
  CHECK(p.parameter_set == "lee_2008");
  CHECK(p.plane == "horizontal");
  CHECK(p.l1 == 0.35);
  CHECK(p.m1 == 11.17);
  CHECK(p.resolver_counts == 4096);
  CHECK(p.angle_noise_bound == 0);
  const ModelSpec spec = BuildScaraSpec(p);
  CHECK(spec.gravity.isApprox(Eigen::Vector3d(0, 0, -kScaraGravity)));
  std::vector<Pose> poses(spec.bodies.size());
  Eigen::VectorXd gradient(2);
  for (const Eigen::Vector2d &q : kPoses) {
    CHECK(ScaraGravityTorque(p, q).norm() == 0);
    ForwardKinematicsInto(spec, q, &poses);
    GravityGradientInto(spec, poses, gradient);
    CHECK(gradient.norm() < 1e-12);
  }
  // plane = "vertical" on the Lee arm gives it a gravity torque; a bad plane
  // names the choices.
  const ScaraParams v = ParamsFromTable<ScaraParams>(Expand("plane = \"vertical\""));
  CHECK(v.l1 == 0.35);
  CHECK(ScaraGravityTorque(v, kPoses[0]).norm() > 10);
  CHECK_THROWS_WITH(Expand("plane = \"sideways\""),
                    Catch::Contains("horizontal") && Catch::Contains("vertical"));
  CHECK_THROWS_WITH(Expand("parameter_set = \"lee\""),
                    Catch::Contains("lee_2008") && Catch::Contains("vertical_lab_arm"));
}

const std::string kSource = std::string(LB_SOURCE_DIR) + "/";

/// The last recorded value of `channel`.
double Last(const Recording &r, const std::string &channel) {
  const int i = r.Find(channel);
  REQUIRE(i >= 0);
  return r.columns[i].back();
}

TEST_CASE("planar robot MRPID: at rest under gravity k_H e = G(q) (no integral action)",
          "[scara]") {
  const Scenario s = LoadScenario(kSource + "bench/scenarios/planar_robot_mrpid.toml");
  const ScaraParams p = ParamsFromTable<ScaraParams>(s.model.params);
  const RunResult run = RunScenario(s, "reference");
  REQUIRE_FALSE(run.diverged);
  const Recording &r = run.recording;
  const Eigen::Vector2d q(Last(r, "x/joint1/angle"), Last(r, "x/joint2/angle"));
  const Eigen::Vector2d e(Last(r, "r/joint1/angle") - q[0], Last(r, "r/joint2/angle") - q[1]);
  const Eigen::Vector2d rate(Last(r, "x/joint1/rate"), Last(r, "x/joint2/rate"));
  const Eigen::Vector2d k_h(4.7, 12.0);  // A3 gains of the scenario (the chapter's k_H)
  const Eigen::Vector2d g = ScaraGravityTorque(p, q);
  INFO("e = " << e.transpose() << " rad, G = " << g.transpose() << " N*m");
  CHECK(rate.norm() < 1e-6);                     // at rest
  CHECK(e[0] > 0.1);                             // a real sag: link 1 hangs below the set point
  CHECK(std::abs(k_h[0] * e[0] - g[0]) < 1e-5);  // N*m
  CHECK(std::abs(k_h[1] * e[1] - g[1]) < 1e-5);
  // The command equals the gravity torque it holds.
  CHECK(std::abs(Last(r, "u/joint1/torque") - g[0]) < 1e-5);
  CHECK(std::abs(Last(r, "u/joint2/torque") - g[1]) < 1e-5);
}

TEST_CASE("planar robot noisy case: the potentiometer noise fills +-angle_noise_bound", "[scara]") {
  // The study's noisy case: the PID scenario with the case's set.
  const Scenario s = LoadScenario(kSource + "bench/scenarios/planar_robot_pid.toml",
                                  {"model.params.angle_noise_bound=0.005", "duration=2.0"});
  const double bound = ParamsFromTable<ScaraParams>(s.model.params).angle_noise_bound;
  REQUIRE(bound == 0.005);
  const RunResult run = RunScenario(s, "reference");
  REQUIRE_FALSE(run.diverged);
  const Recording &r = run.recording;
  for (const char *joint : {"joint1", "joint2"}) {
    INFO(joint);
    const auto &y = r.columns[r.Find(std::string("y/") + joint + "/angle")];
    const auto &x = r.columns[r.Find(std::string("x/") + joint + "/angle")];
    double worst = 0, mean = 0;
    for (size_t k = 0; k < y.size(); ++k) {
      worst = std::max(worst, std::abs(y[k] - x[k]));
      mean += (y[k] - x[k]) / y.size();
    }
    CHECK(worst <= bound);
    CHECK(worst > 0.99 * bound);  // 2000 uniform samples reach the edge
    CHECK(std::abs(mean) < 0.05 * bound);
  }
}

}  // namespace
}  // namespace lb
