#pragma once
/// The incremental (velocity-form) second-order law shared by `pid_velocity` (Lee 2008, eq. 4)
/// and `tdc` (eq. 7): per loop, with e = r - y,
///   u(k) = sat( u(k-1) + k_r (r(k) - r(k-1)) + k_e e(k) - k_1 (y(k) - y(k-1))
///                      - k_2 (y(k) - 2y(k-1) + y(k-2)) ),
/// u(k-1) being the saturated command (so the held command is its own anti-windup). At the
/// first sample past r and y equal the current ones and u(-1) = sat(u0).

#include <Eigen/Core>
#include <vector>

#include "controllers/loops.h"

namespace lb {

/// Coefficients and state of one loop.
struct IncrementalLoop {
  LoopIndex index;
  double k_r = 0, k_e = 0, k_1 = 0, k_2 = 0;  ///< Coefficients (command unit per y unit).
  double lo = 0, hi = 0, u0 = 0;              ///< Output limits and the initial command.
  double u1 = 0, r1 = 0, y1 = 0, y2 = 0;      ///< u(k-1), r(k-1), y(k-1), y(k-2).
};

/// Runs a set of independent incremental loops. No allocation in Step.
class IncrementalLaw {
 public:
  std::vector<IncrementalLoop>& loops() { return loops_; }
  const std::vector<IncrementalLoop>& loops() const { return loops_; }
  void Reset();
  void Step(const Eigen::Ref<const Eigen::VectorXd>& y, const Eigen::Ref<const Eigen::VectorXd>& r,
            Eigen::Ref<Eigen::VectorXd> u);

 private:
  std::vector<IncrementalLoop> loops_;
  bool first_ = true;
};

}  // namespace lb
