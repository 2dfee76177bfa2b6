/// Joint armature (reflected rotor inertia J on a joint's own coordinate, MuJoCo's armature) on
/// Bullet and ODE, which fold it into the body inertia (lb::ArmatureFoldedSpec): one step of a
/// pendulum against tau / (I + J), a yaw-pitch chain against an RK4 reference of M + diag(J)
/// (first order in h), energy conservation with the armature's 1/2 J v^2, and the refusals of
/// an armature the fold cannot realise exactly.

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "models/engines.h"
#include "models/kinematics.h"
#include "models/model_spec.h"
#include "models/plant.h"
#include "tests/engines/engine_test_util.h"

namespace lb {
namespace {

using testing::BulletEngine;
using testing::OdeEngine;

int StepsIn(double duration, double h) { return static_cast<int>(std::lround(duration / h)); }

Eigen::Matrix3d Symmetric(double xx, double yy, double zz, double xy, double xz, double yz) {
  Eigen::Matrix3d m;
  m << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  return m;
}

// ---- (1) one step of a pendulum: alpha = tau / (I + J) ----

/// A pendulum about `axis` (unit, world frame at q = 0) through the origin, COM at -0.4 z.
ModelSpec ArmaturePendulum(const Eigen::Vector3d& axis, const Eigen::Matrix3d& inertia,
                           double armature) {
  ModelSpec spec;
  spec.name = "armature_pendulum";
  spec.gravity = Eigen::Vector3d(0, 0, -9.81);
  BodySpec body;
  body.name = "rotor_arm";
  body.mass = 0.7;
  body.com = Eigen::Vector3d(0, 0, -0.4);
  body.inertia = inertia;
  JointSpec joint;
  joint.name = "hinge";
  joint.axis = axis;
  joint.armature = armature;
  spec.bodies = {body};
  spec.joints = {joint};
  return spec;
}

/// The rigid body's inertia about the joint axis (kg*m^2): a' I a + m |a x c|^2.
double AxisInertia(const ModelSpec& spec) {
  const BodySpec& b = spec.bodies[0];
  const Eigen::Vector3d& a = spec.joints[0].axis;
  return a.dot(b.inertia * a) + b.mass * a.cross(b.com).squaredNorm();
}

TEMPLATE_TEST_CASE("armature: one step of a pendulum accelerates at tau / (I + J)",
                   "[engines][armature]", BulletEngine, OdeEngine) {
  struct Case {
    std::string what;
    ModelSpec spec;
  };
  const std::vector<Case> cases = {
      // A thin rotor: the folded tensor diag(0.05 + 1e-4, 1e-4, 1e-6) breaks the triangle
      // inequality (0.0501 > 1e-4 + 1e-6); both engines must still take it.
      {"axis x, thin body", ArmaturePendulum(Eigen::Vector3d::UnitX(),
                                             Eigen::Vector3d(1e-4, 1e-4, 1e-6).asDiagonal(), 0.05)},
      // A skew axis and a non-diagonal inertia: the folded tensor has new principal axes.
      {"skew axis, full inertia",
       ArmaturePendulum(Eigen::Vector3d(1, 2, 0.5).normalized(),
                        Symmetric(0.02, 0.03, 0.025, 0.004, -0.002, 0.003), 0.2)},
  };
  const double h = 1e-4, tau = 0.3;  // s, N*m.
  for (const Case& c : cases) {
    // ODE with CFM 0: its default CFM (1e-10) softens the hinge rows, an error of CFM / h
    // relative (5e-7 at h = 0.1 ms, with or without armature), which is not the fold's.
    OdeOptions rigid_ode;
    rigid_ode.cfm = 0;
    std::unique_ptr<Plant> plant = std::string(TestType::kName) == "ode"
                                       ? MakeOdePlant(c.spec, rigid_ode, h)
                                       : TestType::Make(c.spec, h);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(1), v = Eigen::VectorXd::Zero(1);
    plant->SetState(q, v);  // At q = 0 the COM is below the pivot: no gravity torque.
    plant->Step(Eigen::VectorXd::Constant(1, tau));
    plant->GetState(q, v);
    const double expected = tau / (AxisInertia(c.spec) + c.spec.joints[0].armature);
    const double without = tau / AxisInertia(c.spec);
    INFO(TestType::kName << " " << c.what << ": alpha = " << v[0] / h
                         << " rad/s^2, tau/(I+J) = " << expected << ", tau/I = " << without
                         << ", relative error " << (v[0] / h - expected) / expected);
    CHECK(std::abs(v[0] / h - expected) < 1e-9 * expected);
  }
}

// ---- (2) a yaw-pitch chain against M + diag(J) ----

/// Yaw about world z, then pitch about the turret's x axis (horizontal in every configuration:
/// perpendicular to the yaw axis), both with armature; gravity -z loads the pitch joint.
ModelSpec YawPitchSpec(bool with_armature) {
  ModelSpec spec;
  spec.name = "yaw_pitch";
  spec.gravity = Eigen::Vector3d(0, 0, -9.81);
  BodySpec turret;
  turret.name = "turret";
  turret.mass = 2.0;
  turret.com = Eigen::Vector3d(0.03, -0.02, 0.12);
  turret.inertia = Symmetric(0.03, 0.025, 0.02, 0.002, -0.001, 0.0015);
  BodySpec arm;
  arm.name = "arm";
  arm.mass = 0.8;
  arm.com = Eigen::Vector3d(0.01, 0.35, 0.02);
  arm.inertia = Symmetric(0.012, 0.001, 0.012, 0.0005, 0.0002, -0.0004);
  JointSpec yaw;
  yaw.name = "yaw";
  yaw.axis = Eigen::Vector3d::UnitZ();
  yaw.armature = with_armature ? 0.4 : 0.0;  // kg*m^2, about the turret's own ~0.03 + m r^2.
  JointSpec pitch;
  pitch.name = "pitch";
  pitch.parent = 0;
  pitch.origin.position = Eigen::Vector3d(0.05, 0, 0.3);
  pitch.axis = Eigen::Vector3d::UnitX();
  pitch.armature = with_armature ? 0.08 : 0.0;  // kg*m^2, about the arm's ~0.11.
  spec.bodies = {turret, arm};
  spec.joints = {yaw, pitch};
  return spec;
}

/// Inverse dynamics by Newton-Euler on the spec's bodies (the armature not folded):
/// tau = M(q) qdd + c(q, v) + g(q) + diag(J) qdd. Body b's wrench about its COM, F = m (a_com -
/// gravity), N = I_w alpha + w x I_w w, acts on every joint of its path to the world.
Eigen::VectorXd InverseDynamics(const ModelSpec& spec, const Eigen::VectorXd& q,
                                const Eigen::VectorXd& v, const Eigen::VectorXd& qdd) {
  const int n = spec.num_joints();
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  const std::vector<Pose> poses = ForwardKinematics(spec, q);
  for (int b = 0; b < n; ++b) {
    const BodySpec& body = spec.bodies[b];
    const BodyMotion m = BodyMotionOf(spec, q, v, qdd, b);
    const Eigen::Matrix3d r = m.pose.orientation.toRotationMatrix();
    const Eigen::Matrix3d inertia_world = r * body.inertia * r.transpose();
    const Eigen::Vector3d com = m.pose.Apply(body.com);
    const Eigen::Vector3d force = body.mass * (m.PointAcceleration(body.com) - spec.gravity);
    const Eigen::Vector3d moment = inertia_world * m.angular_acceleration +
                                   m.angular_velocity.cross(inertia_world * m.angular_velocity);
    for (int k = b; k >= 0; k = spec.joints[k].parent) {
      const Eigen::Vector3d axis = poses[k].orientation * spec.joints[k].axis;
      if (spec.joints[k].type == JointType::kRevolute) {
        tau[k] += axis.dot(moment + (com - poses[k].position).cross(force));
      } else {
        tau[k] += axis.dot(force);
      }
    }
  }
  for (int k = 0; k < n; ++k) tau[k] += spec.joints[k].armature * qdd[k];
  return tau;
}

/// qdd = (M + diag(J))^-1 (tau - c - g), the mass matrix column by column from InverseDynamics.
Eigen::VectorXd ForwardDynamics(const ModelSpec& spec, const Eigen::VectorXd& q,
                                const Eigen::VectorXd& v, const Eigen::VectorXd& tau) {
  const int n = spec.num_joints();
  const Eigen::VectorXd bias = InverseDynamics(spec, q, v, Eigen::VectorXd::Zero(n));
  Eigen::MatrixXd mass(n, n);
  for (int j = 0; j < n; ++j) {
    mass.col(j) = InverseDynamics(spec, q, v, Eigen::VectorXd::Unit(n, j)) - bias;
  }
  return mass.ldlt().solve(tau - bias);
}

/// Open-loop torques (N*m) at time t (s): both joints swing by about a radian in 1 s.
Eigen::VectorXd ChainTorque(double t) {
  return Eigen::Vector2d(1.2 * std::sin(3.0 * t) + 0.4, 2.5 + 0.8 * std::cos(5.0 * t));
}

const Eigen::Vector2d kChainQ0(0.3, -0.4), kChainV0(1.5, -2.0);  // rad, rad/s.
constexpr double kChainDuration = 1.0;                           // s.

/// RK4 of the reference with the torque held over each engine step (as the engines see it),
/// `substeps` RK4 steps per engine step; q at each engine step.
std::vector<Eigen::VectorXd> ChainRk4(const ModelSpec& spec, double h, int substeps) {
  Eigen::VectorXd q = kChainQ0, v = kChainV0;
  std::vector<Eigen::VectorXd> out;
  const int steps = StepsIn(kChainDuration, h);
  const double dt = h / substeps;
  for (int k = 0; k < steps; ++k) {
    const Eigen::VectorXd tau = ChainTorque(k * h);
    for (int s = 0; s < substeps; ++s) {
      const Eigen::VectorXd k1q = v, k1v = ForwardDynamics(spec, q, v, tau);
      const Eigen::VectorXd k2q = v + 0.5 * dt * k1v,
                            k2v = ForwardDynamics(spec, q + 0.5 * dt * k1q, k2q, tau);
      const Eigen::VectorXd k3q = v + 0.5 * dt * k2v,
                            k3v = ForwardDynamics(spec, q + 0.5 * dt * k2q, k3q, tau);
      const Eigen::VectorXd k4q = v + dt * k3v, k4v = ForwardDynamics(spec, q + dt * k3q, k4q, tau);
      q += dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    out.push_back(q);
  }
  return out;
}

constexpr int kChainSubsteps = 4;

double MaxDifference(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b) {
  double d = 0;
  for (size_t k = 0; k < a.size(); ++k) d = std::max(d, (a[k] - b[k]).cwiseAbs().maxCoeff());
  return d;
}

template <class Engine>
std::vector<Eigen::VectorXd> RunChain(const ModelSpec& spec, double h) {
  std::unique_ptr<Plant> plant = Engine::Make(spec, h);
  Eigen::VectorXd q = kChainQ0, v = kChainV0;
  plant->SetState(q, v);
  std::vector<Eigen::VectorXd> out;
  const int steps = StepsIn(kChainDuration, h);
  for (int k = 0; k < steps; ++k) {
    plant->Step(ChainTorque(k * h));
    plant->GetState(q, v);
    out.push_back(q);
  }
  return out;
}

template <class Engine>
double ChainError(double h) {
  const ModelSpec spec = YawPitchSpec(true);
  return MaxDifference(RunChain<Engine>(spec, h), ChainRk4(spec, h, kChainSubsteps));
}

TEST_CASE(
    "armature: the RK4 reference of the yaw-pitch chain is converged and the armature "
    "matters",
    "[engines][armature]") {
  const double h = 1e-3;
  const std::vector<Eigen::VectorXd> ref = ChainRk4(YawPitchSpec(true), h, kChainSubsteps);
  CHECK(MaxDifference(ref, ChainRk4(YawPitchSpec(true), h, 2 * kChainSubsteps)) < 1e-10);
  double amplitude = 0;
  for (const Eigen::VectorXd& q : ref) {
    amplitude = std::max(amplitude, (q - kChainQ0).cwiseAbs().maxCoeff());
  }
  CHECK(amplitude > 0.5);
  // Without the armature the motion differs by far more than the engines' errors below.
  const double armature_effect =
      MaxDifference(ref, ChainRk4(YawPitchSpec(false), h, kChainSubsteps));
  INFO("armature effect on the joint angles: " << armature_effect << " rad");
  CHECK(armature_effect > 0.2);
}

TEMPLATE_TEST_CASE("armature: engine yaw-pitch chain follows M + diag(J) to first order in h",
                   "[engines][armature]", BulletEngine, OdeEngine) {
  const double e2 = ChainError<TestType>(2e-3);
  const double e1 = ChainError<TestType>(1e-3);
  const double e05 = ChainError<TestType>(5e-4);
  INFO(TestType::kName << " max joint-angle error: " << e2 << " (h = 2 ms), " << e1 << " (1 ms), "
                       << e05 << " (0.5 ms) rad");
  // Measured at h = 1 ms: Bullet 2.0e-3 rad, ODE 8.2e-3 rad (without the armature, on the same
  // chain: 9.3e-3 and 2.8e-3). First-order convergence to M + diag(J) is what shows the fold
  // exact: an inexact fold would leave an error floor as h -> 0.
  CHECK(e1 < (std::string(TestType::kName) == "ode" ? 1.5e-2 : 5e-3));
  CHECK(e1 > 1e-6);  // A first-order integrator: an exact match would mean a broken test.
  CHECK(e2 / e1 == Approx(2).epsilon(0.2));
  CHECK(e1 / e05 == Approx(2).epsilon(0.2));
}

/// Max |E(t) - E(0)| (J) of the engine's plant of `spec` over 2 s of free motion from
/// (kChainQ0, kChainV0): E = KineticEnergy (with 1/2 J v^2) + GravityPotential of
/// `energy_spec`.
template <class Engine>
double ChainEnergyError(double h, const ModelSpec& spec, const ModelSpec& energy_spec) {
  std::unique_ptr<Plant> plant = Engine::Make(spec, h);
  Eigen::VectorXd q = kChainQ0, v = kChainV0;
  plant->SetState(q, v);
  auto energy = [&] { return KineticEnergy(energy_spec, q, v) + GravityPotential(energy_spec, q); };
  const double e0 = energy();
  double err = 0;
  const int steps = StepsIn(2.0, h);
  for (int k = 0; k < steps; ++k) {
    plant->Step(Eigen::VectorXd::Zero(2));
    plant->GetState(q, v);
    err = std::max(err, std::abs(energy() - e0));
  }
  return err;
}

TEMPLATE_TEST_CASE(
    "armature: engine yaw-pitch chain conserves energy with 1/2 J v^2, first "
    "order",
    "[engines][armature]", BulletEngine, OdeEngine) {
  const ModelSpec spec = YawPitchSpec(true);
  const double e2 = ChainEnergyError<TestType>(2e-3, spec, spec);
  const double e1 = ChainEnergyError<TestType>(1e-3, spec, spec);
  const double e05 = ChainEnergyError<TestType>(5e-4, spec, spec);
  const double e0 = KineticEnergy(spec, kChainQ0, kChainV0);
  // The energy without the armature's share is not conserved: the armature is in the motion.
  const double without = ChainEnergyError<TestType>(5e-4, spec, YawPitchSpec(false));
  INFO(TestType::kName << " max energy error: " << e2 / e0 << ", " << e1 / e0 << ", " << e05 / e0
                       << " of the initial kinetic energy " << e0
                       << " J at h = 2, 1, 0.5 ms; without the armature term " << without / e0);
  // Measured at h = 1 ms: Bullet 0.64 %, ODE 14 % of the initial kinetic energy (ODE's
  // maximal-coordinate step with the strongly anisotropic folded arm; 4 % without armature).
  CHECK(e1 < (std::string(TestType::kName) == "ode" ? 0.25 : 1e-2) * e0);
  CHECK(e2 / e1 == Approx(2).epsilon(0.25));
  CHECK(e1 / e05 == Approx(2).epsilon(0.25));
  CHECK(without > 10 * e05);
}

// ---- (3) what the fold cannot realise exactly is refused, naming the joint ----

TEMPLATE_TEST_CASE("armature: an armature the fold cannot realise exactly is refused",
                   "[engines][armature]", BulletEngine, OdeEngine) {
  auto refused = [](const ModelSpec& spec, const std::string& joint, const std::string& why) {
    INFO(TestType::kName << " " << joint);
    CHECK_THROWS_AS(TestType::Make(spec, 1e-3), ConfigError);
    CHECK_THROWS_WITH(TestType::Make(spec, 1e-3),
                      Catch::Matchers::Contains("model '" + spec.name + "'") &&
                          Catch::Matchers::Contains("joint '" + joint + "'") &&
                          Catch::Matchers::Contains("armature") && Catch::Matchers::Contains(why) &&
                          Catch::Matchers::Contains(TestType::kName) &&
                          Catch::Matchers::Contains("'reference'"));
  };

  // Parallel axes (a SCARA): the second link's yaw rate is v1 + v2, not v2.
  ModelSpec parallel = YawPitchSpec(false);
  parallel.name = "parallel";
  parallel.joints[1].axis = Eigen::Vector3d::UnitZ();
  parallel.joints[1].armature = 0.01;
  refused(parallel, "pitch", "not perpendicular to the axis of its revolute ancestor 'yaw'");
  // The first joint's armature alone is exact: accepted.
  parallel.joints[1].armature = 0;
  parallel.joints[0].armature = 0.01;
  CHECK_NOTHROW(TestType::Make(parallel, 1e-3));

  // A skew axis, 45 degrees off the yaw axis.
  ModelSpec skew = YawPitchSpec(true);
  skew.name = "skew";
  skew.joints[1].axis = Eigen::Vector3d(1, 0, 1).normalized();
  refused(skew, "pitch", "'yaw' (cosine 0.707)");

  // Perpendicular at q = 0 only: a roll joint about the arm's y axis after yaw and pitch; the
  // pitch angle tilts it toward the yaw axis (cosine sin(q_pitch)).
  ModelSpec tilting = YawPitchSpec(true);
  tilting.name = "tilting";
  BodySpec hand = tilting.bodies[1];
  hand.name = "hand";
  JointSpec roll;
  roll.name = "roll";
  roll.parent = 1;
  roll.origin.position = Eigen::Vector3d(0, 0.5, 0);
  roll.axis = Eigen::Vector3d::UnitY();
  roll.armature = 0.01;
  tilting.bodies.push_back(hand);
  tilting.joints.push_back(roll);
  refused(tilting, "roll", "ancestor 'yaw'");

  // A prismatic joint's armature.
  ModelSpec slider;
  slider.name = "slider";
  BodySpec cart;
  cart.name = "cart";
  JointSpec rail;
  rail.name = "rail";
  rail.type = JointType::kPrismatic;
  rail.axis = Eigen::Vector3d::UnitX();
  rail.armature = 0.5;
  slider.bodies = {cart};
  slider.joints = {rail};
  refused(slider, "rail", "prismatic");

  // A dependent joint's armature: two cranks from the world, their tips pinned together.
  ModelSpec loop;
  loop.name = "pinned_cranks";
  BodySpec crank_a;
  crank_a.name = "crank_a";
  crank_a.com = Eigen::Vector3d(0.25, 0, 0);
  BodySpec crank_b = crank_a;
  crank_b.name = "crank_b";
  crank_b.com = Eigen::Vector3d(-0.25, 0, 0);
  JointSpec joint_a;
  joint_a.name = "joint_a";
  JointSpec joint_b = joint_a;
  joint_b.name = "joint_b";
  joint_b.origin.position = Eigen::Vector3d(1, 0, 0);
  joint_b.dependent = true;
  joint_b.armature = 0.02;
  ClosureSpec pin;
  pin.name = "pin";
  pin.body_a = 0;
  pin.point_a = Eigen::Vector3d(0.5, 0, 0);
  pin.body_b = 1;
  pin.point_b = Eigen::Vector3d(-0.5, 0, 0);
  loop.bodies = {crank_a, crank_b};
  loop.joints = {joint_a, joint_b};
  loop.closures = {pin};
  refused(loop, "joint_b", "dependent");
}

TEST_CASE("armature: the fold adds J a a' to the body inertia and leaves the spec as it is",
          "[engines][armature]") {
  const ModelSpec spec = YawPitchSpec(true);
  const ModelSpec folded = ArmatureFoldedSpec(spec, "bullet");
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), z = Eigen::Vector3d::UnitZ();
  CHECK((folded.bodies[0].inertia - spec.bodies[0].inertia - 0.4 * z * z.transpose()).norm() == 0);
  CHECK((folded.bodies[1].inertia - spec.bodies[1].inertia - 0.08 * x * x.transpose()).norm() == 0);
  CHECK(folded.joints[0].armature == 0);
  CHECK(folded.joints[1].armature == 0);
  CHECK(spec.joints[0].armature == 0.4);
  // Its kinetic energy without armature equals the spec's with it, in any state.
  const Eigen::Vector2d q(1.1, -2.3), v(0.7, 1.9);
  CHECK(KineticEnergy(folded, q, v) == Approx(KineticEnergy(spec, q, v)).epsilon(1e-14));
  CHECK(KineticEnergy(spec, q, v) - KineticEnergy(YawPitchSpec(false), q, v) ==
        Approx(0.5 * (0.4 * v[0] * v[0] + 0.08 * v[1] * v[1])).epsilon(1e-12));
}

}  // namespace
}  // namespace lb
