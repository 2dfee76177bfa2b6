#include "models/haptic_arm/haptic_arm.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "bench/core/error.h"
#include "models/haptic_arm/haptic_arm_reference.h"

namespace lb {
namespace {

// Visual geometry (renderer only; m).
constexpr double kLinkRadius = 0.006;
constexpr double kCouplerRadius = 0.004;
constexpr double kStylusRadius = 0.008;

Eigen::Vector3d Vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

void RequireSize(const std::vector<double>& v, size_t n, const char* key, const char* what) {
  if (v.size() != n) {
    throw KeyError(key, fmt::format("{} needs {} values {}, got {}", key, n, what, v.size()));
  }
}

}  // namespace

template <class A>
void HapticArmModelParams::Serialize(A* a) {
  a->VisitEnum("parameter_set", &parameter_set, HapticArmParameterSets(),
               "the set the other keys start from: cavusoglu_1_5 (the PHANToM 1.5 of Cavusoglu, "
               "Feygin & Tendick 2002) or scaled_1_0 (a guess for the PHANToM Premium 1.0: "
               "l1 = l2 = 0.14 m, the rest scaled); a key given beside it overrides the set");
  a->Visit("l1", &l1, "m", "upper arm length, shoulder to elbow", Positive());
  a->Visit("l2", &l2, "m", "forearm length, elbow to tip", Positive());
  a->Visit("l3", &l3, "m", "rear crank length: the coupler's offset along the forearm", Positive());
  a->Visit("l5", &l5, "m", "upper-arm COM along the arm from the shoulder (< 0: behind it)");
  a->Visit("l6", &l6, "m", "rear-crank COM from the shoulder, opposite the forearm", NonNegative());
  a->Visit("m_a", &m_a, "kg", "forearm mass", Positive());
  a->Visit("m_c", &m_c, "kg", "coupler mass", Positive());
  a->Visit("m_be", &m_be, "kg", "upper arm mass", Positive());
  a->Visit("m_df", &m_df, "kg", "rear crank and counterweight mass", Positive());
  a->Visit("m_base", &m_base, "kg", "base mass (assumed; does not enter the dynamics)", Positive());
  a->Visit("inertia_a", &inertia_a, "kg*m^2",
           "forearm principal inertias [xx, yy, zz] about its COM (y along the forearm)");
  a->Visit("inertia_c", &inertia_c, "kg*m^2",
           "coupler principal inertias [xx, yy, zz] about its COM (z along the coupler)");
  a->Visit("inertia_be", &inertia_be, "kg*m^2",
           "upper arm principal inertias [xx, yy, zz] about the shoulder point (z along the arm)");
  a->Visit("inertia_df", &inertia_df, "kg*m^2",
           "rear crank principal inertias [xx, yy, zz] about the shoulder point (y along it)");
  a->Visit("inertia_base_yy", &inertia_base_yy, "kg*m^2", "base inertia about the yaw axis",
           Positive());
  a->Visit("gravity", &gravity, "m/s^2", "gravitational acceleration (along -y)", NonNegative());
  a->Visit("rotor_inertia", &rotor_inertia, "kg*m^2",
           "motor rotor inertia (Maxon RE25: 1.03e-6), reflected as gear^2 times on each joint; "
           "0 = off",
           NonNegative());
  a->Visit("gear", &gear, "-", "capstan ratios [eta1, eta2, eta3] (motor turns per joint turn)");
  a->Visit("torque_constant", &torque_constant, "N*m/A", "motor torque constant K_t", Positive());
  a->VisitEnum("torque_limit", &torque_limit, HapticArmTorqueLimits(),
               "which motor torque limits the amplifier current: stall or continuous");
  a->Visit("stall_torque", &stall_torque, "N*m", "motor stall torque", Positive());
  a->Visit("continuous_torque", &continuous_torque, "N*m", "motor continuous torque", Positive());
  a->Visit("encoder_counts", &encoder_counts, "counts/rev",
           "motor encoder counts (1024 lines x 4); joint resolution 2*pi/(counts*gear); 0 = exact",
           Range(0, 1e9));
  a->Visit("angle_noise_bound", &angle_noise_bound, "rad",
           "half-width of uniform white noise on each measured joint angle y/jointN/angle, "
           "added before the encoder quantises it (the rate estimate, tip, Jacobian and gravity "
           "torques stay noise-free); 0 = none",
           NonNegative());
  a->Visit("joint_damping", &joint_damping, "N*m*s/rad", "viscous friction on joints 1-3 (assumed)",
           NonNegative());
  a->Visit("joint_coulomb", &joint_coulomb, "N*m",
           "Coulomb friction on joints 1-3 (assumed; Karnopp stick-slip)", NonNegative());
  a->Visit("lower_limits", &lower_limits, "rad", "travel-stop lower limits [theta1..3] (assumed)");
  a->Visit("upper_limits", &upper_limits, "rad", "travel-stop upper limits [theta1..3] (assumed)");
  a->Visit("stop_stiffness", &stop_stiffness, "N*m/rad", "travel-stop stiffness beyond a limit",
           Positive());
  a->Visit("stop_damping", &stop_damping, "N*m*s/rad", "travel-stop damping while on a stop",
           NonNegative());
  a->Visit("initial_angles", &initial_angles, "rad", "[theta1, theta2, theta3] at t = 0");
  a->Visit("initial_rates", &initial_rates, "rad/s", "[theta1', theta2', theta3'] at t = 0");
  a->VisitEnum("user", &user, HapticArmUsers(),
               "the simulated user at the tip: none, hand (a hand model) or velocity (a "
               "velocity source through a stiff grip, driven by w/user/displacement)");
  a->Visit("user_axis", &user_axis, "-", "velocity user: unit world direction of its motion");
  a->Visit("user_stiffness", &user_stiffness, "N/m", "velocity user: grip stiffness", Positive());
  a->Visit("user_damping", &user_damping, "N*s/m", "velocity user: grip damping", NonNegative());
  a->Visit("hand_mass", &hand_mass, "kg", "hand: mass", Positive());
  a->Visit("hand_contact_stiffness", &hand_contact_stiffness, "N/m",
           "hand: finger-pad stiffness on the tip", Positive());
  a->Visit("hand_contact_damping", &hand_contact_damping, "N*s/m", "hand: finger-pad damping",
           NonNegative());
  a->Visit("hand_drive_stiffness", &hand_drive_stiffness, "N/m",
           "hand: arm muscles toward the target", NonNegative());
  a->Visit("hand_drive_damping", &hand_drive_damping, "N*s/m", "hand: muscle damping",
           NonNegative());
  a->Visit("hand_target", &hand_target, "m", "hand: world target [x, y, z]");
}

void HapticArmModelParams::Validate() const {
  RequireSize(inertia_a, 3, "inertia_a", "[xx, yy, zz]");
  RequireSize(inertia_c, 3, "inertia_c", "[xx, yy, zz]");
  RequireSize(inertia_be, 3, "inertia_be", "[xx, yy, zz]");
  RequireSize(inertia_df, 3, "inertia_df", "[xx, yy, zz]");
  RequireSize(gear, 3, "gear", "[eta1, eta2, eta3]");
  RequireSize(lower_limits, 3, "lower_limits", "[theta1, theta2, theta3]");
  RequireSize(upper_limits, 3, "upper_limits", "[theta1, theta2, theta3]");
  RequireSize(initial_angles, 3, "initial_angles", "[theta1, theta2, theta3]");
  RequireSize(initial_rates, 3, "initial_rates", "[theta1', theta2', theta3']");
  RequireSize(user_axis, 3, "user_axis", "[x, y, z]");
  RequireSize(hand_target, 3, "hand_target", "[x, y, z]");
  for (const auto* v : {&inertia_a, &inertia_c, &inertia_be, &inertia_df}) {
    for (double x : *v) {
      if (!(x > 0) || !std::isfinite(x)) {
        throw ConfigError(
            fmt::format("principal inertias must be > 0 kg*m^2, got [{}]", fmt::join(*v, ", ")));
      }
    }
  }
  for (double g : gear) {
    if (!(g > 0)) throw KeyError("gear", fmt::format("gear ratios must be > 0, got {:g}", g));
  }
  if (!std::isfinite(l5)) {
    throw KeyError("l5", fmt::format("l5 must be finite (m), got {:g}", l5));
  }
  for (int j = 0; j < 3; ++j) {
    if (!(lower_limits[j] < upper_limits[j])) {
      throw KeyError("lower_limits",
                     fmt::format("lower_limits[{}] = {:g} must be below upper_limits[{}] = {:g}", j,
                                 lower_limits[j], j, upper_limits[j]));
    }
    if (initial_angles[j] < lower_limits[j] || initial_angles[j] > upper_limits[j]) {
      throw KeyError("initial_angles",
                     fmt::format("initial_angles[{}] = {:g} rad (theta{}) lies outside the joint "
                                 "limits [{:g}, {:g}] (lower_limits, upper_limits)",
                                 j, initial_angles[j], j + 1, lower_limits[j], upper_limits[j]));
    }
  }
  // The parallelogram degenerates where the upper arm and the forearm are parallel.
  const double elbow = initial_angles[2] - initial_angles[1];
  if (std::abs(elbow) >= 0.5 * std::numbers::pi - 1e-3) {
    throw KeyError("initial_angles",
                   fmt::format("initial_angles: theta3 - theta2 = {:g} rad puts the forearm "
                               "parallel to the upper arm (the parallelogram folds); allowed "
                               "|theta3 - theta2| < pi/2",
                               elbow));
  }
  const double axis_norm = Vec3(user_axis).norm();
  if (std::abs(axis_norm - 1) > 1e-9) {
    throw KeyError("user_axis",
                   fmt::format("user_axis must be a unit vector, |axis| = {:g}", axis_norm));
  }
}

HapticArmModelParams HapticArmParamsFromTable(const toml::table& t) {
  return ParamsFromTable<HapticArmModelParams>(t);
}

HapticArmModelParams HapticArmParameterSet(const std::string& name) {
  HapticArmModelParams p;  // cavusoglu_1_5
  if (name == "cavusoglu_1_5") return p;
  if (name == "scaled_1_0") {
    // A guess, not data: the Premium 1.0's l1 = l2 = 0.14 m; the other lengths scaled with the
    // link they belong to (l3, l5 with the upper arm ratio 0.14/0.215, l6 with the forearm
    // ratio 0.14/0.17), masses by the length ratio, inertias by its cube.
    p.parameter_set = name;
    const double r1 = 0.14 / 0.215, r2 = 0.14 / 0.170;
    p.l1 = 0.14;
    p.l2 = 0.14;
    p.l3 *= r1;
    p.l5 *= r1;
    p.l6 *= r2;
    p.m_a *= r2;
    p.m_c *= r1;
    p.m_be *= r1;
    p.m_df *= r2;
    for (double& x : p.inertia_a) x *= r2 * r2 * r2;
    for (double& x : p.inertia_c) x *= r1 * r1 * r1;
    for (double& x : p.inertia_be) x *= r1 * r1 * r1;
    for (double& x : p.inertia_df) x *= r2 * r2 * r2;
    p.inertia_base_yy *= r1 * r1 * r1;
    return p;
  }
  throw ConfigError(fmt::format("unknown haptic_arm parameter_set '{}'; the sets are: {}", name,
                                fmt::join(HapticArmParameterSets(), ", ")));
}

HapticArmParams HapticArmDynamicsParams(const HapticArmModelParams& p) {
  HapticArmParams d;
  d.l1 = p.l1;
  d.l2 = p.l2;
  d.l3 = p.l3;
  d.l5 = p.l5;
  d.l6 = p.l6;
  d.m_a = p.m_a;
  d.m_c = p.m_c;
  d.m_be = p.m_be;
  d.m_df = p.m_df;
  d.I_axx = p.inertia_a[0], d.I_ayy = p.inertia_a[1], d.I_azz = p.inertia_a[2];
  d.I_cxx = p.inertia_c[0], d.I_cyy = p.inertia_c[1], d.I_czz = p.inertia_c[2];
  d.I_bexx = p.inertia_be[0], d.I_beyy = p.inertia_be[1], d.I_bezz = p.inertia_be[2];
  d.I_dfxx = p.inertia_df[0], d.I_dfyy = p.inertia_df[1], d.I_dfzz = p.inertia_df[2];
  d.I_baseyy = p.inertia_base_yy;
  d.g = p.gravity;
  return d;
}

Eigen::Vector3d HapticArmArmature(const HapticArmModelParams& p) {
  Eigen::Vector3d a;
  for (int j = 0; j < 3; ++j) a[j] = p.rotor_inertia * p.gear[j] * p.gear[j];
  return a;
}

HapticArmBodyInertias HapticArmRigidBodyInertias(const HapticArmModelParams& p) {
  HapticArmBodyInertias b;
  // Upper arm: published about the shoulder point; body x = the shoulder axis, z along the arm,
  // so the parallel-axis term m l5^2 comes off x and y.
  const double be_shift = p.m_be * p.l5 * p.l5;
  b.upper_arm = {p.inertia_be[0] - be_shift, p.inertia_be[1] - be_shift, p.inertia_be[2]};
  // Rear crank: about the shoulder point too, y along the crank: m l6^2 comes off x and z.
  const double df_shift = p.m_df * p.l6 * p.l6;
  b.rear_crank = {p.inertia_df[0] - df_shift, p.inertia_df[1], p.inertia_df[2] - df_shift};
  // The triangle inequality about the hinge axis x: xx <= yy + zz for a rigid body. Where the
  // published moments break it, the two axes perpendicular to the hinge both grow by half the
  // excess (their sum then equals xx). Raising yy and zz equally adds the same constant to M11
  // (yy cos^2 + zz sin^2 of the pitch) and nothing to M22, M33; the base's yaw inertia gives
  // it back, so M(theta) stays the published one exactly.
  auto excess = [](Eigen::Vector3d* i) {
    const double e = std::max(0.0, (*i)[0] - ((*i)[1] + (*i)[2]));
    (*i)[1] += 0.5 * e;
    (*i)[2] += 0.5 * e;
    return e;
  };
  b.upper_arm_excess = excess(&b.upper_arm);
  b.rear_crank_excess = excess(&b.rear_crank);
  b.base_yy = p.inertia_base_yy - 0.5 * (b.upper_arm_excess + b.rear_crank_excess);
  return b;
}

ModelSpec BuildHapticArmSpec(const HapticArmModelParams& p) {
  ModelSpec s;
  s.name = "haptic_arm";
  s.gravity = Eigen::Vector3d(0, -p.gravity, 0);
  const HapticArmBodyInertias in = HapticArmRigidBodyInertias(p);
  if (!(in.base_yy > 0)) {
    throw KeyError("inertia_base_yy",
                   fmt::format("inertia_base_yy = {:g} kg*m^2 is too small to give back the "
                               "inertia the upper arm and rear crank need to be rigid bodies "
                               "({:g} kg*m^2; README, 'Body placement')",
                               p.inertia_base_yy, p.inertia_base_yy - in.base_yy));
  }
  for (const Eigen::Vector3d* i : {&in.upper_arm, &in.rear_crank}) {
    if (!(i->minCoeff() > 0)) {
      throw ConfigError(fmt::format(
          "the upper arm or rear crank inertia about its COM is not positive ({:g}, {:g}, "
          "{:g} kg*m^2): the published inertias about the shoulder must exceed m l^2 "
          "(inertia_be, inertia_df, l5, l6)",
          (*i)[0], (*i)[1], (*i)[2]));
    }
  }
  auto body = [](const std::string& name, double mass, const Eigen::Vector3d& com,
                 const Eigen::Vector3d& inertia) {
    BodySpec b;
    b.name = name;
    b.mass = mass;
    b.com = com;
    b.inertia = inertia.asDiagonal();
    return b;
  };
  const Eigen::Vector3d ia = Vec3(p.inertia_a), ic = Vec3(p.inertia_c);
  // Body frames (README, "Body placement"): the base frame sits at the shoulder S, y up; every
  // other body's x is the shoulder axis. Upper arm and coupler: z along the arm; rear crank and
  // forearm: -y along the forearm direction f.
  s.bodies.push_back(body("base", p.m_base, Eigen::Vector3d::Zero(),
                          Eigen::Vector3d(in.base_yy, in.base_yy, in.base_yy)));
  s.bodies.push_back(body("upper_arm", p.m_be, Eigen::Vector3d(0, 0, p.l5), in.upper_arm));
  s.bodies.push_back(body("rear_crank", p.m_df, Eigen::Vector3d(0, p.l6, 0), in.rear_crank));
  s.bodies.push_back(body("forearm", p.m_a, Eigen::Vector3d(0, -0.5 * p.l2, 0), ia));
  s.bodies.push_back(body("coupler", p.m_c, Eigen::Vector3d(0, 0, 0.5 * p.l1), ic));

  const Eigen::Vector3d pitch_axis(-1, 0, 0);
  auto joint = [](const std::string& name, int parent, const Eigen::Vector3d& origin,
                  const Eigen::Vector3d& axis, bool dependent) {
    JointSpec j;
    j.name = name;
    j.parent = parent;
    j.origin.position = origin;
    j.axis = axis;
    j.dependent = dependent;
    return j;
  };
  s.joints.push_back(
      joint("joint1", -1, Eigen::Vector3d(0, p.l2, -p.l1), Eigen::Vector3d::UnitY(), false));
  s.joints.push_back(joint("joint2", 0, Eigen::Vector3d::Zero(), pitch_axis, false));
  s.joints.push_back(joint("joint3", 0, Eigen::Vector3d::Zero(), pitch_axis, false));
  s.joints.push_back(joint("elbow", 1, Eigen::Vector3d(0, 0, p.l1), pitch_axis, true));
  s.joints.push_back(joint("coupler_joint", 2, Eigen::Vector3d(0, -p.l3, 0), pitch_axis, true));
  const Eigen::Vector3d armature = HapticArmArmature(p);
  for (int j = 0; j < 3; ++j) {
    s.joints[j].initial = p.initial_angles[j];
    s.joints[j].initial_rate = p.initial_rates[j];
    s.joints[j].lower = p.lower_limits[j];
    s.joints[j].upper = p.upper_limits[j];
    s.joints[j].armature = armature[j];
  }
  // The parallelogram relation (the assembly solve starts there and lands on it).
  s.joints[3].initial = p.initial_angles[2] - p.initial_angles[1];
  s.joints[4].initial = p.initial_angles[1] - p.initial_angles[2];

  ClosureSpec close;
  close.name = "parallelogram";
  close.type = ClosureType::kPoint;  // a planar loop: kPoint (models/ode/README.md)
  close.body_a = 4;
  close.point_a = Eigen::Vector3d(0, 0, p.l1);
  close.body_b = 3;
  close.point_b = Eigen::Vector3d(0, -p.l3, 0);
  s.closures.push_back(close);

  const double limit_motor = p.torque_limit == "stall" ? p.stall_torque : p.continuous_torque;
  for (int j = 0; j < 3; ++j) {
    if (p.joint_damping > 0) s.forces.push_back(ViscousFriction{j, p.joint_damping});
    if (p.joint_coulomb > 0) {
      s.forces.push_back(CoulombFriction{j, p.joint_coulomb, p.joint_coulomb, 1e-4});
    }
    s.forces.push_back(
        JointTravelStop{j, p.lower_limits[j], p.upper_limits[j], p.stop_stiffness, p.stop_damping});
    const std::string name = fmt::format("joint{}", j + 1);
    ActuatorSpec a;
    a.joint = j;
    a.command = "u/" + name + "/torque";
    a.gear = p.gear[j];
    a.effort_limit = limit_motor * p.gear[j];
    a.type = CurrentAmplifier{p.torque_constant, limit_motor / p.torque_constant};
    s.actuators.push_back(a);
  }
  const Eigen::Vector3d tip(0, -p.l2, 0);  // on the forearm
  s.forces.push_back(EndpointForce{3, tip, {"w/tip/force_x", "w/tip/force_y", "w/tip/force_z"}});
  const Eigen::Vector3d tip0 = HapticArmTip(HapticArmDynamicsParams(p), Vec3(p.initial_angles));
  if (p.user == "velocity") {
    PointCoupling c;
    c.name = "user";
    c.body = 3;
    c.point = tip;
    c.anchor = tip0;
    c.axis = Vec3(p.user_axis);
    c.disturbance = "w/user/displacement";
    c.stiffness = p.user_stiffness;
    c.damping = p.user_damping;
    s.forces.push_back(c);
  } else if (p.user == "hand") {
    HandModel h;
    h.name = "hand";
    h.body = 3;
    h.point = tip;
    h.mass = p.hand_mass;
    h.contact_stiffness = p.hand_contact_stiffness;
    h.contact_damping = p.hand_contact_damping;
    h.drive_stiffness = p.hand_drive_stiffness;
    h.drive_damping = p.hand_drive_damping;
    h.target = Vec3(p.hand_target);
    s.forces.push_back(h);
  }

  for (int j = 0; j < 3; ++j) {
    const std::string name = fmt::format("joint{}", j + 1);
    s.sensors.push_back(JointSensorSpec{"y/" + name + "/angle", j, SensorQuantity::kPosition,
                                        p.encoder_counts, p.gear[j], 0, p.angle_noise_bound});
  }
  for (int j = 0; j < 3; ++j) {
    const std::string name = fmt::format("joint{}", j + 1);
    s.sensors.push_back(JointSensorSpec{"y/" + name + "/rate", j, SensorQuantity::kRateEstimate,
                                        p.encoder_counts, p.gear[j], 0});
  }
  {
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      EncoderKinematicsSpec e;
      e.channel = fmt::format("y/tip/{}", axes[a]);
      e.quantity = EncoderKinematicsQuantity::kPointPosition;
      e.body = 3;
      e.point = tip;
      e.axis = Eigen::Vector3d::Unit(a);
      s.sensors.push_back(e);
    }
    for (int a = 0; a < 3; ++a) {
      for (int j = 0; j < 3; ++j) {
        EncoderKinematicsSpec e;
        e.channel = fmt::format("y/tip/jacobian_{}_joint{}", axes[a], j + 1);
        e.quantity = EncoderKinematicsQuantity::kPointJacobian;
        e.body = 3;
        e.point = tip;
        e.axis = Eigen::Vector3d::Unit(a);
        e.joint = j;
        s.sensors.push_back(e);
      }
    }
    for (int j = 0; j < 3; ++j) {
      EncoderKinematicsSpec e;
      e.channel = fmt::format("y/joint{}/gravity_torque", j + 1);
      e.quantity = EncoderKinematicsQuantity::kGravityTorque;
      e.joint = j;
      s.sensors.push_back(e);
    }
  }
  s.points.push_back({"tip", 3, tip});

  // Visuals: base turntable, upper arm, rear crank with its counterweight, forearm, coupler,
  // stylus tip.
  const Eigen::Vector4d kBase(0.25, 0.27, 0.30, 1), kArm(0.80, 0.45, 0.12, 1),
      kCrank(0.20, 0.45, 0.75, 1), kCoupler(0.55, 0.55, 0.60, 1), kWeight(0.15, 0.15, 0.17, 1),
      kTip(0.90, 0.20, 0.15, 1);
  const Eigen::Quaterniond z_to_y(
      Eigen::AngleAxisd(-0.5 * std::numbers::pi, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond z_to_minus_y(
      Eigen::AngleAxisd(0.5 * std::numbers::pi, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond z_to_x(
      Eigen::AngleAxisd(0.5 * std::numbers::pi, Eigen::Vector3d::UnitY()));
  // The base: a turntable below the shoulder and a column to the world floor.
  VisualSpec table = MakeVisual(0, Shape::kCylinder, {0.05, 0.05, 0.015}, {0, -0.04, 0}, kBase);
  table.pose.orientation = z_to_y;
  s.visuals.push_back(table);
  VisualSpec column = MakeVisual(0, Shape::kBox, {0.03, 0.04, 0.05}, {0, -0.015, 0}, kBase);
  s.visuals.push_back(column);
  VisualSpec hub = MakeVisual(0, Shape::kCylinder, {0.012, 0.012, 0.06}, {0, 0, 0}, kBase);
  hub.pose.orientation = z_to_x;
  s.visuals.push_back(hub);
  s.visuals.push_back(MakeVisual(1, Shape::kCapsule, {kLinkRadius, kLinkRadius, p.l1},
                                 {0.012, 0, 0.5 * p.l1}, kArm));
  VisualSpec crank = MakeVisual(2, Shape::kCapsule, {kLinkRadius, kLinkRadius, p.l3 + p.l6},
                                {-0.012, 0.5 * (p.l6 - p.l3), 0}, kCrank);
  crank.pose.orientation = z_to_minus_y;
  s.visuals.push_back(crank);
  s.visuals.push_back(MakeVisual(2, Shape::kBox, {0.03, 0.025, 0.03}, {-0.012, p.l6, 0}, kWeight));
  VisualSpec fore =
      MakeVisual(3, Shape::kCapsule, {kLinkRadius, kLinkRadius, p.l2}, {0, -0.5 * p.l2, 0}, kArm);
  fore.pose.orientation = z_to_minus_y;
  s.visuals.push_back(fore);
  s.visuals.push_back(MakeVisual(4, Shape::kCapsule, {kCouplerRadius, kCouplerRadius, p.l1},
                                 {-0.012, 0, 0.5 * p.l1}, kCoupler));
  s.visuals.push_back(
      MakeVisual(3, Shape::kSphere, Eigen::Vector3d::Constant(kStylusRadius), tip, kTip));
  return s;
}

std::vector<ModelMetric> HapticArmUserEnergyMetrics(const HapticArmModelParams& p) {
  std::vector<ModelMetric> out;
  if (p.user != "velocity") return out;
  // The energy the velocity-source user puts in at the tip (the device's port, F . v_tip) per
  // whole cycle of its motion w/user/displacement (Colgate & Schenkel's passivity measure).
  ModelMetric m;
  m.name = "user.energy_per_cycle";
  m.kind = "energy_per_cycle";
  m.channel = "x/user/power";
  m.cycle = "w/user/displacement";
  m.unit = "J";
  m.description =
      "energy the user puts in per whole cycle of w/user/displacement, first cycle dropped";
  out.push_back(m);
  return out;
}

namespace {

/// Reads parameter_set first, starts from that set, then reads every key given (strictly).
toml::table ExpandHapticArm(const toml::table* params, const std::string& path,
                            const std::string& file) {
  return ExpandParamsFromSet<HapticArmModelParams>(params, path, file, HapticArmParameterSets(), HapticArmParameterSet);
}

}  // namespace

ModelEntry HapticArmModelEntry() {
  ModelEntry e;
  e.name = "haptic_arm";
  e.summary =
      "3-DOF PHANToM haptic arm of Cavusoglu, Feygin & Tendick (2002): base yaw, shoulder and a "
      "parallelogram-driven elbow (closed chain), capstan-geared motors, encoders";
  e.describe = [] { return Describer::Describe(HapticArmModelParams{}); };
  e.expand = ExpandHapticArm;
  e.spec = [](const toml::table& t) {
    return BuildHapticArmSpec(ParamsFromTable<HapticArmModelParams>(t));
  };
  e.reference = [](const toml::table& t, const ModelSpec& spec,
                   double h) -> std::unique_ptr<Dynamics> {
    return MakeHapticArmReference(ParamsFromTable<HapticArmModelParams>(t), spec, h);
  };
  // Friction and the stops' damping off (the stops' springs are conservative).
  e.conservative = {"joint_damping = 0.0", "joint_coulomb = 0.0", "stop_damping = 0.0"};
  e.metrics = [](const toml::table& t) {
    return HapticArmUserEnergyMetrics(ParamsFromTable<HapticArmModelParams>(t));
  };
  return e;
}

}  // namespace lb
