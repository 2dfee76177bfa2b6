#include "models/model.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "bench/core/error.h"
#include "models/actuators.h"
#include "models/forces.h"
#include "models/kinematics.h"

namespace lb {

MultibodyModel::MultibodyModel(ModelSpec spec, std::unique_ptr<Dynamics> dynamics, uint64_t seed)
    : spec_((spec.Validate(), std::move(spec))),
      dynamics_(std::move(dynamics)),
      sensors_(spec_, dynamics_->step(), seed),
      commands_(ActuatorCommandLayout(spec_)),
      disturbances_(ForceDisturbanceLayout(spec_)) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int n = spec_.num_joints();
  for (const JointSpec& j : spec_.joints) {
    truth_.Add({"x/" + j.name + "/" + PositionQuantity(j.type), PositionUnit(j.type), -kInf,
                kInf, "true position of " + j.name});
    truth_.Add({"x/" + j.name + "/" + RateQuantity(j.type), RateUnit(j.type), -kInf, kInf,
                "true rate of " + j.name});
  }
  const SignalLayout actuator_truth = ActuatorTruthLayout(spec_);
  actuator_truth_ = actuator_truth.size();
  for (const Channel& c : actuator_truth.channels()) truth_.Add(c);
  state_truth_ = truth_.size();
  for (const PointSpec& p : spec_.points) {
    for (const char* axis : {"x", "y", "z"}) {
      truth_.Add({"x/" + p.name + "/" + axis, "m", -kInf, kInf,
                  std::string("world ") + axis + " of " + p.name});
    }
  }
  for (const ClosureSpec& c : spec_.closures) {
    truth_.Add({"x/" + c.name + "/gap", "m", 0, kInf,
                "distance between the two points the loop closure " + c.name +
                    " joins (constraint drift; 0 = closed)"});
  }
  for (const Channel& c : sensors_.truth_layout().channels()) truth_.Add(c);
  for (const SensorSpec& s : spec_.sensors) {
    reads_actuators_ |= std::holds_alternative<ActuatorTruthSensorSpec>(s);
    if (const auto* a = std::get_if<AccelerometerSpec>(&s)) {
      truth_reads_acceleration_ |= !a->truth.empty();
    }
  }
  for (const ForceElement& f : spec_.forces) {
    const auto* d = std::get_if<DrivenSpring>(&f);
    if (d == nullptr || d->name.empty()) continue;
    loads_.push_back(*d);
    load_w_.push_back(disturbances_.Require(d->disturbance, "driven spring load"));
    const JointSpec& j = spec_.joints[d->joint];
    truth_.Add({"x/" + d->name + "/load", EffortUnit(j.type), -kInf, kInf,
                fmt::format("effort of the {}driven spring {} on {} along +axis (a tyre's "
                            "normal force, preload included; < 0 = pulling)",
                            d->unilateral ? "unilateral " : "", d->name, j.name)});
  }
  const SignalLayout force_truth = ForceTruthLayout(spec_);
  force_truth_ = force_truth.size();
  for (const Channel& c : force_truth.channels()) truth_.Add(c);
  if (force_truth_ > 0 && dynamics_->force_elements() == nullptr) {
    own_forces_ = std::make_unique<ForceElements>(spec_, disturbances_, dynamics_->step());
    if (own_forces_->has_hands()) {
      throw ConfigError(fmt::format(
          "model '{}': the realisation '{}' does not run the shared force elements, so it has "
          "no state for the simulated hand (HandModel); run the hand on a realisation that does "
          "(the engines' EngineDynamics)",
          spec_.name, dynamics_->Describe()));
    }
  }
  w_.setZero(disturbances_.size());
  w_rate_.setZero(disturbances_.size());
  actuator_x_.setZero(actuator_truth_);
  q0_ = InitialPositions(spec_);
  v0_ = InitialRates(spec_);
  q_.setZero(n);
  v_.setZero(n);
  qdd_.setZero(n);
  poses_.resize(spec_.bodies.size());
  Reset();
}

void MultibodyModel::Reset() {
  dynamics_->Reset(q0_, v0_);
  sensors_.Reset();
  w_.setZero();
  w_rate_.setZero();
}

void MultibodyModel::Step(const Eigen::Ref<const Eigen::VectorXd>& u,
                          const Eigen::Ref<const Eigen::VectorXd>& w,
                          const Eigen::Ref<const Eigen::VectorXd>& w_rate) {
  dynamics_->Step(u, w, w_rate);
  sensors_.CountStep();
}

void MultibodyModel::Measure(Eigen::Ref<Eigen::VectorXd> y) {
  dynamics_->GetJointState(q_, v_);
  if (sensors_.needs_acceleration()) dynamics_->GetJointAcceleration(qdd_);
  if (reads_actuators_) dynamics_->GetActuatorTruth(actuator_x_);
  sensors_.Measure({&q_, &v_, &qdd_, &w_, &actuator_x_}, y);
}

void MultibodyModel::GetStateTruth(Eigen::Ref<Eigen::VectorXd> x) const {
  dynamics_->GetJointState(q_, v_);
  int k = 0;
  for (int j = 0; j < spec_.num_joints(); ++j) {
    x[k++] = q_[j];
    x[k++] = v_[j];
  }
  dynamics_->GetActuatorTruth(x.segment(k, actuator_truth_));
}

void MultibodyModel::GetTruth(Eigen::Ref<Eigen::VectorXd> x) const {
  GetStateTruth(x.head(state_truth_));
  int k = state_truth_;
  if (!spec_.points.empty()) {
    ForwardKinematicsInto(spec_, q_, &poses_);
    for (const PointSpec& p : spec_.points) {
      const Eigen::Vector3d world = poses_[p.body].Apply(p.point);
      x[k++] = world.x();
      x[k++] = world.y();
      x[k++] = world.z();
    }
  }
  if (!spec_.closures.empty()) {
    ClosureGapsInto(spec_, q_, x.segment(k, static_cast<Eigen::Index>(spec_.closures.size())));
    k += static_cast<int>(spec_.closures.size());
  }
  const int derived = sensors_.truth_layout().size();
  if (derived > 0) {
    if (truth_reads_acceleration_) dynamics_->GetJointAcceleration(qdd_);
    sensors_.Truth({&q_, &v_, &qdd_, &w_, nullptr}, x.segment(k, derived));
    k += derived;
  }
  for (size_t i = 0; i < loads_.size(); ++i) {
    const DrivenSpring& d = loads_[i];
    x[k++] = DrivenSpringEffort(d, q_[d.joint], v_[d.joint], w_[load_w_[i]], w_rate_[load_w_[i]]);
  }
  if (force_truth_ > 0) {
    const ForceElements* forces =
        own_forces_ ? own_forces_.get() : dynamics_->force_elements();
    forces->Truth(q_, v_, w_, w_rate_, x.segment(k, force_truth_));
    k += force_truth_;
  }
}

}  // namespace lb
