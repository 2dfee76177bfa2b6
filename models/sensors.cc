#include "models/sensors.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "bench/core/error.h"
#include "models/actuators.h"
#include "models/forces.h"
#include "models/kinematics.h"

namespace lb {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Describe(const ModelSpec& spec, const JointSensorSpec& s) {
  const JointSpec& j = spec.joints[s.joint];
  const bool revolute = j.type == JointType::kRevolute;
  std::string what;
  switch (s.quantity) {
    case SensorQuantity::kPosition:
      what = "measured position";
      break;
    case SensorQuantity::kRate:
      what = "measured rate";
      break;
    case SensorQuantity::kRateEstimate:
      what = "rate estimate (backward difference of the sampled angle over the time between "
             "samples)";
      break;
    case SensorQuantity::kAcceleration:
      what = "joint acceleration over the last step";
      break;
  }
  const bool encoder = s.counts > 0 && (s.quantity == SensorQuantity::kPosition ||
                                        s.quantity == SensorQuantity::kRateEstimate);
  return fmt::format("{} of {}{}", what, j.name,
                     encoder ? fmt::format(" ({} counts/{} x gear {:g})", s.counts,
                                           revolute ? "rev" : "m", s.gear)
                             : std::string());
}

}  // namespace

double EncoderResolution(JointType type, int counts, double gear) {
  if (counts <= 0) return 0;
  return (type == JointType::kRevolute ? 2 * M_PI : 1.0) / (counts * gear);
}

Sensors::Sensors(const ModelSpec& spec, double h, uint64_t seed)
    : h_(h), seed_(seed), sensors_(spec.sensors) {
  spec_.name = spec.name;
  spec_.bodies = spec.bodies;
  spec_.joints = spec.joints;
  spec_.gravity = spec.gravity;    // encoder kinematics: gravity torques
  spec_.closures = spec.closures;  // encoder kinematics: the dependent joints
  poses_.resize(spec.bodies.size());
  const int n = spec.num_joints();
  independent_index_.assign(n, -1);
  encoder_resolution_.assign(n, 0.0);
  for (int j = 0; j < n; ++j) {
    if (spec.joints[j].dependent) {
      dependent_.push_back(j);
    } else {
      independent_index_[j] = static_cast<int>(independent_.size());
      independent_.push_back(j);
    }
  }
  // Each independent joint's encoder: its first kPosition sensor's (none = exact).
  std::vector<bool> has_encoder(n, false);
  for (const SensorSpec& sensor : spec.sensors) {
    const auto* j = std::get_if<JointSensorSpec>(&sensor);
    if (j == nullptr || j->quantity != SensorQuantity::kPosition || has_encoder[j->joint]) {
      continue;
    }
    has_encoder[j->joint] = true;
    encoder_resolution_[j->joint] =
        EncoderResolution(spec.joints[j->joint].type, j->counts, j->gear);
  }
  const std::vector<Pose> rest = ForwardKinematics(spec_, Eigen::VectorXd::Zero(spec.num_joints()));
  const SignalLayout disturbances = ForceDisturbanceLayout(spec);
  const SignalLayout actuator_truth = ActuatorTruthLayout(spec);
  auto axis_text = [](const Eigen::Vector3d& a) {
    return fmt::format("({:g}, {:g}, {:g})", a.x(), a.y(), a.z());
  };
  for (const SensorSpec& sensor : sensors_) {
    JointReading r;
    int source = -1;
    Eigen::Vector3d reference = Eigen::Vector3d::Zero();
    Channel c;  // the reading's channel (name set below: the measurement's or the truth's)
    std::string truth;
    std::string truth_description;  // "" = "true (noise-free) " + the channel's
    if (const auto* j = std::get_if<JointSensorSpec>(&sensor)) {
      const JointType type = spec.joints[j->joint].type;
      r.joint = j->joint;
      r.quantity = j->quantity;
      r.resolution = EncoderResolution(type, j->counts, j->gear);
      r.noise_std = j->noise_std;
      r.noise_bound = j->noise_bound;
      needs_acceleration_ |= j->quantity == SensorQuantity::kAcceleration;
      c = {j->channel, SensorUnit(type, j->quantity), -kInf, kInf, Describe(spec, *j)};
    } else if (const auto* a = std::get_if<AccelerometerSpec>(&sensor)) {
      r.quantity = SensorQuantity::kAcceleration;
      r.noise_std = a->noise_std;
      needs_acceleration_ = true;
      truth = a->truth;
      c = {a->channel, "m/s^2", -kInf, kInf,
           fmt::format("acceleration of a point of {} along {}, world frame, gravity not "
                       "included",
                       spec.bodies[a->body].name, axis_text(a->axis))};
    } else if (const auto* pv = std::get_if<PointVelocitySpec>(&sensor)) {
      r.noise_std = pv->noise_std;
      truth = pv->truth;
      c = {pv->channel, "m/s", -kInf, kInf,
           fmt::format("velocity of a point of {} along {}, world frame",
                       spec.bodies[pv->body].name, axis_text(pv->axis))};
    } else if (const auto* pd = std::get_if<PointDisplacementSpec>(&sensor)) {
      r.noise_std = pd->noise_std;
      truth = pd->truth;
      reference = rest[pd->body].Apply(pd->point);
      c = {pd->channel, "m", -kInf, kInf,
           fmt::format("displacement of a point of {} along {} from where it is at q = 0, "
                       "world frame",
                       spec.bodies[pd->body].name, axis_text(pd->axis))};
    } else if (const auto* d = std::get_if<DeflectionSensorSpec>(&sensor)) {
      const JointSpec& joint = spec.joints[d->joint];
      r.joint = d->joint;
      r.noise_std = d->noise_std;
      truth = d->truth;
      source = disturbances.Find(d->disturbance);
      if (source < 0) {
        throw ConfigError(fmt::format(
            "model '{}': deflection sensor {}: disturbance '{}' is not one the model reads (a "
            "force element's input); the model's disturbances are: {}",
            spec.name, d->channel.empty() ? d->truth : d->channel, d->disturbance,
            disturbances.empty() ? std::string("none") : disturbances.Names()));
      }
      c = {d->channel, PositionUnit(joint.type), -kInf, kInf,
           fmt::format("{} of {} minus {}", PositionQuantity(joint.type), joint.name,
                       d->disturbance)};
    } else if (const auto* e = std::get_if<EncoderKinematicsSpec>(&sensor)) {
      r.noise_std = e->noise_std;
      truth = e->truth;
      encoder_kinematics_measured_ |= !e->channel.empty();
      encoder_kinematics_truth_ |= !e->truth.empty();
      std::string what;
      std::string unit = "m";
      switch (e->quantity) {
        case EncoderKinematicsQuantity::kPointPosition:
          what = fmt::format("position of a point of {} along {}, world frame",
                             spec.bodies[e->body].name, axis_text(e->axis));
          break;
        case EncoderKinematicsQuantity::kPointJacobian: {
          const JointType type = spec.joints[e->joint].type;
          unit = type == JointType::kRevolute ? "m/rad" : "m/m";
          what = fmt::format(
              "Jacobian entry d(p . {})/d({} of {}) of a point p of {}, world frame, through the "
              "loop closures",
              axis_text(e->axis), PositionQuantity(type), spec.joints[e->joint].name,
              spec.bodies[e->body].name);
          break;
        }
        case EncoderKinematicsQuantity::kGravityTorque:
          unit = EffortUnit(spec.joints[e->joint].type);
          needs_gravity_ = true;
          what = fmt::format("gravity hold effort dV/dq of {}, through the loop closures",
                             spec.joints[e->joint].name);
          break;
      }
      c = {e->channel, unit, -kInf, kInf,
           what + ", from the encoders (the kinematics at the encoder configuration)"};
      truth_description = "true " + what + ", at the true configuration";
    } else {
      const auto& t = std::get<ActuatorTruthSensorSpec>(sensor);
      r.noise_std = t.noise_std;
      source = actuator_truth.Find(t.source);
      if (source < 0) {
        throw ConfigError(fmt::format(
            "model '{}': actuator truth sensor {}: '{}' is not an actuator truth channel; they "
            "are: {}",
            spec.name, t.channel, t.source,
            actuator_truth.empty() ? std::string("none") : actuator_truth.Names()));
      }
      const Channel& from = actuator_truth[source];
      c = {t.channel, from.unit, from.min, from.max, "measured " + from.description};
    }
    const std::string description = c.description;
    if (!c.name.empty()) {
      y_index_.push_back(layout_.size());
      layout_.Add(c);
    } else {
      y_index_.push_back(-1);
    }
    if (!truth.empty()) {
      x_index_.push_back(truth_layout_.size());
      truth_layout_.Add(
          {truth, c.unit, c.min, c.max,
           truth_description.empty() ? "true (noise-free) " + description : truth_description});
    } else {
      x_index_.push_back(-1);
    }
    source_index_.push_back(source);
    reference_point_.push_back(reference);
    joint_.push_back(r);
  }
  last_position_.assign(sensors_.size(), 0.0);
  last_estimate_.assign(sensors_.size(), 0.0);
  if (encoder_kinematics_measured_ || encoder_kinematics_truth_) {
    const Eigen::Index rows = ClosureRows(spec_);
    const auto dep = static_cast<Eigen::Index>(dependent_.size());
    const auto ind = static_cast<Eigen::Index>(independent_.size());
    q_encoder_.setZero(n);
    gravity_gradient_.setZero(n);
    closure_jacobian_.setZero(rows, n);
    closure_dependent_.setZero(rows, dep);
    closure_independent_.setZero(rows, ind);
    normal_.setZero(dep, dep);
    sensitivity_.setZero(dep, ind);
    point_jacobian_.setZero(3, n);
    normal_ldlt_ = Eigen::LDLT<Eigen::MatrixXd>(dep);
    encoder_poses_.resize(spec.bodies.size());
    if (dep > 0) {
      // Factorise once here so that the decomposition's storage is sized before any Measure().
      normal_ldlt_.compute(Eigen::MatrixXd::Identity(dep, dep));
    }
  }
  Reset();
}

void Sensors::ClosureSensitivity(const Eigen::VectorXd& q) const {
  ClosureJacobianInto(spec_, q, &encoder_poses_, closure_jacobian_);
  for (size_t k = 0; k < dependent_.size(); ++k) {
    closure_dependent_.col(static_cast<Eigen::Index>(k)) = closure_jacobian_.col(dependent_[k]);
  }
  for (size_t k = 0; k < independent_.size(); ++k) {
    closure_independent_.col(static_cast<Eigen::Index>(k)) = closure_jacobian_.col(independent_[k]);
  }
  // C_dep dq_dep + C_ind dq_ind = 0 for motions that keep the loops closed; C_dep has full
  // column rank for a well-posed closure (AssembleClosures checks it at the start), while its
  // rows may be redundant (a planar loop closed by a 3D point: rank 2 of 3 rows), so S is the
  // least-squares solution through the normal equations.
  normal_.noalias() = closure_dependent_.transpose() * closure_dependent_;
  sensitivity_.noalias() = -closure_dependent_.transpose() * closure_independent_;
  normal_ldlt_.compute(normal_);
  normal_ldlt_.solveInPlace(sensitivity_);
}

void Sensors::PrepareEncoderKinematics(const Eigen::VectorXd& q, bool at_encoders) const {
  q_encoder_ = q;
  if (at_encoders) {
    for (int j : independent_) q_encoder_[j] = Quantise(q[j], encoder_resolution_[j]);
    if (!dependent_.empty()) {
      // The dependent joints follow the independent ones' encoder error to first order.
      ClosureSensitivity(q);
      for (size_t k = 0; k < dependent_.size(); ++k) {
        double shift = 0;
        for (size_t m = 0; m < independent_.size(); ++m) {
          const int j = independent_[m];
          shift += sensitivity_(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(m)) *
                   (q_encoder_[j] - q[j]);
        }
        q_encoder_[dependent_[k]] += shift;
      }
    }
  }
  // The Jacobian and the gravity torques use S at the configuration they are read at.
  if (!dependent_.empty()) ClosureSensitivity(q_encoder_);
  ForwardKinematicsInto(spec_, q_encoder_, &encoder_poses_);
  point_jacobian_body_ = -1;  // the poses changed
  if (needs_gravity_) GravityGradientInto(spec_, encoder_poses_, gravity_gradient_);
}

double Sensors::ReadEncoderKinematics(const EncoderKinematicsSpec& e) const {
  switch (e.quantity) {
    case EncoderKinematicsQuantity::kPointPosition:
      return e.axis.dot(encoder_poses_[e.body].Apply(e.point));
    case EncoderKinematicsQuantity::kPointJacobian: {
      // The closed chain's column: J_ind + J_dep S.
      if (e.body != point_jacobian_body_ || e.point != point_jacobian_point_) {
        PointJacobianInto(spec_, encoder_poses_, e.body, e.point, point_jacobian_);
        point_jacobian_body_ = e.body;
        point_jacobian_point_ = e.point;
      }
      const Eigen::Index column = independent_index_[e.joint];
      Eigen::Vector3d jac = point_jacobian_.col(e.joint);
      for (size_t k = 0; k < dependent_.size(); ++k) {
        jac +=
            point_jacobian_.col(dependent_[k]) * sensitivity_(static_cast<Eigen::Index>(k), column);
      }
      return e.axis.dot(jac);
    }
    case EncoderKinematicsQuantity::kGravityTorque: {
      // The generalized gravity force of the independent coordinate: G_ind + S' G_dep.
      const Eigen::Index column = independent_index_[e.joint];
      double effort = gravity_gradient_[e.joint];
      for (size_t k = 0; k < dependent_.size(); ++k) {
        effort +=
            sensitivity_(static_cast<Eigen::Index>(k), column) * gravity_gradient_[dependent_[k]];
      }
      return effort;
    }
  }
  return 0;
}

void Sensors::Reset() {
  noise_.clear();
  for (size_t s = 0; s < sensors_.size(); ++s) {
    const std::string channel =
        std::visit([](const auto& e) { return e.channel; }, sensors_[s]);
    noise_.emplace_back(DeriveSeed(seed_, channel.empty() ? truth_layout_[x_index_[s]].name
                                                          : channel));
  }
  std::fill(last_position_.begin(), last_position_.end(), 0.0);
  std::fill(last_estimate_.begin(), last_estimate_.end(), 0.0);
  steps_since_measure_ = 0;
  have_measure_ = false;
}

double Sensors::ReadDerived(size_t s, const SensorInput& in) const {
  const Eigen::VectorXd& q = *in.q;
  const Eigen::VectorXd& v = *in.v;
  const SensorSpec& sensor = sensors_[s];
  if (const auto* a = std::get_if<AccelerometerSpec>(&sensor)) {
    return a->axis.dot(PointAcceleration(spec_, q, v, *in.qdd, a->body, a->point));
  }
  if (const auto* pv = std::get_if<PointVelocitySpec>(&sensor)) {
    return pv->axis.dot(PointVelocity(spec_, q, v, pv->body, pv->point));
  }
  if (const auto* pd = std::get_if<PointDisplacementSpec>(&sensor)) {
    ForwardKinematicsInto(spec_, q, &poses_);
    return pd->axis.dot(poses_[pd->body].Apply(pd->point) - reference_point_[s]);
  }
  if (const auto* e = std::get_if<EncoderKinematicsSpec>(&sensor)) {
    return ReadEncoderKinematics(*e);
  }
  if (std::holds_alternative<DeflectionSensorSpec>(sensor)) {
    const double w = in.w != nullptr ? (*in.w)[source_index_[s]] : 0.0;
    return q[joint_[s].joint] - w;
  }
  return (*in.actuator_truth)[source_index_[s]];
}

void Sensors::Measure(const SensorInput& in, Eigen::Ref<Eigen::VectorXd> y) {
  const Eigen::VectorXd& q = *in.q;
  const Eigen::VectorXd& v = *in.v;
  const double elapsed = static_cast<double>(steps_since_measure_) * h_;
  if (encoder_kinematics_measured_) PrepareEncoderKinematics(q, /*at_encoders=*/true);
  for (size_t s = 0; s < sensors_.size(); ++s) {
    if (y_index_[s] < 0) continue;
    const JointReading& r = joint_[s];
    const bool joint_sensor = std::holds_alternative<JointSensorSpec>(sensors_[s]);
    double value = 0;
    if (!joint_sensor) {
      value = ReadDerived(s, in);
    } else if (r.quantity == SensorQuantity::kRateEstimate) {
      // Backward difference of the (noise-free) quantised position since the last Measure().
      const double position = Quantise(q[r.joint], r.resolution);
      if (!have_measure_) {
        last_estimate_[s] = 0;
      } else if (steps_since_measure_ > 0) {
        last_estimate_[s] = (position - last_position_[s]) / elapsed;
      }
      last_position_[s] = position;
      value = last_estimate_[s];
    } else if (r.quantity == SensorQuantity::kPosition) {
      value = q[r.joint];
    } else if (r.quantity == SensorQuantity::kRate) {
      value = v[r.joint];
    } else {
      value = (*in.qdd)[r.joint];
    }
    value += NoiseSample(noise_[s], r.noise_std, r.noise_bound);
    // An encoder reports whole counts of the (noisy) position.
    if (joint_sensor && r.quantity == SensorQuantity::kPosition) {
      value = Quantise(value, r.resolution);
    }
    y[y_index_[s]] = value;
  }
  have_measure_ = true;
  steps_since_measure_ = 0;
}

void Sensors::Truth(const SensorInput& in, Eigen::Ref<Eigen::VectorXd> x) const {
  if (encoder_kinematics_truth_) PrepareEncoderKinematics(*in.q, /*at_encoders=*/false);
  for (size_t s = 0; s < sensors_.size(); ++s) {
    if (x_index_[s] >= 0) x[x_index_[s]] = ReadDerived(s, in);
  }
}

}  // namespace lb
