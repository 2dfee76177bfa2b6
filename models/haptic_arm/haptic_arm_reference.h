#pragma once
/// The haptic arm's analytic reference: the closed-form M(theta), C(theta, theta'), N(theta) of
/// Cavusoglu, Feygin & Tendick (Presence 11(6), 2002; haptic_arm_dynamics.h) plus the reflected
/// rotor inertia, integrated with classical RK4 on the three independent coordinates.

#include <memory>

#include "models/dynamics.h"
#include "models/haptic_arm/haptic_arm.h"
#include "models/plant.h"

namespace lb {

/// A Plant on the spec's 5-joint tree interface (joint1..3, elbow, coupler_joint). It
/// integrates theta = (q0, q1, q2) with RK4 from M = HapticArmMass + diag(armature),
/// C = HapticArmCoriolis, N = HapticArmGravity; a tree effort vector tau maps onto theta as
/// tau_ind + S^T tau_dep with the parallelogram relation q_elbow = theta3 - theta2,
/// q_coupler = theta2 - theta3 (S = d q_dep / d theta); the dependent joints are reported from
/// the same relation and the body poses are computed in closed form from the geometry. The
/// joint travel stops (the model's lower_limits, upper_limits, stop_stiffness, stop_damping)
/// act inside the RK4 stages. The parameters are the model's; nothing is read from the spec.
std::unique_ptr<Plant> MakeHapticArmReferencePlant(const HapticArmModelParams& p, double step);

/// The reference plant behind the shared actuators and force elements of `spec` (all but the
/// travel stops, which the plant integrates itself).
std::unique_ptr<Dynamics> MakeHapticArmReference(const HapticArmModelParams& p,
                                                 const ModelSpec& spec, double step);

/// The world poses of the five body frames at theta, in closed form (base, upper_arm,
/// rear_crank, forearm, coupler), written from the geometry of README.md "Body placement".
void HapticArmBodyPoses(const HapticArmModelParams& p, const Eigen::Vector3d& theta,
                        std::vector<Pose>* poses);

}  // namespace lb
