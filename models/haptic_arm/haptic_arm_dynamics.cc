#include "models/haptic_arm/haptic_arm_dynamics.h"

#include <cmath>

namespace lb {
namespace {

// k = l1(l2 m_a + l3 m_c): the coupling of the upper arm and forearm.
double CouplingK(const HapticArmParams& p) { return p.l1 * (p.l2 * p.m_a + p.l3 * p.m_c); }

// P, Q: the amplitudes of the cos 2θ2 and cos 2θ3 terms of 8·M11.
double TermP(const HapticArmParams& p) {
  return 4 * p.I_beyy - 4 * p.I_bezz + 4 * p.I_cyy - 4 * p.I_czz +
         p.l1 * p.l1 * (4 * p.m_a + p.m_c);
}
double TermQ(const HapticArmParams& p) {
  return 4 * p.I_ayy - 4 * p.I_azz + 4 * p.I_dfyy - 4 * p.I_dfzz - p.l2 * p.l2 * p.m_a -
         4 * p.l3 * p.l3 * p.m_c;
}

}  // namespace

Eigen::Matrix3d HapticArmMass(const HapticArmParams& p, const Eigen::Vector3d& theta) {
  const double t2 = theta(1), t3 = theta(2);
  const double k = CouplingK(p);
  const double l1s = p.l1 * p.l1, l2s = p.l2 * p.l2, l3s = p.l3 * p.l3;
  const double m11 =
      (4 * p.I_ayy + 4 * p.I_azz + 8 * p.I_baseyy + 4 * p.I_beyy + 4 * p.I_bezz + 4 * p.I_cyy +
       4 * p.I_czz + 4 * p.I_dfyy + 4 * p.I_dfzz + 4 * l1s * p.m_a + l2s * p.m_a + l1s * p.m_c +
       4 * l3s * p.m_c) / 8 +
      TermP(p) / 8 * std::cos(2 * t2) + TermQ(p) / 8 * std::cos(2 * t3) +
      k * std::cos(t2) * std::sin(t3);
  const double m22 = (4 * (p.I_bexx + p.I_cxx + l1s * p.m_a) + l1s * p.m_c) / 4;
  const double m33 = (4 * p.I_axx + 4 * p.I_dfxx + l2s * p.m_a + 4 * l3s * p.m_c) / 4;
  const double m23 = -0.5 * k * std::sin(t2 - t3);
  Eigen::Matrix3d m;
  m << m11, 0, 0,
       0, m22, m23,
       0, m23, m33;
  return m;
}

Eigen::Matrix3d HapticArmCoriolis(const HapticArmParams& p, const Eigen::Vector3d& theta,
                                  const Eigen::Vector3d& theta_dot) {
  // M depends on θ2, θ3 only; its non-constant entries are M11 and M23 = M32. Partials:
  //   a := ∂M11/∂θ2 = −¼P sin 2θ2 − k sin θ2 sin θ3,
  //   b := ∂M11/∂θ3 = −¼Q sin 2θ3 + k cos θ2 cos θ3,
  //   ∂M23/∂θ2 = −½k cos(θ2 − θ3) =: −e,   ∂M23/∂θ3 = +e.
  // The Christoffel symbols c_ijk = ½(∂M_ij/∂θk + ∂M_ik/∂θj − ∂M_jk/∂θi) that are non-zero:
  //   c_112 = c_121 = ½a, c_113 = c_131 = ½b, c_211 = −½a, c_311 = −½b,
  //   c_233 = ∂M23/∂θ3 = e, c_322 = ∂M32/∂θ2 = −e
  // (c_223 = c_232 = ½(∂M22/∂θ3 + ∂M23/∂θ2 − ∂M23/∂θ2) = 0, likewise c_323 = c_332 = 0).
  // With C_ij = Σ_k c_ijk θ̇k:
  //   C11 = ½(a θ̇2 + b θ̇3), C12 = ½a θ̇1, C13 = ½b θ̇1,
  //   C21 = −½a θ̇1, C22 = 0, C23 = +½k cos(θ2 − θ3) θ̇3,
  //   C31 = −½b θ̇1, C32 = −½k cos(θ2 − θ3) θ̇2, C33 = 0.
  const double t2 = theta(1), t3 = theta(2);
  const double d1 = theta_dot(0), d2 = theta_dot(1), d3 = theta_dot(2);
  const double k = CouplingK(p);
  const double a = -0.25 * TermP(p) * std::sin(2 * t2) - k * std::sin(t2) * std::sin(t3);
  const double b = -0.25 * TermQ(p) * std::sin(2 * t3) + k * std::cos(t2) * std::cos(t3);
  const double e = 0.5 * k * std::cos(t2 - t3);
  Eigen::Matrix3d c;
  c << 0.5 * (a * d2 + b * d3), 0.5 * a * d1, 0.5 * b * d1,
       -0.5 * a * d1, 0, e * d3,
       -0.5 * b * d1, -e * d2, 0;
  return c;
}

Eigen::Vector3d HapticArmGravity(const HapticArmParams& p, const Eigen::Vector3d& theta) {
  const double g2 = 0.5 * p.g * (2 * p.l1 * p.m_a + 2 * p.l5 * p.m_be + p.l1 * p.m_c);
  const double g3 = 0.5 * p.g * (p.l2 * p.m_a + 2 * p.l3 * p.m_c - 2 * p.l6 * p.m_df);
  return {0.0, g2 * std::cos(theta(1)), g3 * std::sin(theta(2))};
}

double HapticArmPotential(const HapticArmParams& p, const Eigen::Vector3d& theta) {
  const double g2 = 0.5 * p.g * (2 * p.l1 * p.m_a + 2 * p.l5 * p.m_be + p.l1 * p.m_c);
  const double g3 = 0.5 * p.g * (p.l2 * p.m_a + 2 * p.l3 * p.m_c - 2 * p.l6 * p.m_df);
  return g2 * std::sin(theta(1)) - g3 * std::cos(theta(2));
}

Eigen::Vector3d HapticArmTip(const HapticArmParams& p, const Eigen::Vector3d& theta) {
  const double s1 = std::sin(theta(0)), c1 = std::cos(theta(0));
  const double reach = p.l1 * std::cos(theta(1)) + p.l2 * std::sin(theta(2));
  return {s1 * reach, p.l2 - p.l2 * std::cos(theta(2)) + p.l1 * std::sin(theta(1)),
          -p.l1 + c1 * reach};
}

Eigen::Matrix3d HapticArmJacobian(const HapticArmParams& p, const Eigen::Vector3d& theta) {
  const double s1 = std::sin(theta(0)), c1 = std::cos(theta(0));
  const double s2 = std::sin(theta(1)), c2 = std::cos(theta(1));
  const double s3 = std::sin(theta(2)), c3 = std::cos(theta(2));
  const double reach = p.l1 * c2 + p.l2 * s3;
  Eigen::Matrix3d j;
  j << c1 * reach, -s1 * p.l1 * s2, s1 * p.l2 * c3,
       0, p.l1 * c2, p.l2 * s3,
       -s1 * reach, -c1 * p.l1 * s2, c1 * p.l2 * c3;
  return j;
}

}  // namespace lb
