#include "models/scara/scara.h"

#include <fmt/format.h>

#include "bench/core/error.h"
#include "models/engine_dynamics.h"
#include "models/model.h"

namespace lb {

void ScaraParams::Validate() const {
  if (initial_angles.size() != 2) {
    throw ConfigError(fmt::format("initial_angles: needs 2 values [q1, q2], got {}",
                                  initial_angles.size()));
  }
  if (initial_rates.size() != 2) {
    throw ConfigError(
        fmt::format("initial_rates: needs 2 values [q1', q2'], got {}", initial_rates.size()));
  }
}

ModelSpec BuildScaraSpec(const ScaraParams& p) {
  ModelSpec s;
  s.name = "scara";
  // Horizontal arm: gravity along -z, joint axes along +z, so no gravity torque.
  s.gravity = Eigen::Vector3d(0, 0, -9.81);
  constexpr double kBaseHeight = 0.40;   // m, joint 1 above the floor (visual only)
  constexpr double kLinkDrop = 0.06;     // m, link 2 sits above link 1 (visual only)

  // Link 2 with the payload lumped in: mass, COM and inertia about the combined COM.
  const double m2 = p.m2 + p.payload_mass;
  const double c2 = (p.m2 * p.lc2 + p.payload_mass * p.l2) / m2;
  const double i2 = p.i2 + p.m2 * (p.lc2 - c2) * (p.lc2 - c2) +
                    p.payload_mass * (p.l2 - c2) * (p.l2 - c2);

  // The planar dynamics only see Izz. The other principal moments are those of a slender
  // bar along x (Iyy = Izz, Ixx small) so the triangle inequality holds.
  auto inertia = [](double izz) {
    return Eigen::DiagonalMatrix<double, 3>(0.02 * izz, izz, izz).toDenseMatrix();
  };
  s.bodies.push_back({"link1", p.m1, Eigen::Vector3d(p.lc1, 0, 0), inertia(p.i1)});
  s.bodies.push_back({"link2", m2, Eigen::Vector3d(c2, 0, 0), inertia(i2)});

  JointSpec j1;
  j1.name = "joint1";
  j1.parent = -1;
  j1.origin.position = Eigen::Vector3d(0, 0, kBaseHeight);
  JointSpec j2;
  j2.name = "joint2";
  j2.parent = 0;
  j2.origin.position = Eigen::Vector3d(p.l1, 0, kLinkDrop);
  s.joints = {j1, j2};
  // Reflected rotor inertia gear^2 J_rotor at each joint; initial state.
  const double rotor[2] = {p.rotor_inertia1, p.rotor_inertia2};
  const double gears[2] = {p.gear1, p.gear2};
  for (int j = 0; j < 2; ++j) {
    s.joints[j].armature = gears[j] * gears[j] * rotor[j];
    s.joints[j].initial = p.initial_angles[j];
    s.joints[j].initial_rate = p.initial_rates[j];
  }

  const double viscous[2] = {p.viscous1, p.viscous2};
  const double coulomb[2] = {p.coulomb1, p.coulomb2};
  const double limit[2] = {p.torque_limit1, p.torque_limit2};
  const double gear[2] = {p.gear1, p.gear2};
  for (int j = 0; j < 2; ++j) {
    if (viscous[j] > 0) s.forces.push_back(ViscousFriction{j, viscous[j]});
    if (coulomb[j] > 0) s.forces.push_back(CoulombFriction{j, coulomb[j], coulomb[j], 1e-4});
    const std::string name = fmt::format("joint{}", j + 1);
    ActuatorSpec a;
    a.joint = j;
    a.command = "u/" + name + "/torque";
    a.gear = gear[j];
    a.effort_limit = limit[j];
    s.actuators.push_back(a);
  }
  for (int j = 0; j < 2; ++j) {
    const std::string name = fmt::format("joint{}", j + 1);
    s.sensors.push_back(JointSensorSpec{"y/" + name + "/angle", j, SensorQuantity::kPosition,
                                        p.resolver_counts, gear[j], p.angle_noise});
  }
  for (int j = 0; j < 2; ++j) {
    const std::string name = fmt::format("joint{}", j + 1);
    s.sensors.push_back(
        JointSensorSpec{"y/" + name + "/rate", j, SensorQuantity::kRate, 0, 1, p.rate_noise});
  }
  s.points.push_back({"tool", 1, Eigen::Vector3d(p.l2, 0, 0)});

  // Visuals: a base column, two links with hubs, the tool and the payload.
  const Eigen::Vector4d kBase(0.30, 0.32, 0.36, 1), kLink1(0.90, 0.45, 0.10, 1),
      kLink2(0.15, 0.45, 0.80, 1), kHub(0.20, 0.20, 0.22, 1), kTool(0.85, 0.85, 0.85, 1);
  s.visuals.push_back(MakeVisual(-1, Shape::kCylinder, {0.07, 0.07, kBaseHeight - 0.02},
                                 {0, 0, (kBaseHeight - 0.02) / 2}, kBase));
  // A link: a bar from its joint along +x, and a hub on the joint axis.
  auto bar = [&](int body, double length, double width, const Eigen::Vector4d& rgba) {
    s.visuals.push_back(
        MakeVisual(body, Shape::kBox, {length, width, 0.04}, {length / 2, 0, 0}, rgba));
    s.visuals.push_back(MakeVisual(body, Shape::kCylinder, {width * 0.6, width * 0.6, 0.05},
                                   {0, 0, 0}, kHub));
  };
  bar(0, p.l1, 0.07, kLink1);
  bar(1, p.l2, 0.055, kLink2);
  s.visuals.push_back(
      MakeVisual(1, Shape::kCylinder, {0.012, 0.012, 0.14}, {p.l2, 0, -0.05}, kTool));
  if (p.payload_mass > 0) {
    s.visuals.push_back(MakeVisual(1, Shape::kSphere,
                                   Eigen::Vector3d::Constant(0.02 * std::cbrt(p.payload_mass)),
                                   {p.l2, 0, -0.12}, Eigen::Vector4d(0.75, 0.15, 0.15, 1)));
  }
  return s;
}

Eigen::Matrix2d ScaraMassMatrix(const ScaraParams& p, double q2) {
  const double c = std::cos(q2);
  const double mp = p.payload_mass;
  Eigen::Matrix2d m;
  m(0, 0) = p.i1 + p.i2 + p.m1 * p.lc1 * p.lc1 +
            p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2 + 2 * p.l1 * p.lc2 * c) +
            mp * (p.l1 * p.l1 + p.l2 * p.l2 + 2 * p.l1 * p.l2 * c);
  m(0, 1) = p.i2 + p.m2 * (p.lc2 * p.lc2 + p.l1 * p.lc2 * c) + mp * (p.l2 * p.l2 + p.l1 * p.l2 * c);
  m(1, 0) = m(0, 1);
  m(1, 1) = p.i2 + p.m2 * p.lc2 * p.lc2 + mp * p.l2 * p.l2;
  // Reflected rotor inertia (armature): gear^2 * J_rotor on the diagonal.
  m(0, 0) += p.gear1 * p.gear1 * p.rotor_inertia1;
  m(1, 1) += p.gear2 * p.gear2 * p.rotor_inertia2;
  return m;
}

ModelEntry ScaraModelEntry() {
  ModelEntry e;
  e.name = "scara";
  e.summary =
      "horizontal two-link SCARA of Lee (2008) Sec. 6 (torque-driven, 4096-count resolvers)";
  e.describe = [] { return Describer::Describe(ScaraParams{}); };
  e.expand = ExpandParams<ScaraParams>;
  e.spec = [](const toml::table& table) {
    return BuildScaraSpec(ParamsFromTable<ScaraParams>(table));
  };
  // The closed-form rigid-body dynamics (with the reflected rotor inertia) on RK4; torque
  // limits and friction are the shared elements (nothing stiff to integrate with them).
  e.reference = [](const toml::table& table, const ModelSpec& spec,
                   double step) -> std::unique_ptr<Dynamics> {
    return std::make_unique<EngineDynamics>(
        spec, MakeScaraReferencePlant(ParamsFromTable<ScaraParams>(table), step));
  };
  e.conservative = {"viscous1 = 0.0", "viscous2 = 0.0", "coulomb1 = 0.0", "coulomb2 = 0.0"};
  return e;
}

}  // namespace lb
