#pragma once
/// Actuators: shared code outside the engine seam. Each actuator type of the spec
/// (ActuatorType: an effort source, a DC motor, ...) is a class here that owns its state, its
/// parameters and its integration over one physics step, with the same members:
///
///   Channel command() const;               the command channel (unit and limits by type)
///   std::vector<Channel> truth() const;    its truth channels, x/<joint>/effort first
///   void Reset();                          back to the initial state
///   double Step(double command, double q, double v);
///                                          one physics step with `command` held and the joint
///                                          at (q, v) at its start; returns the joint effort
///                                          over the step (N*m or N; a state-carrying
///                                          actuator's exact average over the step)
///   void GetTruth(double* x) const;        truth().size() values, the last step's effort first
///
/// and Actuators steps them all (statically dispatched: no virtual call in the step loop).
/// Adding a type means a struct in model_spec.h, a class here, its alternative in
/// ActuatorState and a line in MakeActuator — nothing in the model, the engines or the runner
/// (the hydraulic valve-cylinder, with its RK4 sub-steps, was added that way). Step and
/// GetTruth never allocate or throw.

#include <algorithm>
#include <cmath>
#include <variant>
#include <vector>

#include "bench/core/signal.h"
#include "models/model_spec.h"

namespace lb {

/// An ideal torque or force source: effort = command, clamped to +-effort_limit.
class EffortSourceActuator {
 public:
  EffortSourceActuator(const JointSpec& joint, const ActuatorSpec& spec)
      : joint_(joint), spec_(spec) {}
  Channel command() const;
  std::vector<Channel> truth() const;
  void Reset() { effort_ = 0; }
  double Step(double command, double /*q*/, double /*v*/) {
    effort_ = std::clamp(command, -spec_.effort_limit, spec_.effort_limit);
    return effort_;
  }
  void GetTruth(double* x) const { x[0] = effort_; }

 private:
  JointSpec joint_;
  ActuatorSpec spec_;
  double effort_ = 0;
};

/// A DC motor: L di/dt = V - R i - K_b gear v, effort = K_t gear i (clamped to the effort
/// limit). The circuit is linear in i: with V and v held over the step it is integrated exactly
/// (exponential decay toward i_inf = (V - K_b gear v)/R), stable at any h; the effort applied
/// over the step is the exact step-average current's. Truth: effort, current (A).
class DcMotorActuator {
 public:
  DcMotorActuator(const JointSpec& joint, const ActuatorSpec& spec, const DcMotor& motor,
                  double h);
  Channel command() const;
  std::vector<Channel> truth() const;
  void Reset() { current_ = effort_ = 0; }
  double Step(double command, double /*q*/, double v) {
    const double voltage = std::clamp(command, -motor_.voltage_limit, motor_.voltage_limit);
    const double emf = motor_.back_emf_constant * spec_.gear * v;
    const double i_inf = (voltage - emf) / motor_.resistance;
    const double i0 = current_;
    const double i_avg = i_inf + (i0 - i_inf) * average_;
    current_ = i_inf + (i0 - i_inf) * decay_;
    effort_ = std::clamp(motor_.torque_constant * spec_.gear * i_avg, -spec_.effort_limit,
                         spec_.effort_limit);
    return effort_;
  }
  void GetTruth(double* x) const {
    x[0] = effort_;
    x[1] = current_;
  }

 private:
  JointSpec joint_;
  ActuatorSpec spec_;
  DcMotor motor_;
  double decay_ = 0;    // e^{-hR/L}: the current's decay over one step
  double average_ = 0;  // (L/R)/h (1 - decay): the step-average weight
  double current_ = 0, effort_ = 0;
};

/// A hydraulic valve-cylinder (HydraulicValve in models/model_spec.h): states P_L (Pa) and the
/// spool x_v (m), the joint rate v held over the physics step h. Integration: n =
/// ceil(h / max_substep) equal sub-steps; in each, the valve drive u is evaluated once at the
/// sub-step's start (the command, or the inner force loop's (K_f / k_v)(F_des - A P_L)), the
/// spool's linear equation is solved exactly with u held (x_v clamped to +-spool_limit: the
/// clamped exponential, exact because the unclamped one is monotone), and P_L is advanced by
/// classical RK4 with the spool at the stage times. The flow term uses sgn(D) sqrt|D|, finite
/// for every state (no NaN through D = 0 or beyond P_s).
/// The oil column is a stiff spring (alpha A^2 = 5e6 N/m in the quarter car) that the engine
/// integrates with the actuator's effort held over the step. Its compression term
/// -alpha A v follows the joint's true position: each step starts from the pressure the
/// last one ended with, corrected by -alpha A (q - q_predicted) for where the engine actually
/// put the joint; and the effort is A times the step-average P_L plus alpha A^2 v h / 2, i.e.
/// the flow part at its step average and the spring part at the step's start position, as
/// the engines apply every spring. (A plain step average with v held lags the position by a
/// step: an anti-damping alpha A^2 h / 2 = 2500 N*s/m at h = 1 ms, more than the car's
/// damper, and the valve-locked car drifts away from rest. Held this way the column is as
/// neutral as a JointSpringDamper under semi-implicit Euler: stable for omega h < 2.) The
/// effort is clamped to the effort limit.
/// Accuracy (tests/models/actuators_test.cc, against RK4 at 1e-8 s with v held): pressure and
/// step-average force to 1e-9 of P_s and A P_s away from D = 0 at the default 1e-5 s sub-step;
/// within about 1.5 kPa of D = 0 the flow's infinite slope (local stiffness
/// gamma |x_v| / (2 sqrt|D|)) exceeds RK4's stability bound and P_L jitters about P_s by at
/// most that much (1.4e-4 of P_s), bounded and finite. Truth: effort (N), pressure P_L (Pa, at
/// the step's end with the rate held), spool x_v (m).
class HydraulicValveActuator {
 public:
  HydraulicValveActuator(const JointSpec& joint, const ActuatorSpec& spec,
                         const HydraulicValve& valve, double h);
  Channel command() const;
  std::vector<Channel> truth() const;
  void Reset() {
    pressure_ = spool_ = effort_ = 0;
    started_ = false;
  }
  double Step(double command, double q, double v);
  void GetTruth(double* x) const {
    x[0] = effort_;
    x[1] = pressure_;
    x[2] = spool_;
    x[3] = LoadFlow(pressure_, spool_);
  }
  /// The state (tests, and realisations that must start from a given pressure or spool).
  void SetState(double pressure, double spool) {
    pressure_ = pressure;
    started_ = false;
    spool_ = std::clamp(spool, -valve_.spool_limit, valve_.spool_limit);
  }
  /// dP_L/dt (Pa/s) at pressure p, spool x and joint rate v (the equation above).
  double PressureRate(double p, double x, double v) const {
    const double d = valve_.supply_pressure - (x > 0 ? p : x < 0 ? -p : 0.0);
    const double flow = valve_.gamma * x * (d >= 0 ? std::sqrt(d) : -std::sqrt(-d));
    return -valve_.beta * p - valve_.alpha * valve_.piston_area * v + flow;
  }
  /// The load flow through the valve (m^3/s) at pressure p and spool x: the flow term of
  /// dP_L/dt over alpha, Q_L = (gamma / alpha) x sgn(D) sqrt|D| (0 if alpha = 0).
  double LoadFlow(double p, double x) const {
    if (!(valve_.alpha > 0)) return 0.0;
    const double d = valve_.supply_pressure - (x > 0 ? p : x < 0 ? -p : 0.0);
    return valve_.gamma / valve_.alpha * x * (d >= 0 ? std::sqrt(d) : -std::sqrt(-d));
  }
  int substeps() const { return substeps_; }

 private:
  JointSpec joint_;
  ActuatorSpec spec_;
  HydraulicValve valve_;
  int substeps_ = 1;
  double dt_ = 0;                       // s, sub-step
  double decay_half_ = 0, decay_ = 0;   // e^{-dt/(2 tau)}, e^{-dt/tau}
  double pressure_ = 0, spool_ = 0, effort_ = 0;
  double q_end_ = 0;      // m: where the last step left the joint (its start rate held)
  bool started_ = false;  // false until the first step after Reset or SetState
};

/// A motor on a current-command (transconductance) amplifier through the transmission `gear`
/// (CurrentAmplifier in models/model_spec.h): the command is the joint effort wanted u (N*m or
/// N); the amplifier sets the current at once, i = clamp(u / (K_t gear), +-current_limit)
/// (A), further limited so that |K_t gear i| <= effort_limit, and the effort is K_t gear i.
/// Stateless (the amplifier's bandwidth is taken as infinite). Truth: effort, current (A).
class CurrentAmplifierActuator {
 public:
  CurrentAmplifierActuator(const JointSpec& joint, const ActuatorSpec& spec,
                           const CurrentAmplifier& amplifier)
      : joint_(joint),
        spec_(spec),
        torque_per_amp_(amplifier.torque_constant * spec.gear),
        current_limit_(std::min(amplifier.current_limit, spec.effort_limit / torque_per_amp_)) {}
  Channel command() const;
  std::vector<Channel> truth() const;
  void Reset() { current_ = effort_ = 0; }
  double Step(double command, double /*q*/, double /*v*/) {
    current_ = std::clamp(command / torque_per_amp_, -current_limit_, current_limit_);
    effort_ = torque_per_amp_ * current_;
    return effort_;
  }
  void GetTruth(double* x) const {
    x[0] = effort_;
    x[1] = current_;
  }
  /// The largest |effort| it gives (N*m or N): K_t gear times the effective current limit.
  double max_effort() const { return torque_per_amp_ * current_limit_; }

 private:
  JointSpec joint_;
  ActuatorSpec spec_;
  double torque_per_amp_;  // K_t gear: joint effort per ampere
  double current_limit_;   // A: the amplifier's, or the effort limit's if lower
  double current_ = 0, effort_ = 0;
};

/// One actuator of any type.
using ActuatorState = std::variant<EffortSourceActuator, DcMotorActuator, HydraulicValveActuator,
                                   CurrentAmplifierActuator>;

/// The actuator of `actuator` (of `spec`) for the physics step h (s). Throws ConfigError.
ActuatorState MakeActuator(const ModelSpec& spec, const ActuatorSpec& actuator, double h);

/// Every actuator of `spec`, in spec order, with the command layout (u/...) they define and
/// the concatenation of their truth channels.
class Actuators {
 public:
  Actuators(const ModelSpec& spec, double h);
  const SignalLayout& commands() const { return commands_; }
  const SignalLayout& truth() const { return truth_; }
  void Reset();
  /// Steps every actuator with its command u[a] and the state of its joint; adds each effort
  /// to tau[joint] (tau holds one entry per joint). No allocation.
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::VectorXd& q,
            const Eigen::VectorXd& v, Eigen::VectorXd* tau) {
    for (size_t a = 0; a < actuators_.size(); ++a) {
      const int j = joint_[a];
      const double command = u[static_cast<Eigen::Index>(a)];
      double* truth = truth_values_.data() + truth_offset_[a];
      (*tau)[j] += std::visit(
          [&](auto& x) {
            const double effort = x.Step(command, q[j], v[j]);
            x.GetTruth(truth);
            return effort;
          },
          actuators_[a]);
    }
  }
  /// Writes truth().size() values (those of the last Step, zeros after Reset).
  void GetTruth(Eigen::Ref<Eigen::VectorXd> x) const {
    std::copy(truth_values_.begin(), truth_values_.end(), x.data());
  }

 private:
  std::vector<int> joint_;         // per actuator: its joint
  std::vector<int> truth_offset_;  // per actuator: where its truth values start
  std::vector<ActuatorState> actuators_;
  std::vector<double> truth_values_;  // every actuator's truth after the last Step
  SignalLayout commands_, truth_;
};

/// The command layout of `spec`'s actuators (as Actuators builds it), for realisations that
/// integrate their actuators themselves (an analytic reference) and must match it.
SignalLayout ActuatorCommandLayout(const ModelSpec& spec);
/// The concatenated truth layout of `spec`'s actuators (x/<joint>/effort, ...).
SignalLayout ActuatorTruthLayout(const ModelSpec& spec);

}  // namespace lb
