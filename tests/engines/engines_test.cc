/// Engine-level checks of the Bullet and ODE plants, run over both engines: kinematics
/// (poses against lb::ForwardKinematics, state round trips, multi-turn angles), dynamics
/// against a closed-form two-link arm integrated with RK4 (error size and first order), energy
/// of a free pendulum, a prismatic joint under a constant force, and Bullet-ODE agreement.

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "models/kinematics.h"
#include "models/model_spec.h"
#include "models/plant.h"
#include "tests/engines/engine_test_util.h"

namespace lb {
namespace {

using testing::BulletEngine;
using testing::OdeEngine;

// ---- The SCARA of Lee (2008) (models/scara/README.md): horizontal two-link arm. ----

constexpr double kL1 = 0.35, kL2 = 0.20;    // m; l2 does not enter the dynamics (no payload).
constexpr double kM1 = 11.17, kM2 = 6.82;   // kg.
constexpr double kI1 = 1.03, kI2 = 0.224;   // kg*m^2 about z at each COM.
constexpr double kLc1 = 0.30, kLc2 = 0.28;  // m, joint to COM (Lc2 > l2 as printed).
constexpr double kDuration = 5;             // s, dynamics tests.

/// Joint axes along z, gravity along -z: no gravity torque. The x/y inertias do not enter the
/// planar dynamics; they are chosen small but physical, Ixx = Iyy = I/2 + 0.01 kg*m^2, so the
/// principal moments satisfy the triangle inequality (Ixx + Iyy >= Izz).
ModelSpec ScaraSpec() {
  ModelSpec spec;
  spec.name = "scara_test";
  spec.gravity = Eigen::Vector3d(0, 0, -9.81);
  BodySpec link1;
  link1.name = "link1";
  link1.mass = kM1;
  link1.com = Eigen::Vector3d(kLc1, 0, 0);
  link1.inertia = Eigen::Vector3d(kI1 / 2 + 0.01, kI1 / 2 + 0.01, kI1).asDiagonal();
  BodySpec link2 = link1;
  link2.name = "link2";
  link2.mass = kM2;
  link2.com = Eigen::Vector3d(kLc2, 0, 0);
  link2.inertia = Eigen::Vector3d(kI2 / 2 + 0.01, kI2 / 2 + 0.01, kI2).asDiagonal();
  JointSpec joint1;
  joint1.name = "joint1";
  joint1.parent = -1;
  joint1.axis = Eigen::Vector3d::UnitZ();
  JointSpec joint2 = joint1;
  joint2.name = "joint2";
  joint2.parent = 0;
  joint2.origin.position = Eigen::Vector3d(kL1, 0, 0);
  spec.bodies = {link1, link2};
  spec.joints = {joint1, joint2};
  return spec;
}

/// Closed form (models/scara/README.md): M(q) qdd + C(q, qd) qd = tau.
Eigen::Vector2d ScaraAcceleration(const Eigen::Vector2d& q, const Eigen::Vector2d& v,
                                  const Eigen::Vector2d& tau) {
  const double c2 = std::cos(q[1]);
  const double h = kM2 * kL1 * kLc2 * std::sin(q[1]);
  Eigen::Matrix2d m;
  m(0, 0) = kI1 + kI2 + kM1 * kLc1 * kLc1 + kM2 * (kL1 * kL1 + kLc2 * kLc2 + 2 * kL1 * kLc2 * c2);
  m(0, 1) = kI2 + kM2 * (kLc2 * kLc2 + kL1 * kLc2 * c2);
  m(1, 0) = m(0, 1);
  m(1, 1) = kI2 + kM2 * kLc2 * kLc2;
  const Eigen::Vector2d coriolis(-h * v[1] * (2 * v[0] + v[1]), h * v[0] * v[0]);
  return m.ldlt().solve(tau - coriolis);
}

Eigen::Vector2d TestTorque(double t) { return {2 * std::sin(2 * t), std::cos(3 * t)}; }
Eigen::Vector2d ZeroTorque(double) { return Eigen::Vector2d::Zero(); }

/// RK4 of the closed form from (q0, v0) for `steps` periods of h. The torque is sampled at
/// t_k = k h and held over [t_k, t_k + h), exactly as the engines receive it (Plant::Step holds
/// tau over the step); each period is integrated with `substeps` RK4 steps. Returns q at every
/// t_k. (Against a continuously varying torque the engines' error is about 5x larger at every
/// h, dominated by the hold's h/2 delay rather than by the integrator.)
std::vector<Eigen::Vector2d> ScaraRk4(const Eigen::Vector2d& q0, const Eigen::Vector2d& v0,
                                      const std::function<Eigen::Vector2d(double)>& torque,
                                      double h, int steps, int substeps) {
  std::vector<Eigen::Vector2d> out(steps + 1);
  Eigen::Vector4d x;
  x << q0, v0;
  out[0] = q0;
  const double dt = h / substeps;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector2d tau = torque(k * h);
    auto f = [&](const Eigen::Vector4d& s) {
      Eigen::Vector4d d;
      d << s.tail<2>(), ScaraAcceleration(s.head<2>(), s.tail<2>(), tau);
      return d;
    };
    for (int s = 0; s < substeps; ++s) {
      const Eigen::Vector4d k1 = f(x);
      const Eigen::Vector4d k2 = f(x + dt / 2 * k1);
      const Eigen::Vector4d k3 = f(x + dt / 2 * k2);
      const Eigen::Vector4d k4 = f(x + dt * k3);
      x += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    out[k + 1] = x.head<2>();
  }
  return out;
}

constexpr int kRefSubsteps = 10;  // RK4 steps per engine step in the reference.

int StepsIn(double duration, double h) { return static_cast<int>(std::lround(duration / h)); }

/// The reference trajectory of test (b) at engine step h: q at every t_k = k h.
std::vector<Eigen::Vector2d> ScaraReference(double h) {
  return ScaraRk4(Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), TestTorque, h,
                  StepsIn(kDuration, h), kRefSubsteps);
}

/// Runs the SCARA on an engine under the test torque (held over each step, sampled at
/// t_k = k h) for kDuration; returns q at every step.
template <class Engine>
std::vector<Eigen::Vector2d> RunScara(double h) {
  std::unique_ptr<Plant> plant = Engine::Make(ScaraSpec(), h);
  const int steps = StepsIn(kDuration, h);
  std::vector<Eigen::Vector2d> out(steps + 1);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2), v = Eigen::VectorXd::Zero(2);
  plant->SetState(q, v);
  out[0] = q;
  for (int k = 0; k < steps; ++k) {
    const Eigen::VectorXd tau = TestTorque(k * h);
    plant->Step(tau);
    plant->GetState(q, v);
    out[k + 1] = q;
  }
  return out;
}

/// Max over the samples and both joints of |a_k - b_k| (rad).
double MaxDifference(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  REQUIRE(a.size() == b.size());
  double diff = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    diff = std::max(diff, (a[k] - b[k]).cwiseAbs().maxCoeff());
  }
  return diff;
}

/// The engine's max joint-angle error against the closed form at step h (rad).
template <class Engine>
double ScaraError(double h) {
  return MaxDifference(RunScara<Engine>(h), ScaraReference(h));
}

void CheckPoses(const std::vector<Pose>& actual, const std::vector<Pose>& expected,
                double tolerance) {
  REQUIRE(actual.size() == expected.size());
  for (size_t i = 0; i < actual.size(); ++i) {
    INFO("body " << i);
    CHECK((actual[i].position - expected[i].position).norm() < tolerance);
    CHECK(actual[i].orientation.angularDistance(expected[i].orientation) < tolerance);
  }
}

// ---- (a) kinematics ----

TEMPLATE_TEST_CASE("engine body poses equal the spec's forward kinematics", "[engines]",
                   BulletEngine, OdeEngine) {
  const ModelSpec spec = ScaraSpec();
  std::unique_ptr<Plant> plant = TestType::Make(spec, 1e-3);
  REQUIRE(plant->num_q() == 2);
  std::vector<Pose> poses(2);
  const std::vector<Eigen::Vector2d> configurations = {{0, 0},      {0.3, -0.7}, {1.5, 2.5},
                                                       {-2.9, 3.1}, {4.0, -5.5}, {12.0, -9.0}};
  for (const Eigen::Vector2d& q : configurations) {
    INFO(TestType::kName << " q = " << q.transpose());
    plant->SetState(q, Eigen::Vector2d::Zero());
    plant->GetBodyPoses(&poses);
    CheckPoses(poses, ForwardKinematics(spec, q), 1e-9);
  }
}

TEMPLATE_TEST_CASE("engine state round trip, multi-turn angles", "[engines]", BulletEngine,
                   OdeEngine) {
  const ModelSpec spec = ScaraSpec();
  const double h = 1e-3;
  std::unique_ptr<Plant> plant = TestType::Make(spec, h);
  Eigen::VectorXd q(2), v(2);

  // SetState/GetState round trip, angles beyond pi included.
  for (const Eigen::Vector2d& q_set :
       {Eigen::Vector2d(0.2, -0.4), Eigen::Vector2d(3.5, -4.0), Eigen::Vector2d(-7.0, 10.0)}) {
    const Eigen::Vector2d v_set(1.5, -2.5);
    plant->SetState(q_set, v_set);
    plant->GetState(q, v);
    INFO(TestType::kName << " q = " << q_set.transpose());
    CHECK((q - q_set).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((v - v_set).cwiseAbs().maxCoeff() < 1e-12);
  }

  // Free motion through +-pi: joint 1 starts just below pi moving up, joint 2 just above -pi
  // moving down. The angles must stay continuous (no 2 pi jumps) and follow the closed form.
  const Eigen::Vector2d q0(3.0, -3.0), v0(8.0, -8.0);
  const double duration = 1.0;
  const int steps = StepsIn(duration, h);
  plant->SetState(q0, v0);
  Eigen::VectorXd q_prev = q0;
  double max_jump = 0;
  std::vector<Pose> poses(2);
  for (int k = 0; k < steps; ++k) {
    plant->Step(Eigen::VectorXd::Zero(2));
    plant->GetState(q, v);
    max_jump = std::max(max_jump, (q - q_prev).cwiseAbs().maxCoeff());
    q_prev = q;
  }
  const std::vector<Eigen::Vector2d> ref =
      ScaraRk4(q0, v0, ZeroTorque, h, StepsIn(duration, h), kRefSubsteps);
  INFO(TestType::kName << " q(1 s) = " << q.transpose() << ", closed form "
                       << ref.back().transpose());
  CHECK(max_jump < 0.05);
  CHECK(std::abs(q[0]) > 2 * std::numbers::pi);  // Through +pi and beyond a full turn.
  CHECK(std::abs(q[1]) > 2 * std::numbers::pi);
  CHECK((q - ref.back()).cwiseAbs().maxCoeff() < 0.05);

  // After stepping, the poses still follow the kinematics of the reported q (ODE's maximal
  // coordinates drift by the constraint error).
  plant->GetBodyPoses(&poses);
  CheckPoses(poses, ForwardKinematics(spec, q), TestType::kDrift);

  // And a round trip after stepping keeps the multi-turn value.
  const Eigen::Vector2d q_set(q[0] + 0.1, q[1] - 0.1);
  plant->SetState(q_set, Eigen::Vector2d::Zero());
  plant->GetState(q, v);
  CHECK((q - q_set).cwiseAbs().maxCoeff() < 1e-12);
}

// ---- (b) dynamics against the closed form ----

TEST_CASE("the RK4 reference of the SCARA is converged", "[engines]") {
  const double h = 1e-3;
  const std::vector<Eigen::Vector2d> ref = ScaraReference(h);
  const std::vector<Eigen::Vector2d> fine =
      ScaraRk4(Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), TestTorque, h,
               StepsIn(kDuration, h), 2 * kRefSubsteps);
  CHECK(MaxDifference(ref, fine) < 1e-10);
  // The torques move the arm by radians: the error figures below are meaningful.
  double amplitude = 0;
  for (const Eigen::Vector2d& q : ref) amplitude = std::max(amplitude, q.cwiseAbs().maxCoeff());
  CHECK(amplitude > 1);
}

TEMPLATE_TEST_CASE("engine SCARA dynamics match the closed form to first order", "[engines]",
                   BulletEngine, OdeEngine) {
  const double e2 = ScaraError<TestType>(2e-3);
  const double e1 = ScaraError<TestType>(1e-3);
  const double e05 = ScaraError<TestType>(5e-4);
  INFO(TestType::kName << " max joint-angle error: " << e2 << " (h = 2 ms), " << e1 << " (1 ms), "
                       << e05 << " (0.5 ms) rad");
  // Measured (models/bullet and models/ode READMEs): 1.7e-3 rad (Bullet), 1.1e-3 (ODE) at
  // h = 1 ms.
  CHECK(e1 < 5e-3);
  CHECK(e1 > 1e-5);  // A first-order integrator: an exact match would mean a broken test.
  // First order: halving h halves the error, within 20 %.
  CHECK(e2 / e1 == Approx(2).epsilon(0.2));
  CHECK(e1 / e05 == Approx(2).epsilon(0.2));
}

// ---- (c) energy of a free pendulum ----

constexpr double kPendulumMass = 1.0;    // kg.
constexpr double kPendulumLength = 0.5;  // m, pivot to COM.
constexpr double kPendulumIxx = 0.02;    // kg*m^2 about the COM, about the hinge axis.

/// One revolute joint about world x at the origin, the COM hanging at -z: a physical pendulum.
ModelSpec PendulumSpec() {
  ModelSpec spec;
  spec.name = "pendulum_test";
  spec.gravity = Eigen::Vector3d(0, 0, -9.81);
  BodySpec body;
  body.name = "bob";
  body.mass = kPendulumMass;
  body.com = Eigen::Vector3d(0, 0, -kPendulumLength);
  body.inertia = Eigen::Vector3d(kPendulumIxx, kPendulumIxx, 0.01).asDiagonal();
  JointSpec joint;
  joint.name = "hinge";
  joint.axis = Eigen::Vector3d::UnitX();
  spec.bodies = {body};
  spec.joints = {joint};
  return spec;
}

double PendulumEnergy(double q, double v) {
  const double inertia = kPendulumIxx + kPendulumMass * kPendulumLength * kPendulumLength;
  return 0.5 * inertia * v * v - kPendulumMass * 9.81 * kPendulumLength * std::cos(q);
}

/// Max |E(t) - E(0)| over 5 s from q = 1 rad at rest (J).
template <class Engine>
double PendulumEnergyError(double h) {
  std::unique_ptr<Plant> plant = Engine::Make(PendulumSpec(), h);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 1.0), v = Eigen::VectorXd::Zero(1);
  plant->SetState(q, v);
  const double e0 = PendulumEnergy(q[0], v[0]);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  double err = 0;
  const int steps = StepsIn(kDuration, h);
  for (int k = 0; k < steps; ++k) {
    plant->Step(tau);
    plant->GetState(q, v);
    err = std::max(err, std::abs(PendulumEnergy(q[0], v[0]) - e0));
  }
  return err;
}

TEMPLATE_TEST_CASE("engine pendulum conserves energy to first order", "[engines]", BulletEngine,
                   OdeEngine) {
  const double e2 = PendulumEnergyError<TestType>(2e-3);
  const double e1 = PendulumEnergyError<TestType>(1e-3);
  const double e05 = PendulumEnergyError<TestType>(5e-4);
  const double scale = kPendulumMass * 9.81 * kPendulumLength;  // J, the potential swing scale.
  INFO(TestType::kName << " max energy error: " << e2 / scale << ", " << e1 / scale << ", "
                       << e05 / scale << " of m g L at h = 2, 1, 0.5 ms");
  CHECK(e1 < 1e-2 * scale);
  CHECK(e2 / e1 == Approx(2).epsilon(0.25));
  CHECK(e1 / e05 == Approx(2).epsilon(0.25));
}

// ---- (d) prismatic joint under a constant force ----

constexpr double kSliderMass = 2.0;   // kg.
constexpr double kSliderForce = 3.0;  // N.

/// One prismatic joint along world x (horizontal; gravity -z is carried by the joint).
ModelSpec SliderSpec() {
  ModelSpec spec;
  spec.name = "slider_test";
  spec.gravity = Eigen::Vector3d(0, 0, -9.81);
  BodySpec body;
  body.name = "cart";
  body.mass = kSliderMass;
  body.com = Eigen::Vector3d(0.1, 0.05, 0.2);
  body.inertia = Eigen::Vector3d(0.03, 0.04, 0.05).asDiagonal();
  JointSpec joint;
  joint.name = "rail";
  joint.type = JointType::kPrismatic;
  joint.origin.position = Eigen::Vector3d(0.5, 0, 1);
  joint.axis = Eigen::Vector3d::UnitX();
  spec.bodies = {body};
  spec.joints = {joint};
  return spec;
}

/// |x(T) - F T^2 / (2 m)| after T = 2 s from rest (m).
template <class Engine>
double SliderError(double h) {
  const ModelSpec spec = SliderSpec();
  std::unique_ptr<Plant> plant = Engine::Make(spec, h);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(1), v = Eigen::VectorXd::Zero(1);
  plant->SetState(q, v);
  const Eigen::VectorXd force = Eigen::VectorXd::Constant(1, kSliderForce);
  const double duration = 2.0;
  const int steps = StepsIn(duration, h);
  for (int k = 0; k < steps; ++k) plant->Step(force);
  plant->GetState(q, v);
  const double a = kSliderForce / kSliderMass;
  CHECK(v[0] == Approx(a * duration).epsilon(1e-9));
  std::vector<Pose> poses(1);
  plant->GetBodyPoses(&poses);
  CheckPoses(poses, ForwardKinematics(spec, q), 1e-9);
  return std::abs(q[0] - a * duration * duration / 2);
}

TEMPLATE_TEST_CASE("engine prismatic joint under constant force, first order", "[engines]",
                   BulletEngine, OdeEngine) {
  const double a = kSliderForce / kSliderMass;
  const double e2 = SliderError<TestType>(2e-3);
  const double e1 = SliderError<TestType>(1e-3);
  const double e05 = SliderError<TestType>(5e-4);
  INFO(TestType::kName << " position error: " << e2 << ", " << e1 << ", " << e05
                       << " m at h = 2, 1, 0.5 ms");
  // Semi-implicit Euler: x_K = a h^2 K (K + 1) / 2 = a T^2 / 2 + a T h / 2.
  CHECK(e1 < 1.2 * a * 2.0 * 1e-3 / 2);
  CHECK(e2 / e1 == Approx(2).epsilon(0.2));
  CHECK(e1 / e05 == Approx(2).epsilon(0.2));
}

// ---- (e) cross-engine agreement ----

TEST_CASE("Bullet and ODE agree on the SCARA to two digits", "[engines]") {
  const double h = 1e-3;
  const std::vector<Eigen::Vector2d> ref = ScaraReference(h);
  double amplitude = 0;
  for (const Eigen::Vector2d& q : ref) amplitude = std::max(amplitude, q.cwiseAbs().maxCoeff());
  const double diff = MaxDifference(RunScara<BulletEngine>(h), RunScara<OdeEngine>(h));
  INFO("max |q_bullet - q_ode| = " << diff << " rad, motion amplitude " << amplitude << " rad");
  CHECK(diff < 1e-2 * amplitude);
}

// ---- rejection and description ----

TEMPLATE_TEST_CASE("engine rejects what it cannot build", "[engines]", BulletEngine, OdeEngine) {
  ModelSpec spec = ScaraSpec();
  CHECK_THROWS_AS(TestType::Make(spec, 0.0), ConfigError);
  CHECK_THROWS_AS(TestType::Make(spec, -1e-3), ConfigError);
  spec.joints.pop_back();  // Two bodies, one joint.
  CHECK_THROWS_AS(TestType::Make(spec, 1e-3), ConfigError);
  CHECK_THROWS_AS(TestType::Make(ModelSpec{}, 1e-3), ConfigError);
}

TEST_CASE("engine options out of range are rejected", "[engines]") {
  BulletOptions bullet;
  bullet.max_coordinate_velocity = 0;
  CHECK_THROWS_AS(MakeBulletPlant(ScaraSpec(), bullet, 1e-3), ConfigError);
  OdeOptions ode;
  ode.erp = 1.5;
  CHECK_THROWS_AS(MakeOdePlant(ScaraSpec(), ode, 1e-3), ConfigError);
}

TEST_CASE("engine descriptions name version, precision and step", "[engines]") {
  const std::string bullet = MakeBulletPlant(ScaraSpec(), BulletOptions{}, 1e-3)->Describe();
  const std::string ode = MakeOdePlant(ScaraSpec(), OdeOptions{}, 1e-3)->Describe();
  INFO(bullet << " | " << ode);
  CHECK(bullet.find("Bullet 3.") == 0);
  CHECK(bullet.find("(float64)") != std::string::npos);
  CHECK(bullet.find("h = 0.001 s") != std::string::npos);
  CHECK(ode.find("ODE 0.") == 0);
  CHECK(ode.find("(double)") != std::string::npos);
  CHECK(ode.find("h = 0.001 s") != std::string::npos);
}

/// A generic spec: non-diagonal inertia (Bullet must use principal axes), rotated joint
/// frames, a prismatic joint under a rotating parent, a branch (two children of body 0).
ModelSpec GenericSpec() {
  ModelSpec spec;
  spec.name = "generic_test";
  spec.gravity = Eigen::Vector3d(0.3, -1.0, -9.81);
  Eigen::Matrix3d rot = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  BodySpec b;
  b.name = "b0";
  b.mass = 2.0;
  b.com = Eigen::Vector3d(0.1, -0.2, 0.3);
  b.inertia = rot * Eigen::Vector3d(0.05, 0.06, 0.08).asDiagonal() * rot.transpose();
  JointSpec j;
  j.name = "j0";
  j.origin.position = Eigen::Vector3d(0.1, 0.2, 0.3);
  j.origin.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()));
  j.axis = Eigen::Vector3d(1, 1, 0).normalized();
  spec.bodies.push_back(b);
  spec.joints.push_back(j);
  b.name = "b1";
  b.mass = 1.0;
  b.com = Eigen::Vector3d(-0.1, 0.0, 0.25);
  j.name = "j1";
  j.type = JointType::kPrismatic;
  j.parent = 0;
  j.origin.position = Eigen::Vector3d(0.0, 0.3, -0.1);
  j.origin.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitX()));
  j.axis = Eigen::Vector3d(0, 0.6, 0.8);
  spec.bodies.push_back(b);
  spec.joints.push_back(j);
  b.name = "b2";
  b.mass = 0.5;
  b.com = Eigen::Vector3d(0.2, 0.0, 0.0);
  b.inertia = Eigen::Vector3d(0.01, 0.02, 0.02).asDiagonal();
  j.name = "j2";
  j.type = JointType::kRevolute;
  j.parent = 0;
  j.origin.position = Eigen::Vector3d(0.4, 0.0, 0.0);
  j.origin.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()));
  j.axis = Eigen::Vector3d::UnitY();
  spec.bodies.push_back(b);
  spec.joints.push_back(j);
  return spec;
}

TEMPLATE_TEST_CASE("engine builds a generic tree from the spec", "[engines]", BulletEngine,
                   OdeEngine) {
  const ModelSpec spec = GenericSpec();
  spec.Validate();
  std::unique_ptr<Plant> plant = TestType::Make(spec, 1e-3);
  std::vector<Pose> poses(3);
  Eigen::VectorXd q(3), v(3);
  for (const Eigen::Vector3d& q_set : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, 0.2, -1.0),
                                       Eigen::Vector3d(-2.0, -0.3, 4.0)}) {
    const Eigen::Vector3d v_set(0.7, -0.4, 1.3);
    plant->SetState(q_set, v_set);
    plant->GetBodyPoses(&poses);
    INFO(TestType::kName << " q = " << q_set.transpose());
    CheckPoses(poses, ForwardKinematics(spec, q_set), 1e-9);
    plant->GetState(q, v);
    CHECK((q - q_set).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((v - v_set).cwiseAbs().maxCoeff() < 1e-12);
  }
  // A short free motion keeps the poses on the kinematics of the reported q.
  for (int k = 0; k < 200; ++k) plant->Step(Eigen::Vector3d(0.1, 0.2, -0.1));
  plant->GetState(q, v);
  REQUIRE(q.allFinite());
  plant->GetBodyPoses(&poses);
  CheckPoses(poses, ForwardKinematics(spec, q), TestType::kDrift);
}

TEST_CASE("Bullet and ODE agree on a generic tree", "[engines]") {
  const ModelSpec spec = GenericSpec();
  const double h = 2.5e-4;
  std::unique_ptr<Plant> bullet = MakeBulletPlant(spec, BulletOptions{}, h);
  std::unique_ptr<Plant> ode = MakeOdePlant(spec, OdeOptions{}, h);
  const Eigen::Vector3d q0(0.3, 0.1, -0.5), v0(0.5, -0.2, 1.0);
  bullet->SetState(q0, v0);
  ode->SetState(q0, v0);
  Eigen::VectorXd qb(3), vb(3), qo(3), vo(3);
  for (int k = 0; k < 4000; ++k) {  // 1 s
    const Eigen::Vector3d tau(0.2 * std::sin(k * h), -0.5, 0.1);
    bullet->Step(tau);
    ode->Step(tau);
  }
  bullet->GetState(qb, vb);
  ode->GetState(qo, vo);
  INFO("bullet q = " << qb.transpose() << ", ode q = " << qo.transpose());
  CHECK((qb - qo).cwiseAbs().maxCoeff() < 1e-2 * std::max(1.0, qb.cwiseAbs().maxCoeff()));
}

}  // namespace
}  // namespace lb
