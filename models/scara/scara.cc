#include "models/scara/scara.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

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
  const bool vertical = p.plane == "vertical";
  // Joint axes along +z. Horizontal arm: gravity along -z (the axes), so no gravity torque.
  // Vertical arm: gravity along -y, in the plane of motion (+y up, angles from +x).
  s.gravity =
      vertical ? Eigen::Vector3d(0, -kScaraGravity, 0) : Eigen::Vector3d(0, 0, -kScaraGravity);
  // m, joint 1 above the floor (visual only): a column under the horizontal arm, a pedestal
  // under the vertical one, high enough that the hanging arm clears the floor.
  const double base_height = vertical ? p.l1 + p.l2 + 0.08 : 0.40;
  // m, link 2 sits above link 1 (horizontal) or in front of it (vertical), along the joint
  // axes: visual only, an offset along a joint axis changes no joint-space dynamics.
  constexpr double kLinkDrop = 0.06;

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
  j1.origin.position =
      vertical ? Eigen::Vector3d(0, base_height, 0) : Eigen::Vector3d(0, 0, base_height);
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
                                        p.resolver_counts, gear[j], p.angle_noise,
                                        p.angle_noise_bound});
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
  if (vertical) {
    // A pedestal behind the plane of motion, from the floor to joint 1.
    s.visuals.push_back(
        MakeVisual(-1, Shape::kBox, {0.06, base_height, 0.04}, {0, base_height / 2, -0.05}, kBase));
  } else {
    s.visuals.push_back(MakeVisual(-1, Shape::kCylinder, {0.07, 0.07, base_height - 0.02},
                                   {0, 0, (base_height - 0.02) / 2}, kBase));
  }
  // A link: a bar from its joint along +x, and a hub on the joint axis.
  auto bar = [&](int body, double length, double width, const Eigen::Vector4d& rgba) {
    s.visuals.push_back(
        MakeVisual(body, Shape::kBox, {length, width, 0.04}, {length / 2, 0, 0}, rgba));
    s.visuals.push_back(MakeVisual(body, Shape::kCylinder, {width * 0.6, width * 0.6, 0.05},
                                   {0, 0, 0}, kHub));
  };
  // Link widths 0.07 and 0.055 m on the 0.55 m SCARA, thinner on a shorter arm.
  const double scale = std::min((p.l1 + p.l2) / 0.55, 1.0);
  bar(0, p.l1, 0.07 * scale, kLink1);
  bar(1, p.l2, 0.055 * scale, kLink2);
  if (vertical) {
    s.visuals.push_back(
        MakeVisual(1, Shape::kSphere, Eigen::Vector3d::Constant(0.012), {p.l2, 0, 0.03}, kTool));
  } else {
    s.visuals.push_back(
        MakeVisual(1, Shape::kCylinder, {0.012, 0.012, 0.14}, {p.l2, 0, -0.05}, kTool));
  }
  if (p.payload_mass > 0 && !vertical) {
    s.visuals.push_back(MakeVisual(1, Shape::kSphere,
                                   Eigen::Vector3d::Constant(0.02 * std::cbrt(p.payload_mass)),
                                   {p.l2, 0, -0.12}, Eigen::Vector4d(0.75, 0.15, 0.15, 1)));
  }
  return s;
}

Eigen::Vector2d ScaraGravityTorque(const ScaraParams& p, const Eigen::Vector2d& q) {
  if (p.plane != "vertical") return Eigen::Vector2d::Zero();
  // V = g [m1 lc1 sin q1 + (m2 + mp) l1 sin q1 + (m2 lc2 + mp l2) sin(q1 + q2)], G = dV/dq.
  const double mp = p.payload_mass, g = kScaraGravity;
  const double a = p.m1 * p.lc1 + (p.m2 + mp) * p.l1;  // kg*m, link 1 and all carried beyond
  const double b = p.m2 * p.lc2 + mp * p.l2;           // kg*m, link 2 and the payload
  const double c12 = std::cos(q[0] + q[1]);
  return Eigen::Vector2d(a * g * std::cos(q[0]) + b * g * c12, b * g * c12);
}

ScaraParams ScaraParameterSet(const std::string& name) {
  ScaraParams p;  // lee_2008
  if (name == "lee_2008") return p;
  if (name == "vertical_lab_arm") {
    // A small laboratory arm in a vertical plane, two hobby-class servos, potentiometers
    // (README.md, "The vertical laboratory arm"): not data, chosen so that the gains of
    // Cruz Tolentino et al. (2012), Tables 7-8 (N*m/rad), give a stable, sensible response.
    p.parameter_set = name;
    p.plane = "vertical";
    p.l1 = 0.25;
    p.l2 = 0.20;
    p.m1 = 0.35;  // aluminium link 1 and the elbow servo on it
    p.m2 = 0.20;  // aluminium link 2 and its tool
    p.lc1 = 0.14;
    p.lc2 = 0.11;
    p.i1 = 3.0e-3;
    p.i2 = 1.2e-3;
    p.gear1 = 1;  // the potentiometers read the output shafts
    p.gear2 = 1;
    // The servos' back-EMF and gear-train damping at the output shaft, N^2 K_t K_e / R with
    // N = 200, K_t = K_e = 0.01 V*s/rad, R = 4 ohm.
    p.viscous1 = 1.0;
    p.viscous2 = 1.0;
    p.torque_limit1 = 3.0;  // ~30 kg*cm hobby servos
    p.torque_limit2 = 1.5;
    p.resolver_counts = 0;
    p.initial_angles = {-M_PI / 2, 0.0};  // hanging
    return p;
  }
  throw ConfigError(fmt::format("unknown scara parameter_set '{}'; the sets are: {}", name,
                                fmt::join(ScaraParameterSets(), ", ")));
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

namespace {

/// Reads parameter_set first, starts from that set, then reads every key given (strictly).
toml::table ExpandScara(const toml::table* params, const std::string& path,
                        const std::string& file) {
  return ExpandParamsFromSet<ScaraParams>(params, path, file, ScaraParameterSets(),
                                          ScaraParameterSet);
}

}  // namespace

ModelEntry ScaraModelEntry() {
  ModelEntry e;
  e.name = "scara";
  e.summary =
      "two-link SCARA of Lee (2008) Sec. 6 (horizontal, torque-driven, 4096-count resolvers); "
      "plane = \"vertical\" puts gravity in the plane (parameter_set = \"vertical_lab_arm\")";
  e.describe = [] { return Describer::Describe(ScaraParams{}); };
  e.expand = ExpandScara;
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
