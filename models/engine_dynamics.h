#pragma once
/// EngineDynamics: the realisation of a multibody model on a Plant — the shared actuators and
/// force elements turn the held commands and disturbances into joint efforts, and the Plant
/// (Bullet, ODE, or a hand-derived rigid-body reference) integrates the rigid-body dynamics
/// over one step.

#include <memory>

#include "models/actuators.h"
#include "models/dynamics.h"
#include "models/forces.h"
#include "models/plant.h"

namespace lb {

class EngineDynamics final : public Dynamics {
 public:
  /// `plant` integrates the rigid-body part of `spec` with the step h. Throws ConfigError if
  /// the plant does not match the spec.
  EngineDynamics(const ModelSpec& spec, std::unique_ptr<Plant> plant);

  std::string Describe() const override { return plant_->Describe(); }
  double step() const override { return plant_->step(); }
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             const Eigen::Ref<const Eigen::VectorXd>& v) override;
  void SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& v) override;
  void GetJointState(Eigen::Ref<Eigen::VectorXd> q,
                     Eigen::Ref<Eigen::VectorXd> v) const override;
  void GetJointAcceleration(Eigen::Ref<Eigen::VectorXd> qdd) const override;
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u,
            const Eigen::Ref<const Eigen::VectorXd>& w,
            const Eigen::Ref<const Eigen::VectorXd>& w_rate) override;
  void GetActuatorTruth(Eigen::Ref<Eigen::VectorXd> x) const override {
    actuators_.GetTruth(x);
  }
  void GetBodyPoses(std::vector<Pose>* poses) const override { plant_->GetBodyPoses(poses); }

  /// The rigid-body plant (benchmarks step it alone).
  Plant& plant() { return *plant_; }
  /// The force elements (energy checks read their potential energy).
  const ForceElements& forces() const { return forces_; }
  const ForceElements* force_elements() const override { return &forces_; }

 private:
  std::unique_ptr<Plant> plant_;
  Actuators actuators_;
  ForceElements forces_;
  // The plant's joint state, read once after every step (and after SetJointState): the state
  // the next step starts from and what GetJointState reports.
  Eigen::VectorXd q_, v_, tau_;
  Eigen::VectorXd v_start_;  // the rates at the start of the last step
  bool stepped_ = false;
};

}  // namespace lb
