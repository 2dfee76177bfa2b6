#pragma once
/// Kinematics of a ModelSpec (frames and conventions: models/model_spec.h): forward kinematics
/// over the joint tree, point Jacobians, velocities and accelerations by recursive propagation,
/// kinetic and gravity energy, and the loop closures (gaps, residual and Jacobian, assembly of
/// the dependent joints).
///
/// Units and frames: q in rad or m, v in rad/s or m/s, qdd in rad/s^2 or m/s^2, one entry per
/// joint; every returned vector is in the world frame; a `point` argument is in the body's own
/// frame (the world frame for body -1, the fixed world). Functions marked "no allocation" may be
/// called every physics tick.

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "models/model_spec.h"

namespace lb {

/// World poses of every body frame at joint coordinates q (forward kinematics).
std::vector<Pose> ForwardKinematics(const ModelSpec& spec, const Eigen::VectorXd& q);

/// Same, into preallocated `poses` (one per body): no allocation.
void ForwardKinematicsInto(const ModelSpec& spec, const Eigen::VectorXd& q,
                           std::vector<Pose>* poses);

/// The pose of body i's frame relative to its joint frame at coordinate qi.
Pose JointMotion(const JointSpec& joint, double qi);

/// World-frame linear Jacobian (3 x n) of a point on `body` at q: its velocity is J v (m/s).
Eigen::MatrixXd PointJacobian(const ModelSpec& spec, const Eigen::VectorXd& q, int body,
                              const Eigen::Vector3d& point);

/// Same as PointJacobian, into a preallocated 3 x n `jac`, from the world `poses` of every body
/// (ForwardKinematicsInto at q): no allocation.
void PointJacobianInto(const ModelSpec& spec, const std::vector<Pose>& poses, int body,
                       const Eigen::Vector3d& point, Eigen::Ref<Eigen::MatrixXd> jac);

/// World-frame angular Jacobian (3 x n) of `body` at q: its angular velocity is J v (rad/s).
/// Body -1 (the world) gives zeros.
Eigen::MatrixXd AngularJacobian(const ModelSpec& spec, const Eigen::VectorXd& q, int body);

/// The motion of one body frame, all in the world frame.
struct BodyMotion {
  Pose pose;                                                      ///< Body frame in world.
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();     ///< rad/s.
  Eigen::Vector3d origin_velocity = Eigen::Vector3d::Zero();      ///< m/s, of the frame origin.
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero(); ///< rad/s^2.
  Eigen::Vector3d origin_acceleration = Eigen::Vector3d::Zero();  ///< m/s^2, of the origin.

  /// Velocity (m/s, world) of `point` (m, body frame): v_o + w x R p.
  Eigen::Vector3d PointVelocity(const Eigen::Vector3d& point) const;
  /// Acceleration (m/s^2, world) of `point`: a_o + alpha x R p + w x (w x R p).
  Eigen::Vector3d PointAcceleration(const Eigen::Vector3d& point) const;
};

/// The motion of `body` (-1 = the world: identity, at rest) at (q, v, qdd), by the recursive
/// velocity and acceleration propagation along its tree path from the world, exact. A revolute
/// joint adds axis*v to the angular velocity and axis*qdd + w_parent x axis*v to the angular
/// acceleration; a prismatic joint adds axis*v to the linear velocity and axis*qdd +
/// 2 w_parent x axis*v (Coriolis) to the linear acceleration. No allocation.
BodyMotion BodyMotionOf(const ModelSpec& spec, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& v, const Eigen::VectorXd& qdd, int body);

/// World velocity (m/s) of `point` on `body` at (q, v): equals PointJacobian * v. No allocation.
Eigen::Vector3d PointVelocity(const ModelSpec& spec, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& v, int body, const Eigen::Vector3d& point);

/// World acceleration (m/s^2) of `point` on `body` at (q, v, qdd): J qdd + Jdot v, exact
/// (gravity not included: an accelerometer adds -gravity itself). No allocation.
Eigen::Vector3d PointAcceleration(const ModelSpec& spec, const Eigen::VectorXd& q,
                                  const Eigen::VectorXd& v, const Eigen::VectorXd& qdd, int body,
                                  const Eigen::Vector3d& point);

/// Kinetic energy (J): sum over bodies of 1/2 m |v_com|^2 + 1/2 w' I_world w, plus
/// 1/2 J_i v_i^2 of every joint armature, i.e. 1/2 v' M(q) v.
/// No allocation.
double KineticEnergy(const ModelSpec& spec, const Eigen::VectorXd& q, const Eigen::VectorXd& v);

/// Gravity potential energy (J): -sum over bodies of m gravity . p_com (zero at the world
/// origin). No allocation.
double GravityPotential(const ModelSpec& spec, const Eigen::VectorXd& q);

/// The gradient of GravityPotential, dV/dq (N*m per revolute joint, N per prismatic one):
/// G = -sum over bodies of m J_com^T gravity, from the world `poses` of every body
/// (ForwardKinematicsInto at q), into a preallocated n-vector `gradient`. It is the effort each
/// joint of the tree must give to hold it against gravity (the N of M qdd + C qd + N = tau).
/// No allocation.
void GravityGradientInto(const ModelSpec& spec, const std::vector<Pose>& poses,
                         Eigen::Ref<Eigen::VectorXd> gradient);

/// q(0) and v(0) of the spec: every joint's `initial` and `initial_rate`.
Eigen::VectorXd InitialPositions(const ModelSpec& spec);
Eigen::VectorXd InitialRates(const ModelSpec& spec);

// ---- Loop closures ----

/// A closure counts as assembled when its gap is at most this (m) and, for a hinge, the angle
/// between its axes is at most this (rad). AssembleClosures solves to it; the engines require
/// it at the spec's initial configuration.
inline constexpr double kClosureTolerance = 1e-12;

/// World positions (m) of a closure's two points at q: p_a on body_a, p_b on body_b (or the
/// world).
Eigen::Vector3d ClosurePointA(const ModelSpec& spec, const Eigen::VectorXd& q,
                              const ClosureSpec& closure);
Eigen::Vector3d ClosurePointB(const ModelSpec& spec, const Eigen::VectorXd& q,
                              const ClosureSpec& closure);

/// |p_a - p_b| (m) of one closure at q. No allocation.
double ClosureGap(const ModelSpec& spec, const Eigen::VectorXd& q, const ClosureSpec& closure);

/// Angle (rad, in [0, pi]) between a hinge closure's axes in world at q; 0 for kPoint.
/// No allocation.
double ClosureAxisAngle(const ModelSpec& spec, const Eigen::VectorXd& q,
                        const ClosureSpec& closure);

/// Per closure, |p_a - p_b| (m) at q.
std::vector<double> ClosureGaps(const ModelSpec& spec, const Eigen::VectorXd& q);

/// Same into preallocated `gaps` (one entry per closure, e.g. the model's x/<name>/gap truth
/// channels): no allocation.
void ClosureGapsInto(const ModelSpec& spec, const Eigen::VectorXd& q,
                     Eigen::Ref<Eigen::VectorXd> gaps);

/// Rows of ClosureResidual / ClosureJacobian: 3 per kPoint closure, 6 per kHinge.
int ClosureRows(const ModelSpec& spec);

/// The stacked closure equations at q, zero when every loop is closed: per closure, in spec
/// order, p_a - p_b (m, world; 3 rows) and for a hinge also u_a x u_b (3 rows, the sine of the
/// axis angle times the normal; rank 2), u = the world axes. Antiparallel hinge axes also zero
/// the cross product: ClosureAxisAngle tells them apart.
Eigen::VectorXd ClosureResidual(const ModelSpec& spec, const Eigen::VectorXd& q);

/// d ClosureResidual / dq (ClosureRows x n): joint rates v keep the loops closed iff
/// ClosureJacobian(q) v = 0.
Eigen::MatrixXd ClosureJacobian(const ModelSpec& spec, const Eigen::VectorXd& q);

/// Same as ClosureJacobian, into a preallocated ClosureRows x n `jac`; `poses` (one per body) is
/// scratch, left holding ForwardKinematics at q. No allocation.
void ClosureJacobianInto(const ModelSpec& spec, const Eigen::VectorXd& q, std::vector<Pose>* poses,
                         Eigen::Ref<Eigen::MatrixXd> jac);

/// Solves, in place, the dependent joints' `initial` (Gauss-Newton on ClosureResidual with the
/// independent joints held at their `initial`: minimum-norm steps, halved until the residual
/// decreases, to rounding) and `initial_rate` (the minimum-norm solution of
/// ClosureJacobian v = 0 with the independent rates held), so that the spec's initial
/// configuration is assembled to kClosureTolerance. The solve converges to the assembly
/// nearest the dependent joints' `initial` values (a four-bar has two branches: seed the one
/// meant). Validates the spec first. Throws
/// ConfigError naming the closure, the residual left and the joints when the loop cannot reach
/// (gap or axis angle above kClosureTolerance), when the closures do not determine a dependent
/// joint (a singular configuration, or a joint marked dependent that its loop leaves free), or
/// when the independent rates violate a closure (more closure equations than dependent joints
/// can absorb). A no-op without closures.
void AssembleClosures(ModelSpec* spec);

/// Throws ConfigError unless every closure is assembled (kClosureTolerance) at the spec's
/// initial configuration; the message names the model, `engine`, the closure, its gap (and
/// axis angle) and says to call AssembleClosures. The engines build their closures there.
void RequireAssembledClosures(const ModelSpec& spec, std::string_view engine);

}  // namespace lb
