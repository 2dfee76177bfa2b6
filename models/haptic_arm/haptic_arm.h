#pragma once
/// The 3-DOF PHANToM-class haptic arm of Cavusoglu, Feygin & Tendick, "A critical study of the
/// mechanical and electrical properties of the PHANToM haptic interface and improvements for
/// high-performance control", Presence 11(6), 2002 (the PHANToM 1.5), used by ch. 1 of
/// M. Vagia (ed.), PID Controller Design Approaches, InTech, 2012 (a PHANToM Premium 1.0).
/// Equations, body placement, parameter sets and sources: models/haptic_arm/README.md.
///
/// Layout (the spec, the engines and the reference share it). World: y up, z toward the user,
/// origin at the tip at theta = 0, gravity (0, -g, 0).
///   bodies  0 "base", 1 "upper_arm" (be), 2 "rear_crank" (df, with the counterweight),
///           3 "forearm" (a), 4 "coupler" (c)
///   joints  0 "joint1" base yaw theta1 about world +y through the shoulder S = (0, l2, -l1);
///           1 "joint2" shoulder theta2, from the base, about -x of the base frame;
///           2 "joint3" rear crank theta3 = the absolute forearm angle, from the base, about -x;
///           3 "elbow" forearm from the upper arm (dependent): q = theta3 - theta2;
///           4 "coupler_joint" coupler from the rear crank (dependent): q = theta2 - theta3.
///   closure "parallelogram" (kPoint): the coupler's far end on the forearm point l3 along it.
///   commands  u/joint1/torque .. u/joint3/torque (N*m at the joint; current amplifiers).
///   disturbances  w/tip/force_x, _y, _z (N, world, on the tip); w/user/displacement (m) with
///                 user = "velocity"; w/hand/target (m) with user = "hand".
///   measurements  y/jointN/angle (motor encoders), y/jointN/rate (backward difference),
///                 y/tip/x|y|z, y/tip/jacobian_<a>_joint<j>, y/jointN/gravity_torque.
///   truth  x/<joint>/angle|rate, x/tip/x|y|z, x/jointN/current, x/parallelogram/gap,
///          x/user/... or x/hand/....

#include <memory>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "models/dynamics.h"
#include "models/haptic_arm/haptic_arm_dynamics.h"
#include "models/model_spec.h"
#include "models/registry.h"

namespace lb {

/// The parameter sets of model.params.parameter_set.
inline std::vector<std::string> HapticArmParameterSets() { return {"cavusoglu_1_5", "scaled_1_0"}; }
/// The simulated users of model.params.user.
inline std::vector<std::string> HapticArmUsers() { return {"none", "hand", "velocity"}; }
/// The motor torque limits of model.params.torque_limit.
inline std::vector<std::string> HapticArmTorqueLimits() { return {"stall", "continuous"}; }

/// Haptic-arm parameters. Defaults: the `cavusoglu_1_5` set (the PHANToM 1.5 of Cavusoglu et
/// al. 2002; Maxon RE25 motors); `scaled_1_0` is a clearly labelled guess for the PHANToM
/// Premium 1.0 (l1 = l2 = 0.14 m, the rest scaled). A key given beside the set overrides it.
struct HapticArmModelParams {
  std::string parameter_set = "cavusoglu_1_5";  ///< cavusoglu_1_5 | scaled_1_0.
  double l1 = 0.215;                            ///< m, upper arm, shoulder to elbow.
  double l2 = 0.170;                            ///< m, forearm, elbow to tip.
  double l3 = 0.0325;    ///< m, rear-crank length (coupler offset along the forearm).
  double l5 = -0.0368;   ///< m, upper-arm COM along the arm (negative: behind the shoulder).
  double l6 = 0.0527;    ///< m, rear-crank COM opposite the forearm (the counterweight).
  double m_a = 0.0202;   ///< kg, forearm.
  double m_c = 0.0249;   ///< kg, coupler.
  double m_be = 0.2359;  ///< kg, upper arm.
  double m_df = 0.1906;  ///< kg, rear crank with counterweight.
  double m_base = 0.5;   ///< kg, base (assumed; it turns about its own COM, so it does not enter).
  /// kg*m^2, published principal inertias (forearm and coupler about their COMs, upper arm and
  /// rear crank about the shoulder axis point; see README.md).
  std::vector<double> inertia_a{0.4864e-4, 0.001843e-4, 0.4864e-4};
  std::vector<double> inertia_c{0.959e-4, 0.959e-4, 0.0051e-4};
  std::vector<double> inertia_be{11.09e-4, 10.06e-4, 0.591e-4};
  std::vector<double> inertia_df{7.11e-4, 0.629e-4, 6.246e-4};
  double inertia_base_yy = 11.87e-4;           ///< kg*m^2, base about the yaw axis.
  double gravity = 9.81;                       ///< m/s^2 along -y.
  double rotor_inertia = 1.03e-6;              ///< kg*m^2, motor rotor (Maxon RE25); 0 = off.
  std::vector<double> gear{13.3, 11.2, 11.2};  ///< Capstan ratios eta (motor turns per joint turn).
  double torque_constant = 0.0234;             ///< N*m/A, K_t.
  std::string torque_limit = "stall";          ///< stall | continuous.
  double stall_torque = 0.129;                 ///< N*m at the motor.
  double continuous_torque = 0.0286;           ///< N*m at the motor.
  int encoder_counts = 4096;    ///< counts/rev at the motor (1024 lines x 4); 0 = exact.
  /// rad at the joint: half-width of uniform white noise added to each measured joint angle
  /// before the encoder quantises it (y/jointN/angle only; the rate estimate, tip position,
  /// Jacobian and gravity torques stay noise-free); 0 = none.
  double angle_noise_bound = 0;
  double joint_damping = 5e-4;  ///< N*m*s/rad, viscous friction per joint (assumed).
  double joint_coulomb = 0.01;  ///< N*m, Coulomb friction per joint (assumed).
  std::vector<double> lower_limits{-1.0, -0.3, -0.5};  ///< rad, travel stops (assumed).
  std::vector<double> upper_limits{1.0, 1.2, 1.1};     ///< rad.
  double stop_stiffness = 20;                          ///< N*m/rad beyond a limit.
  double stop_damping = 0.05;                          ///< N*m*s/rad while on a stop.
  std::vector<double> initial_angles{0.0, 0.0, 0.0};   ///< rad, theta(0).
  std::vector<double> initial_rates{0.0, 0.0, 0.0};    ///< rad/s.
  std::string user = "none";                           ///< none | hand | velocity.
  std::vector<double> user_axis{0.0, 0.0, 1.0};        ///< unit, world: velocity-source direction.
  double user_stiffness = 2e4;                         ///< N/m, velocity-source grip.
  double user_damping = 20;                            ///< N*s/m.
  double hand_mass = 0.1;                              ///< kg.
  double hand_contact_stiffness = 800;                 ///< N/m.
  double hand_contact_damping = 4;                     ///< N*s/m.
  double hand_drive_stiffness = 60;                    ///< N/m.
  double hand_drive_damping = 3;                       ///< N*s/m.
  std::vector<double> hand_target{0.0, 0.0, 0.0};      ///< m, world.

  template <class A>
  void Serialize(A* a);
  void Validate() const;
};

/// The parameter set `name` (throws ConfigError listing the sets).
HapticArmModelParams HapticArmParameterSet(const std::string& name);

/// An expanded parameter table (ModelEntry::expand) read back.
HapticArmModelParams HapticArmParamsFromTable(const toml::table& params);

/// The rigid-body inertias the spec gives the bodies (kg*m^2, principal, about each COM, in
/// the body frames of BuildHapticArmSpec): the published upper-arm and rear-crank moments moved
/// from the shoulder point to the COM and made physical (README.md, "Body placement").
struct HapticArmBodyInertias {
  Eigen::Vector3d upper_arm = Eigen::Vector3d::Zero();
  Eigen::Vector3d rear_crank = Eigen::Vector3d::Zero();
  double base_yy = 0;
  /// By how much xx exceeded yy + zz after the shift (0 if it did not); yy and zz each grew
  /// by half of it, and the base's yaw inertia gave the sum of the halves back.
  double upper_arm_excess = 0;
  double rear_crank_excess = 0;
};
HapticArmBodyInertias HapticArmRigidBodyInertias(const HapticArmModelParams& p);

/// The closed-form parameters (haptic_arm_dynamics.h) of a parameter table.
HapticArmParams HapticArmDynamicsParams(const HapticArmModelParams& p);

/// The reflected inertia on joints 1..3 (kg*m^2): rotor_inertia * gear^2.
Eigen::Vector3d HapticArmArmature(const HapticArmModelParams& p);

/// The spec: 5 bodies, 5 joints (2 dependent), the parallelogram closure, friction, travel
/// stops, current amplifiers, encoders, tip point, tip force, visuals and the optional user.
ModelSpec BuildHapticArmSpec(const HapticArmModelParams& p);

/// The user.energy_per_cycle metric declaration (user = "velocity"), else none.
std::vector<ModelMetric> HapticArmUserEnergyMetrics(const HapticArmModelParams& p);

ModelEntry HapticArmModelEntry();

}  // namespace lb
