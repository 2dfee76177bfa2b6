// The haptic_1dof reference, written from the equation (README.md, "Equations"), not from the
// ModelSpec's force elements:
//
//   m x'' = F - b x' + f_ext - k_g (x - x_a - w) - c_g (x' - w')     (k_g = c_g = 0: no user)
//
// linear in s = (x, x') with the input g(tau) = g0 + g1 tau over a physics step (tau from the
// step's start): g0 = F + f_ext + k_g (x_a + w) + c_g w' with the force F and f_ext held
// (zero-order hold, as the engines apply them) and the grip anchor moving with its exact rate,
// g1 = k_g w'. Holding w over the step instead would lag the stiff grip by h/2, a spurious
// damper k_g h / 2 (5 N*s/m at k_g = 1e6 N/m, h = 1e-5 s: more than b itself); the ramp leaves
// an O(h^2) error (w'' and the c_g w' term held). One step is solved exactly:
//
//   s' = A s + B g,  A = [0 1; -k_g/m -(b + c_g)/m],  B = [0; 1/m]
//   s_{k+1} = Phi s_k + Gamma0 g0 + Gamma1 g1,
//   [Phi Gamma0 Gamma1; 0 0 1; 0 0 0] = exp([A B 0; 0 0 1; 0 0 0] h)
//
// (Van Loan's augmented matrix exponential, once per h). Coulomb friction is not linear: the
// reference refuses it.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "bench/core/error.h"
#include "models/actuators.h"
#include "models/forces.h"
#include "models/haptic_1dof/haptic_1dof.h"

namespace lb {
namespace {

class Haptic1DofReference final : public Dynamics {
 public:
  Haptic1DofReference(const Haptic1DofParams& p, const ModelSpec& spec, double h)
      : p_(p), h_(h), origin_(spec.joints.at(0).origin), axis_(spec.joints.at(0).axis) {
    if (!(h > 0) || !std::isfinite(h)) {
      throw ConfigError(
          fmt::format("haptic_1dof reference: physics step must be > 0 s, got {:g}", h));
    }
    if (p.coulomb_friction > 0) {
      throw ConfigError(fmt::format(
          "haptic_1dof reference: model.params.coulomb_friction = {:g} N; the analytic "
          "reference is the linear equation (coulomb_friction = 0): run Coulomb friction on an "
          "engine (physics.engine = \"bullet\" or \"ode\")",
          p.coulomb_friction));
    }
    const SignalLayout commands = ActuatorCommandLayout(spec);
    const SignalLayout disturbances = ForceDisturbanceLayout(spec);
    if (spec.num_joints() != 1 || commands.size() != 1 || commands[0].name != "u/handle/force") {
      throw ConfigError(
          "haptic_1dof reference: expects one prismatic joint and the command u/handle/force "
          "(BuildHaptic1DofSpec)");
    }
    push_ = disturbances.Require("w/handle/force", "haptic_1dof reference");
    user_ = p.user == "velocity"
                ? disturbances.Require("w/user/displacement", "haptic_1dof reference")
                : -1;
    const double kg = user_ >= 0 ? p.user_stiffness : 0.0;
    const double cg = user_ >= 0 ? p.user_damping : 0.0;
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    m(0, 1) = 1;
    m(1, 0) = -kg / p.mass;
    m(1, 1) = -(p.damping + cg) / p.mass;
    m(1, 2) = 1 / p.mass;
    m(2, 3) = 1;
    const Eigen::Matrix4d e = (m * h).exp();
    phi_ = e.topLeftCorner<2, 2>();
    gamma0_ = e.block<2, 1>(0, 2);
    gamma1_ = e.block<2, 1>(0, 3);
    phi_row_acc_ = Eigen::Vector2d(m(1, 0), m(1, 1));
  }

  std::string Describe() const override {
    return fmt::format(
        "analytic reference: m x'' = F - b x' + f_ext - k_g (x - x_a - w) - c_g (x' - w') with "
        "the inputs held over the step, exact discretisation (matrix exponential, double), "
        "h = {:g} s",
        h_);
  }
  double step() const override { return h_; }

  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             const Eigen::Ref<const Eigen::VectorXd>& v) override {
    SetJointState(q, v);
    input_ = 0;
    stepped_ = false;
  }
  void SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& v) override {
    s_ = Eigen::Vector2d(q[0], v[0]);
  }
  void GetJointState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const override {
    q[0] = s_[0];
    v[0] = s_[1];
  }
  void GetJointAcceleration(Eigen::Ref<Eigen::VectorXd> qdd) const override {
    // The exact derivative at the current state with the last step's inputs held.
    qdd[0] = stepped_ ? phi_row_acc_.dot(s_) + input_ / p_.mass : 0.0;
  }
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& w,
            const Eigen::Ref<const Eigen::VectorXd>& w_rate) override {
    force_ = std::clamp(u[0], -p_.force_limit, p_.force_limit);
    input_ = force_ + w[push_];
    double ramp = 0;  // g1 (N/s)
    if (user_ >= 0) {
      input_ +=
          p_.user_stiffness * (p_.initial_position + w[user_]) + p_.user_damping * w_rate[user_];
      ramp = p_.user_stiffness * w_rate[user_];
    }
    s_ = phi_ * s_ + gamma0_ * input_ + gamma1_ * ramp;
    input_ += ramp * h_;  // g at the end of the step, for the acceleration there
    stepped_ = true;
  }
  void GetActuatorTruth(Eigen::Ref<Eigen::VectorXd> x) const override {
    x[0] = force_;  // x/handle/effort: the force applied over the last step, after the limit
  }
  void GetBodyPoses(std::vector<Pose>* poses) const override {
    (*poses)[0].position = origin_.position + origin_.orientation * (axis_ * s_[0]);
    (*poses)[0].orientation = origin_.orientation;
  }

 private:
  Haptic1DofParams p_;
  double h_;
  Pose origin_;  // the joint frame (visual layout only)
  Eigen::Vector3d axis_;
  int push_ = -1, user_ = -1;  // disturbance indices (user_ = -1: no user)
  Eigen::Matrix2d phi_;        // e^{A h}
  Eigen::Vector2d gamma0_;     // int_0^h e^{A (h - t)} dt B
  Eigen::Vector2d gamma1_;     // int_0^h e^{A (h - t)} t dt B
  // The acceleration row of A: x'' = [-k_g/m, -(b + c_g)/m] s + g/m.
  Eigen::Vector2d phi_row_acc_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d s_ = Eigen::Vector2d::Zero();
  double force_ = 0, input_ = 0;
  bool stepped_ = false;
};

}  // namespace

std::unique_ptr<Dynamics> MakeHaptic1DofReference(const Haptic1DofParams& p, const ModelSpec& spec,
                                                  double step) {
  return std::make_unique<Haptic1DofReference>(p, spec, step);
}

}  // namespace lb
