#include "controllers/tdc/tdc.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "bench/core/error.h"
#include "controllers/pid_velocity/pid_velocity.h"
#include "tests/controllers/controller_test_util.h"

namespace lb {
namespace {

using test::Driver;
using test::JointSetup;
using test::ReadParams;

Driver MakeTdc(const std::string& toml, double period, int loops = 1) {
  return Driver(std::make_unique<Tdc>(ReadParams<TdcParams>(toml)), JointSetup(period, loops));
}

/// pid_velocity with the gains TdcToPid maps from (wn, zeta, bhat, ts).
Driver MakeMappedVelocity(double wn, double zeta, double bhat, double ts) {
  const TdcPidGains g = TdcToPid(wn, zeta, bhat, ts);
  return Driver(std::make_unique<PidVelocity>(ReadParams<PidVelocityParams>(
                    fmt::format("k = {:.17g}\nti = {:.17g}\ntd = {:.17g}\n", g.k, g.ti, g.td))),
                JointSetup(ts));
}

TEST_CASE("tdc: TdcToPid for wn = 10, zeta = 1, Ts = 0.005 (Lee 2008, Sec. 6)", "[tdc]") {
  const TdcPidGains g = TdcToPid(10, 1, 2, 0.005);
  REQUIRE(g.td == Approx(0.05));
  REQUIRE(g.ti == Approx(0.2));
  REQUIRE(g.k == Approx(2 * 1 * 10 / (2 * 0.005)));  // 2000
  // Table 1 as corrected: K = K_v/(b̂ L), T_D = 1/K_v, T_I = K_v/K_p.
  const double kp = 100, kv = 20;
  REQUIRE(g.k == Approx(kv / (2 * 0.005)));
  REQUIRE(g.td == Approx(1 / kv));
  REQUIRE(g.ti == Approx(kv / kp));
}

TEST_CASE(
    "tdc: equals pid_velocity with the mapped gains for a constant reference, and "
    "differs by K dr after a reference step",
    "[tdc]") {
  const double wn = 10, zeta = 0.8, bhat = 3, ts = 0.005;
  const double k = TdcToPid(wn, zeta, bhat, ts).k;
  Driver tdc = MakeTdc(fmt::format("wn = {}\nzeta = {}\nbhat = {}\n", wn, zeta, bhat), ts);
  Driver pid = MakeMappedVelocity(wn, zeta, bhat, ts);
  std::mt19937 gen(4);
  std::uniform_real_distribution<double> dist(-1, 1);
  const int step_at = 300;
  const double r0 = 0.7, dr = -0.4;
  double scale = 1;
  for (int i = 0; i < 500; ++i) {
    const double r = i < step_at ? r0 : r0 + dr;
    const double y = 0.5 * std::sin(0.05 * i) + 0.02 * dist(gen);
    const double ut = tdc.Step(y, r), up = pid.Step(y, r);
    scale = std::max({scale, std::abs(ut), std::abs(up)});
    // Identical before the step; after it, the held u(k-1) keeps the difference K dr.
    const double offset = i < step_at ? 0 : k * dr;
    REQUIRE(std::abs((up - ut) - offset) <= 1e-12 * scale);
  }
}

/// Max |y - y_m| over 2 s of TDC (b̂ = b, ζ = 1) closed around y'' = b u, simulated by the
/// exact ZOH discretisation at T_s = `ts`, for a unit reference step at t = 0; also returns
/// max y and the final y.
struct Tracking {
  double max_err = 0, max_y = 0, final_y = 0;
};
Tracking TrackDoubleIntegrator(double ts) {
  const double b = 2.5, wn = 10;
  Driver d = MakeTdc(fmt::format("wn = {}\nzeta = 1\nbhat = {}\n", wn, b), ts);
  Tracking out;
  double pos = 0, vel = 0;
  const int n = static_cast<int>(std::lround(2.0 / ts));
  for (int i = 0; i <= n; ++i) {
    const double t = i * ts;
    const double ym = 1 - (1 + wn * t) * std::exp(-wn * t);
    out.max_err = std::max(out.max_err, std::abs(pos - ym));
    out.max_y = std::max(out.max_y, pos);
    const double u = d.Step(pos, 1);
    pos += ts * vel + 0.5 * ts * ts * b * u;
    vel += ts * b * u;
  }
  out.final_y = pos;
  return out;
}

TEST_CASE("tdc: closed around a double integrator it follows the reference model", "[tdc]") {
  // y_m(t) = 1 - (1 + wn t) exp(-wn t), the L -> 0 limit of the reference model.
  const Tracking coarse = TrackDoubleIntegrator(0.004);
  const Tracking fine = TrackDoubleIntegrator(0.001);
  INFO("max |y - y_m|: " << coarse.max_err << " (Ts = 4 ms), " << fine.max_err << " (1 ms)");
  REQUIRE(fine.max_err < 0.005);
  // The error shrinks with T_s (first order in wn T_s).
  REQUIRE(fine.max_err < 0.5 * coarse.max_err);
  // I-PD with ζ = 1: no overshoot.
  REQUIRE(fine.max_y < 1 + 1e-6);
  REQUIRE(fine.final_y == Approx(1).margin(1e-4));
}

TEST_CASE("tdc: I-PD, a reference step enters through K_p/b̂ only", "[tdc]") {
  const double ts = 0.005;
  Driver d = MakeTdc("wn = 10\nzeta = 1\nbhat = 4\n", ts);
  REQUIRE(d.Step(0, 0) == 0);
  REQUIRE(d.Step(0, 1) == Approx(100.0 / 4));
}

TEST_CASE("tdc: per-loop arrays, limits and bad parameters", "[tdc]") {
  Driver d = MakeTdc("wn = [10, 5]\nbhat = [1, 2]\nu_max = [1e9, 10]\n", 0.01, 2);
  d.r() << 1, 1;
  const Eigen::VectorXd u = d.StepVectors();
  REQUIRE(u[0] == Approx(100));
  REQUIRE(u[1] == Approx(10));  // 25/2 saturated at 10
  REQUIRE_THROWS_WITH(MakeTdc("bhat = [1, 2, 3]\n", 0.01, 2),
                      Catch::Contains("controller.params.bhat"));
  REQUIRE_THROWS_WITH(ReadParams<TdcParams>("wn = 0\n"), Catch::Contains("controller.params.wn"));
  REQUIRE_THROWS_WITH(ReadParams<TdcParams>("zeta = -1\n"),
                      Catch::Contains("controller.params.zeta"));
}

}  // namespace
}  // namespace lb
