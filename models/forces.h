#pragma once
/// Force elements evaluated in shared code (outside the engine seam): springs, dampers,
/// couplings, friction, driven springs (tyres), travel stops, joint and endpoint effort inputs,
/// point couplings to a moving world point (a velocity-source user) and simulated hands.

#include <Eigen/Core>
#include <vector>

#include "bench/core/signal.h"
#include "models/model_spec.h"

namespace lb {

/// The effort (N*m or N, along +axis) of a driven spring on its joint at (q, v) with the
/// disturbance w and its rate: -k (q - rest - w) - c (v - w_rate), for a unilateral spring 0
/// while stretched and never negative-of-a-push (max(0, .)) while compressed.
double DrivenSpringEffort(const DrivenSpring& spring, double q, double v, double w,
                          double w_rate);
/// The effort of a travel stop on its joint at (q, v): -k (q - upper) - c v above `upper`, cut
/// at 0 so that it only pushes back (likewise below `lower`), 0 inside the range.
double TravelStopEffort(const JointTravelStop& stop, double q, double v);

/// The disturbance channels (w/...) the force elements of `spec` read, in order of first use:
/// a driven spring's input (the joint's position unit), a joint effort input (N*m or N), an
/// endpoint force's three components (N), a point coupling's displacement (m), a hand's
/// target displacement (m, if it has one). A channel read by several elements appears once.
SignalLayout ForceDisturbanceLayout(const ModelSpec& spec);

/// The force elements' truth channels, in spec order: a named point coupling's
/// x/<name>/force_x, _y, _z (N, the world force on its body point) and x/<name>/power (W,
/// F . v_p); a hand's x/<name>/force_x, _y, _z, x/<name>/power and x/<name>/x, _y, _z (m, the
/// hand's world position). ForceElements::Truth writes them in this order.
SignalLayout ForceTruthLayout(const ModelSpec& spec);

/// The force elements of a spec, bound once at construction: each element's disturbance
/// channels resolved to indices, Coulomb friction ordered after every other element (its
/// stiction balances them), internal states (LuGre bristles, hands) owned. Add and Truth never
/// allocate or throw.
///
/// A hand (HandModel) is integrated in Add by semi-implicit Euler with its body point held at
/// the step's start (p, v_p): F = k_c (x_h - p) + c_c (v_h - v_p) from the hand state at the
/// step's start is the force applied to the body over the step, and
///   v_h += h (k_d (target - x_h) - c_d v_h - F) / m_h,   x_h += h v_h   (the new v_h).
/// The body and the hand get equal and opposite forces over each step, so with an engine's own
/// semi-implicit Euler the pair is the semi-implicit Euler discretisation of the coupled
/// system. Stable for h^2 (k_c + k_d) / m_h + 2 h (c_c + c_d) / m_h < 4 with the point held;
/// the constructor refuses a hand beyond it (ConfigError naming the hand).
class ForceElements {
 public:
  /// `disturbances` is the model's disturbance layout (it holds ForceDisturbanceLayout's
  /// channels); `h` the physics step (s) over which internal states are advanced.
  ForceElements(const ModelSpec& spec, const SignalLayout& disturbances, double h);

  /// Internal states back to zero; every hand back on its body point at rest (x_h = p,
  /// v_h = 0 at the joint positions of the next Add or Truth, i.e. where the realisation was
  /// reset to).
  void Reset();
  /// True if the spec has no force element (Add then does nothing).
  bool empty() const { return elements_.empty(); }
  /// Adds every element's joint efforts at state (q, v) to `tau` (N*m or N per joint), which
  /// already holds every other effort on the joints (actuators). `w` are the disturbances and
  /// `w_rate` their exact time derivatives (unit/s) over the step. Advances internal states
  /// by one step h.
  void Add(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
           const Eigen::Ref<const Eigen::VectorXd>& w,
           const Eigen::Ref<const Eigen::VectorXd>& w_rate, Eigen::VectorXd* tau);
  /// Potential energy (J) stored in the springs at q with disturbances w: 1/2 k x^2 of every
  /// joint spring, coupling, driven spring (a unilateral one only while compressed) and
  /// travel stop (beyond its range), 1/2 k |p_u - p|^2 of every point coupling and
  /// 1/2 k_c |x_h - p|^2 + 1/2 k_d |target - x_h|^2 of every hand (its current state). The
  /// other elements store none (a LuGre bristle's is neglected: it is presliding only).
  double PotentialEnergy(const Eigen::VectorXd& q, const Eigen::Ref<const Eigen::VectorXd>& w) const;
  /// Kinetic energy (J) of the hands' masses, 1/2 m_h |v_h|^2 summed (0 without hands).
  double HandKineticEnergy() const;
  /// The ForceTruthLayout values at state (q, v) with disturbances w and rates w_rate, from
  /// the hands' current states: the forces each element puts on its body point there (a hand's
  /// from its state after the last step), their power F . v_p and the hands' positions. `x`
  /// has ForceTruthLayout(spec).size() entries.
  void Truth(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
             const Eigen::Ref<const Eigen::VectorXd>& w,
             const Eigen::Ref<const Eigen::VectorXd>& w_rate, Eigen::Ref<Eigen::VectorXd> x) const;
  /// True if some element has an internal state that Truth reads (a hand): a realisation that
  /// does not run these shared elements cannot give its force truth.
  bool has_hands() const { return !hands_.empty(); }

 private:
  struct Bound {
    ForceElement element;
    int w[3] = {-1, -1, -1};  // disturbance indices the element reads
    int state = -1;           // index into state_ (LuGre) or hands_ (HandModel), or -1
  };
  struct HandState {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();  // x_h, m, world
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // v_h, m/s
    bool placed = false;  // false after Reset: the hand sits on its point at rest
  };
  /// World position p and velocity v_p of a body point at (q, v). Fills poses_.
  void PointMotion(const Eigen::VectorXd& q, const Eigen::VectorXd& v, int body,
                   const Eigen::Vector3d& point, Eigen::Vector3d* p, Eigen::Vector3d* v_p) const;
  /// tau += J^T F for a world force F at the world point p of `body` (poses_ filled).
  void AddPointForce(int body, const Eigen::Vector3d& p, const Eigen::Vector3d& force,
                     Eigen::VectorXd* tau) const;
  /// A hand's target (m, world) with disturbances w.
  static Eigen::Vector3d HandTarget(const HandModel& hand, const Bound& b,
                                    const Eigen::Ref<const Eigen::VectorXd>& w);

  ModelSpec spec_;  // bodies and joints (point forces walk the kinematics)
  double h_;
  std::vector<Bound> elements_;  // Coulomb friction last
  std::vector<double> state_;
  std::vector<HandState> hands_;
  mutable std::vector<Pose> poses_;  // point-force scratch
};

}  // namespace lb
