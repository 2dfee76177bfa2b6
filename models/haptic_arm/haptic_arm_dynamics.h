#pragma once
/// Closed-form rigid-body dynamics of the 3-DOF PHANToM 1.5 haptic arm, after
/// M. C. Cavusoglu, D. Feygin, F. Tendick, "A critical study of the mechanical and electrical
/// properties of the PHANToM haptic interface and improvements for high-performance control",
/// Presence: Teleoperators and Virtual Environments 11(6), 2002.
///
/// Joints: θ1 base yaw, θ2 shoulder, θ3 elbow driven through a parallelogram, so θ3 is the
/// absolute forearm angle (not relative to the upper arm). Frame: y up, z toward the user,
/// origin at the tip at θ = 0. The equations of motion are
///
///   M(θ) θ̈ + C(θ, θ̇) θ̇ + N(θ) = τ,   τ = Jᵀ(θ) F_tip,
///
/// with C built from the Christoffel symbols of M (so Ṁ − 2C is skew-symmetric) and
/// N = ∂V/∂θ the gravity torque. Units: SI throughout (m, kg, kg·m², rad, N·m).
/// This is the analytic reference written from the equations, independent of any ModelSpec.

#include <Eigen/Core>

namespace lb {

/// Parameters of the PHANToM 1.5 model of Cavusoglu, Feygin and Tendick (Presence 11(6), 2002).
/// Bodies: a forearm, c coupler, be upper arm, df rear crank with counterweight, plus the base.
/// Inertias are principal moments about each body's centre of mass in its body frame.
struct HapticArmParams {
  /// Upper-arm length (shoulder to elbow), m.
  double l1 = 0.215;
  /// Forearm length (elbow to tip), m.
  double l2 = 0.170;
  /// Coupler (c) length parameter, m: by the terms l3²m_c in M33 and l3·m_c in N3, the offset
  /// of the coupler's centre of mass along the forearm direction (an inference, not a quote).
  double l3 = 0.0325;
  /// Upper-arm (be) centre-of-mass offset along the upper arm, m (from l5·m_be in N2;
  /// negative: behind the shoulder axis).
  double l5 = -0.0368;
  /// Rear-crank/counterweight (df) centre-of-mass offset, m (from −l6·m_df in N3: it sits
  /// opposite the forearm, so it balances it).
  double l6 = 0.0527;

  /// Forearm (a) mass, kg.
  double m_a = 0.0202;
  /// Coupler (c) mass, kg.
  double m_c = 0.0249;
  /// Upper arm (be) mass, kg.
  double m_be = 0.2359;
  /// Rear crank with counterweight (df) mass, kg.
  double m_df = 0.1906;

  /// Forearm (a) principal inertias xx, yy, zz, kg·m².
  double I_axx = 0.4864e-4, I_ayy = 0.001843e-4, I_azz = 0.4864e-4;
  /// Coupler (c) principal inertias xx, yy, zz, kg·m².
  double I_cxx = 0.959e-4, I_cyy = 0.959e-4, I_czz = 0.0051e-4;
  /// Upper arm (be) principal inertias xx, yy, zz, kg·m².
  double I_bexx = 11.09e-4, I_beyy = 10.06e-4, I_bezz = 0.591e-4;
  /// Rear crank with counterweight (df) principal inertias xx, yy, zz, kg·m².
  double I_dfxx = 7.11e-4, I_dfyy = 0.629e-4, I_dfzz = 6.246e-4;
  /// Base inertia about the vertical (yaw) axis, kg·m².
  double I_baseyy = 11.87e-4;

  /// Gravitational acceleration, m/s² (acts along −y).
  double g = 9.81;
};

/// Joint-space mass matrix M(θ), kg·m² (symmetric positive definite; M12 = M13 = 0).
Eigen::Matrix3d HapticArmMass(const HapticArmParams& p, const Eigen::Vector3d& theta);

/// Coriolis/centrifugal matrix C(θ, θ̇), N·m·s/rad, from the Christoffel symbols of M:
/// C_ij = Σ_k ½(∂M_ij/∂θ_k + ∂M_ik/∂θ_j − ∂M_jk/∂θ_i) θ̇_k. In particular
/// C23 = +½k cos(θ2 − θ3) θ̇3 and C32 = −½k cos(θ2 − θ3) θ̇2 (k = l1(l2 m_a + l3 m_c)).
Eigen::Matrix3d HapticArmCoriolis(const HapticArmParams& p, const Eigen::Vector3d& theta,
                                  const Eigen::Vector3d& theta_dot);

/// Gravity torque N(θ), N·m: N1 = 0, N2 = ½g(2l1m_a + 2l5m_be + l1m_c) cos θ2,
/// N3 = ½g(l2m_a + 2l3m_c − 2l6m_df) sin θ3. N = ∂V/∂θ with V from HapticArmPotential.
Eigen::Vector3d HapticArmGravity(const HapticArmParams& p, const Eigen::Vector3d& theta);

/// Gravitational potential energy V(θ), J, up to a constant (V(0) = −½g(l2m_a + 2l3m_c −
/// 2l6m_df)): V = ½g(2l1m_a + 2l5m_be + l1m_c) sin θ2 − ½g(l2m_a + 2l3m_c − 2l6m_df) cos θ3.
double HapticArmPotential(const HapticArmParams& p, const Eigen::Vector3d& theta);

/// Tip position, m (forward kinematics; zero at θ = 0):
/// x = sin θ1 (l1 cos θ2 + l2 sin θ3), y = l2 − l2 cos θ3 + l1 sin θ2,
/// z = −l1 + cos θ1 (l1 cos θ2 + l2 sin θ3).
Eigen::Vector3d HapticArmTip(const HapticArmParams& p, const Eigen::Vector3d& theta);

/// Tip Jacobian ∂(x, y, z)/∂θ, m/rad; joint torques from a tip force are τ = Jᵀ F_tip.
Eigen::Matrix3d HapticArmJacobian(const HapticArmParams& p, const Eigen::Vector3d& theta);

}  // namespace lb
