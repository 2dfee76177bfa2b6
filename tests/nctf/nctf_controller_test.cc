#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>

#include "bench/core/error.h"
#include "controllers/nctf/nctf.h"
#include "controllers/registry.h"
#include "tests/controllers/controller_test_util.h"
#include "tests/nctf/nctf_test_util.h"

namespace lb {
namespace {

using test::Ch;
using test::LoadSetup;
using test::LoopResponse;
using test::ReadParams;
using test::RunLoop;
using test::SimplifiedObject;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180;
// The chapter's Sec. 5 design (Yakub et al. 2012): m = -81.169 1/s, h = 61.6 rad/s; Table 3's
// K_p, K_i imply u_r = 12 V (K = h/u_r = 5.133 rad/s per V).
constexpr double kAlpha2 = 81.169, kH = 61.6, kUr = 12, kK = kH / kUr;

/// Steps a configured single-loop controller with y = (angle[, rate]), r; returns u.
double StepOnce(Nctf* c, const ControllerSetup& s, double angle, double rate, double r) {
  Eigen::VectorXd y(s.measurements.size()), ref(1), u(1);
  y[0] = angle;
  if (y.size() > 1) y[1] = rate;
  ref[0] = r;
  c->Step(0, y, ref, u);
  return u[0];
}

TEST_CASE("nctf: u_p = de/dt - de/dt_NCT(e) with the linear-saturated NCT", "[nctf]") {
  // kp = 1, ki = 0, no limits: u = u_p.
  Nctf c(ReadParams<NctfParams>("h = 2\nalpha2 = 10\nkp = 1\nki = 0\n"));
  const ControllerSetup s = LoadSetup(0.001, true, -1e9, 1e9);
  c.Configure(s);
  REQUIRE(c.rate_measured(0));
  for (double e : {-1.0, -0.3, -0.1, -0.02, 0.0, 0.05, 0.15, 0.2, 0.5}) {
    const double nct = -(e > 0 ? 1 : e < 0 ? -1 : 0) * std::min(10 * std::abs(e), 2.0);
    REQUIRE(c.NctRate(0, e) == Approx(nct).margin(1e-15));
    for (double rate : {-3.0, 0.0, 1.7}) {
      // e = r - y with y = 0.4: r = e + 0.4; de/dt = -rate.
      const double u = StepOnce(&c, s, 0.4, rate, e + 0.4);
      REQUIRE(u == Approx(-rate - nct).margin(1e-12));
    }
  }
  // Near the origin: u_p = de/dt + alpha2 e (eq. 11); at rest, a positive error drives u > 0.
  REQUIRE(StepOnce(&c, s, 0, 0, 0.01) == Approx(10 * 0.01));
  REQUIRE(StepOnce(&c, s, 0, 0.3, 0.01) == Approx(-0.3 + 10 * 0.01));
}

TEST_CASE("nctf: table NCT is interpolated, mirrored and held beyond its ends", "[nctf]") {
  Nctf c(ReadParams<NctfParams>(
      "nct_error = [0, 0.1, 0.3]\nnct_rate = [0, -4, -5]\nkp = 1\nki = 0\n"));
  c.Configure(LoadSetup(0.001, true, -1e9, 1e9));
  REQUIRE(c.NctRate(0, 0) == 0);
  REQUIRE(c.NctRate(0, 0.05) == Approx(-2));
  REQUIRE(c.NctRate(0, 0.2) == Approx(-4.5));
  REQUIRE(c.NctRate(0, 0.3) == Approx(-5));
  REQUIRE(c.NctRate(0, 7) == Approx(-5));
  // Mirrored for negative errors.
  REQUIRE(c.NctRate(0, -0.05) == Approx(2));
  REQUIRE(c.NctRate(0, -0.2) == Approx(4.5));
  REQUIRE(c.NctRate(0, -7) == Approx(5));
  // alpha2 is the inclination next to the origin.
  REQUIRE(c.alpha2(0) == Approx(40));

  // A two-sided (asymmetric) table is used as given.
  Nctf a(ReadParams<NctfParams>(
      "nct_error = [-0.2, 0, 0.1]\nnct_rate = [6, 0, -3]\nkp = 1\nki = 0\n"));
  a.Configure(LoadSetup(0.001, true, -1e9, 1e9));
  REQUIRE(a.NctRate(0, -0.1) == Approx(3));
  REQUIRE(a.NctRate(0, -1) == Approx(6));
  REQUIRE(a.NctRate(0, 0.05) == Approx(-1.5));
  REQUIRE(a.NctRate(0, 1) == Approx(-3));
  REQUIRE(a.alpha2(0) == Approx(30));

  // A per-loop table overrides the controller's NCT.
  Nctf l(ReadParams<NctfParams>(
      "h = 1\nalpha2 = 5\nloops = [{measurement = \"y/load/angle\", nct_error = [0, 1], "
      "nct_rate = [0, -2]}]\n"));
  l.Configure(LoadSetup(0.001, true));
  REQUIRE(l.NctRate(0, 0.5) == Approx(-1));
  REQUIRE(l.alpha2(0) == Approx(2));
}

TEST_CASE("nctf: rate from the rate channel, or the backward difference of the angle", "[nctf]") {
  const double T = 0.002;
  // No rate channel: de/dt = -(y(k) - y(k-1))/T, 0 at the first sample.
  {
    Nctf c(ReadParams<NctfParams>("h = 100\nalpha2 = 10\nkp = 1\nki = 0\n"));
    const ControllerSetup s = LoadSetup(T, false, -1e9, 1e9);
    c.Configure(s);
    REQUIRE_FALSE(c.rate_measured(0));
    REQUIRE(StepOnce(&c, s, 0.1, 0, 0.5) == Approx(10 * 0.4));
    REQUIRE(StepOnce(&c, s, 0.104, 0, 0.5) == Approx(-0.004 / T + 10 * 0.396));
    // A reference step gives no derivative kick (the difference is on y, not e).
    REQUIRE(StepOnce(&c, s, 0.104, 0, 0.9) == Approx(10 * 0.796));
  }
  // auto: y/<element>/rate is used when it exists.
  {
    Nctf c(ReadParams<NctfParams>("kp = 1\nki = 0\n"));
    const ControllerSetup s = LoadSetup(T, true, -1e9, 1e9);
    c.Configure(s);
    REQUIRE(c.rate_measured(0));
    REQUIRE(StepOnce(&c, s, 0, 2.5, 0) == Approx(-2.5));
  }
  // difference: the rate channel is ignored.
  {
    Nctf c(ReadParams<NctfParams>("rate_source = \"difference\"\n"));
    c.Configure(LoadSetup(T, true));
    REQUIRE_FALSE(c.rate_measured(0));
  }
  // measurement: a rate channel is required and named.
  {
    Nctf c(ReadParams<NctfParams>("rate_source = \"measurement\"\n"));
    REQUIRE_THROWS_WITH(c.Configure(LoadSetup(T, false)), Catch::Contains("y/load/rate"));
    Nctf d(ReadParams<NctfParams>(
        "loops = [{measurement = \"y/load/angle\", rate = \"y/load/speed\"}]\n"));
    REQUIRE_THROWS_WITH(d.Configure(LoadSetup(T, true)), Catch::Contains("y/load/speed"));
    Nctf e(ReadParams<NctfParams>(
        "rate_source = \"difference\"\nloops = [{measurement = \"y/load/angle\", rate = "
        "\"y/load/rate\"}]\n"));
    REQUIRE_THROWS_WITH(e.Configure(LoadSetup(T, true)), Catch::Contains("rate_source"));
  }
}

TEST_CASE("nctf: PI by Tustin, conditional integration under saturation", "[nctf]") {
  const double T = 0.01, ki = 3;
  // Constant u_p = alpha2 e = 0.5 (at rest): the integral ramps at K_i u_p per second, the first
  // sample holds half a step (trapezoid).
  Nctf c(ReadParams<NctfParams>("h = 100\nalpha2 = 10\nkp = 0\nki = 3\n"));
  const ControllerSetup s = LoadSetup(T, true, -1e9, 1e9);
  c.Configure(s);
  for (int k = 0; k < 100; ++k) {
    const double u = StepOnce(&c, s, 0, 0, 0.05);
    REQUIRE(u == Approx(ki * 0.5 * T * (k + 0.5)).epsilon(1e-12));
  }
  // Saturated at u_max = 1: the integrator stops while the error pushes further.
  Nctf sat(ReadParams<NctfParams>("h = 100\nalpha2 = 10\nkp = 0\nki = 3\nu_max = 1\n"));
  sat.Configure(s);
  double held = 0;
  for (int k = 0; k < 200; ++k) {
    REQUIRE(StepOnce(&sat, s, 0, 0, 0.05) <= 1);
    if (k == 150) held = sat.integral(0);
  }
  REQUIRE(sat.integral(0) == held);
  REQUIRE(sat.integral(0) < 1.1);
  // It integrates back at once when the error reverses.
  const double before = sat.integral(0);
  StepOnce(&sat, s, 0, 0, -0.05);
  REQUIRE(sat.integral(0) < before);
}

TEST_CASE("nctf: the discrete notch is pre-warped at omega_f and has unity DC gain", "[nctf]") {
  const double T = 0.001;
  Nctf c(ReadParams<NctfParams>("notch_frequency = 9.9\nnotch_pole_frequency = 30\n"));
  c.Configure(LoadSetup(T, true));
  const NctfBiquad& b = c.notch(0);
  NctfNotch f{2 * kPi * 9.9, 0.7, 2 * kPi * 30, 0.9};
  REQUIRE(std::abs(b.Response(0, T)) == Approx(1).epsilon(1e-12));
  REQUIRE(std::abs(b.Response(f.wf, T) - f.Response(f.wf)) < 1e-9);
  REQUIRE(std::abs(b.Response(f.wf, T)) == Approx(f.GainAtZero()).epsilon(1e-9));
  // notch_frequency = 0: no filter.
  Nctf none(ReadParams<NctfParams>(""));
  none.Configure(LoadSetup(T, true));
  REQUIRE(none.notch(0).b0 == 1);
  REQUIRE(none.notch(0).a1 == 0);
  // Above the Nyquist frequency of the controller period.
  Nctf fast(ReadParams<NctfParams>("notch_frequency = 600\nnotch_pole_frequency = 900\n"));
  REQUIRE_THROWS_WITH(fast.Configure(LoadSetup(T, true)),
                      Catch::Contains("notch_frequency") && Catch::Contains("Nyquist"));
}

TEST_CASE("nctf: eq. (26) violation is a ConfigError naming notch_pole_zeta/frequency", "[nctf]") {
  // 2 zeta_o omega_o = 2 * 0.9 * 2 pi * 5 = 56.5 rad/s < alpha2 = 81.169.
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("notch_frequency = 3\nnotch_pole_frequency = 5\n"),
                      Catch::Contains("notch_pole_zeta/notch_pole_frequency") &&
                          Catch::Contains("56.5") && Catch::Contains("81.169") &&
                          Catch::Contains("(26)"));
  // No notch: no condition.
  REQUIRE_NOTHROW(ReadParams<NctfParams>("notch_pole_frequency = 5\n"));
  // The table's inclination is the alpha2 checked.
  REQUIRE_THROWS_WITH(
      ReadParams<NctfParams>("nct_error = [0, 0.01]\nnct_rate = [0, -2]\nnotch_frequency = "
                             "3\nnotch_pole_frequency = 20\nnotch_pole_zeta = 0.5\n"),
      Catch::Contains("alpha2 = 200"));
  // Per-loop values: checked in Configure.
  Nctf c(ReadParams<NctfParams>(
      "loops = [{measurement = \"y/load/angle\", nct_error = [0, 0.01], nct_rate = [0, -2]}]\n"
      "notch_frequency = 3\nnotch_pole_frequency = 20\nnotch_pole_zeta = 0.5\n"));
  REQUIRE_THROWS_WITH(c.Configure(LoadSetup(0.001, true)),
                      Catch::Contains("loop 0") && Catch::Contains("notch_pole_zeta"));
}

TEST_CASE("nctf: parameter errors name the keys", "[nctf]") {
  REQUIRE_THROWS_WITH(
      ReadParams<NctfParams>("h = 3\nnct_error = [0, 1]\nnct_rate = [0, -1]\n"),
      Catch::Contains("controller.params.h") && Catch::Contains("controller.params.nct_error"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("nct_error = [0, 1, 2]\nnct_rate = [0, -1]\n"),
                      Catch::Contains("nct_error has 3 values"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("nct_error = [0.1, 1]\nnct_rate = [0, -1]\n"),
                      Catch::Contains("origin e = 0"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("nct_error = [0, 1, 1]\nnct_rate = [0, -1, -2]\n"),
                      Catch::Contains("strictly ascending"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("nct_error = [0, 1, 2]\nnct_rate = [0, -1, 0]\n"),
                      Catch::Contains("non-increasing"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("nct_error = [-1, 0, 1]\nnct_rate = [1, 0.5, -1]\n"),
                      Catch::Contains("rate at e = 0 must be 0"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("nct_error = [0, 1, 2]\nnct_rate = [0, 0, -1]\n"),
                      Catch::Contains("flat next to the origin"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("kp = -1\n"), Catch::Contains("controller.params.kp"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("rate_source = \"filter\"\n"),
                      Catch::Contains("rate_source"));
  REQUIRE_THROWS_WITH(ReadParams<NctfParams>("loops = [{nct_error = [0, 1]}]\n"),
                      Catch::Contains("loops[0]") && Catch::Contains("nct_rate has 0"));
  Nctf c(ReadParams<NctfParams>("kp = [1, 2]\n"));
  REQUIRE_THROWS_WITH(c.Configure(LoadSetup(0.001, true)), Catch::Contains("controller.params.kp"));
}

TEST_CASE("nctf: the effective table reads back as the same NCT form", "[nctf]") {
  const ControllerEntry e = FindController("nctf");
  const toml::table def = e.expand(nullptr, "controller.params", "test");
  REQUIRE(def.contains("h"));
  REQUIRE_FALSE(def.contains("nct_error"));
  toml::table in;
  in.insert("nct_error", toml::array{0.0, 0.5});
  in.insert("nct_rate", toml::array{0.0, -20.0});
  const toml::table t = e.expand(&in, "controller.params", "test");
  REQUIRE(t.contains("nct_error"));
  REQUIRE_FALSE(t.contains("h"));
  REQUIRE_FALSE(t.contains("alpha2"));
  REQUIRE(e.expand(&t, "controller.params", "test") == t);
}

/// Overshoot beyond r (fraction of r), final |e|/r, and the 2 % settling time of a response.
struct StepMetrics {
  double overshoot = 0, final_error = 0, settling = 0;
};
StepMetrics Metrics(const LoopResponse& resp, double r) {
  StepMetrics m;
  double peak = -1e300;
  for (double a : resp.angle) peak = std::max(peak, a / r);
  m.overshoot = std::max(0.0, peak - 1);
  m.final_error = std::abs(r - resp.angle.back()) / r;
  for (size_t k = resp.t.size(); k-- > 0;) {
    if (std::abs(resp.angle[k] - r) > 0.02 * std::abs(r)) {
      m.settling = resp.t[k];
      break;
    }
  }
  return m;
}

/// Step response theta(k T), k < n, of the continuous linear NCTF loop near the origin:
/// theta'' = -alpha2 theta' + alpha2 K u, u = K_p u_p + K_i ∫u_p, u_p = alpha2 (r - theta) -
/// theta' (eq. 11); its transfer function is eqs. (13)-(14).
std::vector<double> ContinuousStep(double kp, double ki, double r, double T, size_t n) {
  // States theta, omega, integral of u_p, and the constant r.
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a(0, 1) = 1;
  a(1, 0) = -kAlpha2 * kK * kp * kAlpha2;
  a(1, 1) = -kAlpha2 - kAlpha2 * kK * kp;
  a(1, 2) = kAlpha2 * kK * ki;
  a(1, 3) = kAlpha2 * kK * kp * kAlpha2;
  a(2, 0) = -kAlpha2;
  a(2, 1) = -1;
  a(2, 3) = kAlpha2;
  const Eigen::Matrix4d phi = (a * T).exp();
  Eigen::Vector4d x(0, 0, 0, r);
  std::vector<double> out;
  for (size_t k = 0; k < n; ++k) {
    out.push_back(x[0]);
    x = phi * x;
  }
  return out;
}

TEST_CASE("nctf: closed around the simplified object, small steps reach e = 0", "[nctf]") {
  // Sign convention: K > 0 and positive gains give the stable loop of eqs. (13)-(14). With the
  // chapter's gains (zeta = 9.5, wn = 10.5), G(s) ~ 1 and the step response follows
  // alpha2/(s + alpha2) (eq. 18): no overshoot, 2 % in ~4/alpha2 = 0.05 s.
  const double T = 0.001;
  const NctfParams p = ReadParams<NctfParams>("");
  for (bool rate_channel : {false, true}) {
    for (double deg : {0.5, 1.0, 5.0, -1.0}) {
      INFO(deg << " deg, rate channel " << rate_channel);
      const double r = deg * kDeg;
      const LoopResponse resp =
          RunLoop(p, SimplifiedObject(kAlpha2, kK, T), T, r, 3.0, rate_channel);
      const StepMetrics m = Metrics(resp, r);
      CHECK(m.overshoot < 0.005);
      CHECK(m.settling < 0.083);  // Table 5: NCTF settles a 0.5 deg step in 0.083 s.
      CHECK(m.settling > 0.03);
      CHECK(m.final_error < 1e-3);
      // e -> 0 monotonically over the last second (the slow PI mode near s = -wn/(2 zeta)).
      const size_t n = resp.angle.size();
      CHECK(std::abs(r - resp.angle[n - 1]) < std::abs(r - resp.angle[n - 1001]));
      // Close to the continuous closed loop of eqs. (13)-(14) all along.
      const std::vector<double> ref = ContinuousStep(0.479, 0.265, r, T, n);
      double dev = 0;
      for (size_t k = 0; k < n; ++k) dev = std::max(dev, std::abs(resp.angle[k] - ref[k]));
      INFO("max deviation from eqs. (13)-(14): " << dev / std::abs(r) << " of the step");
      CHECK(dev < (rate_channel ? 0.03 : 0.06) * std::abs(r));
    }
  }
}

TEST_CASE("nctf: far from the origin the motor saturates and runs near h", "[nctf]") {
  const double T = 0.001, r = 10.0;  // rad: far beyond h/alpha2 = 0.76 rad
  SECTION("chapter gains: cruise at h K K_p/(1 + K K_p) (the P part alone)") {
    const LoopResponse resp =
        RunLoop(ReadParams<NctfParams>(""), SimplifiedObject(kAlpha2, kK, T), T, r, 2.0, true);
    // At the start u_p = h: saturated at u_max.
    REQUIRE(resp.u[0] == 12);
    const double kkp = kK * 0.479, cruise = kH * kkp / (1 + kkp);
    for (size_t k = 0; k < resp.t.size(); ++k) {
      if (resp.t[k] > 0.06 && r - resp.angle[k] > 2 * kH / kAlpha2) {
        REQUIRE(resp.rate[k] == Approx(cruise).epsilon(0.03));
      }
    }
    const StepMetrics m = Metrics(resp, r);
    CHECK(m.overshoot < 0.005);
    CHECK(m.final_error < 1e-3);
  }
  SECTION("high gains (zeta = 40): saturated command, rate within 10 % of h") {
    NctfParams p = ReadParams<NctfParams>("");
    p.kp = {2 * 40 * 10.5 / (kAlpha2 * kK)};
    const LoopResponse resp = RunLoop(p, SimplifiedObject(kAlpha2, kK, T), T, r, 2.0, true);
    int saturated = 0, cruising = 0;
    for (size_t k = 0; k < resp.t.size(); ++k) {
      const double e = r - resp.angle[k];
      if (resp.t[k] > 0.04 && e > 2 * kH / kAlpha2) {
        ++cruising;
        REQUIRE(resp.rate[k] > 0.9 * kH);
        REQUIRE(resp.rate[k] <= kH);
      }
      if (resp.t[k] < 0.02) saturated += resp.u[k] == 12;
    }
    REQUIRE(cruising > 50);
    REQUIRE(saturated >= 19);
    const StepMetrics m = Metrics(resp, r);
    CHECK(m.overshoot < 0.005);
    CHECK(m.final_error < 1e-3);
    // Negative direction: the mirror image.
    const LoopResponse neg = RunLoop(p, SimplifiedObject(kAlpha2, kK, T), T, -r, 2.0, true);
    for (size_t k = 0; k < resp.t.size(); ++k) {
      REQUIRE(neg.angle[k] == Approx(-resp.angle[k]).margin(1e-9));
      REQUIRE(neg.u[k] == Approx(-resp.u[k]).margin(1e-9));
    }
  }
}

TEST_CASE("nctf: registered and paired on the two-mass channels", "[nctf]") {
  const ControllerEntry e = FindController("nctf");
  std::unique_ptr<Controller> c = e.make(e.expand(nullptr, "controller.params", "test"));
  ControllerSetup s = LoadSetup(0.001, true);
  s.measurements.Add(Ch("y/motor/angle", "rad"));
  REQUIRE_NOTHROW(c->Configure(s));
  REQUIRE(static_cast<Nctf*>(c.get())->rate_measured(0));
}

}  // namespace
}  // namespace lb
