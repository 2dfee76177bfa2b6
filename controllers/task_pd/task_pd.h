#pragma once
/// `task_pd`: task-space (Cartesian) PD on a point set-point, mapped to joint commands through
/// the transposed Jacobian, tau = J^T F (+ gravity torque). Law, discretisation and parameters:
/// controllers/task_pd/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"

namespace lb {

/// Parameters of `task_pd`.
struct TaskPdParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  /// Measured point coordinates (m), one channel per task axis (1 to 3 axes).
  std::vector<std::string> position{"y/tip/x", "y/tip/y", "y/tip/z"};
  /// Set-point coordinates (m), one reference channel per task axis.
  std::vector<std::string> reference{"r/tip/x", "r/tip/y", "r/tip/z"};
  /// Jacobian channel prefix: element (axis a, command element E) is <prefix>_<a>_<E> (m/rad or
  /// m/m), a = quantity of the position channel; "" = identity (commands are the forces).
  std::string jacobian = "y/tip/jacobian";
  std::vector<double> kp{200.0};      ///< Stiffness per axis (N/m): one value or one per axis.
  std::vector<double> kd{2.0};        ///< Damping per axis (N*s/m): one value or one per axis.
  double velocity_filter = 0;         ///< Low-pass time constant of the velocity (s); 0 = none.
  bool gravity_compensation = false;  ///< Adds y/<E>/gravity_torque to each command u/<E>/*.
  double force_limit = kInf;          ///< Limit on |F| (N), the Euclidean norm; inf = none.
  std::vector<std::string> commands;  ///< Command channels driven; empty = every command.

  template <class A>
  void Serialize(A* a) {
    a->Visit("position", &position, "-",
             "measured point coordinates (m), one measurement channel per task axis (1-3)");
    a->Visit("reference", &reference, "-",
             "set-point coordinates (m), one reference channel per task axis (same count)");
    a->Visit("jacobian", &jacobian, "-",
             "Jacobian channel prefix: reads <prefix>_<a>_<E> for axis a (the quantity of the "
             "position channel, e.g. x) and command u/<E>/<q>; \"\" = identity: the commands "
             "are the force components along the axes (as many commands as axes)");
    a->Visit("kp", &kp, "N/m", "task-space stiffness, one value or one per axis", NonNegative());
    a->Visit("kd", &kd, "N*s/m",
             "task-space damping on the backward-difference velocity, one value or one per "
             "axis",
             NonNegative());
    a->Visit("velocity_filter", &velocity_filter, "s",
             "first-order low-pass time constant of the velocity estimate; 0 = none",
             NonNegative());
    a->Visit("gravity_compensation", &gravity_compensation, "-",
             "true: add the measurement y/<E>/gravity_torque to each command u/<E>/<q>");
    a->Visit("force_limit", &force_limit, "N",
             "limit on the norm |F| of the task force (F is scaled down, direction kept); inf "
             "= none",
             {0, kInf, true, false});
    a->Visit("commands", &commands, "-",
             "command channels driven (others stay 0); [] = every command in layout order");
  }
};

/// Task-space PD with J^T mapping, per sample k at period T:
///   v(k) = (x(k) - x(k-1))/T (v(0) = 0), low-passed by a = tau/(tau + T) if tau > 0,
///   F = kp (r - x) - kd v, scaled to |F| <= force_limit,
///   u_E = sum_a J_aE F_a (+ g_E), saturated to the command channel's [min, max].
class TaskPd : public Controller {
 public:
  explicit TaskPd(TaskPdParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

  /// Velocity estimate of axis `a` at the last Step (m/s).
  double velocity(int a) const { return velocity_[a]; }
  /// Task force of axis `a` at the last Step, after the force limit (N).
  double force(int a) const { return force_[a]; }

 private:
  TaskPdParams params_;
  std::vector<int> position_, reference_;  ///< Indices in y and r, one per axis.
  std::vector<int> command_;               ///< Indices in u of the driven commands.
  std::vector<int> jacobian_;  ///< Index in y of J(a, c), row-major [axis][command]; -1 = I.
  std::vector<int> gravity_;   ///< Index in y of each command's gravity torque; -1 = none.
  std::vector<double> kp_, kd_, lo_, hi_;
  double alpha_ = 0;  ///< Velocity filter pole tau/(tau + T); 0 = unfiltered.
  double period_ = 0;
  std::vector<double> previous_, velocity_, force_;  ///< State per axis.
  bool first_ = true;
};

}  // namespace lb
