#include "models/model_spec.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "bench/core/error.h"
#include "bench/core/signal.h"

namespace lb {

namespace {

/// The closure part of ModelSpec::Validate (bodies and joints are already checked).
void ValidateClosures(const ModelSpec& spec) {
  const int n = spec.num_joints();
  const std::string model = fmt::format("model '{}'", spec.name);
  std::vector<bool> on_a_loop(n, false);
  for (size_t c = 0; c < spec.closures.size(); ++c) {
    const ClosureSpec& cl = spec.closures[c];
    if (cl.name.empty() || cl.name.find('/') != std::string::npos) {
      throw ConfigError(fmt::format(
          "{}: closure {}: name '{}' must be a non-empty element name without '/' (it names "
          "the truth channel x/<name>/gap)",
          model, c, cl.name));
    }
    const std::string where = fmt::format("{}: closure '{}'", model, cl.name);
    for (size_t o = 0; o < c; ++o) {
      if (spec.closures[o].name == cl.name) {
        throw ConfigError(fmt::format(
            "{}: the name is used by closures {} and {}; closure names must be unique", where, o,
            c));
      }
    }
    for (const JointSpec& j : spec.joints) {
      if (j.name == cl.name) {
        throw ConfigError(fmt::format(
            "{}: the name is also a joint's; element names of joints and closures must differ",
            where));
      }
    }
    if (cl.body_a < 0 || cl.body_a >= n) {
      throw ConfigError(fmt::format("{}: body_a = {} must be a body index in [0, {}]", where,
                                    cl.body_a, n - 1));
    }
    if (cl.body_b < -1 || cl.body_b >= n) {
      throw ConfigError(fmt::format(
          "{}: body_b = {} must be -1 (the world) or a body index in [0, {}]", where, cl.body_b,
          n - 1));
    }
    if (cl.body_a == cl.body_b) {
      throw ConfigError(fmt::format(
          "{}: body_a and body_b are both body '{}'; a closure joins two distinct bodies (or a "
          "body and the world, body_b = -1)",
          where, spec.bodies[cl.body_a].name));
    }
    if (!cl.point_a.allFinite() || !cl.point_b.allFinite()) {
      throw ConfigError(fmt::format("{}: point_a and point_b must be finite (m)", where));
    }
    if (cl.type == ClosureType::kHinge) {
      auto check_axis = [&](const Eigen::Vector3d& axis, const char* key) {
        if (!axis.allFinite() || std::abs(axis.norm() - 1) > 1e-9) {
          throw ConfigError(fmt::format(
              "{}: hinge {} = ({:g}, {:g}, {:g}) must be a unit vector (norm {:g})", where, key,
              axis.x(), axis.y(), axis.z(), axis.norm()));
        }
      };
      check_axis(cl.axis_a, "axis_a");
      check_axis(cl.axis_b, "axis_b");
    }
    for (int j : ClosureLoopJoints(spec, cl)) on_a_loop[j] = true;
  }
  for (int j = 0; j < n; ++j) {
    if (!spec.joints[j].dependent) continue;
    if (spec.closures.empty()) {
      throw ConfigError(fmt::format(
          "{}: joint '{}' is dependent but the model has no closures; a dependent joint's "
          "coordinate follows from a loop closure (add the closure, or set dependent = false)",
          model, spec.joints[j].name));
    }
    if (!on_a_loop[j]) {
      throw ConfigError(fmt::format(
          "{}: dependent joint '{}' lies on no closure's loop (the tree path between a "
          "closure's body_a and body_b), so no closure determines it; allowed: joints of a "
          "loop, or dependent = false",
          model, spec.joints[j].name));
    }
  }
}

/// The world axis letter ("x", "y", "z") of a unit axis along +x, +y or +z; "" otherwise.
std::string WorldAxisName(const Eigen::Vector3d& axis) {
  for (int k = 0; k < 3; ++k) {
    if ((axis - Eigen::Vector3d::Unit(k)).norm() <= 1e-9) return std::string(1, "xyz"[k]);
  }
  return "";
}

/// One EncoderKinematicsSpec of ModelSpec::Validate (the joints and bodies are checked). The
/// channel quantity names the reading: for a point position the axis ("x", "y", "z" for the
/// world's +x, +y, +z; any other axis a name of its own, not x, y or z: "normal"), for a
/// Jacobian entry "jacobian_<axis name>_<joint>", for a gravity torque "gravity_torque" on a
/// channel whose element is the joint's name (y/<joint>/gravity_torque, either joint type).
void ValidateEncoderKinematics(const ModelSpec& spec, const EncoderKinematicsSpec& e) {
  const std::string label = e.channel.empty() ? e.truth : e.channel;
  const std::string what = fmt::format("model '{}': encoder kinematics sensor {}", spec.name,
                                       label.empty() ? std::string("(unnamed)") : label);
  if (e.channel.empty() && e.truth.empty()) {
    throw ConfigError(
        fmt::format("{}: needs a measurement channel y/<element>/<quantity> or a truth channel "
                    "x/<element>/<quantity> (both are empty)",
                    what));
  }
  if (!(e.noise_std >= 0) || !std::isfinite(e.noise_std)) {
    throw ConfigError(
        fmt::format("{}: noise_std must be finite and >= 0, got {:g}", what, e.noise_std));
  }
  const int n = spec.num_joints();
  const bool point = e.quantity != EncoderKinematicsQuantity::kGravityTorque;
  const bool needs_joint = e.quantity != EncoderKinematicsQuantity::kPointPosition;
  std::string axis_name;
  if (point) {
    if (e.body < 0 || e.body >= static_cast<int>(spec.bodies.size())) {
      throw ConfigError(fmt::format("{}: body = {} must be a body index in [0, {}]", what, e.body,
                                    spec.bodies.size() - 1));
    }
    if (!e.point.allFinite()) throw ConfigError(fmt::format("{}: point must be finite (m)", what));
    if (!e.axis.allFinite() || std::abs(e.axis.norm() - 1) > 1e-9) {
      throw ConfigError(fmt::format(
          "{}: axis = ({:g}, {:g}, {:g}) must be a unit vector (world frame; norm {:g})", what,
          e.axis.x(), e.axis.y(), e.axis.z(), e.axis.norm()));
    }
    axis_name = WorldAxisName(e.axis);
  }
  if (needs_joint) {
    if (e.joint < 0 || e.joint >= n) {
      throw ConfigError(
          fmt::format("{}: joint = {} must be a joint index in [0, {}]", what, e.joint, n - 1));
    }
    if (spec.joints[e.joint].dependent) {
      throw ConfigError(fmt::format(
          "{}: joint '{}' is dependent (its coordinate follows from the loop closures); a "
          "Jacobian entry or a gravity torque is taken with respect to an independent joint",
          what, spec.joints[e.joint].name));
    }
  }
  const std::string joint_name = needs_joint ? spec.joints[e.joint].name : std::string();
  auto check = [&](const std::string& channel, const char* role) {
    if (channel.empty()) return;
    const ChannelName c = SplitChannelName(channel);
    if (c.role != role || c.element.empty() || c.quantity.empty()) {
      throw ConfigError(fmt::format("{}: channel '{}' must be named {}/<element>/<quantity>", what,
                                    channel, role));
    }
    const auto is_world_letter = [](const std::string& a) {
      return a == "x" || a == "y" || a == "z";
    };
    // The axis part of a point quantity: the world letter, or for another axis any name but
    // a world letter.
    auto check_axis_part = [&](const std::string& part, const std::string& expected_form) {
      const bool ok =
          axis_name.empty() ? !part.empty() && !is_world_letter(part) : part == axis_name;
      if (!ok) {
        throw ConfigError(fmt::format(
            "{}: channel '{}': axis ({:g}, {:g}, {:g}) must be named {} ({})", what, channel,
            e.axis.x(), e.axis.y(), e.axis.z(),
            axis_name.empty() ? expected_form : fmt::format("'{}'", axis_name),
            axis_name.empty()
                ? "an axis other than the world's +x, +y, +z has a name of its own, not x, y or z"
                : "x, y, z name the world's +x, +y, +z axes"));
      }
    };
    switch (e.quantity) {
      case EncoderKinematicsQuantity::kPointPosition:
        check_axis_part(c.quantity, fmt::format("{}/<element>/<axis name>", role));
        break;
      case EncoderKinematicsQuantity::kPointJacobian: {
        const std::string prefix = "jacobian_", suffix = "_" + joint_name;
        const std::string& q = c.quantity;
        if (q.size() <= prefix.size() + suffix.size() || q.compare(0, prefix.size(), prefix) != 0 ||
            q.compare(q.size() - suffix.size(), suffix.size(), suffix) != 0) {
          throw ConfigError(fmt::format(
              "{}: channel '{}' must be named {}/<element>/jacobian_{}_{} (jacobian_<axis>_<the "
              "independent joint>)",
              what, channel, role, axis_name.empty() ? "<axis name>" : axis_name, joint_name));
        }
        check_axis_part(q.substr(prefix.size(), q.size() - prefix.size() - suffix.size()),
                        fmt::format("{}/<element>/jacobian_<axis name>_{}", role, joint_name));
        break;
      }
      case EncoderKinematicsQuantity::kGravityTorque:
        if (c.element != joint_name || c.quantity != "gravity_torque") {
          throw ConfigError(fmt::format("{}: channel '{}' must be named {}/{}/gravity_torque", what,
                                        channel, role, joint_name));
        }
        break;
    }
  };
  check(e.channel, "y");
  check(e.truth, "x");
}

}  // namespace

void ModelSpec::Validate() const {
  if (bodies.size() != joints.size()) {
    throw ConfigError(fmt::format("model '{}': {} bodies but {} joints (one joint per body)",
                                  name, bodies.size(), joints.size()));
  }
  for (size_t i = 0; i < bodies.size(); ++i) {
    const BodySpec& b = bodies[i];
    if (!(b.mass > 0) || !std::isfinite(b.mass)) {
      throw ConfigError(fmt::format("model '{}': body '{}': mass must be > 0 kg, got {:g}",
                                    name, b.name, b.mass));
    }
    if (!b.inertia.isApprox(b.inertia.transpose(), 1e-12)) {
      throw ConfigError(
          fmt::format("model '{}': body '{}': inertia is not symmetric", name, b.name));
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(b.inertia);
    const Eigen::Vector3d p = es.eigenvalues();
    if (!(p.minCoeff() > 0)) {
      throw ConfigError(fmt::format(
          "model '{}': body '{}': inertia is not positive definite (principal moments "
          "{:g}, {:g}, {:g} kg*m^2)",
          name, b.name, p[0], p[1], p[2]));
    }
    // Triangle inequality of principal moments: I_a + I_b >= I_c for every permutation.
    const double tol = 1e-9 * p.maxCoeff();
    if (p[0] + p[1] < p[2] - tol) {
      throw ConfigError(fmt::format(
          "model '{}': body '{}': principal inertias {:g}, {:g}, {:g} kg*m^2 violate the "
          "triangle inequality (I1 + I2 >= I3): no rigid body has them",
          name, b.name, p[0], p[1], p[2]));
    }
    const JointSpec& j = joints[i];
    if (j.parent < -1 || j.parent >= static_cast<int>(i)) {
      throw ConfigError(fmt::format(
          "model '{}': joint '{}': parent {} must be -1 (world) or an earlier body", name,
          j.name, j.parent));
    }
    if (std::abs(j.axis.norm() - 1) > 1e-9) {
      throw ConfigError(fmt::format("model '{}': joint '{}': axis must be a unit vector", name,
                                    j.name));
    }
    if (!(j.armature >= 0) || !std::isfinite(j.armature)) {
      throw ConfigError(fmt::format("model '{}': joint '{}': armature must be finite and >= 0, "
                                    "got {:g}",
                                    name, j.name, j.armature));
    }
    if (!std::isfinite(j.initial) || !std::isfinite(j.initial_rate)) {
      throw ConfigError(fmt::format(
          "model '{}': joint '{}': initial ({:g}) and initial_rate ({:g}) must be finite", name,
          j.name, j.initial, j.initial_rate));
    }
  }
  const int n = num_joints();
  auto check_joint = [&](int joint, const std::string& what) {
    if (joint < 0 || joint >= n) {
      throw ConfigError(fmt::format("model '{}': {} refers to joint {} (model has {})", name,
                                    what, joint, n));
    }
  };
  // A channel name role/<element>/<quantity>, with the role given and, if `quantity` is not
  // null, that quantity.
  auto check_channel = [&](const std::string& channel, const char* role, const char* quantity,
                           const std::string& what) {
    const ChannelName c = SplitChannelName(channel);
    if (c.role != role || c.element.empty() || c.quantity.empty() ||
        (quantity != nullptr && c.quantity != quantity)) {
      throw ConfigError(fmt::format("model '{}': {}: channel '{}' must be named {}/<element>/{}",
                                    name, what, channel, role,
                                    quantity ? quantity : "<quantity>"));
    }
  };
  std::vector<std::string> commands;
  for (const ActuatorSpec& a : actuators) {
    check_joint(a.joint, "actuator " + a.command);
    check_channel(a.command, "u", CommandQuantity(a, joints[a.joint].type),
                  fmt::format("{} at {} joint '{}'",
                              std::holds_alternative<DcMotor>(a.type) ? "DC motor"
                              : std::holds_alternative<HydraulicValve>(a.type)
                                  ? "hydraulic valve"
                              : std::holds_alternative<CurrentAmplifier>(a.type)
                                  ? "current amplifier"
                                  : "effort source",
                              joints[a.joint].type == JointType::kRevolute ? "revolute"
                                                                          : "prismatic",
                              joints[a.joint].name));
    if (std::find(commands.begin(), commands.end(), a.command) != commands.end()) {
      throw ConfigError(fmt::format("model '{}': two actuators share the command channel '{}'",
                                    name, a.command));
    }
    commands.push_back(a.command);
    if (joints[a.joint].dependent) {
      throw ConfigError(fmt::format(
          "model '{}': actuator {} drives joint '{}', which is dependent (passive: its "
          "coordinate follows from the loop closures); drive an independent joint of the loop, "
          "or make this joint independent and another one of its loop dependent",
          name, a.command, joints[a.joint].name));
    }
    if (!(a.gear > 0)) {
      throw ConfigError(fmt::format("model '{}': actuator {}: gear must be > 0", name, a.command));
    }
    if (!(a.effort_limit > 0)) {
      throw ConfigError(
          fmt::format("model '{}': actuator {}: effort limit must be > 0", name, a.command));
    }
    if (const HydraulicValve* hv = std::get_if<HydraulicValve>(&a.type)) {
      if (joints[a.joint].type != JointType::kPrismatic) {
        throw ConfigError(fmt::format(
            "model '{}': actuator {}: a hydraulic valve-cylinder needs a prismatic joint ('{}' "
            "is revolute)",
            name, a.command, joints[a.joint].name));
      }
      struct Field {
        const char* key;
        double value;
        bool zero_allowed;
        const char* unit;
      };
      const Field fields[] = {{"piston_area", hv->piston_area, false, "m^2"},
                              {"alpha", hv->alpha, false, "N/m^5"},
                              {"beta", hv->beta, true, "1/s"},
                              {"gamma", hv->gamma, false, "N/(m^2.5 kg^0.5)"},
                              {"supply_pressure", hv->supply_pressure, false, "Pa"},
                              {"spool_time_constant", hv->spool_time_constant, false, "s"},
                              {"valve_gain", hv->valve_gain, false, "m per unit of the drive"},
                              {"spool_limit", hv->spool_limit, false, "m"},
                              {"force_loop_gain", hv->force_loop_gain, true, "m/N"},
                              {"max_substep", hv->max_substep, false, "s"}};
      for (const Field& f : fields) {
        const bool ok = std::isfinite(f.value) && (f.zero_allowed ? f.value >= 0 : f.value > 0);
        if (!ok) {
          throw ConfigError(fmt::format(
              "model '{}': actuator {}: hydraulic valve {} must be finite and {} 0 ({}), got {:g}",
              name, a.command, f.key, f.zero_allowed ? ">=" : ">", f.unit, f.value));
        }
      }
    }
    if (const CurrentAmplifier* ca = std::get_if<CurrentAmplifier>(&a.type)) {
      if (!(ca->torque_constant > 0) || !std::isfinite(ca->torque_constant)) {
        throw ConfigError(fmt::format(
            "model '{}': actuator {}: current amplifier torque_constant must be finite and > 0 "
            "(N*m/A), got {:g}",
            name, a.command, ca->torque_constant));
      }
      if (!(ca->current_limit > 0)) {
        throw ConfigError(fmt::format(
            "model '{}': actuator {}: current amplifier current_limit must be > 0 (A; inf = "
            "none), got {:g}",
            name, a.command, ca->current_limit));
      }
    }
    if (const DcMotor* m = std::get_if<DcMotor>(&a.type)) {
      if (!(m->resistance > 0) || !(m->inductance > 0) || !(m->torque_constant > 0) ||
          !(m->back_emf_constant >= 0) || !(m->voltage_limit > 0)) {
        throw ConfigError(fmt::format(
            "model '{}': actuator {}: DC motor needs R, L, K_t, voltage limit > 0 and K_b >= 0",
            name, a.command));
      }
    }
  }
  // A derived sensor's measurement `channel` and truth `truth` (x/<element>/<quantity>): at
  // least one, each "" or named with the quantity.
  auto check_optional = [&](const std::string& channel, const std::string& truth,
                            const char* quantity, const std::string& what) {
    if (channel.empty() && truth.empty()) {
      throw ConfigError(fmt::format(
          "model '{}': {}: needs a measurement channel y/<element>/{} or a truth channel "
          "x/<element>/{} (both are empty)",
          name, what, quantity, quantity));
    }
    if (!channel.empty()) check_channel(channel, "y", quantity, what);
    if (!truth.empty()) check_channel(truth, "x", quantity, what + " truth");
  };
  auto check_point_sensor = [&](const std::string& channel, const std::string& truth,
                                const char* quantity, int body, const Eigen::Vector3d& axis,
                                double noise_std, const char* kind) {
    const std::string what = std::string(kind) + " " + (channel.empty() ? truth : channel);
    check_optional(channel, truth, quantity, what);
    if (body < 0 || body >= static_cast<int>(bodies.size())) {
      throw ConfigError(fmt::format("model '{}': {} is on body {} (model has {})", name, what,
                                    body, bodies.size()));
    }
    if (!axis.allFinite() || std::abs(axis.norm() - 1) > 1e-9 || !(noise_std >= 0)) {
      throw ConfigError(fmt::format(
          "model '{}': {}: axis must be a unit vector and noise_std >= 0", name, what));
    }
  };
  std::vector<std::string> measured;
  std::vector<std::string> derived_truth;
  for (const SensorSpec& sensor : sensors) {
    const std::string channel =
        std::visit([](const auto& e) { return e.channel; }, sensor);
    if (!channel.empty() &&
        std::find(measured.begin(), measured.end(), channel) != measured.end()) {
      throw ConfigError(
          fmt::format("model '{}': two sensors share the channel '{}'", name, channel));
    }
    if (!channel.empty()) measured.push_back(channel);
    const std::string truth = std::visit(
        [](const auto& e) -> std::string {
          if constexpr (requires { e.truth; }) {
            return e.truth;
          } else {
            return "";
          }
        },
        sensor);
    if (!truth.empty()) {
      if (std::find(derived_truth.begin(), derived_truth.end(), truth) != derived_truth.end()) {
        throw ConfigError(
            fmt::format("model '{}': two sensors share the truth channel '{}'", name, truth));
      }
      // A gravity-torque reading is named for its joint (x/<joint>/gravity_torque: no joint
      // state channel has that quantity); every other derived truth names another element.
      const auto* encoder = std::get_if<EncoderKinematicsSpec>(&sensor);
      const bool named_for_joint =
          encoder != nullptr && encoder->quantity == EncoderKinematicsQuantity::kGravityTorque;
      for (const JointSpec& j : joints) {
        if (!named_for_joint && SplitChannelName(truth).element == j.name) {
          throw ConfigError(fmt::format(
              "model '{}': sensor truth channel '{}' is named for joint '{}', whose truth "
              "channels are the joint state's; name it for another element",
              name, truth, j.name));
        }
      }
      derived_truth.push_back(truth);
    }
    if (const auto* j = std::get_if<JointSensorSpec>(&sensor)) {
      check_joint(j->joint, "sensor " + j->channel);
      check_channel(j->channel, "y", SensorQuantityName(joints[j->joint].type, j->quantity),
                    fmt::format("sensor at {} joint '{}'",
                                joints[j->joint].type == JointType::kRevolute ? "revolute"
                                                                             : "prismatic",
                                joints[j->joint].name));
      if (j->counts < 0 || !(j->gear > 0) || !(j->noise_std >= 0) ||
          !std::isfinite(j->noise_std) || !(j->noise_bound >= 0) ||
          !std::isfinite(j->noise_bound)) {
        throw ConfigError(fmt::format(
            "model '{}': sensor {}: needs counts >= 0, gear > 0, and noise_std and noise_bound "
            "finite and >= 0",
            name, j->channel));
      }
    } else if (const auto* pv = std::get_if<PointVelocitySpec>(&sensor)) {
      check_point_sensor(pv->channel, pv->truth, "velocity", pv->body, pv->axis, pv->noise_std,
                         "point velocity sensor");
    } else if (const auto* pd = std::get_if<PointDisplacementSpec>(&sensor)) {
      check_point_sensor(pd->channel, pd->truth, "position", pd->body, pd->axis, pd->noise_std,
                         "point displacement sensor");
    } else if (const auto* d = std::get_if<DeflectionSensorSpec>(&sensor)) {
      const std::string what = "deflection sensor " + (d->channel.empty() ? d->truth : d->channel);
      check_joint(d->joint, what);
      check_optional(d->channel, d->truth, "deflection", what);
      check_channel(d->disturbance, "w", nullptr, what + " disturbance");
      if (!(d->noise_std >= 0)) {
        throw ConfigError(fmt::format("model '{}': {}: noise_std must be >= 0", name, what));
      }
    } else if (const auto* t = std::get_if<ActuatorTruthSensorSpec>(&sensor)) {
      const std::string what = "actuator truth sensor " + t->channel;
      check_channel(t->channel, "y", nullptr, what);
      check_channel(t->source, "x", nullptr, what + " source");
      if (!(t->noise_std >= 0)) {
        throw ConfigError(fmt::format("model '{}': {}: noise_std must be >= 0", name, what));
      }
      // The source must be one of the actuators' truth channels (checked by name: the
      // actuators' truth is x/<joint>/effort plus the type's own, see models/actuators.h).
      const ChannelName c = SplitChannelName(t->source);
      bool found = false;
      for (const ActuatorSpec& a : actuators) {
        if (c.element != joints[a.joint].name) continue;
        if (c.quantity == "effort") found = true;
        if (std::holds_alternative<DcMotor>(a.type) && c.quantity == "current") found = true;
        if (std::holds_alternative<HydraulicValve>(a.type) &&
            (c.quantity == "pressure" || c.quantity == "spool")) {
          found = true;
        }
      }
      if (!found) {
        throw ConfigError(fmt::format(
            "model '{}': {}: source '{}' is not a truth channel of any actuator (an actuator "
            "on joint <j> gives x/<j>/effort, a DC motor also x/<j>/current, a hydraulic "
            "valve x/<j>/pressure and x/<j>/spool)",
            name, what, t->source));
      }
    } else if (const auto* e = std::get_if<EncoderKinematicsSpec>(&sensor)) {
      ValidateEncoderKinematics(*this, *e);
    } else {
      const auto& acc = std::get<AccelerometerSpec>(sensor);
      check_channel(acc.channel, "y", "acceleration", "accelerometer");
      if (acc.body < 0 || acc.body >= static_cast<int>(bodies.size())) {
        throw ConfigError(fmt::format("model '{}': accelerometer {} is on body {} (model has {})",
                                      name, acc.channel, acc.body, bodies.size()));
      }
      if (std::abs(acc.axis.norm() - 1) > 1e-9 || !(acc.noise_std >= 0)) {
        throw ConfigError(fmt::format(
            "model '{}': accelerometer {}: axis must be a unit vector and noise_std >= 0", name,
            acc.channel));
      }
    }
  }
  // A point coupling's or hand's element name (its truth channels x/<name>/...): without '/',
  // not a joint's, point's, closure's or another such element's (a point coupling may have
  // none: no truth channels).
  auto check_point_force_name = [&](const std::string& element, const std::string& what,
                                    bool required) {
    if (element.empty() && !required) return;
    if (element.empty() || element.find('/') != std::string::npos) {
      throw ConfigError(fmt::format(
          "model '{}': {}: name must be a non-empty element name without '/' (it names the "
          "truth channels x/<name>/force_x, ...)",
          name, what));
    }
    auto clash = [&](const std::string& other, const char* kind) {
      if (other == element) {
        throw ConfigError(fmt::format(
            "model '{}': {}: the name is also a {}'s; its truth channels x/{}/... need an "
            "element name of their own",
            name, what, kind, element));
      }
    };
    for (const JointSpec& j : joints) clash(j.name, "joint");
    for (const PointSpec& p : points) clash(p.name, "point");
    for (const ClosureSpec& c : closures) clash(c.name, "closure");
    int uses = 0;
    for (const ForceElement& other : forces) {
      if (const auto* c = std::get_if<PointCoupling>(&other)) uses += c->name == element;
      if (const auto* h = std::get_if<HandModel>(&other)) uses += h->name == element;
      if (const auto* d = std::get_if<DrivenSpring>(&other)) uses += d->name == element;
    }
    if (uses > 1) {
      throw ConfigError(fmt::format(
          "model '{}': {}: {} force elements (point couplings, hands, driven springs) are "
          "named '{}'; each needs its own name",
          name, what, uses, element));
    }
  };
  for (const ForceElement& f : forces) {
    std::visit(
        [&](const auto& e) {
          using T = std::decay_t<decltype(e)>;
          if constexpr (std::is_same_v<T, JointCoupling>) {
            check_joint(e.joint_a, "coupling");
            check_joint(e.joint_b, "coupling");
          } else if constexpr (std::is_same_v<T, LuGreFriction>) {
            check_joint(e.joint, "LuGre friction");
            if (!(e.sigma0 > 0) || !(e.stribeck_velocity > 0) || e.coulomb_force < 0 ||
                e.static_force < e.coulomb_force || e.sigma1 < 0 || e.sigma2 < 0) {
              throw ConfigError(fmt::format(
                  "model '{}': LuGre friction at joint {}: needs sigma0 > 0, vs > 0, "
                  "0 <= Fc <= Fs, sigma1, sigma2 >= 0",
                  name, e.joint));
            }
          } else if constexpr (std::is_same_v<T, JointEffortInput>) {
            check_joint(e.joint, "joint effort input " + e.disturbance);
            check_channel(e.disturbance, "w", nullptr,
                          fmt::format("joint effort input at joint {}", e.joint));
          } else if constexpr (std::is_same_v<T, DrivenSpring>) {
            const std::string what =
                "driven spring " + (e.name.empty() ? e.disturbance : "'" + e.name + "'");
            check_joint(e.joint, what);
            check_channel(e.disturbance, "w", nullptr,
                          fmt::format("driven spring at joint {}", e.joint));
            if (!(e.stiffness >= 0) || !std::isfinite(e.stiffness) || !(e.damping >= 0) ||
                !std::isfinite(e.damping) || !std::isfinite(e.rest)) {
              throw ConfigError(fmt::format(
                  "model '{}': {}: stiffness ({:g}) and damping ({:g}) must be finite and >= 0, "
                  "rest ({:g}) finite",
                  name, what, e.stiffness, e.damping, e.rest));
            }
            if (!e.name.empty()) {
              if (e.name.find('/') != std::string::npos) {
                throw ConfigError(fmt::format(
                    "model '{}': {}: name must be an element name without '/' (it names the "
                    "truth channel x/<name>/load)",
                    name, what));
              }
              for (const JointSpec& j : joints) {
                if (j.name == e.name) {
                  throw ConfigError(fmt::format(
                      "model '{}': {}: the name is also a joint's; a driven spring's load "
                      "channel x/{}/load needs an element name of its own",
                      name, what, e.name));
                }
              }
              for (const ForceElement& other : forces) {
                const auto* o = std::get_if<DrivenSpring>(&other);
                if (o != nullptr && o != &e && o->name == e.name) {
                  throw ConfigError(fmt::format(
                      "model '{}': two driven springs are named '{}'", name, e.name));
                }
              }
            }
          } else if constexpr (std::is_same_v<T, JointTravelStop>) {
            check_joint(e.joint, "travel stop");
            const std::string what =
                fmt::format("travel stop on joint '{}'", joints[e.joint].name);
            if (!(e.lower < e.upper) || std::isnan(e.lower) || std::isnan(e.upper)) {
              throw ConfigError(fmt::format(
                  "model '{}': {}: lower ({:g}) must be < upper ({:g})", name, what, e.lower,
                  e.upper));
            }
            if (!(e.stiffness > 0) || !std::isfinite(e.stiffness)) {
              throw ConfigError(fmt::format(
                  "model '{}': {}: stiffness must be finite and > 0, got {:g}", name, what,
                  e.stiffness));
            }
            if (!(e.damping >= 0) || !std::isfinite(e.damping)) {
              throw ConfigError(fmt::format(
                  "model '{}': {}: damping must be finite and >= 0, got {:g}", name, what,
                  e.damping));
            }
          } else if constexpr (std::is_same_v<T, EndpointForce>) {
            if (e.body < 0 || e.body >= n) {
              throw ConfigError(fmt::format("model '{}': endpoint force on body {}", name, e.body));
            }
            if (e.channels.size() != 3) {
              throw ConfigError(fmt::format(
                  "model '{}': endpoint force on body {}: needs 3 channels (world x, y, z), got {}",
                  name, e.body, e.channels.size()));
            }
            for (const std::string& c : e.channels) {
              check_channel(c, "w", nullptr, fmt::format("endpoint force on body {}", e.body));
            }
          } else if constexpr (std::is_same_v<T, PointCoupling> || std::is_same_v<T, HandModel>) {
            constexpr bool kHand = std::is_same_v<T, HandModel>;
            const std::string what =
                fmt::format("{} '{}'", kHand ? "hand" : "point coupling", e.name);
            check_point_force_name(e.name, what, kHand);
            if (e.body < 0 || e.body >= n) {
              throw ConfigError(fmt::format("model '{}': {}: body {} must be a body index in "
                                            "[0, {}]",
                                            name, what, e.body, n - 1));
            }
            if (!e.point.allFinite()) {
              throw ConfigError(fmt::format("model '{}': {}: point must be finite (m)", name,
                                            what));
            }
            auto check_unit = [&](const Eigen::Vector3d& axis, const char* key) {
              if (!axis.allFinite() || std::abs(axis.norm() - 1) > 1e-9) {
                throw ConfigError(fmt::format(
                    "model '{}': {}: {} = ({:g}, {:g}, {:g}) must be a unit vector (norm {:g})",
                    name, what, key, axis.x(), axis.y(), axis.z(), axis.norm()));
              }
            };
            auto check_value = [&](double value, const char* key, bool zero_allowed,
                                   const char* unit) {
              if (!std::isfinite(value) || !(zero_allowed ? value >= 0 : value > 0)) {
                throw ConfigError(fmt::format("model '{}': {}: {} must be finite and {} 0 ({}), "
                                              "got {:g}",
                                              name, what, key, zero_allowed ? ">=" : ">", unit,
                                              value));
              }
            };
            if constexpr (kHand) {
              check_value(e.mass, "mass", false, "kg");
              check_value(e.contact_stiffness, "contact_stiffness", false, "N/m");
              check_value(e.contact_damping, "contact_damping", true, "N*s/m");
              check_value(e.drive_stiffness, "drive_stiffness", true, "N/m");
              check_value(e.drive_damping, "drive_damping", true, "N*s/m");
              if (!e.target.allFinite()) {
                throw ConfigError(
                    fmt::format("model '{}': {}: target must be finite (m)", name, what));
              }
              if (!e.target_disturbance.empty()) {
                check_channel(e.target_disturbance, "w", nullptr, what + " target_disturbance");
                check_unit(e.target_axis, "target_axis");
              }
            } else {
              if (!e.anchor.allFinite()) {
                throw ConfigError(
                    fmt::format("model '{}': {}: anchor must be finite (m)", name, what));
              }
              check_unit(e.axis, "axis");
              check_channel(e.disturbance, "w", nullptr, what + " disturbance");
              check_value(e.stiffness, "stiffness", false, "N/m");
              check_value(e.damping, "damping", true, "N*s/m");
            }
          } else {
            check_joint(e.joint, "force element");
          }
        },
        f);
  }
  ValidateClosures(*this);
  {
    // Link and road visuals (renderer only). Whether a road's disturbance is recorded is
    // checked where the renderer binds it (RunRenderer::CheckChannels, renders/README.md).
    const int nb = static_cast<int>(bodies.size());
    for (size_t i = 0; i < links.size(); ++i) {
      const LinkVisualSpec& l = links[i];
      const std::string what = fmt::format("model '{}': link visual {}", name, i);
      if (l.body_a < -1 || l.body_a >= nb || l.body_b < -1 || l.body_b >= nb) {
        throw ConfigError(fmt::format(
            "{}: body_a {} and body_b {} must be -1 (world) or a body index below {}", what,
            l.body_a, l.body_b, nb));
      }
      if (!l.point_a.allFinite() || !l.point_b.allFinite()) {
        throw ConfigError(fmt::format("{}: point_a and point_b must be finite (m)", what));
      }
      if (!(l.radius > 0) || !std::isfinite(l.radius)) {
        throw ConfigError(fmt::format("{}: radius must be > 0 m, got {:g}", what, l.radius));
      }
      if (l.shape == LinkShape::kSpring && l.turns < 1) {
        throw ConfigError(fmt::format("{}: a spring needs turns >= 1, got {}", what, l.turns));
      }
    }
    for (size_t i = 0; i < roads.size(); ++i) {
      const RoadVisualSpec& r = roads[i];
      const std::string what = fmt::format("model '{}': road visual {}", name, i);
      check_channel(r.disturbance, "w", nullptr, what);
      if (!(r.speed > 0) || !std::isfinite(r.speed)) {
        throw ConfigError(fmt::format("{}: speed must be > 0 m/s, got {:g}", what, r.speed));
      }
      if (!(r.ahead >= 0) || !(r.behind >= 0) || !std::isfinite(r.ahead) ||
          !std::isfinite(r.behind) || !(r.ahead + r.behind > 0)) {
        throw ConfigError(fmt::format(
            "{}: ahead ({:g} m) and behind ({:g} m) must be finite, >= 0 and not both 0", what,
            r.ahead, r.behind));
      }
      if (!(r.width > 0) || !std::isfinite(r.width)) {
        throw ConfigError(fmt::format("{}: width must be > 0 m, got {:g}", what, r.width));
      }
      if (!r.contact.allFinite()) {
        throw ConfigError(fmt::format("{}: contact must be finite (m)", what));
      }
    }
  }
}

const char* PositionQuantity(JointType type) {
  return type == JointType::kRevolute ? "angle" : "position";
}
const char* RateQuantity(JointType type) {
  return type == JointType::kRevolute ? "rate" : "velocity";
}
const char* PositionUnit(JointType type) { return type == JointType::kRevolute ? "rad" : "m"; }
const char* RateUnit(JointType type) { return type == JointType::kRevolute ? "rad/s" : "m/s"; }
const char* AccelerationUnit(JointType type) {
  return type == JointType::kRevolute ? "rad/s^2" : "m/s^2";
}
const char* EffortUnit(JointType type) { return type == JointType::kRevolute ? "N*m" : "N"; }

const char* CommandQuantity(const ActuatorSpec& actuator, JointType type) {
  if (std::holds_alternative<DcMotor>(actuator.type)) return "voltage";
  if (const auto* v = std::get_if<HydraulicValve>(&actuator.type)) {
    return v->force_loop_gain > 0 ? "force" : "input";
  }
  return type == JointType::kRevolute ? "torque" : "force";
}

const char* SensorQuantityName(JointType type, SensorQuantity quantity) {
  switch (quantity) {
    case SensorQuantity::kPosition:
      return PositionQuantity(type);
    case SensorQuantity::kRate:
    case SensorQuantity::kRateEstimate:
      return RateQuantity(type);
    case SensorQuantity::kAcceleration:
      return "acceleration";
  }
  return "";
}

const char* SensorUnit(JointType type, SensorQuantity quantity) {
  switch (quantity) {
    case SensorQuantity::kPosition:
      return PositionUnit(type);
    case SensorQuantity::kRate:
    case SensorQuantity::kRateEstimate:
      return RateUnit(type);
    case SensorQuantity::kAcceleration:
      return AccelerationUnit(type);
  }
  return "";
}

std::vector<int> ClosureLoopJoints(const ModelSpec& spec, const ClosureSpec& closure) {
  // Bodies are listed parent-before-child: climb from the deeper (larger index) side until
  // both walks meet at the common ancestor (-1 = the world).
  std::vector<int> side_a, side_b;
  int a = closure.body_a, b = closure.body_b;
  while (a != b) {
    if (a > b) {
      side_a.push_back(a);
      a = spec.joints[a].parent;
    } else {
      side_b.push_back(b);
      b = spec.joints[b].parent;
    }
  }
  side_a.insert(side_a.end(), side_b.rbegin(), side_b.rend());
  return side_a;
}

}  // namespace lb
