#pragma once
// Test specs of the encoder-kinematics tests: a planar 2-link arm (a tree) and a 3-DOF arm whose
// elbow is driven through a parallelogram (the PHANToM's topology), both with motor encoders.

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "models/kinematics.h"
#include "models/model_spec.h"

namespace lb::testing {

inline BodySpec ArmBody(const std::string& name, double mass, const Eigen::Vector3d& com) {
  BodySpec b;
  b.name = name;
  b.mass = mass;
  b.com = com;
  b.inertia = Eigen::Vector3d(2e-4, 3e-4, 4e-4).asDiagonal();
  return b;
}

inline JointSpec ArmJoint(const std::string& name, int parent, const Eigen::Vector3d& origin,
                          const Eigen::Vector3d& axis, bool dependent = false) {
  JointSpec j;
  j.name = name;
  j.parent = parent;
  j.origin.position = origin;
  j.axis = axis;
  j.dependent = dependent;
  return j;
}

// ---- Planar 2-link arm: joints about +z, links along their x, gravity -y ----
inline constexpr double kLink1 = 0.3, kLink2 = 0.25;  // m
inline constexpr double kCom1 = 0.12, kCom2 = 0.1;    // m, along the links
inline constexpr double kMass1 = 0.8, kMass2 = 0.5;   // kg
inline constexpr double kArmGravity = 9.81;           // m/s^2

inline ModelSpec TwoLinkArm() {
  ModelSpec s;
  s.name = "two_link_arm";
  s.gravity = Eigen::Vector3d(0, -kArmGravity, 0);
  s.bodies = {ArmBody("link1", kMass1, {kCom1, 0, 0}), ArmBody("link2", kMass2, {kCom2, 0, 0})};
  s.joints = {ArmJoint("shoulder", -1, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()),
              ArmJoint("elbow", 0, {kLink1, 0, 0}, Eigen::Vector3d::UnitZ())};
  return s;
}

// ---- The parallelogram arm ----
//
// World y up. "yaw" turns the base about +y; in the base's y-z plane, with every loop joint
// about the base's +x: "shoulder" carries the upper arm (length kUpper along its +y at 0),
// "crank" the rear crank (kCrank along its -z, a counterweight behind), "forearm_joint" (dependent)
// the forearm from the upper arm's end (tip kFore along its +z, its rear end kCrank along -z),
// "coupler_joint" (dependent) the coupler from the crank's end (kUpper along its +y); the
// closure "parallelogram" (kPoint, 3 rows on a planar loop: rank 2) joins the coupler's end to
// the forearm's rear end. Assembled: q_forearm = q_crank - q_shoulder, q_coupler = -q_forearm
// (exactly: the forearm keeps the crank's absolute angle), singular where the upper arm and the
// crank align (q_crank - q_shoulder = +-pi/2).
inline constexpr double kUpper = 0.14, kFore = 0.16, kCrank = 0.05;  // m

inline ModelSpec ParallelogramArm(double yaw, double shoulder, double crank) {
  ModelSpec s;
  s.name = "parallelogram_arm";
  s.gravity = Eigen::Vector3d(0, -kArmGravity, 0);
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  s.bodies = {
      ArmBody("base", 1.0, {0.01, 0.02, 0.0}), ArmBody("upper_arm", 0.07, {0.0, 0.07, 0.002}),
      ArmBody("rear_crank", 0.2, {0.0, 0.003, 0.02}),  // counterweight behind (+z)
      ArmBody("forearm", 0.06, {0.0, 0.004, 0.05}), ArmBody("coupler", 0.03, {0.0, 0.07, 0.0})};
  s.joints = {ArmJoint("yaw", -1, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY()),
              ArmJoint("shoulder", 0, {0, 0.05, 0}, x), ArmJoint("crank", 0, {0, 0.05, 0}, x),
              ArmJoint("forearm_joint", 1, {0, kUpper, 0}, x, true),
              ArmJoint("coupler_joint", 2, {0, 0, -kCrank}, x, true)};
  s.joints[0].initial = yaw;
  s.joints[1].initial = shoulder;
  s.joints[2].initial = crank;
  s.joints[3].initial = crank - shoulder + 0.05;  // off, for AssembleClosures
  s.joints[4].initial = shoulder - crank - 0.05;
  ClosureSpec c;
  c.name = "parallelogram";
  c.body_a = 4;
  c.point_a = {0, kUpper, 0};
  c.body_b = 3;
  c.point_b = {0, 0, -kCrank};
  s.closures = {c};
  AssembleClosures(&s);
  return s;
}

/// The assembled configuration of ParallelogramArm at the independent angles (exact relation).
inline Eigen::VectorXd ParallelogramArmConfiguration(double yaw, double shoulder, double crank) {
  Eigen::VectorXd q(5);
  q << yaw, shoulder, crank, crank - shoulder, shoulder - crank;
  return q;
}

inline Eigen::Vector3d ParallelogramArmTipOffset() { return {0, 0, kFore}; }  // forearm frame

}  // namespace lb::testing
