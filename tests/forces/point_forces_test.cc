// PointCoupling, HandModel and CurrentAmplifier (models/forces.h, models/actuators.h):
// - a point coupling's efforts are J^T F with F = k (p_u - p) + c (v_u - v_p) on a 2-link planar
//   arm (closed-form kinematics), its truth F and F . v_p, its potential energy; on the
//   engines, a slider gripped by it follows a sinusoidal anchor with the gain and phase of the
//   linear transfer function, and the port energy closes: the integral of the truth power
//   equals the kinetic energy gained plus the device's viscous dissipation; a realisation that
//   does not expose shared force elements gets the same truth (a hand is refused there);
// - a hand held on a fixed point settles where k_d (target - x_h) = k_c (x_h - p), the force
//   on the point then k_c k_d / (k_c + k_d) (target - p); on a sprung slider the hand and the
//   slider follow the exact linear 4-state ODE (RK4 at 1e-6 s) to first order in h; Reset puts
//   the hand back on the point at rest; runs repeat bit for bit; Add does not allocate; a step
//   beyond the integration's stability bound is refused;
// - a current amplifier sets i = clamp(u / (K_t gear), +-limit), gives K_t gear i and
//   reports the current; validation names the element and the parameter.

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <numbers>

#include "bench/core/error.h"
#include "models/actuators.h"
#include "models/engine_dynamics.h"
#include "models/engines.h"
#include "models/forces.h"
#include "models/kinematics.h"
#include "models/model.h"
#include "tests/common/alloc_counter.h"

namespace lb {
namespace {

constexpr double kL1 = 0.3, kL2 = 0.25;  // m, link lengths of the planar arm

BodySpec Link(const std::string& name, double mass, const Eigen::Vector3d& com) {
  BodySpec b;
  b.name = name;
  b.mass = mass;
  b.com = com;
  b.inertia = Eigen::Vector3d(1e-4, 2e-3, 2e-3).asDiagonal();
  return b;
}

/// A 2-link planar arm in the world x-y plane: "shoulder" about z at the origin, "elbow" about z
/// at (kL1, 0, 0) of the upper link; the tip is (kL2, 0, 0) of the forearm. No gravity.
ModelSpec PlanarArm() {
  ModelSpec s;
  s.name = "planar_arm";
  s.gravity = Eigen::Vector3d::Zero();
  s.bodies = {Link("upper", 0.4, Eigen::Vector3d(kL1 / 2, 0, 0)),
              Link("fore", 0.3, Eigen::Vector3d(kL2 / 2, 0, 0))};
  JointSpec shoulder;
  shoulder.name = "shoulder";
  JointSpec elbow;
  elbow.name = "elbow";
  elbow.parent = 0;
  elbow.origin.position = Eigen::Vector3d(kL1, 0, 0);
  s.joints = {shoulder, elbow};
  return s;
}

/// One body "slider" of mass `mass` on a prismatic joint "slide" along world x.
ModelSpec Slider(double mass) {
  ModelSpec s;
  s.name = "slider";
  s.gravity = Eigen::Vector3d(0, 0, -9.81);  // across the joint: no effect on x
  s.bodies = {Link("slider", mass, Eigen::Vector3d::Zero())};
  JointSpec slide;
  slide.name = "slide";
  slide.type = JointType::kPrismatic;
  slide.axis = Eigen::Vector3d::UnitX();
  s.joints = {slide};
  return s;
}

/// Closed-form tip position and Jacobian of the planar arm.
Eigen::Vector3d ArmTip(const Eigen::Vector2d& q) {
  return {kL1 * std::cos(q[0]) + kL2 * std::cos(q[0] + q[1]),
          kL1 * std::sin(q[0]) + kL2 * std::sin(q[0] + q[1]), 0};
}
Eigen::Matrix<double, 3, 2> ArmJacobian(const Eigen::Vector2d& q) {
  const double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
  const double s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
  Eigen::Matrix<double, 3, 2> j;
  j << -kL1 * s1 - kL2 * s12, -kL2 * s12, kL1 * c1 + kL2 * c12, kL2 * c12, 0, 0;
  return j;
}

PointCoupling Grip(int body, const Eigen::Vector3d& point, double k, double c) {
  PointCoupling g;
  g.name = "user";
  g.body = body;
  g.point = point;
  g.stiffness = k;
  g.damping = c;
  return g;
}

std::unique_ptr<MultibodyModel> OnEngine(const ModelSpec& spec, const std::string& engine,
                                         double h) {
  return std::make_unique<MultibodyModel>(
      spec, std::make_unique<EngineDynamics>(spec, MakePlant(engine, spec, EngineOptions{}, h)), 1);
}

TEST_CASE("point coupling: efforts J^T F, F = k (p_u - p) + c (v_u - v_p), truth and energy",
          "[forces][point_coupling]") {
  ModelSpec spec = PlanarArm();
  PointCoupling grip = Grip(1, Eigen::Vector3d(kL2, 0, 0), 3000, 12);
  grip.anchor = Eigen::Vector3d(0.35, 0.28, 0.01);
  grip.axis = Eigen::Vector3d(0.6, 0.8, 0);
  spec.forces = {grip};
  REQUIRE_NOTHROW(spec.Validate());
  const SignalLayout w_layout = ForceDisturbanceLayout(spec);
  REQUIRE(w_layout.size() == 1);
  CHECK(w_layout[0].name == "w/user/displacement");
  CHECK(w_layout[0].unit == "m");
  const SignalLayout truth = ForceTruthLayout(spec);
  REQUIRE(truth.size() == 4);
  CHECK(truth[0].name == "x/user/force_x");
  CHECK(truth[1].name == "x/user/force_y");
  CHECK(truth[2].name == "x/user/force_z");
  CHECK(truth[3].name == "x/user/power");
  CHECK(truth[3].unit == "W");

  const Eigen::Vector2d q(0.4, 0.9), v(0.5, -1.2);
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, 0.02);
  const Eigen::VectorXd w_rate = Eigen::VectorXd::Constant(1, 0.3);
  // By hand: the user's point and velocity, the arm's tip and its velocity J v.
  const Eigen::Vector3d p_u = grip.anchor + 0.02 * grip.axis, v_u = 0.3 * grip.axis;
  const Eigen::Vector3d p = ArmTip(q), v_p = ArmJacobian(q) * v;
  const Eigen::Vector3d force = 3000 * (p_u - p) + 12 * (v_u - v_p);
  const Eigen::Vector2d expected = ArmJacobian(q).transpose() * force;

  ForceElements forces(spec, w_layout, 1e-3);
  Eigen::VectorXd tau = Eigen::Vector2d(0.1, -0.2);  // the actuators' efforts already there
  forces.Add(q, v, w, w_rate, &tau);
  CHECK(tau[0] == Approx(0.1 + expected[0]).epsilon(1e-12));
  CHECK(tau[1] == Approx(-0.2 + expected[1]).epsilon(1e-12));
  Eigen::VectorXd x(4);
  forces.Truth(q, v, w, w_rate, x);
  CHECK(x[0] == Approx(force.x()).epsilon(1e-12));
  CHECK(x[1] == Approx(force.y()).epsilon(1e-12));
  CHECK(x[2] == Approx(3000 * 0.01).epsilon(1e-12));  // the anchor 1 cm off the arm's plane
  CHECK(x[3] == Approx(force.dot(v_p)).epsilon(1e-12));
  CHECK(forces.PotentialEnergy(q, w) == Approx(0.5 * 3000 * (p_u - p).squaredNorm()));
  CHECK(forces.HandKineticEnergy() == 0);
  // Stateless: a second Add at the same state adds the same efforts.
  Eigen::VectorXd again = Eigen::Vector2d::Zero();
  forces.Add(q, v, w, w_rate, &again);
  CHECK(again[0] == Approx(expected[0]).epsilon(1e-12));
  // A coupling without a name gives no truth channels.
  spec.forces = {Grip(1, Eigen::Vector3d(kL2, 0, 0), 3000, 12)};
  std::get<PointCoupling>(spec.forces[0]).name = "";
  REQUIRE_NOTHROW(spec.Validate());
  CHECK(ForceTruthLayout(spec).size() == 0);
}

/// The steady-state gain and phase of x / w for a mass M gripped by (k, c) to a point moving
/// along x, with viscous friction b to the ground: X/W = (k + c s) / (M s^2 + (b + c) s + k).
std::complex<double> GripResponse(double mass, double k, double c, double b, double omega) {
  const std::complex<double> s(0, omega);
  return (k + c * s) / (mass * s * s + (b + c) * s + k);
}

TEST_CASE(
    "point coupling on the engines: a gripped slider follows a moving anchor, and the "
    "port energy balances",
    "[forces][point_coupling][engines]") {
  const double mass = 0.2, k = 2000, c = 4, b = 2;  // kg, N/m, N*s/m, N*s/m
  const double amplitude = 0.01, frequency = 3;     // m, Hz
  const double omega = 2 * std::numbers::pi * frequency;
  ModelSpec spec = Slider(mass);
  spec.forces = {Grip(0, Eigen::Vector3d::Zero(), k, c), ViscousFriction{0, b}};
  const std::complex<double> response = GripResponse(mass, k, c, b, omega);
  for (const std::string engine : {"bullet", "ode"}) {
    INFO(engine);
    const double h = 1e-4;
    auto model = OnEngine(spec, engine, h);
    REQUIRE(model->disturbances().size() == 1);
    const int power = model->truth().Require("x/user/power", "test");
    const int force_x = model->truth().Require("x/user/force_x", "test");
    const int position = model->truth().Require("x/slide/position", "test");
    const int velocity = model->truth().Require("x/slide/velocity", "test");
    Eigen::VectorXd x(model->truth().size());
    const Eigen::VectorXd u = Eigen::VectorXd::Zero(0);
    Eigen::VectorXd w(1), w_rate(1);
    model->Reset();
    // 2 s: the free transient (decay rate (b + c) / 2M = 15 /s) has died out by 1 s.
    const int steps = static_cast<int>(std::lround(2.0 / h));
    const int settled = steps / 2;
    double work = 0, dissipated = 0, kinetic_start = 0;
    double in_phase = 0, quadrature = 0;  // Fourier coefficients of x over the last second
    for (int i = 0; i <= steps; ++i) {
      const double t = i * h;
      w[0] = amplitude * std::sin(omega * t);
      w_rate[0] = amplitude * omega * std::cos(omega * t);
      model->SetDisturbances(w, w_rate);
      model->GetTruth(x);
      const double vx = x[velocity];
      if (i == settled) kinetic_start = 0.5 * mass * vx * vx;
      if (i >= settled && i < steps) {
        // The power over step i is the force at its start times the rate it produces; the
        // engine's semi-implicit step moves the mass with v_{i+1}, whose work is F_i v_{i+1}:
        // the rectangle rule on F . v_p is first order, as good as the engines.
        work += x[power] * h;
        dissipated += b * vx * vx * h;
        in_phase += x[position] * std::sin(omega * t) * h;
        quadrature += x[position] * std::cos(omega * t) * h;
        CHECK(x[power] == Approx(x[force_x] * vx).margin(1e-12));
      }
      if (i < steps) model->Step(u, w, w_rate);
    }
    const double kinetic_end = 0.5 * mass * x[velocity] * x[velocity];
    // Follows the anchor with the transfer function's gain and lag (3 whole cycles: the
    // Fourier coefficients over 1 s are exact for a 3 Hz sinusoid).
    const double gain = 2 * std::hypot(in_phase, quadrature) / amplitude;
    const double lag = std::atan2(-quadrature, in_phase);  // x = A g sin(omega t - lag)
    // First order in h omega_n = 0.01: measured 6e-5 in gain, 3e-6 rad in lag at 0.1 ms.
    CHECK(gain == Approx(std::abs(response)).epsilon(3e-4));
    CHECK(lag == Approx(-std::arg(response)).margin(3e-5));
    CHECK(gain > 1);  // below resonance (16 Hz), the grip's spring amplifies
    // Port energy: what the user put in went into kinetic energy and friction. The mean power
    // over whole cycles equals b <v^2>, about 0.04 W here; the rectangle rule on the recorded
    // power closes the balance to first order in h (measured 1.8e-3 of it at 0.1 ms).
    const double balance = work - (kinetic_end - kinetic_start) - dissipated;
    CHECK(dissipated > 0.03);
    CHECK(std::abs(balance) < 5e-3 * dissipated);
  }
}

HandModel Hand(int body, const Eigen::Vector3d& point) {
  HandModel hand;
  hand.body = body;
  hand.point = point;
  hand.mass = 0.1;
  hand.contact_stiffness = 1000;
  hand.contact_damping = 5;
  hand.drive_stiffness = 100;
  hand.drive_damping = 5;
  return hand;
}

/// A realisation that runs EngineDynamics inside but does not expose its force elements, as an
/// analytic reference that integrates its couplings itself.
class OpaqueDynamics final : public Dynamics {
 public:
  explicit OpaqueDynamics(std::unique_ptr<EngineDynamics> inner) : inner_(std::move(inner)) {}
  std::string Describe() const override { return "opaque " + inner_->Describe(); }
  double step() const override { return inner_->step(); }
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             const Eigen::Ref<const Eigen::VectorXd>& v) override {
    inner_->Reset(q, v);
  }
  void SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& v) override {
    inner_->SetJointState(q, v);
  }
  void GetJointState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const override {
    inner_->GetJointState(q, v);
  }
  void GetJointAcceleration(Eigen::Ref<Eigen::VectorXd> qdd) const override {
    inner_->GetJointAcceleration(qdd);
  }
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& w,
            const Eigen::Ref<const Eigen::VectorXd>& w_rate) override {
    inner_->Step(u, w, w_rate);
  }
  void GetActuatorTruth(Eigen::Ref<Eigen::VectorXd> x) const override {
    inner_->GetActuatorTruth(x);
  }
  void GetBodyPoses(std::vector<Pose>* poses) const override { inner_->GetBodyPoses(poses); }

 private:
  std::unique_ptr<EngineDynamics> inner_;
};

TEST_CASE(
    "point coupling: a realisation without shared force elements still gets its truth, "
    "a hand needs them",
    "[forces][point_coupling][hand]") {
  ModelSpec spec = Slider(0.2);
  spec.forces = {Grip(0, Eigen::Vector3d::Zero(), 2000, 4)};
  const double h = 1e-4;
  auto engine = std::make_unique<EngineDynamics>(spec, MakePlant("bullet", spec, {}, h));
  MultibodyModel opaque(spec, std::make_unique<OpaqueDynamics>(std::move(engine)), 1);
  auto shared = OnEngine(spec, "bullet", h);
  REQUIRE(opaque.truth().size() == shared->truth().size());
  Eigen::VectorXd a(opaque.truth().size()), b(shared->truth().size());
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(0);
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, 0.01);
  const Eigen::VectorXd w_rate = Eigen::VectorXd::Constant(1, 0.2);
  for (Model* m : {static_cast<Model*>(&opaque), static_cast<Model*>(shared.get())}) {
    m->Reset();
    for (int i = 0; i < 500; ++i) m->Step(u, w, w_rate);
    m->SetDisturbances(w, w_rate);
  }
  opaque.GetTruth(a);
  shared->GetTruth(b);
  CHECK(a == b);
  CHECK(std::abs(a[opaque.truth().Require("x/user/force_x", "test")]) > 1);
  // A hand's state lives in the realisation's force elements: refused without them.
  spec.forces = {Hand(0, Eigen::Vector3d::Zero())};
  auto inner = std::make_unique<EngineDynamics>(spec, MakePlant("bullet", spec, {}, h));
  CHECK_THROWS_WITH(MultibodyModel(spec, std::make_unique<OpaqueDynamics>(std::move(inner)), 1),
                    Catch::Contains("HandModel") && Catch::Contains("model 'slider'"));
}

TEST_CASE("hand: held on a fixed point it settles where the pad balances the drive",
          "[forces][hand]") {
  ModelSpec spec = PlanarArm();
  HandModel hand = Hand(1, Eigen::Vector3d(kL2, 0, 0));
  hand.target = Eigen::Vector3d(0.2, 0.35, 0.04);
  hand.target_disturbance = "w/hand/target";
  hand.target_axis = Eigen::Vector3d(0, 0, 1);
  spec.forces = {hand};
  REQUIRE_NOTHROW(spec.Validate());
  const SignalLayout w_layout = ForceDisturbanceLayout(spec);
  REQUIRE(w_layout.size() == 1);
  CHECK(w_layout[0].name == "w/hand/target");
  const SignalLayout truth = ForceTruthLayout(spec);
  REQUIRE(truth.size() == 7);
  const char* names[] = {"x/hand/force_x", "x/hand/force_y", "x/hand/force_z", "x/hand/power",
                         "x/hand/x",       "x/hand/y",       "x/hand/z"};
  for (int i = 0; i < 7; ++i) CHECK(truth[i].name == names[i]);

  const Eigen::Vector2d q(0.3, 1.1), v(0, 0);
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, 0.02), w_rate = Eigen::VectorXd::Zero(1);
  const Eigen::Vector3d p = ArmTip(q);
  const Eigen::Vector3d target = hand.target + Eigen::Vector3d(0, 0, 0.02);
  ForceElements forces(spec, w_layout, 1e-3);
  Eigen::VectorXd x(7);
  // Before any step the hand sits on the point at rest: no force.
  forces.Truth(q, v, w, w_rate, x);
  CHECK(x.head<3>().norm() == 0);
  CHECK((x.tail<3>() - p).norm() < 1e-15);
  Eigen::VectorXd tau(2);
  for (int i = 0; i < 10000; ++i) {  // 10 s; the slowest mode decays at about 21 /s
    tau.setZero();
    forces.Add(q, v, w, w_rate, &tau);
  }
  const double k_c = 1000, k_d = 100;
  const Eigen::Vector3d settled = (k_d * target + k_c * p) / (k_c + k_d);
  const Eigen::Vector3d force = k_c * k_d / (k_c + k_d) * (target - p);
  forces.Truth(q, v, w, w_rate, x);
  CHECK((x.tail<3>() - settled).norm() < 1e-12);
  CHECK((x.head<3>() - force).norm() < 1e-9 * force.norm());
  CHECK(x[3] == 0);  // the point does not move: no power
  const Eigen::Vector2d expected = ArmJacobian(q).transpose() * force;
  CHECK((tau - expected).norm() < 1e-9 * expected.norm());
  CHECK(forces.PotentialEnergy(q, w) == Approx(0.5 * k_c * (settled - p).squaredNorm() +
                                               0.5 * k_d * (target - settled).squaredNorm()));
  CHECK(forces.HandKineticEnergy() < 1e-20);
  // Reset: back on the point at rest (at whatever configuration the realisation restarts at).
  forces.Reset();
  const Eigen::Vector2d q2(-0.2, 0.5);
  forces.Truth(q2, v, w, w_rate, x);
  CHECK((x.tail<3>() - ArmTip(q2)).norm() < 1e-15);
  CHECK(x.head<3>().norm() == 0);
  CHECK(forces.HandKineticEnergy() == 0);
}

/// The slider of mass M on a spring-damper (k_b, c_b) to the world, with the hand on it:
/// state (x_b, v_b, x_h, v_h), the exact linear ODE of the model's equations.
struct SprungSliderWithHand {
  double mass = 0.5, k_b = 200, c_b = 1;
  HandModel hand;
  double target = 0.05;
  Eigen::Vector4d Rate(const Eigen::Vector4d& s) const {
    const double force =
        hand.contact_stiffness * (s[2] - s[0]) + hand.contact_damping * (s[3] - s[1]);
    const double drive = hand.drive_stiffness * (target - s[2]) - hand.drive_damping * s[3];
    return {s[1], (force - k_b * s[0] - c_b * s[1]) / mass, s[3], (drive - force) / hand.mass};
  }
  /// The state at the times k * every (s), from rest at 0, by RK4 with step dt.
  std::vector<Eigen::Vector4d> Solve(double dt, double every, int samples) const {
    std::vector<Eigen::Vector4d> out;
    Eigen::Vector4d s = Eigen::Vector4d::Zero();
    const int per = static_cast<int>(std::lround(every / dt));
    for (int k = 0; k < samples; ++k) {
      out.push_back(s);
      for (int i = 0; i < per; ++i) {
        const Eigen::Vector4d k1 = Rate(s), k2 = Rate(s + 0.5 * dt * k1),
                              k3 = Rate(s + 0.5 * dt * k2), k4 = Rate(s + dt * k3);
        s += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
    }
    return out;
  }
};

ModelSpec SprungSliderSpec(const SprungSliderWithHand& system) {
  ModelSpec spec = Slider(system.mass);
  HandModel hand = system.hand;
  hand.target = Eigen::Vector3d(system.target, 0, 0);
  spec.forces = {hand, JointSpringDamper{0, system.k_b, system.c_b, 0}};
  return spec;
}

/// The largest |error| of x_b and x_h (m) over 1 s against `exact` (samples every 10 ms), with
/// the body stepped by semi-implicit Euler here (the scheme the engines use) and the hand by
/// the force elements, at step h.
double SemiImplicitError(const SprungSliderWithHand& system,
                         const std::vector<Eigen::Vector4d>& exact, double h) {
  const ModelSpec spec = SprungSliderSpec(system);
  ForceElements forces(spec, ForceDisturbanceLayout(spec), h);
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(0);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(1), v = Eigen::VectorXd::Zero(1), tau(1), x(7);
  const int per = static_cast<int>(std::lround(0.01 / h));
  double error = 0;
  for (size_t k = 0; k < exact.size(); ++k) {
    forces.Truth(q, v, none, none, x);
    error = std::max({error, std::abs(q[0] - exact[k][0]), std::abs(x[4] - exact[k][2])});
    for (int i = 0; i < per; ++i) {
      tau.setZero();
      forces.Add(q, v, none, none, &tau);
      v[0] += h * tau[0] / system.mass;
      q[0] += h * v[0];
    }
  }
  return error;
}

TEST_CASE("hand: on a sprung slider the hand and the slider follow the exact 2-mass ODE",
          "[forces][hand]") {
  SprungSliderWithHand system;
  system.hand = Hand(0, Eigen::Vector3d::Zero());
  const std::vector<Eigen::Vector4d> exact = system.Solve(1e-6, 0.01, 101);
  // The slider is pulled toward the target: about 2 cm of travel, with the pad compressed.
  double peak = 0;
  for (const Eigen::Vector4d& e : exact) peak = std::max(peak, std::abs(e[0]));
  REQUIRE(peak > 0.01);
  // First order: the error halves with the step, and is below 0.2 % of the travel at 0.1 ms
  // (measured 8e-4: h times the fastest mode, about 110 rad/s, is 0.011).
  const double coarse = SemiImplicitError(system, exact, 2e-4);
  const double fine = SemiImplicitError(system, exact, 1e-4);
  INFO("errors " << coarse << " m at 0.2 ms, " << fine << " m at 0.1 ms");
  CHECK(fine < 2e-3 * peak);
  CHECK(coarse / fine == Approx(2).epsilon(0.15));
  // On the engines, through the model (truth x/hand/x and the slider's position).
  const ModelSpec spec = SprungSliderSpec(system);
  for (const std::string engine : {"bullet", "ode"}) {
    INFO(engine);
    const double h = 1e-4;
    auto model = OnEngine(spec, engine, h);
    const int hand_x = model->truth().Require("x/hand/x", "test");
    const int slide = model->truth().Require("x/slide/position", "test");
    const int force_x = model->truth().Require("x/hand/force_x", "test");
    Eigen::VectorXd x(model->truth().size());
    const Eigen::VectorXd none = Eigen::VectorXd::Zero(0);
    model->Reset();
    double error = 0, force_error = 0, peak_force = 0;
    for (size_t k = 0; k < exact.size(); ++k) {
      model->GetTruth(x);
      const Eigen::Vector4d& e = exact[k];
      error = std::max({error, std::abs(x[slide] - e[0]), std::abs(x[hand_x] - e[2])});
      const double force = system.hand.contact_stiffness * (e[2] - e[0]) +
                           system.hand.contact_damping * (e[3] - e[1]);
      force_error = std::max(force_error, std::abs(x[force_x] - force));
      peak_force = std::max(peak_force, std::abs(force));
      for (int i = 0; i < 100; ++i) model->Step(none, none, none);
    }
    INFO("error " << error << " m, force error " << force_error << " of " << peak_force << " N");
    // The engines' semi-implicit Euler: as above (measured 8e-4 of the travel, 5e-3 of the
    // peak pad force, whose damper part follows the rates, first order too).
    CHECK(error < 2e-3 * peak);
    CHECK(force_error < 1e-2 * peak_force);
  }
}

TEST_CASE("hand: runs repeat bit for bit after Reset, and Add does not allocate",
          "[forces][hand]") {
  SprungSliderWithHand system;
  system.hand = Hand(0, Eigen::Vector3d::Zero());
  const ModelSpec spec = SprungSliderSpec(system);
  auto model = OnEngine(spec, "bullet", 1e-4);
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(0);
  Eigen::VectorXd first(model->truth().size()), second(model->truth().size());
  for (Eigen::VectorXd* run : {&first, &second}) {
    model->Reset();
    for (int i = 0; i < 3000; ++i) model->Step(none, none, none);
    model->GetTruth(*run);
  }
  CHECK(first.allFinite());
  CHECK(first == second);

  ForceElements forces(spec, ForceDisturbanceLayout(spec), 1e-4);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.01), v = Eigen::VectorXd::Zero(1), tau(1);
  Eigen::VectorXd x(ForceTruthLayout(spec).size());
  testing::allocations = 0;
  testing::count_allocations = true;
  for (int i = 0; i < 100; ++i) {
    tau.setZero();
    forces.Add(q, v, none, none, &tau);
    forces.Truth(q, v, none, none, x);
  }
  testing::count_allocations = false;
  CHECK(testing::allocations == 0);
}

TEST_CASE("hand: a physics step beyond the hand's stability bound is refused, naming it",
          "[forces][hand]") {
  ModelSpec spec = Slider(1);
  HandModel hand = Hand(0, Eigen::Vector3d::Zero());
  hand.mass = 1e-3;  // h^2 k / m = 1.1 at 1 ms, + 2 h c / m = 20
  spec.forces = {hand};
  REQUIRE_NOTHROW(spec.Validate());
  CHECK_THROWS_WITH(ForceElements(spec, ForceDisturbanceLayout(spec), 1e-3),
                    Catch::Contains("hand 'hand'") && Catch::Contains("< 4"));
  CHECK_NOTHROW(ForceElements(spec, ForceDisturbanceLayout(spec), 1e-5));
}

ActuatorSpec Amplifier(int joint, const std::string& command, double gear, double limit) {
  ActuatorSpec a;
  a.joint = joint;
  a.command = command;
  a.gear = gear;
  CurrentAmplifier amp;
  amp.torque_constant = 0.0234;
  amp.current_limit = limit;
  a.type = amp;
  return a;
}

TEST_CASE("current amplifier: effort K_t gear clamp(u / (K_t gear), +-limit), current truth",
          "[actuators][current_amplifier]") {
  ModelSpec spec = PlanarArm();
  const double gear = 13.3, limit = 5.5;  // A: 0.129 N*m stall torque / K_t
  spec.actuators = {Amplifier(0, "u/shoulder/torque", gear, limit),
                    Amplifier(1, "u/elbow/torque", 11.2, 1e9)};
  spec.actuators[1].effort_limit = 0.5;  // N*m at the joint: 0.5 / (K_t 11.2) = 1.908 A
  REQUIRE_NOTHROW(spec.Validate());
  Actuators actuators(spec, 1e-3);
  REQUIRE(actuators.commands().size() == 2);
  CHECK(actuators.commands()[0].name == "u/shoulder/torque");
  CHECK(actuators.commands()[0].unit == "N*m");
  CHECK(actuators.commands()[0].max == Approx(0.0234 * gear * limit));
  CHECK(actuators.commands()[1].max == Approx(0.5));
  REQUIRE(actuators.truth().size() == 4);
  CHECK(actuators.truth()[0].name == "x/shoulder/effort");
  CHECK(actuators.truth()[1].name == "x/shoulder/current");
  CHECK(actuators.truth()[1].unit == "A");
  CHECK(actuators.truth()[3].name == "x/elbow/current");
  CHECK(ActuatorTruthLayout(spec).size() == 4);

  const Eigen::VectorXd q = Eigen::VectorXd::Zero(2), v = Eigen::VectorXd::Zero(2);
  Eigen::VectorXd tau(2), x(4);
  // Inside the limits: the effort wanted, at the current u / (K_t gear).
  tau.setZero();
  actuators.Step(Eigen::Vector2d(0.9, -0.3), q, v, &tau);
  actuators.GetTruth(x);
  CHECK(tau[0] == Approx(0.9).epsilon(1e-14));
  CHECK(x[1] == Approx(0.9 / (0.0234 * gear)).epsilon(1e-14));
  CHECK(tau[1] == Approx(-0.3).epsilon(1e-14));
  CHECK(x[3] == Approx(-0.3 / (0.0234 * 11.2)).epsilon(1e-14));
  // Saturated: the current at the limit, the effort K_t gear i_max; the effort limit, lower
  // than the amplifier's on the elbow, caps the current too.
  tau.setZero();
  actuators.Step(Eigen::Vector2d(-3.0, 2.0), q, v, &tau);
  actuators.GetTruth(x);
  CHECK(x[1] == -limit);
  CHECK(tau[0] == Approx(-0.0234 * gear * limit).epsilon(1e-14));
  CHECK(x[0] == tau[0]);
  CHECK(tau[1] == Approx(0.5).epsilon(1e-14));
  CHECK(x[3] == Approx(0.5 / (0.0234 * 11.2)).epsilon(1e-14));
  actuators.Reset();
  actuators.GetTruth(x);
  CHECK(x.norm() == 0);
  // On a prismatic joint the command is a force.
  ModelSpec slider = Slider(1);
  slider.actuators = {Amplifier(0, "u/slide/force", 100, 2)};
  REQUIRE_NOTHROW(slider.Validate());
  CHECK(Actuators(slider, 1e-3).commands()[0].unit == "N");
  slider.actuators = {Amplifier(0, "u/slide/current", 100, 2)};
  CHECK_THROWS_WITH(slider.Validate(),
                    Catch::Contains("current amplifier") && Catch::Contains("u/<element>/force"));
  // Bad parameters.
  slider.actuators = {Amplifier(0, "u/slide/force", 100, 0)};
  CHECK_THROWS_WITH(slider.Validate(), Catch::Contains("current_limit"));
  slider.actuators = {Amplifier(0, "u/slide/force", 100, 2)};
  std::get<CurrentAmplifier>(slider.actuators[0].type).torque_constant = -1;
  CHECK_THROWS_WITH(slider.Validate(), Catch::Contains("torque_constant"));
}

TEST_CASE("point coupling and hand: bad parameters are ConfigErrors naming the element",
          "[forces][validate]") {
  ModelSpec spec = PlanarArm();
  auto rejects = [&](const ForceElement& element, const std::string& what, const std::string& key) {
    spec.forces = {element};
    INFO(what << " / " << key);
    CHECK_THROWS_AS(spec.Validate(), ConfigError);
    CHECK_THROWS_WITH(spec.Validate(), Catch::Contains(what) && Catch::Contains(key));
  };
  const PointCoupling grip = Grip(1, Eigen::Vector3d(kL2, 0, 0), 3000, 12);
  PointCoupling g = grip;
  g.stiffness = 0;
  rejects(g, "point coupling 'user'", "stiffness");
  g = grip;
  g.damping = -1;
  rejects(g, "point coupling 'user'", "damping");
  g = grip;
  g.axis = Eigen::Vector3d(1, 1, 0);
  rejects(g, "point coupling 'user'", "axis");
  g = grip;
  g.disturbance = "y/user/displacement";
  rejects(g, "point coupling 'user'", "w/<element>/<quantity>");
  g = grip;
  g.disturbance = "displacement";
  rejects(g, "point coupling 'user'", "w/<element>/<quantity>");
  g = grip;
  g.body = 2;
  rejects(g, "point coupling 'user'", "body");
  g = grip;
  g.name = "elbow";
  rejects(g, "point coupling 'elbow'", "joint");

  const HandModel hand = Hand(1, Eigen::Vector3d(kL2, 0, 0));
  HandModel hm = hand;
  hm.mass = 0;
  rejects(hm, "hand 'hand'", "mass");
  hm = hand;
  hm.contact_stiffness = -5;
  rejects(hm, "hand 'hand'", "contact_stiffness");
  hm = hand;
  hm.drive_damping = std::nan("");
  rejects(hm, "hand 'hand'", "drive_damping");
  hm = hand;
  hm.target_disturbance = "w/hand";
  rejects(hm, "hand 'hand'", "target_disturbance");
  hm = hand;
  hm.target_disturbance = "w/hand/target";
  hm.target_axis = Eigen::Vector3d(0, 0, 2);
  rejects(hm, "hand 'hand'", "target_axis");
  hm = hand;
  hm.name = "";
  rejects(hm, "hand ''", "name");
  // Two elements of one name; a name that is a point's.
  spec.forces = {hand, grip};
  std::get<PointCoupling>(spec.forces[1]).name = "hand";
  CHECK_THROWS_WITH(spec.Validate(), Catch::Contains("named 'hand'"));
  spec.forces = {hand};
  spec.points = {PointSpec{"hand", 1, Eigen::Vector3d::Zero()}};
  CHECK_THROWS_WITH(spec.Validate(), Catch::Contains("hand 'hand'") && Catch::Contains("point"));
}

}  // namespace
}  // namespace lb
