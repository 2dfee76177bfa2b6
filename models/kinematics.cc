#include "models/kinematics.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "bench/core/error.h"

namespace lb {
namespace {

/// World pose of `body` (-1 = the world) by recursion over its tree path; the same products
/// as ForwardKinematicsInto. No allocation.
Pose BodyPose(const ModelSpec& spec, const Eigen::VectorXd& q, int body) {
  if (body < 0) return Pose{};
  const JointSpec& j = spec.joints[body];
  return BodyPose(spec, q, j.parent) * j.origin * JointMotion(j, q[body]);
}

/// BodyMotionOf, with velocities only when `qdd` is null and the pose only when `v` is null.
BodyMotion Propagate(const ModelSpec& spec, const Eigen::VectorXd& q, const Eigen::VectorXd* v,
                     const Eigen::VectorXd* qdd, int body) {
  if (body < 0) return BodyMotion{};
  const JointSpec& j = spec.joints[body];
  const BodyMotion parent = Propagate(spec, q, v, qdd, j.parent);
  const Pose joint_frame = parent.pose * j.origin;
  BodyMotion m;
  m.pose = joint_frame * JointMotion(j, q[body]);
  if (v == nullptr) return m;
  const bool revolute = j.type == JointType::kRevolute;
  const Eigen::Vector3d axis = joint_frame.orientation * j.axis;  // Moves with the parent.
  const Eigen::Vector3d r = m.pose.position - parent.pose.position;
  const Eigen::Vector3d& w = parent.angular_velocity;
  const double rate = (*v)[body];
  // The body origin: a point of the parent (revolute: on the axis), plus the slide.
  m.angular_velocity = w;
  m.origin_velocity = parent.origin_velocity + w.cross(r);
  if (revolute) {
    m.angular_velocity += axis * rate;
  } else {
    m.origin_velocity += axis * rate;
  }
  if (qdd == nullptr) return m;
  const double acc = (*qdd)[body];
  const Eigen::Vector3d& alpha = parent.angular_acceleration;
  const Eigen::Vector3d axis_rate = w.cross(axis);  // d(axis)/dt.
  m.angular_acceleration = alpha;
  m.origin_acceleration = parent.origin_acceleration + alpha.cross(r) + w.cross(w.cross(r));
  if (revolute) {
    m.angular_acceleration += axis * acc + axis_rate * rate;
  } else {
    m.origin_acceleration += axis * acc + 2 * axis_rate * rate;
  }
  return m;
}

/// Linear (or, with `angular`, angular) world Jacobian of `point` on `body` from the poses of
/// every body; body -1 gives zeros.
Eigen::MatrixXd JacobianFromPoses(const ModelSpec& spec, const std::vector<Pose>& poses,
                                  int body, const Eigen::Vector3d& point, bool angular) {
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(3, spec.num_joints());
  if (body < 0) return jac;
  const Eigen::Vector3d p = poses[body].Apply(point);
  // Walk from the body to the root; each joint on the path moves the point.
  for (int i = body; i >= 0; i = spec.joints[i].parent) {
    const JointSpec& j = spec.joints[i];
    const Pose parent = j.parent < 0 ? Pose{} : poses[j.parent];
    const Pose joint_frame = parent * j.origin;
    const Eigen::Vector3d axis = joint_frame.orientation * j.axis;
    const bool revolute = j.type == JointType::kRevolute;
    if (angular) {
      if (revolute) jac.col(i) = axis;
    } else if (revolute) {
      jac.col(i) = axis.cross(p - joint_frame.position);
    } else {
      jac.col(i) = axis;
    }
  }
  return jac;
}

/// Adds `weight` times each column of the linear (or, with `angular`, angular) world Jacobian
/// of `point` on `body` to `jac` (3 x n), from the poses of every body; body -1 adds nothing.
/// The same columns as JacobianFromPoses. No allocation.
void AddJacobianFromPoses(const ModelSpec& spec, const std::vector<Pose>& poses, int body,
                          const Eigen::Vector3d& point, bool angular, const Eigen::Matrix3d& weight,
                          Eigen::Ref<Eigen::MatrixXd> jac) {
  if (body < 0) return;
  const Eigen::Vector3d p = poses[body].Apply(point);
  for (int i = body; i >= 0; i = spec.joints[i].parent) {
    const JointSpec& j = spec.joints[i];
    const Pose parent = j.parent < 0 ? Pose{} : poses[j.parent];
    const Pose joint_frame = parent * j.origin;
    const Eigen::Vector3d axis = joint_frame.orientation * j.axis;
    const bool revolute = j.type == JointType::kRevolute;
    Eigen::Vector3d column = Eigen::Vector3d::Zero();
    if (angular) {
      if (revolute) column = axis;
    } else if (revolute) {
      column = axis.cross(p - joint_frame.position);
    } else {
      column = axis;
    }
    jac.col(i) += weight * column;
  }
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& u) {
  Eigen::Matrix3d s;
  s << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  return s;
}

/// World axes of a hinge closure at q.
void ClosureAxes(const ModelSpec& spec, const Eigen::VectorXd& q, const ClosureSpec& c,
                 Eigen::Vector3d* u_a, Eigen::Vector3d* u_b) {
  *u_a = BodyPose(spec, q, c.body_a).orientation * c.axis_a;
  *u_b = BodyPose(spec, q, c.body_b).orientation * c.axis_b;
}

const char* Unit(const JointSpec& joint) {
  return joint.type == JointType::kRevolute ? "rad" : "m";
}

/// "'crank1' = 0.3 rad, 'crank2' = -0.1 rad" for the listed joints' `values`; `per` follows
/// the unit ("/s" for rates).
std::string JointValues(const ModelSpec& spec, const std::vector<int>& joints,
                        const Eigen::VectorXd& values, const char* per = "") {
  std::string out;
  for (int j : joints) {
    if (!out.empty()) out += ", ";
    out += fmt::format("'{}' = {:.6g} {}{}", spec.joints[j].name, values[j],
                       Unit(spec.joints[j]), per);
  }
  return out.empty() ? "none" : out;
}

/// Gap and axis-angle text of a closure at q: "gap 0.0523 m" or "gap 0 m, axis angle 0.1 rad".
std::string ClosureError(const ModelSpec& spec, const Eigen::VectorXd& q, const ClosureSpec& c) {
  std::string out = fmt::format("gap {:.3g} m", ClosureGap(spec, q, c));
  if (c.type == ClosureType::kHinge) {
    out += fmt::format(", axis angle {:.3g} rad", ClosureAxisAngle(spec, q, c));
  }
  return out;
}

bool Assembled(const ModelSpec& spec, const Eigen::VectorXd& q, const ClosureSpec& c) {
  return ClosureGap(spec, q, c) <= kClosureTolerance &&
         ClosureAxisAngle(spec, q, c) <= kClosureTolerance;
}

/// The columns `cols` of `m`.
Eigen::MatrixXd Columns(const Eigen::MatrixXd& m, const std::vector<int>& cols) {
  Eigen::MatrixXd out(m.rows(), static_cast<Eigen::Index>(cols.size()));
  for (size_t k = 0; k < cols.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = m.col(cols[k]);
  return out;
}

/// The dependent and the independent joints of a closure's loop with their `values`, as text.
struct LoopValues {
  std::string dependent, independent;
};
LoopValues LoopJointValues(const ModelSpec& spec, const ClosureSpec& c,
                           const Eigen::VectorXd& values, const char* per = "") {
  std::vector<int> dependent, independent;
  for (int j : ClosureLoopJoints(spec, c)) {
    (spec.joints[j].dependent ? dependent : independent).push_back(j);
  }
  return {JointValues(spec, dependent, values, per), JointValues(spec, independent, values, per)};
}

}  // namespace

Pose JointMotion(const JointSpec& joint, double qi) {
  Pose m;
  if (joint.type == JointType::kRevolute) {
    m.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(qi, joint.axis));
  } else {
    m.position = qi * joint.axis;
  }
  return m;
}

void ForwardKinematicsInto(const ModelSpec& spec, const Eigen::VectorXd& q,
                           std::vector<Pose>* poses) {
  for (size_t i = 0; i < spec.joints.size(); ++i) {
    const JointSpec& j = spec.joints[i];
    const Pose parent = j.parent < 0 ? Pose{} : (*poses)[j.parent];
    (*poses)[i] = parent * j.origin * JointMotion(j, q[i]);
  }
}

std::vector<Pose> ForwardKinematics(const ModelSpec& spec, const Eigen::VectorXd& q) {
  std::vector<Pose> poses(spec.bodies.size());
  ForwardKinematicsInto(spec, q, &poses);
  return poses;
}

Eigen::MatrixXd PointJacobian(const ModelSpec& spec, const Eigen::VectorXd& q, int body,
                              const Eigen::Vector3d& point) {
  return JacobianFromPoses(spec, ForwardKinematics(spec, q), body, point, /*angular=*/false);
}

void PointJacobianInto(const ModelSpec& spec, const std::vector<Pose>& poses, int body,
                       const Eigen::Vector3d& point, Eigen::Ref<Eigen::MatrixXd> jac) {
  jac.setZero();
  AddJacobianFromPoses(spec, poses, body, point, /*angular=*/false, Eigen::Matrix3d::Identity(),
                       jac);
}

Eigen::MatrixXd AngularJacobian(const ModelSpec& spec, const Eigen::VectorXd& q, int body) {
  return JacobianFromPoses(spec, ForwardKinematics(spec, q), body, Eigen::Vector3d::Zero(),
                           /*angular=*/true);
}

Eigen::Vector3d BodyMotion::PointVelocity(const Eigen::Vector3d& point) const {
  return origin_velocity + angular_velocity.cross(pose.orientation * point);
}

Eigen::Vector3d BodyMotion::PointAcceleration(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d s = pose.orientation * point;
  return origin_acceleration + angular_acceleration.cross(s) +
         angular_velocity.cross(angular_velocity.cross(s));
}

BodyMotion BodyMotionOf(const ModelSpec& spec, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& v, const Eigen::VectorXd& qdd, int body) {
  return Propagate(spec, q, &v, &qdd, body);
}

Eigen::Vector3d PointVelocity(const ModelSpec& spec, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& v, int body, const Eigen::Vector3d& point) {
  return Propagate(spec, q, &v, nullptr, body).PointVelocity(point);
}

Eigen::Vector3d PointAcceleration(const ModelSpec& spec, const Eigen::VectorXd& q,
                                  const Eigen::VectorXd& v, const Eigen::VectorXd& qdd, int body,
                                  const Eigen::Vector3d& point) {
  return Propagate(spec, q, &v, &qdd, body).PointAcceleration(point);
}

double KineticEnergy(const ModelSpec& spec, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  double energy = 0;
  for (int b = 0; b < spec.num_joints(); ++b) {
    const BodySpec& body = spec.bodies[b];
    const BodyMotion m = Propagate(spec, q, &v, nullptr, b);
    const Eigen::Vector3d v_com = m.PointVelocity(body.com);
    // w' R I R' w = (R' w)' I (R' w): the angular velocity in the body frame.
    const Eigen::Vector3d w_body = m.pose.orientation.conjugate() * m.angular_velocity;
    energy += 0.5 * body.mass * v_com.squaredNorm() + 0.5 * w_body.dot(body.inertia * w_body);
    // The joint's armature (reflected rotor inertia J on its own coordinate): 1/2 J v^2.
    energy += 0.5 * spec.joints[b].armature * v[b] * v[b];
  }
  return energy;
}

double GravityPotential(const ModelSpec& spec, const Eigen::VectorXd& q) {
  double energy = 0;
  for (int b = 0; b < spec.num_joints(); ++b) {
    const BodySpec& body = spec.bodies[b];
    energy -= body.mass * spec.gravity.dot(BodyPose(spec, q, b).Apply(body.com));
  }
  return energy;
}

void GravityGradientInto(const ModelSpec& spec, const std::vector<Pose>& poses,
                         Eigen::Ref<Eigen::VectorXd> gradient) {
  gradient.setZero();
  for (int b = 0; b < spec.num_joints(); ++b) {
    const BodySpec& body = spec.bodies[b];
    const Eigen::Vector3d force = body.mass * spec.gravity;  // N, world.
    const Eigen::Vector3d p = poses[b].Apply(body.com);
    // dV/dq_i = -force . dp/dq_i for every joint i on the body's path to the root.
    for (int i = b; i >= 0; i = spec.joints[i].parent) {
      const JointSpec& j = spec.joints[i];
      const Pose joint_frame = (j.parent < 0 ? Pose{} : poses[j.parent]) * j.origin;
      const Eigen::Vector3d axis = joint_frame.orientation * j.axis;
      const Eigen::Vector3d column = j.type == JointType::kRevolute
                                         ? Eigen::Vector3d(axis.cross(p - joint_frame.position))
                                         : axis;
      gradient[i] -= force.dot(column);
    }
  }
}

Eigen::VectorXd InitialPositions(const ModelSpec& spec) {
  Eigen::VectorXd q(spec.num_joints());
  for (int i = 0; i < spec.num_joints(); ++i) q[i] = spec.joints[i].initial;
  return q;
}

Eigen::VectorXd InitialRates(const ModelSpec& spec) {
  Eigen::VectorXd v(spec.num_joints());
  for (int i = 0; i < spec.num_joints(); ++i) v[i] = spec.joints[i].initial_rate;
  return v;
}

// ---- Loop closures ----

Eigen::Vector3d ClosurePointA(const ModelSpec& spec, const Eigen::VectorXd& q,
                              const ClosureSpec& closure) {
  return BodyPose(spec, q, closure.body_a).Apply(closure.point_a);
}

Eigen::Vector3d ClosurePointB(const ModelSpec& spec, const Eigen::VectorXd& q,
                              const ClosureSpec& closure) {
  return BodyPose(spec, q, closure.body_b).Apply(closure.point_b);
}

double ClosureGap(const ModelSpec& spec, const Eigen::VectorXd& q, const ClosureSpec& closure) {
  return (ClosurePointA(spec, q, closure) - ClosurePointB(spec, q, closure)).norm();
}

double ClosureAxisAngle(const ModelSpec& spec, const Eigen::VectorXd& q,
                        const ClosureSpec& closure) {
  if (closure.type != ClosureType::kHinge) return 0;
  Eigen::Vector3d u_a, u_b;
  ClosureAxes(spec, q, closure, &u_a, &u_b);
  return std::atan2(u_a.cross(u_b).norm(), u_a.dot(u_b));
}

std::vector<double> ClosureGaps(const ModelSpec& spec, const Eigen::VectorXd& q) {
  std::vector<double> gaps(spec.closures.size());
  for (size_t c = 0; c < gaps.size(); ++c) gaps[c] = ClosureGap(spec, q, spec.closures[c]);
  return gaps;
}

void ClosureGapsInto(const ModelSpec& spec, const Eigen::VectorXd& q,
                     Eigen::Ref<Eigen::VectorXd> gaps) {
  for (size_t c = 0; c < spec.closures.size(); ++c) {
    gaps[static_cast<Eigen::Index>(c)] = ClosureGap(spec, q, spec.closures[c]);
  }
}

int ClosureRows(const ModelSpec& spec) {
  int rows = 0;
  for (const ClosureSpec& c : spec.closures) rows += c.type == ClosureType::kHinge ? 6 : 3;
  return rows;
}

Eigen::VectorXd ClosureResidual(const ModelSpec& spec, const Eigen::VectorXd& q) {
  Eigen::VectorXd r(ClosureRows(spec));
  int row = 0;
  for (const ClosureSpec& c : spec.closures) {
    r.segment<3>(row) = ClosurePointA(spec, q, c) - ClosurePointB(spec, q, c);
    row += 3;
    if (c.type == ClosureType::kHinge) {
      Eigen::Vector3d u_a, u_b;
      ClosureAxes(spec, q, c, &u_a, &u_b);
      r.segment<3>(row) = u_a.cross(u_b);
      row += 3;
    }
  }
  return r;
}

Eigen::MatrixXd ClosureJacobian(const ModelSpec& spec, const Eigen::VectorXd& q) {
  const std::vector<Pose> poses = ForwardKinematics(spec, q);
  Eigen::MatrixXd jac(ClosureRows(spec), spec.num_joints());
  int row = 0;
  for (const ClosureSpec& c : spec.closures) {
    jac.middleRows<3>(row) = JacobianFromPoses(spec, poses, c.body_a, c.point_a, false) -
                             JacobianFromPoses(spec, poses, c.body_b, c.point_b, false);
    row += 3;
    if (c.type == ClosureType::kHinge) {
      // d(u_a x u_b)/dt = (w_a x u_a) x u_b + u_a x (w_b x u_b)
      //                 = [u_b]x [u_a]x w_a - [u_a]x [u_b]x w_b.
      Eigen::Vector3d u_a, u_b;
      ClosureAxes(spec, q, c, &u_a, &u_b);
      jac.middleRows<3>(row) =
          Skew(u_b) * Skew(u_a) * JacobianFromPoses(spec, poses, c.body_a, c.point_a, true) -
          Skew(u_a) * Skew(u_b) * JacobianFromPoses(spec, poses, c.body_b, c.point_b, true);
      row += 3;
    }
  }
  return jac;
}

void ClosureJacobianInto(const ModelSpec& spec, const Eigen::VectorXd& q, std::vector<Pose>* poses,
                         Eigen::Ref<Eigen::MatrixXd> jac) {
  ForwardKinematicsInto(spec, q, poses);
  jac.setZero();
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  int row = 0;
  for (const ClosureSpec& c : spec.closures) {
    AddJacobianFromPoses(spec, *poses, c.body_a, c.point_a, false, identity,
                         jac.middleRows(row, 3));
    AddJacobianFromPoses(spec, *poses, c.body_b, c.point_b, false, -identity,
                         jac.middleRows(row, 3));
    row += 3;
    if (c.type == ClosureType::kHinge) {
      // As ClosureJacobian: [u_b]x [u_a]x w_a - [u_a]x [u_b]x w_b.
      Eigen::Vector3d u_a, u_b;
      ClosureAxes(spec, q, c, &u_a, &u_b);
      const Eigen::Matrix3d weight_a = Skew(u_b) * Skew(u_a);
      const Eigen::Matrix3d weight_b = -(Skew(u_a) * Skew(u_b));
      AddJacobianFromPoses(spec, *poses, c.body_a, c.point_a, true, weight_a,
                           jac.middleRows(row, 3));
      AddJacobianFromPoses(spec, *poses, c.body_b, c.point_b, true, weight_b,
                           jac.middleRows(row, 3));
      row += 3;
    }
  }
}

void AssembleClosures(ModelSpec* spec) {
  if (spec->closures.empty()) return;
  spec->Validate();
  const ModelSpec& s = *spec;
  const int n = s.num_joints();
  std::vector<int> dependent, independent;
  for (int j = 0; j < n; ++j) (s.joints[j].dependent ? dependent : independent).push_back(j);

  // Positions: Gauss-Newton damped as Levenberg-Marquardt (a pure Gauss-Newton step explodes
  // near a stretched loop whose Jacobian is nearly singular): step = -(J'J + lambda D)^-1 J' r
  // with D the largest diagonal entry of J'J, lambda divided by 10 after a step that decreases
  // |r| and multiplied by 10 until one does. With lambda small it is Gauss-Newton (quadratic
  // near the solution; the zero out-of-plane rows of a planar loop are harmless). It ends when
  // no step decreases |r| any more: rounding, or the least-squares minimum of a loop that cannot
  // close. Revolute angles end within pi of their start (the residual is 2 pi periodic).
  const Eigen::VectorXd q_start = InitialPositions(s);
  Eigen::VectorXd q = q_start;
  constexpr int kMaxIterations = 200;
  constexpr double kMaxDamping = 1e12, kMinDamping = 1e-15;
  double damping = 1e-3;
  for (int iteration = 0; iteration < kMaxIterations && !dependent.empty(); ++iteration) {
    const Eigen::VectorXd residual = ClosureResidual(s, q);
    const double norm = residual.norm();
    if (norm == 0) break;
    const Eigen::MatrixXd jac = Columns(ClosureJacobian(s, q), dependent);
    const Eigen::MatrixXd normal = jac.transpose() * jac;
    const Eigen::VectorXd gradient = jac.transpose() * residual;
    const double diagonal = std::max(normal.diagonal().maxCoeff(), 1e-300);
    const Eigen::MatrixXd identity =
        Eigen::MatrixXd::Identity(normal.rows(), normal.cols());
    bool decreased = false;
    for (; damping <= kMaxDamping && !decreased; damping *= 10) {
      const Eigen::VectorXd step =
          -(normal + damping * diagonal * identity).ldlt().solve(gradient);
      Eigen::VectorXd trial = q;
      for (size_t k = 0; k < dependent.size(); ++k) trial[dependent[k]] += step[k];
      if (ClosureResidual(s, trial).norm() < norm) {
        q = trial;
        decreased = true;
      }
    }
    if (!decreased) break;
    damping = std::max(damping / 100, kMinDamping);  // The loop multiplied once more.
  }
  for (int j : dependent) {
    if (s.joints[j].type == JointType::kRevolute) {
      q[j] = q_start[j] + std::remainder(q[j] - q_start[j], 2 * std::numbers::pi);
    }
  }
  for (const ClosureSpec& c : s.closures) {
    if (Assembled(s, q, c)) continue;
    const LoopValues loop = LoopJointValues(s, c, q);
    throw ConfigError(fmt::format(
        "model '{}': closure '{}' cannot be assembled: {} left (allowed {:g}) after solving "
        "the dependent joints of its loop ({}) with the independent ones held at their initial "
        "values ({}); the loop cannot reach this configuration: check the link lengths, the "
        "closure points{} and the independent joints' initial values, or mark other joints "
        "dependent",
        s.name, c.name, ClosureError(s, q, c), kClosureTolerance, loop.dependent,
        loop.independent,
        c.type == ClosureType::kHinge ? " and axes (antiparallel axes do not count)" : ""));
  }

  // Rates: J_d v_d = -J_i v_i, minimum norm; the dependent joints must be determined.
  Eigen::VectorXd v = InitialRates(s);
  for (int j : dependent) v[j] = 0;
  const Eigen::MatrixXd jac = ClosureJacobian(s, q);
  if (!dependent.empty()) {
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(Columns(jac, dependent));
    cod.setThreshold(1e-9);  // Relative to the largest pivot: a numerically singular loop.
    if (cod.rank() < static_cast<Eigen::Index>(dependent.size())) {
      throw ConfigError(fmt::format(
          "model '{}': the closures do not determine every dependent joint at the assembled "
          "configuration (closure Jacobian rank {} for {} dependent joints: {}): the "
          "configuration is singular (e.g. a loop stretched straight), or a joint is marked "
          "dependent that its loop leaves free; change the independent joints' initial values, "
          "or make fewer joints dependent",
          s.name, cod.rank(), dependent.size(), JointValues(s, dependent, q)));
    }
    const Eigen::VectorXd v_dependent = cod.solve(-jac * v);
    for (size_t k = 0; k < dependent.size(); ++k) v[dependent[k]] = v_dependent[k];
  }
  const Eigen::VectorXd rate_residual = jac * v;
  const double rate_scale = std::max(1.0, (Columns(jac, independent) *
                                           InitialRates(s)(independent)).cwiseAbs().maxCoeff());
  Eigen::Index worst_row = 0;
  if (rate_residual.size() > 0 &&
      rate_residual.cwiseAbs().maxCoeff(&worst_row) > 1e-9 * rate_scale) {
    int closure = 0;
    bool axis_row = false;
    for (Eigen::Index row = worst_row; closure < static_cast<int>(s.closures.size()); ++closure) {
      const int rows = s.closures[closure].type == ClosureType::kHinge ? 6 : 3;
      if (row < rows) {
        axis_row = row >= 3;
        break;
      }
      row -= rows;
    }
    const ClosureSpec& c = s.closures[closure];
    const LoopValues loop = LoopJointValues(s, c, v, "/s");
    throw ConfigError(fmt::format(
        "model '{}': the independent joints' initial rates ({}) open closure '{}' at {:.3g} {} "
        "and its dependent joints ({}) cannot absorb it: the closure has more equations than "
        "dependent joints; give rates that keep the loop closed, or mark more joints of the "
        "loop dependent",
        s.name, loop.independent, c.name, std::abs(rate_residual[worst_row]),
        axis_row ? "rad/s" : "m/s", loop.dependent));
  }
  for (int j : dependent) {
    spec->joints[j].initial = q[j];
    spec->joints[j].initial_rate = v[j];
  }
}

void RequireAssembledClosures(const ModelSpec& spec, std::string_view engine) {
  const Eigen::VectorXd q = InitialPositions(spec);
  for (const ClosureSpec& c : spec.closures) {
    if (Assembled(spec, q, c)) continue;
    throw ConfigError(fmt::format(
        "model '{}': closure '{}' is not assembled at the joints' initial values ({}, allowed "
        "{:g}); the {} backend builds its closures at that configuration: solve the dependent "
        "joints' initial values with lb::AssembleClosures (models/kinematics.h) when building "
        "the spec",
        spec.name, c.name, ClosureError(spec, q, c), kClosureTolerance, engine));
  }
}

}  // namespace lb
