#include "models/haptic_1dof/haptic_1dof.h"

#include <fmt/format.h>

#include <cmath>

#include "bench/core/error.h"

namespace lb {

void Haptic1DofParams::Validate() const {
  if (!std::isfinite(initial_position)) {
    throw KeyError("initial_position",
                   fmt::format("initial_position must be finite (m), got {:g}", initial_position));
  }
  if (!std::isfinite(initial_velocity)) {
    throw KeyError(
        "initial_velocity",
        fmt::format("initial_velocity must be finite (m/s), got {:g}", initial_velocity));
  }
}

ModelSpec BuildHaptic1DofSpec(const Haptic1DofParams& p) {
  ModelSpec s;
  s.name = "haptic_1dof";
  s.gravity = Eigen::Vector3d::Zero();  // horizontal device: gravity does no work along x
  constexpr double kRailHeight = 0.05;  // m, joint frame above the floor (visual only)
  // A 0.04 x 0.03 x 0.03 m slider block: only the mass matters along x.
  const Eigen::Vector3d box(0.04, 0.03, 0.03);
  const Eigen::Matrix3d inertia =
      Eigen::Vector3d(p.mass / 12 * (box.y() * box.y() + box.z() * box.z()),
                      p.mass / 12 * (box.x() * box.x() + box.z() * box.z()),
                      p.mass / 12 * (box.x() * box.x() + box.y() * box.y()))
          .asDiagonal();
  s.bodies.push_back({"handle", p.mass, Eigen::Vector3d::Zero(), inertia});

  JointSpec handle;
  handle.name = "handle";
  handle.type = JointType::kPrismatic;
  handle.parent = -1;
  handle.origin.position = Eigen::Vector3d(0, 0, kRailHeight);
  handle.axis = Eigen::Vector3d::UnitX();
  handle.initial = p.initial_position;
  handle.initial_rate = p.initial_velocity;
  s.joints = {handle};
  constexpr int kHandle = 0;

  if (p.damping > 0) s.forces.push_back(ViscousFriction{kHandle, p.damping});
  if (p.coulomb_friction > 0) {
    s.forces.push_back(CoulombFriction{kHandle, p.coulomb_friction, p.coulomb_friction, 1e-4});
  }
  s.forces.push_back(JointEffortInput{kHandle, "w/handle/force"});
  if (p.user == "velocity") {
    DrivenSpring grip;
    grip.joint = kHandle;
    grip.disturbance = "w/user/displacement";
    grip.stiffness = p.user_stiffness;
    grip.damping = p.user_damping;
    grip.rest = p.initial_position;  // the anchor x_a: the grip is relaxed at the start
    grip.name = "user";
    s.forces.push_back(grip);
  }

  ActuatorSpec a;
  a.joint = kHandle;
  a.command = "u/handle/force";
  a.effort_limit = p.force_limit;
  a.type = EffortSource{};
  s.actuators.push_back(a);

  s.sensors.push_back(JointSensorSpec{"y/handle/position", kHandle, SensorQuantity::kPosition,
                                      p.encoder_counts, 1, 0});
  s.sensors.push_back(JointSensorSpec{"y/handle/velocity", kHandle, SensorQuantity::kRateEstimate,
                                      p.encoder_counts, 1, 0});

  const Eigen::Vector4d kRail(0.30, 0.32, 0.35, 1), kHandleColour(0.15, 0.45, 0.80, 1),
      kKnob(0.90, 0.90, 0.90, 1);
  s.visuals = {
      MakeVisual(-1, Shape::kBox, {0.3, 0.02, 0.01}, {0, 0, kRailHeight - 0.02}, kRail),
      MakeVisual(kHandle, Shape::kBox, box, Eigen::Vector3d::Zero(), kHandleColour),
      MakeVisual(kHandle, Shape::kBox, {0.01, 0.01, 0.05}, {0, 0, 0.04}, kKnob),
  };
  return s;
}

ModelEntry Haptic1DofModelEntry() {
  ModelEntry e;
  e.name = "haptic_1dof";
  e.summary =
      "1-DOF haptic handle (m, b, Coulomb) on a prismatic joint, force actuator, encoder, "
      "optional velocity-source user (stiff grip)";
  e.describe = [] { return Describer::Describe(Haptic1DofParams{}); };
  e.expand = ExpandParams<Haptic1DofParams>;
  e.spec = [](const toml::table& t) {
    return BuildHaptic1DofSpec(ParamsFromTable<Haptic1DofParams>(t));
  };
  e.reference = [](const toml::table& t, const ModelSpec& spec,
                   double h) -> std::unique_ptr<Dynamics> {
    return MakeHaptic1DofReference(ParamsFromTable<Haptic1DofParams>(t), spec, h);
  };
  // The device damper and the grip damper are the dissipative elements (Coulomb is 0 by
  // default). The free handle alone is a trivial energy check (semi-implicit Euler keeps a
  // constant velocity exactly), so the check holds it by a soft grip spring (w = 0): an
  // oscillator at 22 rad/s.
  e.conservative = {"damping = 0.0", "user = \"velocity\"", "user_damping = 0.0",
                    "user_stiffness = 100.0"};
  e.metrics = [](const toml::table& t) {
    std::vector<ModelMetric> m;
    if (ParamsFromTable<Haptic1DofParams>(t).user != "velocity") return m;
    ModelMetric energy;
    energy.name = "user.energy_per_cycle";
    energy.kind = "energy_per_cycle";
    energy.channel = "x/user/load";
    energy.channel2 = "x/handle/velocity";
    energy.cycle = "w/user/displacement";
    energy.unit = "J";
    energy.description =
        "energy the velocity-source user puts into the device per cycle of its displacement "
        "(integral of x/user/load * x/handle/velocity over whole cycles, the first dropped): "
        "> 0 when the device and wall dissipate, < 0 when the sampled wall generates energy";
    m.push_back(energy);
    return m;
  };
  return e;
}

}  // namespace lb
