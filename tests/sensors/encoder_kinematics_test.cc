// Encoder kinematics (models/sensors.h, EncoderKinematicsSpec): the tip position, its Jacobian
// and the gravity torques of a planar 2-link arm against forward kinematics, finite differences
// and the closed form; the same through a parallelogram closure against finite differences
// along the constrained manifold (the exact parallelogram relation); encoder quantisation (the
// reading is the kinematics at whole counts); the truth channel at the true configuration;
// the allocation-free kinematics it uses against the allocating functions; validation.

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "models/kinematics.h"
#include "models/sensors.h"
#include "tests/kinematics/closed_chain_specs.h"
#include "tests/sensors/arm_specs.h"

namespace lb {
namespace {

using Catch::Matchers::Contains;
using Kind = EncoderKinematicsQuantity;
constexpr double kPi = std::numbers::pi;

EncoderKinematicsSpec Point(const std::string& channel, int body, const Eigen::Vector3d& point,
                            const Eigen::Vector3d& axis, const std::string& truth = "") {
  EncoderKinematicsSpec e;
  e.channel = channel;
  e.truth = truth;
  e.quantity = Kind::kPointPosition;
  e.body = body;
  e.point = point;
  e.axis = axis;
  return e;
}

EncoderKinematicsSpec Jacobian(const std::string& channel, int body, const Eigen::Vector3d& point,
                               const Eigen::Vector3d& axis, int joint) {
  EncoderKinematicsSpec e = Point(channel, body, point, axis);
  e.quantity = Kind::kPointJacobian;
  e.joint = joint;
  return e;
}

EncoderKinematicsSpec Gravity(const std::string& channel, int joint,
                              const std::string& truth = "") {
  EncoderKinematicsSpec e;
  e.channel = channel;
  e.truth = truth;
  e.quantity = Kind::kGravityTorque;
  e.joint = joint;
  return e;
}

JointSensorSpec Encoder(const std::string& channel, int joint, int counts, double gear) {
  return {channel, joint, SensorQuantity::kPosition, counts, gear, 0};
}

const char* kAxes[3] = {"x", "y", "z"};

/// Adds y/tip/<a>, y/tip/jacobian_<a>_<joint> for a in x, y, z and every independent joint,
/// and y/<joint>/gravity_torque, in that order.
void AddTipSensors(ModelSpec* spec, int body, const Eigen::Vector3d& tip) {
  for (int a = 0; a < 3; ++a) {
    spec->sensors.push_back(Point(std::string("y/tip/") + kAxes[a], body, tip,
                                  Eigen::Vector3d::Unit(a), std::string("x/tip_true/") + kAxes[a]));
  }
  for (int a = 0; a < 3; ++a) {
    for (int j = 0; j < spec->num_joints(); ++j) {
      if (spec->joints[j].dependent) continue;
      spec->sensors.push_back(
          Jacobian("y/tip/jacobian_" + std::string(kAxes[a]) + "_" + spec->joints[j].name, body,
                   tip, Eigen::Vector3d::Unit(a), j));
    }
  }
  for (int j = 0; j < spec->num_joints(); ++j) {
    if (spec->joints[j].dependent) continue;
    const std::string& name = spec->joints[j].name;
    spec->sensors.push_back(
        Gravity("y/" + name + "/gravity_torque", j, "x/" + name + "/gravity_torque"));
  }
}

struct Readings {
  Eigen::VectorXd y, x;
  double At(const Sensors& s, const std::string& name) const {
    const int i = s.layout().Find(name);
    REQUIRE(i >= 0);
    return y[i];
  }
  double TruthAt(const Sensors& s, const std::string& name) const {
    const int i = s.truth_layout().Find(name);
    REQUIRE(i >= 0);
    return x[i];
  }
};

Readings Read(Sensors& sensors, const Eigen::VectorXd& q) {
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(q.size());
  Readings r{Eigen::VectorXd(sensors.layout().size()),
             Eigen::VectorXd(sensors.truth_layout().size())};
  sensors.Measure({&q, &v}, r.y);
  sensors.Truth({&q, &v}, r.x);
  return r;
}

Eigen::Vector3d Tip(const ModelSpec& spec, const Eigen::VectorXd& q, int body,
                    const Eigen::Vector3d& point) {
  return ForwardKinematics(spec, q)[body].Apply(point);
}

// ---- A tree: the planar 2-link arm ----

TEST_CASE("encoder kinematics: a 2-link arm's tip, Jacobian and gravity torques (no closures)",
          "[sensors][encoder_kinematics]") {
  ModelSpec spec = testing::TwoLinkArm();
  const Eigen::Vector3d tip(testing::kLink2, 0, 0);
  AddTipSensors(&spec, 1, tip);
  REQUIRE_NOTHROW(spec.Validate());
  Sensors sensors(spec, 1e-3, 7);
  CHECK(sensors.layout()[sensors.layout().Find("y/tip/x")].unit == "m");
  CHECK(sensors.layout()[sensors.layout().Find("y/tip/jacobian_y_elbow")].unit == "m/rad");
  CHECK(sensors.layout()[sensors.layout().Find("y/shoulder/gravity_torque")].unit == "N*m");

  for (const auto& [q1, q2] : {std::pair{0.3, -0.7}, std::pair{-1.2, 2.0}, std::pair{2.5, 0.4}}) {
    INFO("q = " << q1 << ", " << q2);
    const Eigen::Vector2d q(q1, q2);
    const Readings r = Read(sensors, q);
    // Position: the closed form of the planar arm (no encoder: exact).
    CHECK(
        r.At(sensors, "y/tip/x") ==
        Approx(testing::kLink1 * std::cos(q1) + testing::kLink2 * std::cos(q1 + q2)).margin(1e-15));
    CHECK(
        r.At(sensors, "y/tip/y") ==
        Approx(testing::kLink1 * std::sin(q1) + testing::kLink2 * std::sin(q1 + q2)).margin(1e-15));
    CHECK(r.At(sensors, "y/tip/z") == Approx(0).margin(1e-15));
    // Jacobian: central differences of forward kinematics.
    const double h = 1e-6;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d dq = Eigen::Vector2d::Zero();
      dq[j] = h;
      const Eigen::Vector3d fd = (Tip(spec, q + dq, 1, tip) - Tip(spec, q - dq, 1, tip)) / (2 * h);
      for (int a = 0; a < 3; ++a) {
        const std::string name =
            "y/tip/jacobian_" + std::string(kAxes[a]) + "_" + spec.joints[j].name;
        INFO(name);
        CHECK(r.At(sensors, name) == Approx(fd[a]).margin(1e-9));
      }
    }
    // Gravity torques: the closed form and central differences of the potential.
    const double g = testing::kArmGravity;
    const double g2 = testing::kMass2 * g * testing::kCom2 * std::cos(q1 + q2);
    const double g1 =
        (testing::kMass1 * testing::kCom1 + testing::kMass2 * testing::kLink1) * g * std::cos(q1) +
        g2;
    CHECK(r.At(sensors, "y/shoulder/gravity_torque") == Approx(g1).epsilon(1e-12));
    CHECK(r.At(sensors, "y/elbow/gravity_torque") == Approx(g2).margin(1e-12));
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d dq = Eigen::Vector2d::Zero();
      dq[j] = h;
      const double fd = (GravityPotential(spec, q + dq) - GravityPotential(spec, q - dq)) / (2 * h);
      CHECK(r.At(sensors, "y/" + spec.joints[j].name + "/gravity_torque") ==
            Approx(fd).margin(1e-8));
    }
    // Without encoders the truth channel reads the same.
    CHECK(r.TruthAt(sensors, "x/tip_true/x") == r.At(sensors, "y/tip/x"));
    CHECK(r.TruthAt(sensors, "x/elbow/gravity_torque") == r.At(sensors, "y/elbow/gravity_torque"));
  }
}

TEST_CASE(
    "encoder kinematics: with encoders the 2-link arm reads its kinematics at floor-"
    "quantised angles, the truth at the true angles",
    "[sensors][encoder_kinematics]") {
  ModelSpec spec = testing::TwoLinkArm();
  const Eigen::Vector3d tip(testing::kLink2, 0, 0);
  // A coarse encoder so that quantisation is visible: 64 counts/rev at a motor geared 2:1,
  // 256 counts/rev direct on the elbow.
  spec.sensors = {Encoder("y/shoulder/angle", 0, 64, 2), Encoder("y/elbow/angle", 1, 256, 1)};
  AddTipSensors(&spec, 1, tip);
  Sensors sensors(spec, 1e-3, 7);
  const double res1 = 2 * kPi / 128, res2 = 2 * kPi / 256;
  for (const auto& [q1, q2] : {std::pair{0.3, -0.7}, std::pair{-1.2, 2.0}}) {
    const Eigen::Vector2d q(q1, q2);
    const Eigen::Vector2d qe(res1 * std::floor(q1 / res1), res2 * std::floor(q2 / res2));
    REQUIRE((qe - q).cwiseAbs().maxCoeff() > 1e-3);  // the quantisation is not negligible
    const Readings r = Read(sensors, q);
    CHECK(r.At(sensors, "y/shoulder/angle") == qe[0]);
    const Eigen::Vector3d p = Tip(spec, qe, 1, tip), p_true = Tip(spec, q, 1, tip);
    const Eigen::MatrixXd jac = PointJacobian(spec, qe, 1, tip);
    for (int a = 0; a < 3; ++a) {
      CHECK(r.At(sensors, std::string("y/tip/") + kAxes[a]) == Approx(p[a]).margin(1e-15));
      CHECK(r.TruthAt(sensors, std::string("x/tip_true/") + kAxes[a]) ==
            Approx(p_true[a]).margin(1e-15));
      CHECK(r.At(sensors, "y/tip/jacobian_" + std::string(kAxes[a]) + "_elbow") ==
            Approx(jac(a, 1)).margin(1e-15));
    }
    const double g = testing::kArmGravity;
    CHECK(r.At(sensors, "y/elbow/gravity_torque") ==
          Approx(testing::kMass2 * g * testing::kCom2 * std::cos(qe[0] + qe[1])).margin(1e-12));
    CHECK(r.TruthAt(sensors, "x/elbow/gravity_torque") ==
          Approx(testing::kMass2 * g * testing::kCom2 * std::cos(q1 + q2)).margin(1e-12));
  }
}

// ---- Through the closure: the parallelogram arm ----

TEST_CASE(
    "encoder kinematics: the parallelogram arm's tip, Jacobian and gravity torques "
    "follow the closed chain (finite differences along the manifold)",
    "[sensors][encoder_kinematics]") {
  const Eigen::Vector3d tip = testing::ParallelogramArmTipOffset();
  for (const auto& [yaw, shoulder, crank] :
       {std::tuple{0.0, 0.0, 0.0}, std::tuple{0.4, 0.3, -0.5}, std::tuple{-0.8, -0.6, 0.5}}) {
    INFO("yaw " << yaw << ", shoulder " << shoulder << ", crank " << crank);
    ModelSpec spec = testing::ParallelogramArm(yaw, shoulder, crank);
    const Eigen::VectorXd q = testing::ParallelogramArmConfiguration(yaw, shoulder, crank);
    REQUIRE((InitialPositions(spec) - q).cwiseAbs().maxCoeff() < 1e-10);  // the relation holds
    AddTipSensors(&spec, 3, tip);
    REQUIRE_NOTHROW(spec.Validate());
    Sensors sensors(spec, 1e-3, 3);
    const Readings r = Read(sensors, q);
    const Eigen::Vector3d p = Tip(spec, q, 3, tip);
    for (int a = 0; a < 3; ++a) {
      CHECK(r.At(sensors, std::string("y/tip/") + kAxes[a]) == Approx(p[a]).margin(1e-15));
    }
    // Finite differences along the manifold: move one independent joint, the dependent ones
    // follow by the parallelogram relation.
    const double h = 1e-6;
    const Eigen::Vector3d ind(yaw, shoulder, crank);
    auto on_manifold = [](const Eigen::Vector3d& a) {
      return testing::ParallelogramArmConfiguration(a[0], a[1], a[2]);
    };
    const int independent[3] = {0, 1, 2};
    for (int k = 0; k < 3; ++k) {
      const std::string& joint = spec.joints[independent[k]].name;
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = h;
      const Eigen::Vector3d fd =
          (Tip(spec, on_manifold(ind + d), 3, tip) - Tip(spec, on_manifold(ind - d), 3, tip)) /
          (2 * h);
      for (int a = 0; a < 3; ++a) {
        const std::string name = "y/tip/jacobian_" + std::string(kAxes[a]) + "_" + joint;
        INFO(name);
        CHECK(r.At(sensors, name) == Approx(fd[a]).margin(1e-9));
      }
      const double fd_gravity = (GravityPotential(spec, on_manifold(ind + d)) -
                                 GravityPotential(spec, on_manifold(ind - d))) /
                                (2 * h);
      INFO(joint << " gravity torque");
      CHECK(r.At(sensors, "y/" + joint + "/gravity_torque") == Approx(fd_gravity).margin(1e-9));
      // The tree's own entry alone (the dependent joints held) differs: the closure matters.
      Eigen::VectorXd dq = Eigen::VectorXd::Zero(5);
      dq[independent[k]] = h;
      const double tree =
          (GravityPotential(spec, q + dq) - GravityPotential(spec, q - dq)) / (2 * h);
      if (k > 0) CHECK(std::abs(tree - fd_gravity) > 1e-3);
    }
    // The yaw axis is vertical: gravity does no work along it.
    CHECK(r.At(sensors, "y/yaw/gravity_torque") == Approx(0).margin(1e-12));
  }
}

TEST_CASE(
    "encoder kinematics: the Jacobian through the closure maps a tip force to the "
    "independent joints as virtual work says (J^T F)",
    "[sensors][encoder_kinematics]") {
  // Hold the arm with a tip force F: the independent efforts tau = J^T F are the power balance
  // F . dp/dt = tau . dq_ind/dt for every manifold motion; checked on a random rate.
  ModelSpec spec = testing::ParallelogramArm(0.2, 0.35, -0.25);
  const Eigen::Vector3d tip = testing::ParallelogramArmTipOffset();
  AddTipSensors(&spec, 3, tip);
  Sensors sensors(spec, 1e-3, 3);
  const Eigen::VectorXd q = testing::ParallelogramArmConfiguration(0.2, 0.35, -0.25);
  const Readings r = Read(sensors, q);
  const Eigen::Vector3d rate(0.7, -1.3, 0.4);  // independent joint rates, rad/s
  Eigen::VectorXd v(5);
  v << rate[0], rate[1], rate[2], rate[2] - rate[1], rate[1] - rate[2];
  const Eigen::Vector3d tip_velocity = PointVelocity(spec, q, v, 3, tip);
  const Eigen::Vector3d force(1.5, -2.0, 0.8);  // N
  double power = 0;
  for (int k = 0; k < 3; ++k) {
    double tau = 0;
    for (int a = 0; a < 3; ++a) {
      tau += force[a] *
             r.At(sensors, "y/tip/jacobian_" + std::string(kAxes[a]) + "_" + spec.joints[k].name);
    }
    power += tau * rate[k];
  }
  CHECK(power == Approx(force.dot(tip_velocity)).epsilon(1e-12));
}

TEST_CASE("encoder kinematics: through the closure the tip moves by whole encoder counts",
          "[sensors][encoder_kinematics]") {
  // Motor encoders of 4096 counts/rev behind gears of 11.2 (the PHANToM's joints 2 and 3).
  ModelSpec spec = testing::ParallelogramArm(0.1, 0.2, -0.3);
  const Eigen::Vector3d tip = testing::ParallelogramArmTipOffset();
  const double gear = 11.2;
  const double count = 2 * kPi / (4096 * gear);
  spec.sensors = {Encoder("y/yaw/angle", 0, 4096, gear), Encoder("y/shoulder/angle", 1, 4096, gear),
                  Encoder("y/crank/angle", 2, 4096, gear)};
  AddTipSensors(&spec, 3, tip);
  Sensors sensors(spec, 1e-3, 3);
  // The parallelogram relation is linear, so the first-order move of the dependent joints is
  // exact: the reading is the kinematics at the manifold point of the quantised angles.
  auto quantised = [&](double angle) { return count * std::floor(angle / count); };
  std::vector<double> tip_y;  // readings while the crank sweeps 5 counts in 97 sub-count steps
  for (int step = 0; step <= 97; ++step) {
    const double crank = -0.3 + 5 * count * step / 97.0;
    const Eigen::VectorXd q = testing::ParallelogramArmConfiguration(0.1, 0.2, crank);
    const Readings r = Read(sensors, q);
    const Eigen::VectorXd qe =
        testing::ParallelogramArmConfiguration(quantised(0.1), quantised(0.2), quantised(crank));
    const Eigen::Vector3d p = Tip(spec, qe, 3, tip), p_true = Tip(spec, q, 3, tip);
    for (int a = 0; a < 3; ++a) {
      INFO("step " << step << " axis " << kAxes[a]);
      CHECK(r.At(sensors, std::string("y/tip/") + kAxes[a]) == Approx(p[a]).margin(1e-14));
      CHECK(r.TruthAt(sensors, std::string("x/tip_true/") + kAxes[a]) ==
            Approx(p_true[a]).margin(1e-15));
    }
    // Gravity torque and Jacobian at the encoder configuration, by the manifold differences.
    const double h = 1e-6;
    const double fd =
        (GravityPotential(spec, testing::ParallelogramArmConfiguration(
                                    quantised(0.1), quantised(0.2), quantised(crank) + h)) -
         GravityPotential(spec, testing::ParallelogramArmConfiguration(
                                    quantised(0.1), quantised(0.2), quantised(crank) - h))) /
        (2 * h);
    CHECK(r.At(sensors, "y/crank/gravity_torque") == Approx(fd).margin(1e-9));
    tip_y.push_back(r.At(sensors, "y/tip/y"));
  }
  // The reading takes one value per count crossed: 6 over 5 counts (a half-open sweep of 5
  // whole counts crosses 5 count boundaries), each step between them one count of the forearm
  // (which keeps the crank's absolute angle) turning about the elbow: |dy| = kFore count cos.
  // Within a count the reading varies by rounding only (q_dep + S (q_e - q) is evaluated anew).
  std::vector<double> distinct = {tip_y.front()};
  for (double y : tip_y) {
    if (std::abs(y - distinct.back()) > 1e-12) distinct.push_back(y);
  }
  CHECK(distinct.size() == 6);
  for (size_t k = 1; k < distinct.size(); ++k) {
    CHECK(std::abs(distinct[k] - distinct[k - 1]) ==
          Approx(testing::kFore * count * std::cos(0.3)).epsilon(1e-3));
  }
}

TEST_CASE(
    "encoder kinematics: the first-order move of the dependent joints on a four-bar that "
    "is not a parallelogram errs by the square of the encoder error",
    "[sensors][encoder_kinematics]") {
  // Lengthen crank 2 of the closed-chain parallelogram: the coupler now turns, the relation is
  // nonlinear. Without encoders the reading is exact; with a coarse encoder the tip read is the
  // kinematics at q_dep + S dq, and its closure gap is second order in the encoder error.
  ModelSpec spec;
  spec.name = "four_bar";
  spec.gravity = Eigen::Vector3d(0, 0, -9.81);
  testing::AddParallelogram(&spec, -1, Eigen::Vector3d::Zero());
  spec.closures[0].point_b = Eigen::Vector3d(1.3 * testing::kCrankLength, 0, 0);
  testing::SeedParallelogram(&spec, 0, 0.9, 0);
  AssembleClosures(&spec);
  const Eigen::VectorXd q = InitialPositions(spec);
  std::vector<double> ratios;
  for (int counts : {300, 500, 1500}) {  // encoder errors 0.020, 0.0078, 0.0036 rad
    ModelSpec s = spec;
    s.sensors = {Encoder("y/crank1/angle", 0, counts, 1)};
    // The coupler's closure point: its reading against crank 2's exact tip measures the gap.
    s.sensors.push_back(Point("y/coupler_end/x", 1, s.closures[0].point_a, {1, 0, 0}));
    s.sensors.push_back(Point("y/coupler_end/z", 1, s.closures[0].point_a, {0, 0, 1}));
    Sensors sensors(s, 1e-3, 1);
    const Readings r = Read(sensors, q);
    const double dq = 2 * kPi / counts * std::floor(q[0] / (2 * kPi / counts)) - q[0];
    // Where crank 2's tip would be at the first-order dependent angles: recompute with the
    // spec's q_e (the sensors do not expose it; rebuild it from the reading's definition).
    Eigen::VectorXd qe = q;
    qe[0] += dq;
    const Eigen::MatrixXd c = ClosureJacobian(s, q);
    const Eigen::MatrixXd c_dep = c.rightCols(2);
    const Eigen::VectorXd sens =
        -(c_dep.transpose() * c_dep).ldlt().solve(c_dep.transpose() * c.col(0));
    qe.tail(2) += sens * dq;
    const Eigen::Vector3d read(r.At(sensors, "y/coupler_end/x"), 0,
                               r.At(sensors, "y/coupler_end/z"));
    const Eigen::Vector3d coupler_end = ClosurePointA(s, qe, s.closures[0]);
    CHECK((read - Eigen::Vector3d(coupler_end.x(), 0, coupler_end.z())).norm() < 1e-14);
    // First order: the gap left is second order in the encoder error, far below the gap of
    // holding the dependent joints (first order), and gap / dq^2 tends to a constant.
    const double gap = ClosureGap(s, qe, s.closures[0]);
    Eigen::VectorXd held = q;
    held[0] += dq;
    const double held_gap = ClosureGap(s, held, s.closures[0]);
    INFO(counts << " counts: encoder error " << dq << " rad, gap " << gap << " m, held " << held_gap
                << " m, gap/dq^2 " << gap / (dq * dq));
    CHECK(gap > 0);
    CHECK(gap < 0.1 * held_gap);
    ratios.push_back(gap / (dq * dq));
  }
  CHECK(ratios[2] == Approx(ratios[1]).epsilon(0.01));
  CHECK(ratios[1] == Approx(ratios[0]).epsilon(0.02));
}

TEST_CASE(
    "encoder kinematics: through a hinge closure (6 rows of rank 4 on this tree) the "
    "pendulum reads its closed form",
    "[sensors][encoder_kinematics]") {
  // The hinge pendulum: three dependent slides and a dependent pitch, the hinge pins the bob to
  // the world origin about world x; only "roll" (joint 3) is free: the bob's COM sits at
  // L (0, sin, -cos)(roll) and V = -m g L cos(roll), so dV/droll = m g L sin(roll).
  const double roll = 0.7;
  ModelSpec spec = testing::HingePendulumSpec(ClosureType::kHinge, roll);
  const Eigen::Vector3d com(0, 0, -testing::kBobLength);
  spec.sensors = {Encoder("y/roll/angle", 3, 1000, 1),
                  Point("y/bob/y", 4, com, {0, 1, 0}, "x/bob_true/y"),
                  Jacobian("y/bob/jacobian_z_roll", 4, com, {0, 0, 1}, 3),
                  Gravity("y/roll/gravity_torque", 3, "x/roll/gravity_torque")};
  REQUIRE_NOTHROW(spec.Validate());
  Sensors sensors(spec, 1e-3, 2);
  const Eigen::VectorXd q = InitialPositions(spec);
  REQUIRE(q.norm() == Approx(roll).epsilon(1e-12));  // the slides and the pitch sit at 0
  const Readings r = Read(sensors, q);
  const double count = 2 * kPi / 1000, roll_e = count * std::floor(roll / count);
  const double l = testing::kBobLength, mgl = testing::kBobMass * testing::kGravity * l;
  CHECK(r.At(sensors, "y/bob/y") == Approx(l * std::sin(roll_e)).epsilon(1e-12));
  CHECK(r.TruthAt(sensors, "x/bob_true/y") == Approx(l * std::sin(roll)).epsilon(1e-12));
  CHECK(r.At(sensors, "y/bob/jacobian_z_roll") == Approx(l * std::sin(roll_e)).epsilon(1e-9));
  CHECK(r.At(sensors, "y/roll/gravity_torque") == Approx(mgl * std::sin(roll_e)).epsilon(1e-9));
  CHECK(r.TruthAt(sensors, "x/roll/gravity_torque") == Approx(mgl * std::sin(roll)).epsilon(1e-9));
}

// ---- The allocation-free kinematics ----

TEST_CASE(
    "kinematics: the *Into variants equal the allocating functions, the gravity gradient "
    "is dV/dq",
    "[sensors][encoder_kinematics][kinematics]") {
  std::vector<ModelSpec> specs = {testing::ParallelogramArm(0.3, 0.2, -0.4),
                                  testing::TurntableParallelogramSpec(0.5, 0.1, 0.2),
                                  testing::HingePendulumSpec(ClosureType::kHinge, 0.4)};
  for (const ModelSpec& spec : specs) {
    INFO(spec.name);
    const int n = spec.num_joints();
    Eigen::VectorXd q = InitialPositions(spec);
    for (int i = 0; i < n; ++i) q[i] += 0.1 * std::sin(1.7 * i + 0.3);  // off the manifold
    std::vector<Pose> poses(spec.bodies.size());
    Eigen::MatrixXd closure(ClosureRows(spec), n);
    ClosureJacobianInto(spec, q, &poses, closure);
    CHECK((closure - ClosureJacobian(spec, q)).cwiseAbs().maxCoeff() < 1e-15);
    ForwardKinematicsInto(spec, q, &poses);
    Eigen::MatrixXd jac(3, n);
    for (int b = 0; b < n; ++b) {
      const Eigen::Vector3d point(0.03, -0.02, 0.05);
      PointJacobianInto(spec, poses, b, point, jac);
      CHECK((jac - PointJacobian(spec, q, b, point)).cwiseAbs().maxCoeff() < 1e-15);
    }
    Eigen::VectorXd gradient(n);
    GravityGradientInto(spec, poses, gradient);
    const double h = 1e-6;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
      d[i] = h;
      CHECK(gradient[i] ==
            Approx((GravityPotential(spec, q + d) - GravityPotential(spec, q - d)) / (2 * h))
                .margin(1e-8));
    }
  }
}

// ---- Validation ----

TEST_CASE("encoder kinematics: validation names the channel, what is wrong and what is allowed",
          "[sensors][encoder_kinematics]") {
  const ModelSpec arm = testing::ParallelogramArm(0.1, 0.2, -0.3);
  const Eigen::Vector3d tip = testing::ParallelogramArmTipOffset();
  auto with = [&](const EncoderKinematicsSpec& e) {
    ModelSpec s = arm;
    s.sensors = {e};
    return s;
  };
  // Accepted: world axes named x, y, z, an oblique axis with a name of its own, a prismatic
  // joint's Jacobian in m/m.
  const Eigen::Vector3d oblique = Eigen::Vector3d(0, 0.6, 0.8);
  CHECK_NOTHROW(with(Point("y/tip/z", 3, tip, {0, 0, 1})).Validate());
  CHECK_NOTHROW(with(Point("y/tip/normal", 3, tip, oblique)).Validate());
  CHECK_NOTHROW(with(Jacobian("y/tip/jacobian_normal_crank", 3, tip, oblique, 2)).Validate());
  CHECK_NOTHROW(with(Gravity("", 1, "x/shoulder/gravity_torque")).Validate());

  struct Bad {
    EncoderKinematicsSpec sensor;
    std::vector<std::string> says;
  };
  const std::vector<Bad> bad = {
      {Jacobian("y/tip/jacobian_x_forearm_joint", 3, tip, {1, 0, 0}, 3),
       {"y/tip/jacobian_x_forearm_joint", "'forearm_joint' is dependent", "independent"}},
      {Gravity("y/coupler_joint/gravity_torque", 4), {"'coupler_joint' is dependent"}},
      {Point("y/tip/w", 3, tip, {1, 0, 0}), {"y/tip/w", "must be named 'x'"}},
      {Point("y/tip/x", 3, tip, {0, 1, 0}), {"y/tip/x", "must be named 'y'"}},
      {Point("y/tip/x", 3, tip, oblique), {"y/tip/x", "not x, y or z"}},
      {Point("y/tip/x", 3, tip, {1, 0.1, 0}), {"y/tip/x", "must be a unit vector"}},
      {Point("y/tip/x", 7, tip, {1, 0, 0}), {"body = 7", "[0, 4]"}},
      {Jacobian("y/tip/jacobian_x_yaw", 3, tip, {1, 0, 0}, 1),
       {"y/tip/jacobian_x_yaw", "jacobian_x_shoulder"}},
      {Jacobian("y/tip/jacobian_y_shoulder", 3, tip, {1, 0, 0}, 1), {"must be named 'x'"}},
      {Jacobian("y/tip/jacobian_x_shoulder", 3, tip, {1, 0, 0}, 9), {"joint = 9"}},
      {Gravity("y/tip/gravity_torque", 1), {"y/tip/gravity_torque", "y/shoulder/gravity_torque"}},
      {Gravity("y/shoulder/torque", 1), {"y/shoulder/gravity_torque"}},
      {Gravity("", 1, "y/shoulder/gravity_torque"), {"x/<element>/<quantity>"}},
      {Point("", 3, tip, {1, 0, 0}), {"both are empty"}},
  };
  for (const Bad& b : bad) {
    const ModelSpec s = with(b.sensor);
    INFO(b.sensor.channel << " / " << b.sensor.truth);
    try {
      s.Validate();
      FAIL("accepted");
    } catch (const ConfigError& e) {
      const std::string message = e.what();
      CHECK_THAT(message, Contains("encoder kinematics sensor"));
      for (const std::string& part : b.says) CHECK_THAT(message, Contains(part));
    }
  }
  EncoderKinematicsSpec noisy = Point("y/tip/x", 3, tip, {1, 0, 0});
  noisy.noise_std = -1;
  CHECK_THROWS_WITH(with(noisy).Validate(), Contains("noise_std"));
}

}  // namespace
}  // namespace lb
