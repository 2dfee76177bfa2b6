#pragma once
/// ModelSpec: the immutable description of a multibody model, from which every engine
/// builds its plant and the renderer builds its scene. Plain data; `Validate()` checks it.
///
/// Frames and conventions
/// - World frame: right-handed, metres. `gravity` is the world gravity vector (m/s^2).
/// - Bodies are listed parent-before-child; body i hangs from joint i (one joint per body,
///   a tree). Joint i connects `parent` (-1 = world) to body i.
/// - The joint frame of joint i sits at `origin` in the parent's body frame (the world frame
///   if parent = -1) when its coordinate is zero. Body i's frame is the joint frame moved by
///   the coordinate q_i: rotated by q_i about `axis` (revolute, right-hand rule) or translated
///   by q_i along `axis` (prismatic). `axis` is a unit vector in the joint frame.
/// - A body's `com` is in its own frame; `inertia` is about the COM, in the body frame.
/// - Closed chains: the joints stay a spanning tree; each ClosureSpec adds the constraint that
///   closes one kinematic loop. Joints marked `dependent` are the passive ones whose
///   coordinates follow from the closures (lb::AssembleClosures in models/kinematics.h solves
///   their `initial` and `initial_rate`). Kinematics: models/kinematics.h.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <variant>
#include <vector>

namespace lb {

/// A rigid transform: position (m) and orientation.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  /// This pose applied to a point expressed in the local frame.
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const { return position + orientation * p; }
  Pose operator*(const Pose& other) const {
    return {Apply(other.position), orientation * other.orientation};
  }
};

struct BodySpec {
  std::string name;
  double mass = 1;                                          ///< kg, > 0.
  Eigen::Vector3d com = Eigen::Vector3d::Zero();            ///< m, in the body frame.
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();    ///< kg*m^2 about the COM.
};

enum class JointType { kRevolute, kPrismatic };

struct JointSpec {
  std::string name;                                   ///< Element name in channels: "joint1".
  JointType type = JointType::kRevolute;
  int parent = -1;                                    ///< Parent body index, -1 = world.
  Pose origin;                                        ///< Joint frame in the parent frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();    ///< Unit axis in the joint frame.
  double lower = -std::numeric_limits<double>::infinity();  ///< rad or m (not enforced yet).
  double upper = std::numeric_limits<double>::infinity();
  bool dependent = false;    ///< Passive joint whose coordinate follows from the loop closures.
  double initial = 0;        ///< rad or m, q(0); for a dependent joint the start of the solve.
  double initial_rate = 0;   ///< rad/s or m/s, v(0); dependent joints: solved.
  /// kg*m^2 (revolute) or kg (prismatic): inertia added to the joint's own coordinate, e.g. a
  /// geared motor's reflected rotor inertia gear^2 * J_rotor (MuJoCo's "armature"). Engines that
  /// cannot model it refuse a nonzero value (see models/engines.h).
  double armature = 0;
};

enum class ClosureType {
  kPoint,  ///< Ball-and-socket: point_a of body_a coincides with point_b of body_b (3 eqs).
  kHinge,  ///< As kPoint, and axis_a of body_a stays parallel to axis_b of body_b (5 eqs).
};

/// A loop-closure joint. The joints form a spanning tree (one joint per body, as before); each
/// closure adds the constraint that closes one kinematic loop: the loop is the closure plus the
/// tree path between body_a and body_b (ClosureLoopJoints).
struct ClosureSpec {
  std::string name;                 ///< Element name (truth channel x/<name>/gap, m).
  ClosureType type = ClosureType::kPoint;
  int body_a = 0;
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();  ///< m, in body_a's frame.
  int body_b = -1;                                    ///< -1 = the world.
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();  ///< m, in body_b's frame (or world).
  Eigen::Vector3d axis_a = Eigen::Vector3d::UnitZ();  ///< kHinge: unit axis, body_a frame.
  Eigen::Vector3d axis_b = Eigen::Vector3d::UnitZ();  ///< kHinge: unit axis, body_b frame.
};

/// What a joint sensor or a truth channel calls a joint's position and rate: "angle", "rate"
/// for a revolute joint, "position", "velocity" for a prismatic one.
const char* PositionQuantity(JointType type);
const char* RateQuantity(JointType type);
/// SI units of a joint's position, rate, acceleration and effort: rad, rad/s, rad/s^2, N*m for a
/// revolute joint; m, m/s, m/s^2, N for a prismatic one.
const char* PositionUnit(JointType type);
const char* RateUnit(JointType type);
const char* AccelerationUnit(JointType type);
const char* EffortUnit(JointType type);

// ---- Force elements: computed in shared code (models/forces.cc), never by an engine. ----

/// Viscous joint friction: tau = -damping * v.
struct ViscousFriction {
  int joint = 0;
  double damping = 0;  ///< N*m*s/rad (revolute) or N*s/m (prismatic).
};

/// Coulomb friction with stiction, as a smooth-free stick-slip model (Karnopp): when the
/// joint rate is below `stick_velocity`, friction cancels the other efforts up to
/// `static_force`; otherwise it is -coulomb_force * sign(v).
struct CoulombFriction {
  int joint = 0;
  double coulomb_force = 0;   ///< N*m or N, kinetic level.
  double static_force = 0;    ///< N*m or N, breakaway level (>= coulomb_force).
  double stick_velocity = 1e-4;  ///< rad/s or m/s, Karnopp band half-width.
};

/// LuGre dynamic friction (Canudas de Wit et al. 1993): bristle state z,
///   dz/dt = v - sigma0 |v| z / g(v),  g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2),
///   F = sigma0 z + sigma1 dz/dt + sigma2 v   (opposes the motion: tau -= F).
/// It sticks at zero velocity through the bristle spring (no sign() chatter). The bristle
/// state is integrated exactly over each step with v held (linear in z), stable at any h.
struct LuGreFriction {
  int joint = 0;
  double coulomb_force = 0;      ///< Fc, N*m or N.
  double static_force = 0;       ///< Fs >= Fc, breakaway level.
  double stribeck_velocity = 1e-2;  ///< vs, rad/s or m/s.
  double sigma0 = 1e3;           ///< Bristle stiffness, N*m/rad or N/m.
  double sigma1 = 1;             ///< Bristle damping, N*m*s/rad or N*s/m.
  double sigma2 = 0;             ///< Viscous coefficient, N*m*s/rad or N*s/m.
};

/// Linear spring-damper from a joint to a fixed rest position.
struct JointSpringDamper {
  int joint = 0;
  double stiffness = 0;  ///< N*m/rad or N/m.
  double damping = 0;    ///< N*m*s/rad or N*s/m.
  double rest = 0;       ///< rad or m.
};

/// Spring-damper between two joint coordinates (a torsional shaft between coaxial joints):
/// tau_a = -k (q_a - q_b) - c (v_a - v_b), tau_b = -tau_a.
struct JointCoupling {
  int joint_a = 0, joint_b = 1;
  double stiffness = 0;
  double damping = 0;
};

/// A spring-damper from a joint to a disturbance channel (a tyre on a road height):
/// tau = -k (q - rest - w) - c (v - dw/dt), with dw/dt the driving source's exact derivative;
/// optionally one-sided (a tyre pushes, never pulls): a unilateral spring gives no force while
/// stretched (q - rest - w > 0, contact lost) and, while compressed, never a pulling one (its
/// damper part cannot pull the joint back toward the road either: tau = max(0, ...)).
/// `rest` is the joint position at which the spring is relaxed with w = 0: a preload makes the
/// spring carry a static load at q = 0 (rest = load / k).
struct DrivenSpring {
  int joint = 0;
  std::string disturbance;  ///< Channel name, e.g. "w/road/height".
  double stiffness = 0;     ///< N*m/rad or N/m, >= 0.
  double damping = 0;       ///< N*m*s/rad or N*s/m, >= 0.
  double rest = 0;          ///< rad or m.
  bool unilateral = false;
  /// Optional element name: non-empty adds the truth channel x/<name>/load (N*m or N, the
  /// element's effort on the joint, positive along +axis: a tyre's normal force including its
  /// preload; negative = pulling, which only a linear one does).
  std::string name;
};

/// A bump stop: beyond [lower, upper] of a joint a stiff spring-damper pushes the joint back
/// into the range, tau = -k (q - upper) - c v above `upper` (and likewise below `lower`), and
/// only pushes: the effort is cut at zero, so the damper never pulls the joint onto the stop
/// while it leaves it. Its potential energy is 1/2 k (q - limit)^2 beyond the range.
struct JointTravelStop {
  int joint = 0;
  double lower = -std::numeric_limits<double>::infinity();  ///< rad or m, < upper.
  double upper = std::numeric_limits<double>::infinity();   ///< rad or m.
  double stiffness = 0;  ///< N*m/rad or N/m, > 0.
  double damping = 0;    ///< N*m*s/rad or N*s/m, >= 0 (acts only while on the stop).
};

/// A force from three disturbance channels (world x, y, z components, N) at a body point,
/// mapped to joint efforts by the transposed point Jacobian (a hand pushing on a tool tip).
struct EndpointForce {
  int body = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< m, in the body frame.
  std::vector<std::string> channels;                ///< x, y, z force channels in world (N).
};

/// A disturbance effort on a joint from a disturbance channel: tau += w, positive about (along)
/// +axis, e.g. a load torque "w/load/torque" in N*m (N for a prismatic joint). The channel is
/// declared in the model's disturbance layout; a scenario may drive it with a source
/// (undriven disturbances are 0).
struct JointEffortInput {
  int joint = 0;
  std::string disturbance;  ///< Channel name, e.g. "w/load/torque".
};


/// A spring-damper between a body point and a world point that a disturbance moves along a
/// fixed axis: a velocity-source user holding a tool tip through a stiff grip. The world point
/// is p_u = anchor + axis * w (w the disturbance, m; its exact rate w_rate gives the point's
/// velocity), the force on the body point F = k (p_u - p) + c (v_u - v_p) (world, N, all three
/// components), mapped to joint efforts by the transposed point Jacobian. Truth channels (with
/// a non-empty name): x/<name>/force_x, _y, _z (N, on the body point) and x/<name>/power
/// (W, F . v_p: the power the user puts into the device at its port).
struct PointCoupling {
  std::string name = "user";
  int body = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< m, in the body frame.
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();  ///< m, world: p_u at w = 0.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();   ///< Unit, world: direction of w.
  std::string disturbance = "w/user/displacement";   ///< m.
  double stiffness = 0;  ///< N/m, > 0.
  double damping = 0;    ///< N*s/m, >= 0.
};

/// A simulated hand: a point mass m_h (position x_h, velocity v_h, world) held on a body point
/// by a spring-damper (the finger pad) and pushed toward a target by the arm's muscles,
///   m_h dv_h/dt = k_d (target - x_h) - c_d v_h - F,
///   F = k_c (x_h - p) + c_c (v_h - v_p)   (the force on the body point, world, N),
/// integrated in shared code over each physics step (semi-implicit Euler, the body point held);
/// the target is `target` plus, optionally, `target_disturbance` (m) along `target_axis`. At
/// Reset the hand sits on the point at rest (x_h = p, v_h = 0). Gravity does not act on it (the
/// user carries the hand's weight). Truth channels: x/<name>/force_x, _y, _z (N, on the body
/// point), x/<name>/power (W, F . v_p), x/<name>/x, _y, _z (m, hand position).
struct HandModel {
  std::string name = "hand";
  int body = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< m, in the body frame.
  double mass = 0.1;                ///< kg, m_h > 0.
  double contact_stiffness = 1000;  ///< N/m, k_c > 0 (finger pad on the tip).
  double contact_damping = 5;       ///< N*s/m, c_c >= 0.
  double drive_stiffness = 100;     ///< N/m, k_d >= 0 (arm muscles toward the target).
  double drive_damping = 5;         ///< N*s/m, c_d >= 0.
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  ///< m, world.
  std::string target_disturbance;   ///< "" = fixed target; else a w/... channel (m).
  Eigen::Vector3d target_axis = Eigen::Vector3d::UnitX();  ///< Unit, world.
};

using ForceElement =
    std::variant<ViscousFriction, CoulombFriction, LuGreFriction, JointSpringDamper,
                 JointCoupling, DrivenSpring, EndpointForce, JointEffortInput, JointTravelStop,
                 PointCoupling, HandModel>;

// ---- Actuators (state and integration: models/actuators.h) ----

/// The command is the joint effort itself (N*m or N), clamped to the actuator's effort limit:
/// an ideal torque or force source.
struct EffortSource {};

/// A DC motor circuit: L di/dt = V - R i - K_b * gear * v, effort = K_t * gear * i; the command
/// is the drive voltage, clamped to +-voltage_limit.
struct DcMotor {
  double resistance = 1;        ///< Ohm.
  double inductance = 1e-3;     ///< H.
  double torque_constant = 0.01;   ///< N*m/A.
  double back_emf_constant = 0.01; ///< V*s/rad.
  double voltage_limit = 12;    ///< V, symmetric.
};

/// A hydraulic valve-cylinder on a prismatic joint (Lin & Kanellakopoulos, "Nonlinear design
/// of active suspensions", IEEE Control Systems Magazine 17(3), 1997; the Merritt valve model):
/// a double-acting cylinder of piston area A whose load (differential) pressure P_L is fed by
/// a critically centred spool valve of opening x_v,
///   dP_L/dt = -beta P_L - alpha A v + gamma x_v sgn(D) sqrt|D|,   D = P_s - sgn(x_v) P_L,
///   dx_v/dt = (-x_v + k_v u) / tau,   |x_v| <= spool_limit (the state is clamped),
///   effort  = A P_L (clamped to the actuator's effort limit),
/// with v the joint rate (held over the physics step). The command is the valve drive u
/// ("-", channel quantity "input"; the spool settles at k_v u), or with force_loop_gain > 0 the
/// desired force F_des (N, quantity "force") of an inner force loop
/// u = (force_loop_gain / k_v) (F_des - A P_L), evaluated in every sub-step.
struct HydraulicValve {
  double piston_area = 3.35e-4;       ///< m^2, A.
  double alpha = 4.515e13;            ///< N/m^5, 4 beta_e / V_t (bulk modulus over volume).
  double beta = 1;                    ///< 1/s, alpha C_tp (leakage through the piston).
  double gamma = 1.545e9;             ///< N/(m^2.5 kg^0.5), alpha C_d w / sqrt(rho).
  double supply_pressure = 10342500;  ///< Pa, P_s.
  double spool_time_constant = 1.0 / 30;  ///< s, tau.
  double valve_gain = 1e-3;           ///< m per unit of the valve drive, k_v.
  double spool_limit = 0.01;          ///< m, |x_v|.
  /// m/N: 0 = the command is the valve drive; > 0 = the command is a desired force and the
  /// spool target is force_loop_gain (F_des - A P_L).
  double force_loop_gain = 0;
  /// s: the longest sub-step of the pressure integration (RK4, the spool solved exactly); a
  /// physics step h uses ceil(h / max_substep) equal sub-steps.
  double max_substep = 1e-5;
};


/// A motor driven by a current-command (transconductance) amplifier through a transmission of
/// ratio `gear` (a capstan cable drive): the command is the joint effort wanted (N*m or N,
/// quantity "torque"/"force"); the amplifier sets the motor current
///   i = clamp(u / (K_t gear), -current_limit, current_limit)   (A)
/// instantly, and the joint effort is K_t gear i. Truth: x/<joint>/current (A).
struct CurrentAmplifier {
  double torque_constant = 0.0234;  ///< N*m/A, K_t > 0.
  double current_limit = std::numeric_limits<double>::infinity();  ///< A, > 0.
};

/// The actuator types; each is a peer behind models/actuators.h's Actuator interface and
/// decides its command's unit (an effort source: N*m or N; a DC motor: V; a hydraulic valve:
/// "-" or, with its force loop, N).
using ActuatorType = std::variant<EffortSource, DcMotor, HydraulicValve, CurrentAmplifier>;

/// A joint actuator driven by one command channel.
struct ActuatorSpec {
  int joint = 0;
  /// Command channel u/<element>/<quantity>, the element named for what it drives and the
  /// quantity for what the command is (CommandQuantity): "u/joint1/torque", "u/cart/force",
  /// "u/motor/voltage", "u/valve/input".
  std::string command;
  /// Transmission ratio: motor turns per joint turn (revolute) or motor radians per metre
  /// (prismatic, e.g. a ball screw). A DC motor's effort is K_t gear i and its back-EMF
  /// K_b gear v; an effort source commands the joint effort directly and does not use it.
  double gear = 1;
  double effort_limit = std::numeric_limits<double>::infinity();  ///< |effort| at the joint.
  ActuatorType type;
};

/// The quantity an actuator's command channel must be named with: "torque" (an effort source
/// on a revolute joint), "force" (on a prismatic joint), "voltage" (a DC motor), "input" (a
/// hydraulic valve's drive) or "force" (a hydraulic valve with its inner force loop).
const char* CommandQuantity(const ActuatorSpec& actuator, JointType type);

// ---- Sensors (models/sensors.h) ----

/// What a joint sensor reports (units by joint type: see PositionUnit and friends).
/// - kPosition: the joint coordinate, optionally quantised by an encoder (see JointSensorSpec).
///   Channel quantity "angle" (revolute) or "position" (prismatic).
/// - kRate: the joint rate from the realisation, exact up to noise. Quantity "rate" or
///   "velocity".
/// - kRateEstimate: the rate a controller would compute from the encoder: the backward
///   difference of the quantised position (noise-free, as a kPosition sensor with the same
///   encoder reports it) between two successive Measure() calls, divided by the physics time
///   elapsed between them: (Q(q_k) - Q(q_{k-1})) / (n h). The first Measure() after Reset()
///   has no earlier sample and reports 0; a Measure() with no step since the last one repeats
///   the last estimate. `noise_std` is added to the estimate. Quantity "rate" or "velocity".
/// - kAcceleration: the joint acceleration over the last physics step (rad/s^2 or m/s^2;
///   quantity "acceleration"); see models/dynamics.h for how each realisation provides it.
enum class SensorQuantity { kPosition, kRate, kRateEstimate, kAcceleration };

/// The channel quantity a joint sensor of `quantity` on a joint of `type` must be named with,
/// and the unit of its readings.
const char* SensorQuantityName(JointType type, SensorQuantity quantity);
const char* SensorUnit(JointType type, SensorQuantity quantity);

/// A joint sensor. An encoder with `counts` on the sensor side of a gear `gear` quantises the
/// position to whole counts (floor): resolution 2*pi/(counts*gear) rad on a revolute joint
/// (counts per revolution), 1/(counts*gear) m on a prismatic one (counts per metre). Gaussian
/// noise of `noise_std` plus uniform noise on +-`noise_bound` (channel unit; NoiseSample of
/// bench/core/rng.h) from a stream seeded by the scenario seed and the channel name; an encoder
/// quantises the noisy position.
struct JointSensorSpec {
  std::string channel;          ///< y/<element>/<quantity>, e.g. "y/joint1/angle".
  int joint = 0;
  SensorQuantity quantity = SensorQuantity::kPosition;
  int counts = 0;               ///< Per revolution (revolute) or per metre (prismatic); 0 = exact.
  double gear = 1;              ///< Sensor turns per joint turn (a motor-side encoder: the gear).
  double noise_std = 0;         ///< In the channel unit: std of Gaussian white noise.
  double noise_bound = 0;       ///< In the channel unit: half-width of uniform white noise.
};

/// An accelerometer: the world-frame acceleration of a body point along a fixed world axis
/// (m/s^2, kinematic: gravity is not included, as the chapters' body-acceleration signals are),
/// from the joint state and joint accelerations through the spec's kinematics. Quantity
/// "acceleration".
struct AccelerometerSpec {
  std::string channel;          ///< y/<element>/acceleration, e.g. "y/body/acceleration".
  int body = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< m, in the body frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< Unit measuring axis, world frame.
  double noise_std = 0;         ///< m/s^2.
  /// Optional noise-free truth channel x/<element>/acceleration of the same reading ("" = none).
  std::string truth;
};

// The derived sensors below read the joint state (and the disturbances or the actuators'
// truth) through shared code. Each may also give a noise-free truth channel `truth`
// (x/<element>/<quantity>, "" = none), computed on recorded ticks like the body points; a
// truth-only sensor has an empty `channel` (no measurement).

/// The world velocity (m/s) of a body point along a fixed world axis. Quantity "velocity".
struct PointVelocitySpec {
  std::string channel;          ///< y/<element>/velocity, or "" (truth only).
  std::string truth;            ///< x/<element>/velocity, or "".
  int body = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< m, in the body frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< Unit axis, world frame.
  double noise_std = 0;         ///< m/s.
};

/// The world displacement (m) of a body point along a fixed world axis from where the point is
/// at q = 0 (the spec's reference configuration, e.g. the static equilibrium). Quantity
/// "position".
struct PointDisplacementSpec {
  std::string channel;          ///< y/<element>/position, or "" (truth only).
  std::string truth;            ///< x/<element>/position, or "".
  int body = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< m, in the body frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< Unit axis, world frame.
  double noise_std = 0;         ///< m.
};

/// A joint's position minus a disturbance channel (same unit), e.g. a tyre's deflection
/// z_us - z_r (positive = the wheel above the road). Quantity "deflection".
struct DeflectionSensorSpec {
  std::string channel;          ///< y/<element>/deflection, or "" (truth only).
  std::string truth;            ///< x/<element>/deflection, or "".
  int joint = 0;
  std::string disturbance;      ///< w/... channel of the model's disturbance layout.
  double noise_std = 0;         ///< In the joint's position unit.
};

/// One of the actuators' truth values (ActuatorTruthLayout: x/<joint>/effort, a valve's
/// x/<joint>/spool, ...) as a measurement, e.g. y/actuator/force from a load cell; unit that
/// channel's. It has no truth channel of its own (its source is one).
struct ActuatorTruthSensorSpec {
  std::string channel;          ///< y/<element>/<quantity>.
  std::string source;           ///< The actuator truth channel read, e.g. "x/suspension/spool".
  double noise_std = 0;         ///< In the source's unit.
};


/// What an encoder-kinematics sensor reports.
/// - kPointPosition: axis . p, the world coordinate (m) of a body point along `axis`.
///   Quantity by axis: "x", "y", "z" for the world axes.
/// - kPointJacobian: axis . dp/dq_joint, one entry (m/rad or m/m) of the point's Jacobian
///   with respect to the independent joint `joint` (through the loop closures: the dependent
///   joints follow). tau = J^T F maps a world force F at the point onto the independent joints.
/// - kGravityTorque: dV/dq_joint, the effort (N*m or N) the independent joint `joint` must
///   give to hold the model against gravity (gravity compensation feeds it forward).
enum class EncoderKinematicsQuantity { kPointPosition, kPointJacobian, kGravityTorque };

/// A reading computed in shared code from the encoders, as a device driver computes it: the
/// spec's kinematics at the encoder configuration q_e, where each independent joint sits at the
/// reading of its kPosition JointSensorSpec (quantised by its counts and gear; exact if it has
/// none) and the dependent joints are moved with them through the closures to first order,
/// q_e,dep = q_dep + S (q_e,ind - q_ind), S = dq_dep/dq_ind. Noise-free but for `noise_std`.
/// The truth channel, if any, is the same reading at the true configuration.
struct EncoderKinematicsSpec {
  std::string channel;  ///< y/tip/x, y/tip/jacobian_x_joint1, y/joint2/gravity_torque, or "".
  std::string truth;    ///< x/... or "".
  EncoderKinematicsQuantity quantity = EncoderKinematicsQuantity::kPointPosition;
  int body = 0;                                      ///< Point quantities: the body.
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< m, in the body frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();   ///< Unit, world.
  int joint = 0;         ///< kPointJacobian, kGravityTorque: an independent joint.
  double noise_std = 0;  ///< In the channel unit.
};

using SensorSpec = std::variant<JointSensorSpec, AccelerometerSpec, PointVelocitySpec,
                                PointDisplacementSpec, DeflectionSensorSpec,
                                ActuatorTruthSensorSpec, EncoderKinematicsSpec>;

// ---- Visuals (renderer only) ----

enum class Shape { kBox, kCylinder, kSphere, kCapsule };

struct VisualSpec {
  int body = 0;                 ///< -1 = world (ground fixtures).
  Shape shape = Shape::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Constant(0.1);  ///< box: full extents; cylinder and
                                ///< capsule: (radius, radius, length along local z); sphere: r.
  Pose pose;                    ///< In the body frame.
  Eigen::Vector4d rgba = Eigen::Vector4d(0.7, 0.7, 0.7, 1);
};

/// A visual of `shape` and `size` (see VisualSpec) at `position` in the body frame, unrotated.
inline VisualSpec MakeVisual(int body, Shape shape, const Eigen::Vector3d& size,
                             const Eigen::Vector3d& position, const Eigen::Vector4d& rgba) {
  VisualSpec v;
  v.body = body;
  v.shape = shape;
  v.size = size;
  v.pose.position = position;
  v.rgba = rgba;
  return v;
}

/// How a link visual is drawn between its two end points.
enum class LinkShape {
  kSpring,  ///< A coil (helix) of `turns` turns and radius `radius`.
  kDamper,  ///< A cylinder body on one end and a rod on the other (telescoping).
  kRod,     ///< A straight rod (an actuator's piston rod, a tie).
};

/// A visual stretched between a point of body_a and a point of body_b, redrawn every frame from
/// the body poses (springs, dampers, actuators between two bodies). Renderer only.
struct LinkVisualSpec {
  int body_a = -1;                                   ///< -1 = world.
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero(); ///< m, in body_a's frame.
  int body_b = 0;                                    ///< -1 = world.
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero(); ///< m, in body_b's frame.
  LinkShape shape = LinkShape::kSpring;
  double radius = 0.02;                              ///< m: coil, damper body or rod radius.
  int turns = 8;                                     ///< kSpring: coil turns.
  Eigen::Vector4d rgba = Eigen::Vector4d(0.8, 0.8, 0.8, 1);
};

/// The road under a wheel, drawn as a ribbon along world x that scrolls at `speed`: at time t
/// the ribbon point at world x = contact.x + s shows the road displacement the disturbance
/// `disturbance` has at time t + s / speed (the road ahead arrives later), added to
/// contact.z. Renderer only (the renderer reads the recorded disturbance).
struct RoadVisualSpec {
  std::string disturbance = "w/road/height";         ///< Recorded channel (m).
  double speed = 10;                                 ///< m/s, vehicle speed the road scrolls at.
  Eigen::Vector3d contact = Eigen::Vector3d::Zero(); ///< World point of the tyre contact at z_r = 0.
  double ahead = 3;                                  ///< m of road drawn ahead (+x).
  double behind = 1.5;                               ///< m of road drawn behind (-x).
  double width = 0.3;                                ///< m, ribbon width (along y).
  Eigen::Vector4d rgba = Eigen::Vector4d(0.35, 0.35, 0.38, 1);
};

/// A named body point whose world position is reported as truth (e.g. the tool).
struct PointSpec {
  std::string name;             ///< Element name: "tool" gives x/tool/x, x/tool/y, x/tool/z.
  int body = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

struct ModelSpec {
  std::string name;
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);
  std::vector<BodySpec> bodies;
  std::vector<JointSpec> joints;   ///< joints[i] carries bodies[i].
  std::vector<ForceElement> forces;
  std::vector<ActuatorSpec> actuators;
  std::vector<SensorSpec> sensors;
  std::vector<PointSpec> points;
  std::vector<VisualSpec> visuals;
  std::vector<LinkVisualSpec> links;  ///< Visuals between two bodies (renderer only).
  std::vector<RoadVisualSpec> roads;  ///< Road ribbons (renderer only).
  std::vector<ClosureSpec> closures;  ///< Loop closures; empty = a tree.

  int num_joints() const { return static_cast<int>(joints.size()); }
  /// Throws ConfigError naming the offending element and parameter.
  void Validate() const;
};

/// The joints on the tree path between a closure's two bodies (body_b = -1: the world), i.e.
/// the joints of the loop the closure closes, from body_a's side up to the common ancestor,
/// then body_b's side. Needs valid body indices (as Validate checks).
std::vector<int> ClosureLoopJoints(const ModelSpec& spec, const ClosureSpec& closure);

}  // namespace lb
