#pragma once
/// `virtual_wall`: a one-sided plane wall rendered by a sampled spring-damper, the haptic
/// "virtual wall" of Colgate & Schenkel ("Passivity of a class of sampled-data systems:
/// application to haptic interfaces", J. Robotic Systems 14(1), 1997), with an optional pure
/// delay of whole samples, the mapping of the Cartesian force to joint efforts through the
/// transposed Jacobian measured by the device, and optional gravity compensation. Law, signs and
/// parameters: controllers/virtual_wall/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"

namespace lb {

/// Parameters of `virtual_wall`.
struct VirtualWallParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  /// Measurement channels of the position x (m), 1 to 3 of them (the wall's axes).
  std::vector<std::string> position = {"y/tip/x", "y/tip/y", "y/tip/z"};
  std::vector<double> normal = {0, 0, 1};   ///< Unit normal n (-), one per position channel.
  std::vector<double> point = {0, 0, 0};    ///< A point x0 of the plane (m), one per channel.
  double stiffness = 500;                   ///< K (N/m).
  double damping = 0;                       ///< B (N*s/m), on the backward difference of p.
  int delay_samples = 0;                    ///< d (samples): F_k is output at sample k + d.
  std::string jacobian = "y/tip/jacobian";  ///< Prefix of J entries; "" = direct force.
  bool gravity_compensation = false;        ///< Add y/<element>/gravity_torque.
  std::vector<std::string> commands;        ///< Command channels; empty = all, layout order.

  template <class A>
  void Serialize(A* a) {
    a->Visit("position", &position, "-",
             "measurement channels of the position (m), 1 to 3; the i-th is the axis named by "
             "its quantity (x, y or z) when it is one of those, else the i-th of x, y, z");
    a->Visit("normal", &normal, "-",
             "unit normal of the wall, one component per position channel; the wall pushes "
             "along +normal and the free side is where (x - point).normal > 0");
    a->Visit("point", &point, "m", "a point of the wall plane, one component per position channel");
    a->Visit("stiffness", &stiffness, "N/m", "wall stiffness K", NonNegative());
    a->Visit("damping", &damping, "N*s/m",
             "wall damping B on the backward difference (p_k - p_{k-1})/T of the penetration "
             "(may be negative, for passivity studies)",
             {-kInf, kInf, true, true});
    a->Visit("delay_samples", &delay_samples, "samples",
             "pure delay d: the force computed at sample k is output at sample k + d, 0 before",
             Range(0, 100000));
    a->Visit("jacobian", &jacobian, "-",
             "prefix of the Jacobian measurements <prefix>_<axis>_<element> (m/rad or m/m) for "
             "each command's element: u = J^T F; \"\" = the commands are the force components "
             "along the position axes directly (one command per position channel)");
    a->Visit("gravity_compensation", &gravity_compensation, "-",
             "add the measurement y/<element>/gravity_torque to each command");
    a->Visit("commands", &commands, "-",
             "command channels (N or N*m); empty = every command channel in layout order");
  }

  void Validate() const;
};

/// The sampled one-sided wall, per sample k (period T):
///   p_k = (point - x_k).n                                  penetration (m)
///   F_k = K p_k + B (p_k - max(p_{k-1}, 0)) / T   if p_k > 0, else 0   (N, along +n)
///   u_k = J_k^T n F_{k-d} (+ g_k)                 (F_{k-d} = 0 for k < d)
/// At the first sample after Configure/Reset there is no p_{k-1}: the difference is 0 there.
/// References are not used. Each command is clamped to its channel's [min, max].
class VirtualWall : public Controller {
 public:
  explicit VirtualWall(VirtualWallParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

 private:
  VirtualWallParams params_;
  double period_ = 0;
  std::vector<int> position_;        ///< Indices in y of the position channels.
  std::vector<int> command_;         ///< Indices in u of the commands driven.
  std::vector<int> jacobian_;        ///< Indices in y, [command * axes + axis]; empty = direct.
  std::vector<int> gravity_;         ///< Indices in y per command; empty = none.
  std::vector<double> lo_, hi_;      ///< Command ranges, per command driven.
  std::vector<double> history_;      ///< Ring of the last d + 1 wall forces (N).
  int head_ = 0;                     ///< Ring slot of the current sample.
  long samples_ = 0;                 ///< Samples since Reset.
  double previous_penetration_ = 0;  ///< p_{k-1} (m).
};

}  // namespace lb
