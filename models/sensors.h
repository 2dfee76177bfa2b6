#pragma once
/// Sensors: shared code outside the engine seam, the same for every realisation of a model
/// (Bullet, ODE, the analytic reference). Joint position/rate sensors with encoder quantisation
/// (counts per revolution or per metre), rate estimates from the encoder, joint accelerations,
/// accelerometers, velocities and displacements of body points, deflections (a joint minus a
/// disturbance), actuator truth values as measurements, encoder kinematics (a body point's
/// position, its Jacobian and the gravity torques at the encoder configuration, through the loop
/// closures), and seeded Gaussian noise. The derived sensors may also give noise-free truth
/// channels (truth_layout, Truth).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "bench/core/rng.h"
#include "bench/core/signal.h"
#include "models/model_spec.h"

namespace lb {

/// Encoder resolution of a joint sensor (rad or m per count); 0 = not quantised:
/// 2*pi/(counts*gear) on a revolute joint, 1/(counts*gear) on a prismatic one.
double EncoderResolution(JointType type, int counts, double gear);

/// An incremental encoder's reading of `value`: whole counts of `resolution`, floor (not
/// round); `value` itself when resolution is 0.
inline double Quantise(double value, double resolution) {
  return resolution > 0 ? resolution * std::floor(value / resolution) : value;
}

/// The joint state (and what the derived sensors read besides) a sensor reading needs.
struct SensorInput {
  const Eigen::VectorXd* q = nullptr;    ///< Joint positions.
  const Eigen::VectorXd* v = nullptr;    ///< Joint rates.
  const Eigen::VectorXd* qdd = nullptr;  ///< Joint accelerations (only if needs_acceleration()).
  /// The disturbances at the current time, ForceDisturbanceLayout(spec) order (only if a
  /// deflection sensor reads one; null reads as 0).
  const Eigen::VectorXd* w = nullptr;
  /// The actuators' truth, ActuatorTruthLayout(spec) order (only if an actuator truth sensor
  /// reads one).
  const Eigen::VectorXd* actuator_truth = nullptr;
};

/// Every sensor of a spec: the measurement layout (y/...) and the readings.
///
/// Encoder kinematics (EncoderKinematicsSpec, models/model_spec.h), as implemented:
/// - Channel names (ModelSpec::Validate): a point position's quantity is its axis, "x", "y" or
///   "z" for the world's +x, +y, +z (unit m); any other unit axis (-x included) takes a name of
///   its own that is not x, y or z ("normal"). A Jacobian entry is
///   "jacobian_<axis name>_<joint name>" (m/rad on a revolute joint, m/m on a prismatic one). A
///   gravity reading is "gravity_torque" on either joint type (N*m or N) and its element is the
///   joint's name (y/joint2/gravity_torque; its truth x/joint2/gravity_torque). The joint of a
///   Jacobian or gravity reading must be independent.
/// - The encoder of an independent joint is its first kPosition JointSensorSpec (counts, gear;
///   none = exact); the reading uses it noise-free, floor-quantised.
/// - S = dq_dep/dq_ind = -(C_dep' C_dep)^-1 C_dep' C_ind, C = ClosureJacobian (the least-squares
///   solution: redundant closure rows, e.g. a planar loop closed by a 3D point, are harmless).
///   S at the true q moves the dependent joints to q_e; the Jacobian J_ind + J_dep S and the
///   gravity torque G_ind + S' G_dep (G = dV/dq of the tree) use S at q_e, the configuration
///   they are read at, as a driver computing from its encoders would. At a singular
///   configuration of the loop (C_dep rank deficient) the readings are not defined.
/// - Truth: the same reading at the true configuration (no quantisation, S at q).
class Sensors {
 public:
  /// `seed` is the scenario seed; each sensor's noise stream is DeriveSeed(seed, channel).
  Sensors(const ModelSpec& spec, double h, uint64_t seed);

  const SignalLayout& layout() const { return layout_; }
  /// The derived sensors' noise-free truth channels (x/..., the sensors' `truth`), spec order.
  const SignalLayout& truth_layout() const { return truth_layout_; }
  /// True if a sensor reads joint accelerations (kAcceleration or an accelerometer).
  bool needs_acceleration() const { return needs_acceleration_; }

  /// Back to the state after construction: noise streams restart, rate estimates forget.
  void Reset();
  /// Counts one physics step (the rate estimates divide by the time since the last Measure).
  void CountStep() { ++steps_since_measure_; }
  /// Reads every sensor into y (layout order). No allocation.
  void Measure(const SensorInput& in, Eigen::Ref<Eigen::VectorXd> y);
  /// The noise-free readings of the sensors with a truth channel into x (truth_layout order).
  /// Touches no noise stream or rate-estimate state. No allocation.
  void Truth(const SensorInput& in, Eigen::Ref<Eigen::VectorXd> x) const;

 private:
  /// The noise-free reading of a derived sensor (not a joint sensor); an encoder-kinematics
  /// sensor reads the configuration PrepareEncoderKinematics left.
  double ReadDerived(size_t s, const SensorInput& in) const;
  /// The encoder-kinematics state at q: with `at_encoders` the encoder configuration q_e (each
  /// independent joint quantised by its kPosition sensor's encoder, the dependent joints moved
  /// with them through S(q) to first order), else q itself; then, at that configuration, the
  /// closure sensitivity S = dq_dep/dq_ind, the body poses and the gravity gradient. No
  /// allocation.
  void PrepareEncoderKinematics(const Eigen::VectorXd& q, bool at_encoders) const;
  /// S = -(C_dep' C_dep)^-1 C_dep' C_ind at q into sensitivity_ (C = ClosureJacobian: the
  /// least-squares solution, exact when redundant closure rows are consistent). No allocation.
  void ClosureSensitivity(const Eigen::VectorXd& q) const;
  /// An encoder-kinematics reading at the prepared configuration.
  double ReadEncoderKinematics(const EncoderKinematicsSpec& e) const;

  struct JointReading {
    int joint = 0;
    SensorQuantity quantity = SensorQuantity::kPosition;
    double resolution = 0;  // rad or m per count; 0 = exact
    double noise_std = 0;
    double noise_bound = 0;  // uniform noise half-width (joint sensors)
  };
  ModelSpec spec_;  // bodies and joints (accelerometer kinematics)
  double h_;
  uint64_t seed_;
  std::vector<SensorSpec> sensors_;
  std::vector<JointReading> joint_;  // per sensor (unused for accelerometers)
  std::vector<int> y_index_;         // per sensor: its measurement's index, -1 = truth only
  std::vector<int> x_index_;         // per sensor: its truth's index, -1 = none
  std::vector<int> source_index_;    // per sensor: disturbance or actuator-truth index, or -1
  std::vector<Eigen::Vector3d> reference_point_;  // per sensor: a displacement's point at q = 0
  mutable std::vector<Pose> poses_;  // displacement scratch
  SignalLayout layout_, truth_layout_;
  bool needs_acceleration_ = false;
  std::vector<NoiseStream> noise_;
  // Rate estimates: per sensor, the quantised position and the estimate at the last Measure(),
  // and the physics steps taken since that call.
  std::vector<double> last_position_, last_estimate_;
  int64_t steps_since_measure_ = 0;
  bool have_measure_ = false;
  // Encoder kinematics: whether a sensor has a measurement (y) or a truth (x) reading, the
  // independent and dependent joints, each joint's index among them, the independent joints'
  // encoder resolutions (rad or m per count, 0 = exact), and preallocated scratch.
  bool encoder_kinematics_measured_ = false, encoder_kinematics_truth_ = false;
  bool needs_gravity_ = false;
  std::vector<int> independent_, dependent_, independent_index_;
  std::vector<double> encoder_resolution_;  // per joint
  mutable Eigen::VectorXd q_encoder_, gravity_gradient_;
  mutable Eigen::MatrixXd closure_jacobian_, closure_dependent_, closure_independent_;
  mutable Eigen::MatrixXd normal_, sensitivity_, point_jacobian_;
  // The body and point point_jacobian_ holds at the prepared configuration (body -1: none), so
  // the nine Jacobian readings of one tip compute it once per Measure or Truth.
  mutable int point_jacobian_body_ = -1;
  mutable Eigen::Vector3d point_jacobian_point_ = Eigen::Vector3d::Zero();
  mutable Eigen::LDLT<Eigen::MatrixXd> normal_ldlt_;
  mutable std::vector<Pose> encoder_poses_;
};

}  // namespace lb
