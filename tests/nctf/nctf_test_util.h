#pragma once
/// Test helpers for the NCTF tests: the chapter's simplified object, exactly zero-order held,
/// and a closed loop of it with an `nctf` controller.

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "controllers/nctf/nctf.h"
#include "tests/controllers/controller_test_util.h"

namespace lb::test {

/// The simplified object K α₂/(s(s+α₂)) of Yakub et al. (2012), eq. (2) (state space eq. 3), times
/// the resonance ω_r²/(s² + 2ζ_r ω_r s + ω_r²) of eq. (1) (Sec. 3.2) when resonance_hz > 0,
/// integrated exactly over each step of `dt` with the input held (matrix exponential).
/// States: θ_l (rad), θ̇_l (rad/s), and the resonance filter's q, q̇.
class SimplifiedObject {
 public:
  SimplifiedObject(double alpha2, double k, double dt, double resonance_hz = 0,
                   double zeta_r = 0.02) {
    const int n = resonance_hz > 0 ? 4 : 2;
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
    m(0, 1) = 1;
    m(1, 1) = -alpha2;
    if (n == 4) {
      const double wr = 2 * std::numbers::pi * resonance_hz;
      m(1, 2) = alpha2 * k;
      m(2, 3) = 1;
      m(3, 2) = -wr * wr;
      m(3, 3) = -2 * zeta_r * wr;
      m(3, n) = wr * wr;
    } else {
      m(1, n) = alpha2 * k;
    }
    const Eigen::MatrixXd e = (m * dt).exp();
    phi_ = e.topLeftCorner(n, n);
    gamma_ = e.topRightCorner(n, 1);
    x_ = Eigen::VectorXd::Zero(n);
  }
  /// One step of dt with the input u held.
  void Step(double u) { x_ = phi_ * x_ + gamma_ * u; }
  double angle() const { return x_[0]; }
  double rate() const { return x_[1]; }

 private:
  Eigen::MatrixXd phi_;
  Eigen::VectorXd gamma_, x_;
};

/// Single-loop setup y/load/angle (+ y/load/rate), r/load/angle, u/load/voltage in [lo, hi].
inline ControllerSetup LoadSetup(double period, bool rate_channel, double lo = -12,
                                 double hi = 12) {
  ControllerSetup s;
  s.period = period;
  s.measurements.Add(Ch("y/load/angle", "rad"));
  if (rate_channel) s.measurements.Add(Ch("y/load/rate", "rad/s"));
  s.references.Add(Ch("r/load/angle", "rad"));
  Channel u = Ch("u/load/voltage", "V");
  u.min = lo;
  u.max = hi;
  s.commands.Add(u);
  return s;
}

/// A closed-loop response, one entry per controller sample.
struct LoopResponse {
  std::vector<double> t, angle, rate, u, up;
};

/// Runs `params` on `object` (its dt = the controller period) toward the constant reference r.
inline LoopResponse RunLoop(const NctfParams& params, SimplifiedObject object, double period,
                            double r, double duration, bool rate_channel, double lo = -12,
                            double hi = 12) {
  Nctf c(params);
  const ControllerSetup s = LoadSetup(period, rate_channel, lo, hi);
  c.Configure(s);
  Eigen::VectorXd y(s.measurements.size()), ref(1), u(1);
  ref[0] = r;
  LoopResponse out;
  const long n = std::lround(duration / period);
  for (long k = 0; k <= n; ++k) {
    y[0] = object.angle();
    if (rate_channel) y[1] = object.rate();
    c.Step(k * period, y, ref, u);
    out.t.push_back(k * period);
    out.angle.push_back(object.angle());
    out.rate.push_back(object.rate());
    out.u.push_back(u[0]);
    out.up.push_back(c.up(0));
    object.Step(u[0]);
  }
  return out;
}

}  // namespace lb::test
