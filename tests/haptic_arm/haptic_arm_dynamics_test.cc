// The closed-form PHANToM 1.5 dynamics (Cavusoglu, Feygin, Tendick, Presence 11(6), 2002):
// M symmetric positive definite, its values at θ = 0, the apparent tip mass, the Christoffel
// structure of C (Ṁ − 2C skew, C against numerical Christoffel symbols), J against finite
// differences of the tip, N = ∇V, and energy conservation of the free arm under RK4.

#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "models/haptic_arm/haptic_arm_dynamics.h"

namespace {

using lb::HapticArmParams;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

// A grid over (and beyond) the device's workspace: base yaw ±90°, shoulder −45°…90°,
// forearm −90°…90°.
std::vector<Vector3d> WorkspaceGrid(int n) {
  std::vector<Vector3d> grid;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l) {
        const double u = double(i) / (n - 1), v = double(j) / (n - 1), w = double(l) / (n - 1);
        grid.emplace_back(-kPi / 2 + u * kPi, -kPi / 4 + v * 0.75 * kPi, -kPi / 2 + w * kPi);
      }
  return grid;
}

// ∂M/∂θk by central differences.
Matrix3d MassPartial(const HapticArmParams& p, const Vector3d& th, int k, double h = 1e-5) {
  Vector3d tp = th, tm = th;
  tp(k) += h;
  tm(k) -= h;
  return (lb::HapticArmMass(p, tp) - lb::HapticArmMass(p, tm)) / (2 * h);
}

// Ṁ = d/dt M(θ + t θ̇) at t = 0 by the fourth-order central difference
// (8(M(h) − M(−h)) − (M(2h) − M(−2h)))/(12h): the second-order one leaves ~3e-9 relative
// truncation error at |θ̇| ~ 5 rad/s, the size of the tolerance itself.
Matrix3d MassRate(const HapticArmParams& p, const Vector3d& th, const Vector3d& td,
                  double h = 1e-4) {
  auto m = [&](double t) { return lb::HapticArmMass(p, th + t * td); };
  return (8 * (m(h) - m(-h)) - (m(2 * h) - m(-2 * h))) / (12 * h);
}

struct State {
  Vector3d q, v;
};

State Deriv(const HapticArmParams& p, const State& s) {
  const Matrix3d m = lb::HapticArmMass(p, s.q);
  const Vector3d rhs = -lb::HapticArmCoriolis(p, s.q, s.v) * s.v - lb::HapticArmGravity(p, s.q);
  return {s.v, m.llt().solve(rhs)};
}

State Rk4Step(const HapticArmParams& p, const State& s, double h) {
  auto add = [](const State& a, const State& b, double c) {
    return State{a.q + c * b.q, a.v + c * b.v};
  };
  const State k1 = Deriv(p, s);
  const State k2 = Deriv(p, add(s, k1, h / 2));
  const State k3 = Deriv(p, add(s, k2, h / 2));
  const State k4 = Deriv(p, add(s, k3, h));
  return {s.q + h / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q),
          s.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v)};
}

double Energy(const HapticArmParams& p, const State& s) {
  return 0.5 * s.v.dot(lb::HapticArmMass(p, s.q) * s.v) + lb::HapticArmPotential(p, s.q);
}

// Max |E(t) − E(0)| over a free run of duration T from s0 with step h.
double EnergyDrift(const HapticArmParams& p, State s, double duration, double h) {
  const double e0 = Energy(p, s);
  const int n = int(std::lround(duration / h));
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    s = Rk4Step(p, s, h);
    worst = std::max(worst, std::abs(Energy(p, s) - e0));
  }
  return worst;
}

}  // namespace

TEST_CASE("haptic arm: M is symmetric positive definite over the workspace", "[haptic_arm]") {
  const HapticArmParams p;
  double min_eig = 1e9;
  for (const Vector3d& th : WorkspaceGrid(13)) {
    const Matrix3d m = lb::HapticArmMass(p, th);
    REQUIRE((m - m.transpose()).norm() == 0.0);
    REQUIRE(m(0, 1) == 0.0);
    REQUIRE(m(0, 2) == 0.0);
    Eigen::SelfAdjointEigenSolver<Matrix3d> es(m);
    min_eig = std::min(min_eig, es.eigenvalues().minCoeff());
    REQUIRE(es.eigenvalues().minCoeff() > 0.0);
  }
  std::printf("haptic arm: smallest eigenvalue of M over the grid %.4e kg m^2\n", min_eig);
  CHECK(min_eig > 5e-4);
}

TEST_CASE("haptic arm: M(0) equals the published diagonal", "[haptic_arm]") {
  const HapticArmParams p;
  const Matrix3d m = lb::HapticArmMass(p, Vector3d::Zero());
  std::printf("haptic arm: M(0) = diag(%.6e, %.6e, %.6e) kg m^2\n", m(0, 0), m(1, 1), m(2, 2));
  // Printed as 3.573e-3, 2.426e-3, 0.932e-3: equal when rounded to those digits.
  CHECK(std::abs(m(0, 0) - 3.573e-3) <= 0.5e-6);
  CHECK(std::abs(m(1, 1) - 2.426e-3) <= 0.5e-6);
  CHECK(std::abs(m(2, 2) - 0.932e-3) <= 0.5e-6);
  // θ2 = θ3 = 0: sin(θ2 − θ3) = 0, so M is diagonal there.
  CHECK(m(1, 2) == 0.0);
  CHECK(m(2, 1) == 0.0);
}

TEST_CASE("haptic arm: apparent tip mass at θ = 0", "[haptic_arm]") {
  const HapticArmParams p;
  const Vector3d th = Vector3d::Zero();
  const Matrix3d m = lb::HapticArmMass(p, th);
  const Matrix3d j = lb::HapticArmJacobian(p, th);
  const Matrix3d lambda = (j * m.inverse() * j.transpose()).inverse();
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(0.5 * (lambda + lambda.transpose()));
  const Vector3d grams = 1e3 * es.eigenvalues();  // ascending
  std::printf("haptic arm: apparent tip mass eigenvalues at 0: %.3f %.3f %.3f g\n", grams(0),
              grams(1), grams(2));
  // At θ = 0, J = diag(l1, l1, l2) and M is diagonal: the eigenvalues are M33/l2², M22/l1²,
  // M11/l1² = 32.25, 52.49, 77.31 g.
  CHECK(grams(0) == Approx(m(2, 2) / (p.l2 * p.l2) * 1e3).epsilon(1e-12));
  CHECK(grams(1) == Approx(m(1, 1) / (p.l1 * p.l1) * 1e3).epsilon(1e-12));
  CHECK(grams(2) == Approx(m(0, 0) / (p.l1 * p.l1) * 1e3).epsilon(1e-12));
  // The published 32 and 77 g hold to the printed precision (±0.5 g).
  CHECK(std::abs(grams(0) - 32.0) <= 0.5);
  CHECK(std::abs(grams(2) - 77.0) <= 0.5);
  // The published 53 g does not quite: the parameters give 52.49 g (rounds to 52), 0.51 g off.
  // Within 1 g of the printed figure; the exact value is pinned above.
  CHECK(std::abs(grams(1) - 53.0) <= 1.0);
  CHECK(std::abs(grams(1) - 52.49) <= 0.005);
}

TEST_CASE("haptic arm: Mdot - 2C is skew-symmetric", "[haptic_arm]") {
  const HapticArmParams p;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ang(-1.5, 1.5), vel(-5.0, 5.0);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3d th(ang(rng), ang(rng), ang(rng));
    const Vector3d td(vel(rng), vel(rng), vel(rng));
    const Matrix3d mdot = MassRate(p, th, td);
    const Matrix3d n = mdot - 2 * lb::HapticArmCoriolis(p, th, td);
    const double rel = (n + n.transpose()).norm() / mdot.norm();
    worst = std::max(worst, rel);
    REQUIRE(rel < 1e-9);
  }
  std::printf("haptic arm: max |(Mdot - 2C) + (Mdot - 2C)^T| / |Mdot| = %.2e\n", worst);
}

TEST_CASE("haptic arm: the widely copied C32 sign breaks the skew symmetry", "[haptic_arm]") {
  const HapticArmParams p;
  const Vector3d th(0.3, 0.4, -0.2), td(0.5, 1.0, -0.7);
  Matrix3d c = lb::HapticArmCoriolis(p, th, td);
  const Matrix3d mdot = MassRate(p, th, td);
  c(2, 1) = -c(2, 1);  // the misprint: C32 = +½k cos(θ2 − θ3) θ̇2
  const Matrix3d n = mdot - 2 * c;
  CHECK((n + n.transpose()).norm() / mdot.norm() > 0.1);
}

TEST_CASE("haptic arm: C equals the Christoffel symbols of M computed numerically",
          "[haptic_arm]") {
  const HapticArmParams p;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> ang(-1.5, 1.5), vel(-5.0, 5.0);
  double worst = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Vector3d th(ang(rng), ang(rng), ang(rng));
    const Vector3d td(vel(rng), vel(rng), vel(rng));
    const std::array<Matrix3d, 3> dm = {MassPartial(p, th, 0), MassPartial(p, th, 1),
                                        MassPartial(p, th, 2)};
    Matrix3d c_num = Matrix3d::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          c_num(i, j) += 0.5 * (dm[k](i, j) + dm[j](i, k) - dm[i](j, k)) * td(k);
    const Matrix3d c = lb::HapticArmCoriolis(p, th, td);
    const double rel = (c - c_num).norm() / c.norm();
    worst = std::max(worst, rel);
    REQUIRE(rel < 1e-8);
  }
  std::printf("haptic arm: max |C - C_christoffel,num| / |C| = %.2e\n", worst);
}

TEST_CASE("haptic arm: the Jacobian equals finite differences of the tip", "[haptic_arm]") {
  const HapticArmParams p;
  REQUIRE(lb::HapticArmTip(p, Vector3d::Zero()).norm() == 0.0);
  double worst = 0;
  for (const Vector3d& th : WorkspaceGrid(7)) {
    Matrix3d j_num;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vector3d tp = th, tm = th;
      tp(k) += h;
      tm(k) -= h;
      j_num.col(k) = (lb::HapticArmTip(p, tp) - lb::HapticArmTip(p, tm)) / (2 * h);
    }
    const double err = (lb::HapticArmJacobian(p, th) - j_num).norm();
    worst = std::max(worst, err);
    REQUIRE(err < 1e-9);
  }
  std::printf("haptic arm: max |J - J_num| = %.2e m/rad\n", worst);
}

TEST_CASE("haptic arm: gravity is the gradient of the potential", "[haptic_arm]") {
  const HapticArmParams p;
  for (const Vector3d& th : WorkspaceGrid(7)) {
    const Vector3d n = lb::HapticArmGravity(p, th);
    REQUIRE(n(0) == 0.0);
    const double h = 1e-6;
    Vector3d grad;
    Matrix3d dn;  // dn(i, j) = ∂N_i/∂θ_j
    for (int k = 0; k < 3; ++k) {
      Vector3d tp = th, tm = th;
      tp(k) += h;
      tm(k) -= h;
      grad(k) = (lb::HapticArmPotential(p, tp) - lb::HapticArmPotential(p, tm)) / (2 * h);
      dn.col(k) = (lb::HapticArmGravity(p, tp) - lb::HapticArmGravity(p, tm)) / (2 * h);
    }
    REQUIRE((grad - n).norm() < 1e-9);
    REQUIRE((dn - dn.transpose()).norm() < 1e-9);  // curl-free
  }
  // The counterweights over-balance: both gravity coefficients are negative.
  const Vector3d n = lb::HapticArmGravity(p, Vector3d(0, 0, kPi / 2));
  std::printf("haptic arm: N(0, 0, pi/2) = (%.4e, %.4e, %.4e) N m\n", n(0), n(1), n(2));
  CHECK(n(1) < 0);
  CHECK(n(2) < 0);
}

TEST_CASE("haptic arm: the free arm conserves energy under RK4, fourth order",
          "[haptic_arm]") {
  const HapticArmParams p;
  const State s0{Vector3d(0.2, 0.3, -0.4), Vector3d(2.0, -1.5, 3.0)};
  const double duration = 2.0;
  const double e_scale = std::abs(Energy(p, s0) - lb::HapticArmPotential(p, s0.q)) +
                         std::abs(lb::HapticArmPotential(p, s0.q));
  const double d1 = EnergyDrift(p, s0, duration, 1e-3);
  const double d2 = EnergyDrift(p, s0, duration, 5e-4);
  const double d4 = EnergyDrift(p, s0, duration, 2.5e-4);
  std::printf("haptic arm: energy drift over %.1f s: h=1e-3 %.3e J, 5e-4 %.3e J, 2.5e-4 %.3e J "
              "(scale %.3e J); ratios %.2f %.2f\n",
              duration, d1, d2, d4, e_scale, d1 / d2, d2 / d4);
  CHECK(d1 / e_scale < 1e-7);
  // Fourth order: halving h divides the drift by ~16.
  CHECK(d1 / d2 > 12.0);
  CHECK(d1 / d2 < 20.0);
  CHECK(d2 / d4 > 12.0);
  CHECK(d2 / d4 < 20.0);
}
