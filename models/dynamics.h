#pragma once
/// Dynamics: one realisation of a multibody model — everything between the held commands and
/// disturbances and the joint state. Every realisation of a model, engine or analytic
/// reference, has this one shape, behind the same MultibodyModel (models/model.h), so the
/// sensors, channel layouts and truth are the same code for all of them and the conformance
/// suite runs every check (kinematics, energy, engine vs reference) on every realisation.
///
/// - An engine realisation is EngineDynamics (models/engine_dynamics.h): the shared actuators
///   and force elements around the engine's Plant (rigid-body dynamics only).
/// - A model's analytic reference is written from the model's equations, not from the spec.
///   It integrates what it must integrate together for accuracy (e.g. a motor circuit, a
///   stiff shaft and friction bristles, or a linear system solved exactly); a model whose
///   shared elements need no such treatment may wrap its hand-derived rigid-body Plant in
///   EngineDynamics.
///
/// Layouts: commands u in the order of ActuatorCommandLayout(spec); disturbances w (and their
/// rates) in the order of ForceDisturbanceLayout(spec); actuator truth in the order of
/// ActuatorTruthLayout(spec). A realisation that does not use the shared classes reads these
/// layouts to place its values.
///
/// Step, the getters and GetActuatorTruth never allocate or throw.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "models/model_spec.h"

namespace lb {

class ForceElements;

class Dynamics {
 public:
  virtual ~Dynamics() = default;
  /// Engine (or method) name, version, precision and step.
  virtual std::string Describe() const = 0;
  /// Physics step h (s).
  virtual double step() const = 0;
  /// Internal states (motor currents, friction bristles, ...) back to their initial values and
  /// the joints at (q, v).
  virtual void Reset(const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& v) = 0;
  /// Moves the joints to (q, v) and keeps every internal state (tests of kinematics and
  /// energy).
  virtual void SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                             const Eigen::Ref<const Eigen::VectorXd>& v) = 0;
  /// Joint positions (rad or m; revolute angles multi-turn) and rates.
  virtual void GetJointState(Eigen::Ref<Eigen::VectorXd> q,
                             Eigen::Ref<Eigen::VectorXd> v) const = 0;
  /// Joint accelerations (rad/s^2 or m/s^2) after the last step. An engine's semi-implicit
  /// Euler step v_{k+1} = v_k + h a_k applies a_k = (v_{k+1} - v_k)/h exactly: EngineDynamics
  /// reports that (the acceleration the engine applied over the last step, from the forces at
  /// its start). An analytic reference reports the exact derivative of its equations at the
  /// current state with the last step's inputs held (a reference Plant inside EngineDynamics
  /// through Plant::GetJointAcceleration). Zero before the first step.
  virtual void GetJointAcceleration(Eigen::Ref<Eigen::VectorXd> qdd) const = 0;
  /// Advances exactly one step h with commands u held over it and disturbances w, with their
  /// exact rates w_rate, at the start of the step.
  virtual void Step(const Eigen::Ref<const Eigen::VectorXd>& u,
                    const Eigen::Ref<const Eigen::VectorXd>& w,
                    const Eigen::Ref<const Eigen::VectorXd>& w_rate) = 0;
  /// The actuators' truth values of the last step (ActuatorTruthLayout order).
  virtual void GetActuatorTruth(Eigen::Ref<Eigen::VectorXd> x) const = 0;
  /// World poses of every body frame (one per spec body, preallocated by the caller).
  virtual void GetBodyPoses(std::vector<Pose>* poses) const = 0;
  /// The shared force elements (models/forces.h) this realisation steps, whose internal
  /// states (a simulated hand's position and velocity) the model's force truth channels read;
  /// null if it runs no shared force elements. A model with a HandModel needs them.
  virtual const ForceElements* force_elements() const { return nullptr; }
};

}  // namespace lb
