#include "controllers/virtual_wall/virtual_wall.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bench/core/error.h"
#include "controllers/output_limits.h"

namespace lb {

void VirtualWallParams::Validate() const {
  const size_t n = position.size();
  if (n < 1 || n > 3) {
    throw KeyError("position",
                   fmt::format("controller 'virtual_wall': position has {} channels; expected 1 "
                               "to 3 measurement channels (m)",
                               n));
  }
  if (normal.size() != n) {
    throw KeyError("normal", fmt::format("controller 'virtual_wall': normal has {} components; "
                                         "expected {}, one per position channel",
                                         normal.size(), n));
  }
  if (point.size() != n) {
    throw KeyError("point", fmt::format("controller 'virtual_wall': point has {} components; "
                                        "expected {}, one per position channel",
                                        point.size(), n));
  }
  double norm2 = 0;
  for (double c : normal) {
    if (!std::isfinite(c)) {
      throw KeyError("normal", "controller 'virtual_wall': normal has a non-finite component");
    }
    norm2 += c * c;
  }
  if (std::abs(std::sqrt(norm2) - 1) > 1e-6) {
    throw KeyError("normal", fmt::format("controller 'virtual_wall': |normal| = {:g}; expected a "
                                         "unit vector (|normal| = 1 within 1e-6)",
                                         std::sqrt(norm2)));
  }
  for (double c : point) {
    if (!std::isfinite(c)) {
      throw KeyError("point", "controller 'virtual_wall': point has a non-finite component");
    }
  }
}

namespace {

/// The axis letter of the i-th position channel: its quantity if it is x, y or z, else the
/// i-th of x, y, z.
std::string AxisLetter(const std::string& channel, size_t i) {
  const std::string q = SplitChannelName(channel).quantity;
  if (q == "x" || q == "y" || q == "z") return q;
  return std::string(1, "xyz"[i]);
}

}  // namespace

void VirtualWall::Configure(const ControllerSetup& setup) {
  const auto require = [](const SignalLayout& layout, const std::string& name,
                          const std::string& key, const char* what) {
    const int i = layout.Find(name);
    if (i < 0) {
      throw ConfigError(fmt::format(
          "controller 'virtual_wall': controller.params.{}: '{}': no such {} channel; {} "
          "channels: {}",
          key, name, what, what, layout.empty() ? std::string("(none)") : layout.Names()));
    }
    return i;
  };
  if (!(setup.period > 0)) {
    throw ConfigError("controller 'virtual_wall': the controller period must be > 0 s");
  }
  period_ = setup.period;
  const size_t axes = params_.position.size();
  position_.clear();
  for (size_t i = 0; i < axes; ++i) {
    position_.push_back(require(setup.measurements, params_.position[i],
                                fmt::format("position[{}]", i), "measurement"));
  }
  command_.clear();
  if (params_.commands.empty()) {
    for (int i = 0; i < setup.commands.size(); ++i) command_.push_back(i);
  } else {
    for (size_t i = 0; i < params_.commands.size(); ++i) {
      command_.push_back(
          require(setup.commands, params_.commands[i], fmt::format("commands[{}]", i), "command"));
    }
  }
  if (command_.empty()) {
    throw ConfigError("controller 'virtual_wall': the model has no command channel to drive");
  }
  jacobian_.clear();
  if (params_.jacobian.empty()) {
    if (command_.size() != axes) {
      throw ConfigError(fmt::format(
          "controller 'virtual_wall': controller.params.jacobian = \"\" (direct force) needs "
          "one command per position channel; got {} commands ({}) for {} position channels. "
          "Set controller.params.commands, or a jacobian prefix",
          command_.size(), setup.commands.Names(), axes));
    }
  } else {
    for (int c : command_) {
      const std::string element = SplitChannelName(setup.commands[c].name).element;
      for (size_t a = 0; a < axes; ++a) {
        const std::string name =
            fmt::format("{}_{}_{}", params_.jacobian, AxisLetter(params_.position[a], a), element);
        jacobian_.push_back(require(setup.measurements, name, "jacobian", "measurement"));
      }
    }
  }
  gravity_.clear();
  if (params_.gravity_compensation) {
    for (int c : command_) {
      const std::string name =
          "y/" + SplitChannelName(setup.commands[c].name).element + "/gravity_torque";
      gravity_.push_back(require(setup.measurements, name, "gravity_compensation", "measurement"));
    }
  }
  lo_.clear();
  hi_.clear();
  for (int c : command_) {
    lo_.push_back(setup.commands[c].min);
    hi_.push_back(setup.commands[c].max);
  }
  history_.assign(params_.delay_samples + 1, 0.0);
  Reset();
}

void VirtualWall::Reset() {
  std::fill(history_.begin(), history_.end(), 0.0);
  head_ = 0;
  samples_ = 0;
  previous_penetration_ = 0;
}

void VirtualWall::Step(double, const Eigen::Ref<const Eigen::VectorXd>& y,
                       const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd> u) {
  const size_t axes = position_.size();
  double p = 0;
  for (size_t a = 0; a < axes; ++a) {
    p += (params_.point[a] - y[position_[a]]) * params_.normal[a];
  }
  // No p_{k-1} at the first sample: the difference is 0 there.
  const double before = samples_ == 0 ? p : std::max(previous_penetration_, 0.0);
  const double force =
      p > 0 ? params_.stiffness * p + params_.damping * (p - before) / period_ : 0.0;
  previous_penetration_ = p;
  ++samples_;
  const int slots = static_cast<int>(history_.size());
  history_[head_] = force;
  const double out = history_[(head_ + 1) % slots];  // F_{k-d}, 0 before sample d.
  head_ = (head_ + 1) % slots;

  u.setZero();
  for (size_t i = 0; i < command_.size(); ++i) {
    double v = 0;
    if (jacobian_.empty()) {
      v = out * params_.normal[i];
    } else {
      for (size_t a = 0; a < axes; ++a) v += y[jacobian_[i * axes + a]] * params_.normal[a] * out;
    }
    if (!gravity_.empty()) v += y[gravity_[i]];
    u[command_[i]] = Saturate(v, lo_[i], hi_[i]);
  }
}

}  // namespace lb
