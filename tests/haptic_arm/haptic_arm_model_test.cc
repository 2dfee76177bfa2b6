// The haptic_arm model (models/haptic_arm/README.md): the spec's closed chain reproduces the
// closed-form M, N and tip of Cavusoglu, Feygin & Tendick (2002); the reference's closed-form
// body poses equal the spec's kinematics; the reference conserves energy with friction off;
// the apparent tip mass; parameter sets; bad input names the key.

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>

#include "bench/core/error.h"
#include "models/haptic_arm/haptic_arm.h"
#include "models/haptic_arm/haptic_arm_reference.h"
#include "models/kinematics.h"
#include "models/registry.h"

namespace lb {
namespace {

toml::table Expand(const std::string& text) {
  const toml::table given = toml::parse(text);
  return HapticArmModelEntry().expand(&given, "model.params", "test.toml");
}

HapticArmModelParams Params(const std::string& text = "") {
  return HapticArmParamsFromTable(Expand(text));
}

/// The tree coordinates (5) on the parallelogram manifold for theta.
Eigen::VectorXd TreeQ(const Eigen::Vector3d& th) {
  Eigen::VectorXd q(5);
  q << th[0], th[1], th[2], th[2] - th[1], th[1] - th[2];
  return q;
}

/// d q_tree / d theta (5 x 3).
Eigen::MatrixXd TreeMap() {
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(5, 3);
  g.topRows<3>().setIdentity();
  g.row(3) << 0, -1, 1;
  g.row(4) << 0, 1, -1;
  return g;
}

/// The tree mass matrix of the spec (with its armature: KineticEnergy includes 1/2 J v^2) by
/// polarisation of KineticEnergy.
Eigen::MatrixXd TreeMass(const ModelSpec& spec, const Eigen::VectorXd& q) {
  const int n = spec.num_joints();
  Eigen::MatrixXd m(n, n);
  auto t = [&](const Eigen::VectorXd& v) { return KineticEnergy(spec, q, v); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::VectorXd ei = Eigen::VectorXd::Unit(n, i), ej = Eigen::VectorXd::Unit(n, j);
      m(i, j) = t(ei + ej) - t(ei) - t(ej);
    }
    m(i, i) = 2 * t(Eigen::VectorXd::Unit(n, i));
  }
  return m;
}

/// Random configurations inside the joint limits.
std::vector<Eigen::Vector3d> Workspace(const HapticArmModelParams& p, int count) {
  std::mt19937 rng(11);
  std::vector<Eigen::Vector3d> out;
  while (static_cast<int>(out.size()) < count) {
    Eigen::Vector3d th;
    for (int j = 0; j < 3; ++j) {
      th[j] = std::uniform_real_distribution<double>(p.lower_limits[j], p.upper_limits[j])(rng);
    }
    if (std::abs(th[2] - th[1]) < 1.3) out.push_back(th);
  }
  return out;
}

TEST_CASE("haptic_arm: the spec's closed chain has the closed-form mass matrix", "[haptic_arm]") {
  for (const char* set : {"cavusoglu_1_5", "scaled_1_0"}) {
    const HapticArmModelParams p = Params(std::string("parameter_set = \"") + set + "\"");
    const ModelSpec spec = BuildHapticArmSpec(p);
    const Eigen::MatrixXd g = TreeMap();
    double worst = 0;
    for (const Eigen::Vector3d& th : Workspace(p, 200)) {
      const Eigen::VectorXd q = TreeQ(th);
      // The parallelogram relation closes the loop exactly.
      REQUIRE(ClosureGaps(spec, q)[0] < 1e-15);
      // The tree rates along the manifold satisfy the closure Jacobian.
      REQUIRE((ClosureJacobian(spec, q) * g).norm() < 1e-14);
      const Eigen::Matrix3d m = g.transpose() * TreeMass(spec, q) * g;
      Eigen::Matrix3d expected = HapticArmMass(HapticArmDynamicsParams(p), th);
      expected.diagonal() += HapticArmArmature(p);
      const double err = (m - expected).norm() / expected.norm();
      worst = std::max(worst, err);
      REQUIRE(err < 1e-10);
    }
    INFO(set << ": worst relative |M_spec - M_closed|: " << worst);
    CHECK(worst < 1e-10);
  }
}

TEST_CASE("haptic_arm: the spec's bodies are physical rigid bodies", "[haptic_arm]") {
  const HapticArmModelParams p = Params();
  const ModelSpec spec = BuildHapticArmSpec(p);
  for (const BodySpec& b : spec.bodies) {
    INFO(b.name);
    const Eigen::Vector3d i = b.inertia.diagonal();
    CHECK(i.minCoeff() > 0);
    for (int k = 0; k < 3; ++k) CHECK(i[k] <= i[(k + 1) % 3] + i[(k + 2) % 3] + 1e-15);
  }
  // The published upper-arm and rear-crank moments break the triangle inequality about the
  // hinge axis after the parallel-axis shift (README, "Body placement"): by these amounts.
  const HapticArmBodyInertias in = HapticArmRigidBodyInertias(p);
  CHECK(in.upper_arm_excess == Approx(0.439e-4).margin(0.005e-4));
  CHECK(in.rear_crank_excess == Approx(0.235e-4).margin(0.005e-4));
  // The published upper arm itself: xx > yy + zz about the shoulder.
  CHECK(p.inertia_be[0] > p.inertia_be[1] + p.inertia_be[2]);
}

TEST_CASE("haptic_arm: the spec's gravity potential gives the closed-form gravity torque",
          "[haptic_arm]") {
  const HapticArmModelParams p = Params();
  const ModelSpec spec = BuildHapticArmSpec(p);
  const HapticArmParams d = HapticArmDynamicsParams(p);
  for (const Eigen::Vector3d& th : Workspace(p, 100)) {
    Eigen::Vector3d n;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d tp = th, tm = th;
      tp[k] += h;
      tm[k] -= h;
      // Along the constrained manifold: the dependent joints move with theta.
      n[k] = (GravityPotential(spec, TreeQ(tp)) - GravityPotential(spec, TreeQ(tm))) / (2 * h);
    }
    const Eigen::Vector3d expected = HapticArmGravity(d, th);
    REQUIRE((n - expected).norm() < 1e-8);
  }
}

TEST_CASE("haptic_arm: the spec's tip is the closed-form tip, the world origin at theta = 0",
          "[haptic_arm]") {
  const HapticArmModelParams p = Params();
  const ModelSpec spec = BuildHapticArmSpec(p);
  REQUIRE(spec.points.size() == 1);
  const PointSpec& tip = spec.points[0];
  CHECK(tip.name == "tip");
  CHECK(ForwardKinematics(spec, TreeQ(Eigen::Vector3d::Zero()))[tip.body].Apply(tip.point).norm() <
        1e-15);
  const HapticArmParams d = HapticArmDynamicsParams(p);
  for (const Eigen::Vector3d& th : Workspace(p, 100)) {
    const Eigen::VectorXd q = TreeQ(th);
    const Eigen::Vector3d x = ForwardKinematics(spec, q)[tip.body].Apply(tip.point);
    REQUIRE((x - HapticArmTip(d, th)).norm() < 1e-14);
    // The tip Jacobian through the closure equals the closed-form J.
    const Eigen::MatrixXd j = PointJacobian(spec, q, tip.body, tip.point) * TreeMap();
    REQUIRE((j - HapticArmJacobian(d, th)).norm() < 1e-13);
  }
}

TEST_CASE("haptic_arm: the reference's closed-form body poses equal the spec's kinematics",
          "[haptic_arm]") {
  for (const char* set : {"cavusoglu_1_5", "scaled_1_0"}) {
    const HapticArmModelParams p = Params(std::string("parameter_set = \"") + set + "\"");
    const ModelSpec spec = BuildHapticArmSpec(p);
    for (const Eigen::Vector3d& th : Workspace(p, 50)) {
      std::vector<Pose> poses;
      HapticArmBodyPoses(p, th, &poses);
      const std::vector<Pose> fk = ForwardKinematics(spec, TreeQ(th));
      REQUIRE(poses.size() == fk.size());
      for (size_t b = 0; b < fk.size(); ++b) {
        INFO(set << " body " << spec.bodies[b].name);
        REQUIRE((poses[b].position - fk[b].position).norm() < 1e-14);
        REQUIRE(poses[b].orientation.angularDistance(fk[b].orientation) < 1e-12);
      }
    }
  }
}

TEST_CASE("haptic_arm: the reference conserves energy with friction and actuators off",
          "[haptic_arm]") {
  // The conservative overrides; the plant alone: inertia, gravity (which tips the
  // over-balanced forearm over) and the undamped travel stops it integrates itself.
  std::string overrides;
  for (const std::string& o : HapticArmModelEntry().conservative) overrides += o + "\n";
  const HapticArmModelParams p =
      Params(overrides + "initial_angles = [0.2, 0.3, -0.2]\ninitial_rates = [1.0, -0.8, 0.6]\n");
  ModelSpec spec = BuildHapticArmSpec(p);
  AssembleClosures(&spec);
  std::unique_ptr<Plant> plant = MakeHapticArmReferencePlant(p, 1e-4);
  Eigen::VectorXd q = InitialPositions(spec), v = InitialRates(spec);
  plant->SetState(q, v);
  auto energy = [&] {
    double stops = 0;
    for (int j = 0; j < 3; ++j) {
      const double x = q[j] > p.upper_limits[j]   ? q[j] - p.upper_limits[j]
                       : q[j] < p.lower_limits[j] ? q[j] - p.lower_limits[j]
                                                  : 0.0;
      stops += 0.5 * p.stop_stiffness * x * x;
    }
    return KineticEnergy(spec, q, v) + GravityPotential(spec, q) + stops;  // KE has the armature
  };
  const double e0 = energy(), k0 = energy() - GravityPotential(spec, q);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(5);
  double worst = 0, worst_gap = 0, deepest = 0;
  for (int k = 0; k < 10000; ++k) {  // 1 s
    plant->Step(tau);
    plant->GetState(q, v);
    for (int j = 0; j < 3; ++j) {
      deepest = std::max({deepest, q[j] - p.upper_limits[j], p.lower_limits[j] - q[j]});
    }
    worst = std::max(worst, std::abs(energy() - e0));
    worst_gap = std::max(worst_gap, ClosureGaps(spec, q)[0]);
  }
  INFO("energy drift " << worst << " J of kinetic energy " << k0 << " J; deepest on a stop "
                       << deepest << " rad");
  CHECK(deepest > 0);  // the forearm falls onto a stop and bounces
  CHECK(worst < 1e-9 * k0);
  CHECK(worst_gap < 1e-15);  // the reference lives on the manifold
}

TEST_CASE("haptic_arm: apparent tip mass at theta = 0 without rotor inertia", "[haptic_arm]") {
  const HapticArmModelParams p = Params("rotor_inertia = 0.0");
  const ModelSpec spec = BuildHapticArmSpec(p);
  const Eigen::MatrixXd g = TreeMap();
  const Eigen::VectorXd q = TreeQ(Eigen::Vector3d::Zero());
  const Eigen::Matrix3d m = g.transpose() * TreeMass(spec, q) * g;
  const Eigen::Matrix3d j = PointJacobian(spec, q, 3, spec.points[0].point) * g;
  const Eigen::Matrix3d lambda = (j * m.inverse() * j.transpose()).inverse();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(lambda);
  const Eigen::Vector3d grams = 1e3 * eig.eigenvalues();
  INFO("apparent tip mass eigenvalues " << grams.transpose() << " g");
  // Cavusoglu et al. (2002): 32, 53, 77 g (to the gram).
  CHECK(grams[0] == Approx(32).margin(1));
  CHECK(grams[1] == Approx(53).margin(1));
  CHECK(grams[2] == Approx(77).margin(1));
}

TEST_CASE("haptic_arm: the reflected rotor inertia is J_m eta^2 on joints 1..3", "[haptic_arm]") {
  const ModelSpec spec = BuildHapticArmSpec(Params());
  CHECK(spec.joints[0].armature == Approx(1.03e-6 * 13.3 * 13.3).epsilon(1e-12));
  CHECK(spec.joints[1].armature == Approx(1.03e-6 * 11.2 * 11.2).epsilon(1e-12));
  CHECK(spec.joints[2].armature == Approx(1.03e-6 * 11.2 * 11.2).epsilon(1e-12));
  CHECK(spec.joints[3].armature == 0);
  CHECK(spec.joints[4].armature == 0);
  const ModelSpec off = BuildHapticArmSpec(Params("rotor_inertia = 0.0"));
  for (const JointSpec& j : off.joints) CHECK(j.armature == 0);
}

TEST_CASE("haptic_arm: actuators are current amplifiers limited by the motor torque",
          "[haptic_arm]") {
  for (const char* limit : {"stall", "continuous"}) {
    const ModelSpec spec =
        BuildHapticArmSpec(Params(std::string("torque_limit = \"") + limit + "\""));
    const double motor = std::string(limit) == "stall" ? 0.129 : 0.0286;
    REQUIRE(spec.actuators.size() == 3);
    const double gears[3] = {13.3, 11.2, 11.2};
    for (int j = 0; j < 3; ++j) {
      const ActuatorSpec& a = spec.actuators[j];
      CHECK(a.command == "u/joint" + std::to_string(j + 1) + "/torque");
      const auto* amp = std::get_if<CurrentAmplifier>(&a.type);
      REQUIRE(amp != nullptr);
      CHECK(amp->torque_constant == 0.0234);
      CHECK(amp->current_limit == Approx(motor / 0.0234));
      CHECK(a.gear == gears[j]);
      CHECK(a.effort_limit == Approx(motor * gears[j]));
    }
  }
}

TEST_CASE("haptic_arm: the scaled_1_0 set and overrides of a set", "[haptic_arm]") {
  const HapticArmModelParams p = Params("parameter_set = \"scaled_1_0\"\nm_a = 0.03");
  CHECK(p.l1 == 0.14);
  CHECK(p.l2 == 0.14);
  CHECK(p.l3 == Approx(0.0325 * 0.14 / 0.215));
  CHECK(p.m_a == 0.03);  // the key given overrides the set
  CHECK(p.m_be == Approx(0.2359 * 0.14 / 0.215));
  const double r = 0.14 / 0.17;
  CHECK(p.inertia_df[0] == Approx(7.11e-4 * r * r * r));
  // The scaled arm is assembled at theta = 0 with its tip at the origin.
  const ModelSpec spec = BuildHapticArmSpec(p);
  CHECK(ClosureGaps(spec, TreeQ(Eigen::Vector3d::Zero()))[0] < 1e-15);
}

TEST_CASE("haptic_arm: bad input is a ConfigError naming model.params.<key>", "[haptic_arm]") {
  auto message = [](const std::string& text) -> std::string {
    try {
      Expand(text);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  for (const char* key : {"l1", "l2", "l3"}) {
    const std::string m = message(std::string(key) + " = 0.0");
    INFO(m);
    CHECK(m.find("model.params") != std::string::npos);
    CHECK(m.find(key) != std::string::npos);
  }
  {
    const std::string m = message("l1 = -0.1");
    INFO(m);
    CHECK(m.find("l1") != std::string::npos);
  }
  {
    const std::string m = message("initial_angles = [0.0, 1.5, 0.0]");
    INFO(m);
    CHECK(m.find("model.params") != std::string::npos);
    CHECK(m.find("initial_angles") != std::string::npos);
    CHECK(m.find("limits") != std::string::npos);
  }
  {
    const std::string m = message("parameter_set = \"premium\"");
    INFO(m);
    CHECK(m.find("parameter_set") != std::string::npos);
    CHECK(m.find("cavusoglu_1_5") != std::string::npos);
  }
  {
    const std::string m = message("user = \"robot\"");
    INFO(m);
    CHECK(m.find("user") != std::string::npos);
  }
  {
    const std::string m = message("gear = [13.3, 11.2]");
    INFO(m);
    CHECK(m.find("gear") != std::string::npos);
  }
  CHECK(message("no_such_key = 1").find("no_such_key") != std::string::npos);
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

TEST_CASE("haptic_arm: the simulated users are declared at the tip", "[haptic_arm]") {
  {
    const HapticArmModelParams p = Params("user = \"velocity\"\ninitial_angles = [0.1, 0.2, 0.3]");
    const ModelSpec spec = BuildHapticArmSpec(p);
    const PointCoupling* user = nullptr;
    for (const ForceElement& f : spec.forces) {
      if (const auto* c = std::get_if<PointCoupling>(&f)) user = c;
    }
    REQUIRE(user != nullptr);
    CHECK(user->name == "user");
    CHECK(user->body == 3);
    CHECK(user->disturbance == "w/user/displacement");
    CHECK(user->stiffness == 2e4);
    CHECK(user->damping == 20);
    CHECK((user->axis - Eigen::Vector3d::UnitZ()).norm() == 0);
    // The anchor is the tip's initial position: no force at w = 0.
    const Eigen::Vector3d th(0.1, 0.2, 0.3);
    const Eigen::Vector3d tip = ForwardKinematics(spec, TreeQ(th))[3].Apply(user->point);
    CHECK((user->anchor - tip).norm() < 1e-15);
    const std::vector<ModelMetric> metrics = HapticArmUserEnergyMetrics(p);
    REQUIRE(metrics.size() == 1);
    CHECK(metrics[0].name == "user.energy_per_cycle");
    CHECK(metrics[0].kind == "energy_per_cycle");
    CHECK(metrics[0].channel == "x/user/power");
  }
  {
    const HapticArmModelParams p = Params("user = \"hand\"\nhand_target = [0.0, 0.0, 0.02]");
    const ModelSpec spec = BuildHapticArmSpec(p);
    const HandModel* hand = nullptr;
    for (const ForceElement& f : spec.forces) {
      if (const auto* h = std::get_if<HandModel>(&f)) hand = h;
    }
    REQUIRE(hand != nullptr);
    CHECK(hand->name == "hand");
    CHECK(hand->mass == 0.1);
    CHECK(hand->contact_stiffness == 800);
    CHECK(hand->drive_stiffness == 60);
    CHECK(hand->target.z() == 0.02);
    CHECK(HapticArmUserEnergyMetrics(p).empty());
  }
  const ModelSpec none = BuildHapticArmSpec(Params());
  for (const ForceElement& f : none.forces) {
    CHECK_FALSE(std::holds_alternative<PointCoupling>(f));
    CHECK_FALSE(std::holds_alternative<HandModel>(f));
  }
}

}  // namespace
}  // namespace lb
