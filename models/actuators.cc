#include "models/actuators.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "bench/core/error.h"

namespace lb {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The effort channel every actuator reports first.
Channel EffortTruth(const JointSpec& joint) {
  return {"x/" + joint.name + "/effort", EffortUnit(joint.type), -kInf, kInf,
          "actuator effort applied at " + joint.name + " (after limits)"};
}

}  // namespace

Channel EffortSourceActuator::command() const {
  return {spec_.command, EffortUnit(joint_.type), -spec_.effort_limit, spec_.effort_limit,
          "effort command at " + joint_.name};
}

std::vector<Channel> EffortSourceActuator::truth() const { return {EffortTruth(joint_)}; }

DcMotorActuator::DcMotorActuator(const JointSpec& joint, const ActuatorSpec& spec,
                                 const DcMotor& motor, double h)
    : joint_(joint), spec_(spec), motor_(motor) {
  const double tau_e = motor.inductance / motor.resistance;
  decay_ = std::exp(-h * motor.resistance / motor.inductance);
  average_ = tau_e / h * (1 - decay_);
}

Channel DcMotorActuator::command() const {
  return {spec_.command, "V", -motor_.voltage_limit, motor_.voltage_limit,
          "drive voltage of the motor at " + joint_.name};
}

std::vector<Channel> DcMotorActuator::truth() const {
  return {EffortTruth(joint_),
          {"x/" + joint_.name + "/current", "A", -kInf, kInf,
           "motor armature current at " + joint_.name}};
}

HydraulicValveActuator::HydraulicValveActuator(const JointSpec& joint, const ActuatorSpec& spec,
                                               const HydraulicValve& valve, double h)
    : joint_(joint), spec_(spec), valve_(valve) {
  substeps_ = std::max(1, static_cast<int>(std::ceil(h / valve.max_substep - 1e-9)));
  dt_ = h / substeps_;
  decay_half_ = std::exp(-0.5 * dt_ / valve.spool_time_constant);
  decay_ = decay_half_ * decay_half_;
}

double HydraulicValveActuator::Step(double command, double q, double v) {
  const double limit = valve_.spool_limit;
  const double area = valve_.piston_area;
  const bool force_loop = valve_.force_loop_gain > 0;
  const double column = valve_.alpha * area;  // Pa/m: the oil column's compression per metre
  // The last step moved the joint to q_end_ with its start rate held; the engine moved it to
  // q. The compression term -alpha A (q - q_ref) follows the joint's true position.
  double p = started_ ? pressure_ - column * (q - q_end_) : pressure_;
  double x = spool_;
  double integral = 0;  // of P_L over the step, Pa*s
  for (int k = 0; k < substeps_; ++k) {
    // The spool target k_v u with u held over the sub-step: the valve drive itself, or the
    // force loop's K_f (F_des - A P_L) (k_v cancels).
    const double target = force_loop ? valve_.force_loop_gain * (command - area * p)
                                     : valve_.valve_gain * command;
    const double x_half = std::clamp(target + (x - target) * decay_half_, -limit, limit);
    const double x_end = std::clamp(target + (x - target) * decay_, -limit, limit);
    // RK4 on P_L, and on its integral (d/dt of the integral is P_L: the stage values).
    const double k1 = PressureRate(p, x, v);
    const double p2 = p + 0.5 * dt_ * k1;
    const double k2 = PressureRate(p2, x_half, v);
    const double p3 = p + 0.5 * dt_ * k2;
    const double k3 = PressureRate(p3, x_half, v);
    const double p4 = p + dt_ * k3;
    const double k4 = PressureRate(p4, x_end, v);
    const double p_end = p + dt_ / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    integral += dt_ / 6 * (p + 2 * p2 + 2 * p3 + p4);
    p = p_end;
    x = x_end;
  }
  pressure_ = p;
  spool_ = x;
  q_end_ = q + v * dt_ * substeps_;
  started_ = true;
  // The flow part at its step average; the oil column's spring part at the step's start
  // position (A times the average P_L plus alpha A v h / 2), as the engines apply a spring.
  const double h = dt_ * substeps_;
  const double average = integral / h + 0.5 * column * v * h;
  effort_ = std::clamp(area * average, -spec_.effort_limit, spec_.effort_limit);
  return effort_;
}

Channel HydraulicValveActuator::command() const {
  if (valve_.force_loop_gain > 0) {
    const double f_max = std::min(spec_.effort_limit, valve_.piston_area * valve_.supply_pressure);
    return {spec_.command, "N", -f_max, f_max,
            "desired force of the hydraulic actuator at " + joint_.name +
                " (inner force loop on the valve)"};
  }
  const double u_max = valve_.spool_limit / valve_.valve_gain;
  return {spec_.command, "-", -u_max, u_max,
          fmt::format("valve drive of the hydraulic actuator at {} (spool target {:g} m per "
                      "unit; the spool saturates at +-{:g})",
                      joint_.name, valve_.valve_gain, u_max)};
}

std::vector<Channel> HydraulicValveActuator::truth() const {
  return {EffortTruth(joint_),
          {"x/" + joint_.name + "/pressure", "Pa", -kInf, kInf,
           "load (differential) pressure P_L of the cylinder at " + joint_.name},
          {"x/" + joint_.name + "/spool", "m", -valve_.spool_limit, valve_.spool_limit,
           "spool opening x_v of the valve at " + joint_.name},
          {"x/" + joint_.name + "/flow", "m^3/s", -kInf, kInf,
           "load flow Q_L through the valve at " + joint_.name +
               " (the supply delivers |Q_L| at P_s: hydraulic power P_s |Q_L|)"}};
}

Channel CurrentAmplifierActuator::command() const {
  return {spec_.command, EffortUnit(joint_.type), -max_effort(), max_effort(),
          fmt::format("effort wanted at {} (a current amplifier drives the motor with "
                      "u / (K_t gear), K_t gear = {:g} {}/A, limited to +-{:g} A)",
                      joint_.name, torque_per_amp_, EffortUnit(joint_.type), current_limit_)};
}

std::vector<Channel> CurrentAmplifierActuator::truth() const {
  return {EffortTruth(joint_),
          {"x/" + joint_.name + "/current", "A", -current_limit_, current_limit_,
           "motor current set by the current amplifier at " + joint_.name}};
}

ActuatorState MakeActuator(const ModelSpec& spec, const ActuatorSpec& actuator, double h) {
  if (actuator.joint < 0 || actuator.joint >= spec.num_joints()) {
    throw ConfigError(fmt::format("model '{}': actuator {} refers to joint {} (model has {})",
                                  spec.name, actuator.command, actuator.joint, spec.num_joints()));
  }
  if (!(h > 0) || !std::isfinite(h)) {
    throw ConfigError(fmt::format("model '{}': physics step must be > 0 s, got {:g}", spec.name, h));
  }
  const JointSpec& joint = spec.joints[actuator.joint];
  return std::visit(
      [&](const auto& type) -> ActuatorState {
        using T = std::decay_t<decltype(type)>;
        if constexpr (std::is_same_v<T, DcMotor>) {
          return DcMotorActuator(joint, actuator, type, h);
        } else if constexpr (std::is_same_v<T, HydraulicValve>) {
          return HydraulicValveActuator(joint, actuator, type, h);
        } else if constexpr (std::is_same_v<T, CurrentAmplifier>) {
          if (!(type.torque_constant > 0) || !std::isfinite(type.torque_constant) ||
              !(type.current_limit > 0)) {
            throw ConfigError(fmt::format(
                "model '{}': actuator {}: current amplifier needs torque_constant > 0 (N*m/A, "
                "finite) and current_limit > 0 (A), got {:g} and {:g}",
                spec.name, actuator.command, type.torque_constant, type.current_limit));
          }
          return CurrentAmplifierActuator(joint, actuator, type);
        } else {
          return EffortSourceActuator(joint, actuator);
        }
      },
      actuator.type);
}

Actuators::Actuators(const ModelSpec& spec, double h) {
  for (const ActuatorSpec& a : spec.actuators) {
    actuators_.push_back(MakeActuator(spec, a, h));
    joint_.push_back(a.joint);
    commands_.Add(std::visit([](const auto& x) { return x.command(); }, actuators_.back()));
    const std::vector<Channel> truth =
        std::visit([](const auto& x) { return x.truth(); }, actuators_.back());
    truth_offset_.push_back(truth_.size());
    for (const Channel& c : truth) truth_.Add(c);
  }
  truth_values_.assign(truth_.size(), 0.0);
}

void Actuators::Reset() {
  for (size_t a = 0; a < actuators_.size(); ++a) {
    std::visit(
        [&](auto& x) {
          x.Reset();
          x.GetTruth(truth_values_.data() + truth_offset_[a]);
        },
        actuators_[a]);
  }
}

SignalLayout ActuatorCommandLayout(const ModelSpec& spec) { return Actuators(spec, 1).commands(); }

SignalLayout ActuatorTruthLayout(const ModelSpec& spec) { return Actuators(spec, 1).truth(); }

}  // namespace lb
