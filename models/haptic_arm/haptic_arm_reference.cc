// The haptic-arm reference: the closed-form equations of motion on the independent
// coordinates, RK4. Written from the equations (haptic_arm_dynamics.h), not from the spec.

#include "models/haptic_arm/haptic_arm_reference.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <variant>
#include <vector>

#include "models/engine_dynamics.h"

namespace lb {

void HapticArmBodyPoses(const HapticArmModelParams& p, const Eigen::Vector3d& theta,
                        std::vector<Pose>* poses) {
  // S the shoulder; the yaw R_y(theta1); the pitch of the upper arm and coupler (theta2) and of
  // the rear crank and forearm (theta3) about -x of the yawed frame. u = upper arm direction,
  // f = forearm direction (the body -y axis of the forearm and rear crank).
  const Eigen::Vector3d shoulder(0, p.l2, -p.l1);
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(theta[0], Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond arm = yaw * Eigen::AngleAxisd(-theta[1], Eigen::Vector3d::UnitX());
  const Eigen::Quaterniond fore = yaw * Eigen::AngleAxisd(-theta[2], Eigen::Vector3d::UnitX());
  const double s1 = std::sin(theta[0]), c1 = std::cos(theta[0]);
  const Eigen::Vector3d h(s1, 0, c1), y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = std::cos(theta[1]) * h + std::sin(theta[1]) * y;
  const Eigen::Vector3d f = std::sin(theta[2]) * h - std::cos(theta[2]) * y;
  poses->resize(5);
  (*poses)[0] = {shoulder, yaw};
  (*poses)[1] = {shoulder, arm};
  (*poses)[2] = {shoulder, fore};
  (*poses)[3] = {shoulder + p.l1 * u, fore};
  (*poses)[4] = {shoulder + p.l3 * f, arm};
}

namespace {

class HapticArmReferencePlant : public Plant {
 public:
  HapticArmReferencePlant(const HapticArmModelParams& p, double step)
      : p_(p), dyn_(HapticArmDynamicsParams(p)), armature_(HapticArmArmature(p)), h_(step) {}

  std::string Describe() const override {
    return fmt::format(
        "analytic reference: closed-form PHANToM M(theta)theta'' + C theta' + N = tau "
        "(Cavusoglu et al. 2002, with the reflected rotor inertia), classical RK4 on the 3 "
        "independent coordinates (double), h = {:g} s",
        h_);
  }
  int num_q() const override { return 5; }
  double step() const override { return h_; }
  void SetState(const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& v) override {
    x_ << q[0], q[1], q[2], v[0], v[1], v[2];
  }
  void GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const override {
    q << x_[0], x_[1], x_[2], x_[2] - x_[1], x_[1] - x_[2];
    v << x_[3], x_[4], x_[5], x_[5] - x_[4], x_[4] - x_[5];
  }
  void Step(const Eigen::Ref<const Eigen::VectorXd>& tau) override {
    // Generalized forces on theta: tau_ind + S^T tau_dep, S rows (0, -1, 1) and (0, 1, -1).
    const double dep = tau[3] - tau[4];
    tau_ = Eigen::Vector3d(tau[0], tau[1] - dep, tau[2] + dep);
    // RK4 is fourth order only where the dynamics are smooth: a step that crosses a travel
    // limit (the stop's kink) is split at the crossing, located by bisection.
    Vec6 x = x_;
    double left = h_;
    for (int split = 0; split < 4 && left > 0; ++split) {
      const Vec6 end = Rk4(x, left);
      if (SameRegions(x, end)) {
        x = end;
        left = 0;
        break;
      }
      double lo = 0, hi = left;
      for (int k = 0; k < 60 && hi - lo > 1e-15 * h_; ++k) {
        const double mid = 0.5 * (lo + hi);
        (SameRegions(x, Rk4(x, mid)) ? lo : hi) = mid;
      }
      x = Rk4(x, hi);
      left -= hi;
    }
    if (left > 0) x = Rk4(x, left);
    x_ = x;
  }
  bool GetJointAcceleration(Eigen::Ref<Eigen::VectorXd> qdd) const override {
    const Vec6 d = Derivative(x_, tau_);
    qdd << d[3], d[4], d[5], d[5] - d[4], d[4] - d[5];
    return true;
  }
  void GetBodyPoses(std::vector<Pose>* poses) const override {
    HapticArmBodyPoses(p_, x_.head<3>(), poses);
  }

 private:
  using Vec6 = Eigen::Matrix<double, 6, 1>;

  Vec6 Rk4(const Vec6& x, double h) const {
    const Vec6 k1 = Derivative(x, tau_);
    const Vec6 k2 = Derivative(x + 0.5 * h * k1, tau_);
    const Vec6 k3 = Derivative(x + 0.5 * h * k2, tau_);
    const Vec6 k4 = Derivative(x + h * k3, tau_);
    return x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4);
  }

  // -1 below the lower limit, 0 inside, 1 above the upper one.
  int Region(const Vec6& x, int j) const {
    return x[j] > p_.upper_limits[j] ? 1 : x[j] < p_.lower_limits[j] ? -1 : 0;
  }
  bool SameRegions(const Vec6& a, const Vec6& b) const {
    for (int j = 0; j < 3; ++j) {
      if (Region(a, j) != Region(b, j)) return false;
    }
    return true;
  }

  // x = (theta, theta'); returns x'.
  Vec6 Derivative(const Vec6& x, const Eigen::Vector3d& tau) const {
    const Eigen::Vector3d th = x.head<3>(), dth = x.tail<3>();
    Eigen::Matrix3d m = HapticArmMass(dyn_, th);
    m.diagonal() += armature_;
    Eigen::Vector3d rhs = tau - HapticArmCoriolis(dyn_, th, dth) * dth - HapticArmGravity(dyn_, th);
    // The travel stops, evaluated at every RK4 stage (a stiff spring held over the step
    // would make the reference first order): pushing only, as JointTravelStop.
    for (int j = 0; j < 3; ++j) {
      const double q = th[j], v = dth[j];
      if (q > p_.upper_limits[j]) {
        rhs[j] +=
            std::min(0.0, -p_.stop_stiffness * (q - p_.upper_limits[j]) - p_.stop_damping * v);
      } else if (q < p_.lower_limits[j]) {
        rhs[j] +=
            std::max(0.0, -p_.stop_stiffness * (q - p_.lower_limits[j]) - p_.stop_damping * v);
      }
    }
    Vec6 d;
    d << dth, m.ldlt().solve(rhs);
    return d;
  }

  HapticArmModelParams p_;
  HapticArmParams dyn_;
  Eigen::Vector3d armature_;
  double h_;
  Vec6 x_ = Vec6::Zero();
  Eigen::Vector3d tau_ = Eigen::Vector3d::Zero();  // the last step's generalized forces
};

}  // namespace

std::unique_ptr<Plant> MakeHapticArmReferencePlant(const HapticArmModelParams& p, double step) {
  return std::make_unique<HapticArmReferencePlant>(p, step);
}

std::unique_ptr<Dynamics> MakeHapticArmReference(const HapticArmModelParams& p,
                                                 const ModelSpec& spec, double step) {
  // The plant integrates the travel stops itself (at every RK4 stage); the shared force
  // elements apply the rest (friction, the tip force, the user).
  ModelSpec without_stops = spec;
  std::erase_if(without_stops.forces,
                [](const ForceElement& f) { return std::holds_alternative<JointTravelStop>(f); });
  return std::make_unique<EngineDynamics>(without_stops, MakeHapticArmReferencePlant(p, step));
}

}  // namespace lb
