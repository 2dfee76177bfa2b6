// The SCARA reference: the closed-form two-link equations of motion (with the gravity torque of
// the vertical plane) integrated with RK4.
// Written from the textbook Lagrangian (models/scara/README.md), not from the ModelSpec.

#include <fmt/format.h>

#include "models/kinematics.h"
#include "models/scara/scara.h"

namespace lb {
namespace {

class ScaraReferencePlant : public Plant {
 public:
  ScaraReferencePlant(const ScaraParams& p, double step)
      : p_(p), h_(step), spec_(BuildScaraSpec(p)) {}

  std::string Describe() const override {
    return fmt::format(
        "analytic reference: closed-form SCARA M(q)q'' + C(q,q')q' + G(q) = tau ({} plane), "
        "classical RK4 (double), h = {:g} s",
        p_.plane, h_);
  }
  int num_q() const override { return 2; }
  double step() const override { return h_; }
  void SetState(const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& v) override {
    x_ << q[0], q[1], v[0], v[1];
  }
  void GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const override {
    q << x_[0], x_[1];
    v << x_[2], x_[3];
  }
  void Step(const Eigen::Ref<const Eigen::VectorXd>& tau) override {
    const Eigen::Vector2d t(tau[0], tau[1]);
    tau_ = t;
    const Eigen::Vector4d k1 = Derivative(x_, t);
    const Eigen::Vector4d k2 = Derivative(x_ + 0.5 * h_ * k1, t);
    const Eigen::Vector4d k3 = Derivative(x_ + 0.5 * h_ * k2, t);
    const Eigen::Vector4d k4 = Derivative(x_ + h_ * k3, t);
    x_ += (h_ / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  bool GetJointAcceleration(Eigen::Ref<Eigen::VectorXd> qdd) const override {
    const Eigen::Vector4d d = Derivative(x_, tau_);
    qdd << d[2], d[3];
    return true;
  }
  void GetBodyPoses(std::vector<Pose>* poses) const override {
    // Planar kinematics from the same geometry as the spec (base height and link offset
    // are visual conventions shared with BuildScaraSpec).
    ForwardKinematicsInto(spec_, Eigen::Vector2d(x_[0], x_[1]), poses);
  }

 private:
  // x = (q1, q2, q1', q2'); returns x'.
  Eigen::Vector4d Derivative(const Eigen::Vector4d& x, const Eigen::Vector2d& tau) const {
    const double q1 = x[0], q2 = x[1], dq1 = x[2], dq2 = x[3];
    const Eigen::Matrix2d m = ScaraMassMatrix(p_, q2);
    // Coriolis/centrifugal: h = (m2*lc2 + mp*l2) * l1 * sin q2.
    const double h = (p_.m2 * p_.lc2 + p_.payload_mass * p_.l2) * p_.l1 * std::sin(q2);
    const Eigen::Vector2d c(-h * dq2 * (2 * dq1 + dq2), h * dq1 * dq1);
    // Gravity (zero in the horizontal plane).
    const Eigen::Vector2d g = ScaraGravityTorque(p_, Eigen::Vector2d(q1, q2));
    const Eigen::Vector2d qdd = m.ldlt().solve(tau - c - g);
    return Eigen::Vector4d(dq1, dq2, qdd[0], qdd[1]);
  }

  ScaraParams p_;
  double h_;
  ModelSpec spec_;  // for body poses only (rendering); the dynamics above do not use it
  Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
  Eigen::Vector2d tau_ = Eigen::Vector2d::Zero();  // the last step's efforts
};

}  // namespace

std::unique_ptr<Plant> MakeScaraReferencePlant(const ScaraParams& p, double step) {
  return std::make_unique<ScaraReferencePlant>(p, step);
}

}  // namespace lb
