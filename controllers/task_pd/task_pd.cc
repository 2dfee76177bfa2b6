#include "controllers/task_pd/task_pd.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bench/core/error.h"
#include "controllers/output_limits.h"

namespace lb {
namespace {

/// Index of `name` in `layout`; throws ConfigError naming the key and listing the channels.
int Require(const SignalLayout& layout, const std::string& name, const std::string& key,
            const char* what) {
  const int i = layout.Find(name);
  if (i < 0) {
    throw ConfigError(fmt::format(
        "controller 'task_pd': controller.params.{} = '{}': no such {} channel; {} channels: "
        "{}",
        key, name, what, what, layout.empty() ? std::string("(none)") : layout.Names()));
  }
  return i;
}

/// One value per axis from `values` (one for all or one per axis).
std::vector<double> PerAxis(const std::vector<double>& values, size_t axes, const char* key) {
  if (values.size() == 1) return std::vector<double>(axes, values[0]);
  if (values.size() == axes) return values;
  throw ConfigError(fmt::format(
      "controller.params.{}: has {} values; give one value for every axis or exactly one per "
      "axis ({} axes)",
      key, values.size(), axes));
}

}  // namespace

void TaskPd::Configure(const ControllerSetup& setup) {
  if (!(setup.period > 0)) {
    throw ConfigError(
        fmt::format("controller 'task_pd': period must be > 0 s (got {:g})", setup.period));
  }
  const size_t n = params_.position.size();
  if (n < 1 || n > 3) {
    throw ConfigError(fmt::format(
        "controller.params.position: {} channels given; give 1 to 3 (one per task axis)", n));
  }
  if (params_.reference.size() != n) {
    throw ConfigError(
        fmt::format("controller.params.reference: {} channels for {} position channels; give one "
                    "reference per axis",
                    params_.reference.size(), n));
  }
  position_.assign(n, -1);
  reference_.assign(n, -1);
  for (size_t a = 0; a < n; ++a) {
    position_[a] = Require(setup.measurements, params_.position[a], fmt::format("position[{}]", a),
                           "measurement");
    reference_[a] = Require(setup.references, params_.reference[a], fmt::format("reference[{}]", a),
                            "reference");
  }
  command_.clear();
  if (params_.commands.empty()) {
    for (int i = 0; i < setup.commands.size(); ++i) command_.push_back(i);
  } else {
    for (size_t c = 0; c < params_.commands.size(); ++c) {
      const int i =
          Require(setup.commands, params_.commands[c], fmt::format("commands[{}]", c), "command");
      for (int j : command_) {
        if (j == i) {
          throw ConfigError(
              fmt::format("controller.params.commands: '{}' is listed twice", params_.commands[c]));
        }
      }
      command_.push_back(i);
    }
  }
  const size_t m = command_.size();
  if (m == 0) {
    throw ConfigError("controller 'task_pd': the model has no command channel to drive");
  }
  jacobian_.assign(n * m, -1);
  if (params_.jacobian.empty()) {
    if (m != n) {
      throw ConfigError(fmt::format(
          "controller.params.jacobian = \"\" (identity) needs as many commands as position "
          "axes; {} commands ({}) for {} axes",
          m, setup.commands.Names(), n));
    }
  } else {
    for (size_t a = 0; a < n; ++a) {
      const std::string axis = SplitChannelName(params_.position[a]).quantity;
      for (size_t c = 0; c < m; ++c) {
        const std::string element = SplitChannelName(setup.commands[command_[c]].name).element;
        jacobian_[a * m + c] =
            Require(setup.measurements, fmt::format("{}_{}_{}", params_.jacobian, axis, element),
                    "jacobian", "measurement");
      }
    }
  }
  gravity_.assign(m, -1);
  lo_.assign(m, 0);
  hi_.assign(m, 0);
  for (size_t c = 0; c < m; ++c) {
    const Channel& ch = setup.commands[command_[c]];
    lo_[c] = ch.min;
    hi_[c] = ch.max;
    if (params_.gravity_compensation) {
      gravity_[c] = Require(setup.measurements,
                            fmt::format("y/{}/gravity_torque", SplitChannelName(ch.name).element),
                            "gravity_compensation", "measurement");
    }
  }
  kp_ = PerAxis(params_.kp, n, "kp");
  kd_ = PerAxis(params_.kd, n, "kd");
  period_ = setup.period;
  alpha_ = params_.velocity_filter > 0
               ? params_.velocity_filter / (params_.velocity_filter + setup.period)
               : 0;
  previous_.assign(n, 0);
  velocity_.assign(n, 0);
  force_.assign(n, 0);
  Reset();
}

void TaskPd::Reset() {
  std::fill(previous_.begin(), previous_.end(), 0);
  std::fill(velocity_.begin(), velocity_.end(), 0);
  std::fill(force_.begin(), force_.end(), 0);
  first_ = true;
}

void TaskPd::Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
                  const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) {
  const size_t n = position_.size(), m = command_.size();
  double norm2 = 0;
  for (size_t a = 0; a < n; ++a) {
    const double x = y[position_[a]];
    // Backward difference; no velocity at the first sample (the past equals the present).
    const double raw = first_ ? 0.0 : (x - previous_[a]) / period_;
    previous_[a] = x;
    velocity_[a] = alpha_ * velocity_[a] + (1 - alpha_) * raw;
    force_[a] = kp_[a] * (r[reference_[a]] - x) - kd_[a] * velocity_[a];
    norm2 += force_[a] * force_[a];
  }
  first_ = false;
  const double norm = std::sqrt(norm2);
  if (norm > params_.force_limit) {
    const double scale = params_.force_limit / norm;
    for (size_t a = 0; a < n; ++a) force_[a] *= scale;
  }
  u.setZero();
  for (size_t c = 0; c < m; ++c) {
    double v = gravity_[c] >= 0 ? y[gravity_[c]] : 0.0;
    for (size_t a = 0; a < n; ++a) {
      const int j = jacobian_[a * m + c];
      v += (j >= 0 ? y[j] : (a == c ? 1.0 : 0.0)) * force_[a];
    }
    u[command_[c]] = Saturate(v, lo_[c], hi_[c]);
  }
}

}  // namespace lb
