#include "controllers/open_loop/open_loop.h"

#include <fmt/format.h>

#include "bench/core/error.h"
#include "controllers/loops.h"

namespace lb {

void OpenLoop::Configure(const ControllerSetup& setup) {
  const int m = setup.commands.size();
  scale_ = PerLoop(params_.scale, m, "scale");
  offset_ = PerLoop(params_.offset, m, "offset");
  reference_.assign(m, -1);
  damping_gain_.assign(m, 0.0);
  previous_.assign(m, 0.0);
  damped_ = PerLoopMeasurements(setup, params_.damping_measurement, m, "damping_measurement",
                                "command", "open_loop");
  if (!params_.damping_measurement.empty()) {
    const std::vector<double> d = PerLoop(params_.damping, m, "damping");
    for (int i = 0; i < m; ++i) damping_gain_[i] = damped_[i] >= 0 ? d[i] / setup.period : 0.0;
  }
  first_ = true;
  for (int i = 0; i < m; ++i) {
    const ChannelName cu = SplitChannelName(setup.commands[i].name);
    const std::string name = "r/" + cu.element + "/" + cu.quantity;
    reference_[i] = setup.references.Find(name);
    if (reference_[i] < 0) {
      throw ConfigError(fmt::format(
          "controller 'open_loop': no reference '{}' for command '{}': add a source for it "
          "under [references] (references given: {})",
          name, setup.commands[i].name,
          setup.references.empty() ? "none" : setup.references.Names()));
    }
  }
}

void OpenLoop::Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
                    const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) {
  for (size_t i = 0; i < reference_.size(); ++i) {
    double v = scale_[i] * r[reference_[i]] + offset_[i];
    if (damped_[i] >= 0) {
      const double yk = y[damped_[i]];
      if (first_) previous_[i] = yk;
      v -= damping_gain_[i] * (yk - previous_[i]);
      previous_[i] = yk;
    }
    u[static_cast<Eigen::Index>(i)] = v;
  }
  first_ = false;
}

}  // namespace lb
