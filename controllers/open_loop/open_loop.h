#pragma once
/// `open_loop`: commands straight from the scenario's sources, u/E/Q = scale·r/E/Q + offset,
/// optionally less a damping term on one measurement per command (an inner rate loop).
/// Law and parameters: controllers/open_loop/README.md.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"

namespace lb {

/// Parameters of `open_loop`. `scale` and `offset` are one value for every command or an
/// array with one value per command, in the order of the model's commands.
struct OpenLoopParams {
  std::vector<double> scale{1.0};   ///< Factor on the reference (-).
  std::vector<double> offset{0.0};  ///< Added to the scaled reference (command unit).
  /// Measurement whose backward-difference rate each command is damped by ("" = none), one per
  /// command in the model's command order; empty = no damping.
  std::vector<std::string> damping_measurement;
  /// Damping gain D per command (command unit per measurement unit per s):
  /// u -= D (y_k - y_{k-1})/T_s.
  std::vector<double> damping{0.0};

  template <class A>
  void Serialize(A* a) {
    a->Visit("scale", &scale, "-", "u/E/Q = scale * r/E/Q + offset: factor on the reference");
    a->Visit("offset", &offset, "u", "u/E/Q = scale * r/E/Q + offset: offset (command unit)");
    a->Visit("damping_measurement", &damping_measurement, "-",
             "measurement per command (\"\" = none) whose rate damps it: u -= damping * (y_k - "
             "y_{k-1})/period; empty = no damping");
    a->Visit("damping", &damping, "u*s/y",
             "damping gain per command on the rate of damping_measurement (command unit per "
             "measurement unit per s)",
             NonNegative());
  }
};

/// Open loop: every command u/E/Q copies the reference r/E/Q of the same element and
/// quantity (a source in the scenario), scaled and offset. Measurements are used only by the
/// optional damping (no kick at the first sample: the past value is the first one).
class OpenLoop : public Controller {
 public:
  explicit OpenLoop(OpenLoopParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override { first_ = true; }
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

 private:
  OpenLoopParams params_;
  std::vector<int> reference_;  ///< Index in r of command i's reference.
  std::vector<double> scale_, offset_;
  std::vector<int> damped_;           ///< Index in y of command i's damping measurement; -1 = none.
  std::vector<double> damping_gain_;  ///< damping_i / period.
  std::vector<double> previous_;      ///< y of the damping measurement at the last sample.
  bool first_ = true;
};

}  // namespace lb
