#include "controllers/pid/pid.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "bench/core/error.h"
#include "tests/controllers/controller_test_util.h"

namespace lb {
namespace {

using test::Driver;
using test::JointSetup;
using test::ReadParams;

Driver MakePid(const std::string& toml, double period = 0.01, int loops = 1) {
  return Driver(std::make_unique<Pid>(ReadParams<PidParams>(toml)), JointSetup(period, loops));
}

TEST_CASE("pid: P-only is K (b r - y)", "[pid]") {
  Driver d = MakePid("k = 2.5\nb = 0.7\n");
  std::mt19937 gen(1);
  std::uniform_real_distribution<double> dist(-3, 3);
  for (int k = 0; k < 200; ++k) {
    const double y = dist(gen), r = dist(gen);
    REQUIRE(d.Step(y, r) == Approx(2.5 * (0.7 * r - y)).margin(1e-12));
  }
}

TEST_CASE("pid: integral ramps at K/T_i per second for constant error", "[pid]") {
  const double h = 0.01, k = 2, ti = 0.5, e = 1.5;
  Driver d = MakePid("k = 2\nti = 0.5\n", h);
  // Forward Euler: the first sample sees an empty integrator.
  double prev = d.Step(0, e);
  REQUIRE(prev == Approx(k * e));
  for (int i = 1; i < 300; ++i) {
    const double u = d.Step(0, e);
    REQUIRE((u - prev) / h == Approx(k * e / ti).epsilon(1e-9));
    REQUIRE(u == Approx(k * e + k * e / ti * h * i).epsilon(1e-12));
    prev = u;
  }
}

TEST_CASE("pid: derivative filter step response decays with time constant T_d/N", "[pid]") {
  const double h = 1e-4, k = 1.5, td = 0.1, n = 10, tf = td / n;
  // r = 0, no integral: u = -K y + D; the derivative term is D = u + K y.
  Driver d = MakePid("k = 1.5\ntd = 0.1\nn = 10\n", h);
  REQUIRE(d.Step(0, 0) == 0);
  // Unit step of y at sample 1: D = -K T_d/(T_f + h), then a geometric decay.
  const double d0 = d.Step(1, 0) + k;
  REQUIRE(d0 == Approx(-k * td / (tf + h)).epsilon(1e-12));
  REQUIRE(d0 == Approx(-k * n).epsilon(0.02));
  double prev = d0;
  for (int j = 1; j <= 300; ++j) {
    const double dj = d.Step(1, 0) + k;
    REQUIRE(dj / prev == Approx(tf / (tf + h)).epsilon(1e-12));
    // Continuous first-order decay exp(-t/T_f), to O(h/T_f).
    REQUIRE(dj / d0 == Approx(std::exp(-j * h / tf)).margin(0.01));
    prev = dj;
  }
}

TEST_CASE("pid: set-point weights remove the proportional and derivative kicks", "[pid]") {
  const double h = 0.01, k = 2, td = 0.1, n = 10, tf = td / n;
  auto jump = [&](const std::string& weights) {
    Driver d = MakePid("k = 2\nti = 0.5\ntd = 0.1\nn = 10\n" + weights, h);
    for (int i = 0; i < 10; ++i) d.Step(0, 0);
    const double before = d.Step(0, 0);
    return d.Step(0, 1) - before;  // unit reference step, y held at 0
  };
  // b = 0, c = 0 (I-PD): no kick at all at the step sample.
  REQUIRE(jump("b = 0\nc = 0\n") == 0);
  // b = 1, c = 0: the proportional kick K Δr only.
  REQUIRE(jump("b = 1\nc = 0\n") == Approx(k).epsilon(1e-12));
  // c = 1: plus the derivative kick K T_d/(T_f + h) Δr.
  REQUIRE(jump("b = 1\nc = 1\n") == Approx(k + k * td / (tf + h)).epsilon(1e-12));
}

TEST_CASE("pid: parallel form equals the standard form with kp = K, ki = K/T_i, kd = K T_d",
          "[pid]") {
  const double k = 3, ti = 0.4, td = 0.05;
  const std::string common = "b = 0.6\nc = 0.3\nn = 8\nu_min = -2\nu_max = 2.5\n";
  Driver s = MakePid(fmt::format("k = {}\nti = {}\ntd = {}\n", k, ti, td) + common);
  Driver p = MakePid(fmt::format("kp = {:.17g}\nki = {:.17g}\nkd = {:.17g}\n", k, k / ti, k * td) +
                     common);
  std::mt19937 gen(2);
  std::uniform_real_distribution<double> dist(-1, 1);
  double r = 0;
  for (int i = 0; i < 500; ++i) {
    if (i % 50 == 0) r = dist(gen);
    const double y = 0.5 * std::sin(0.03 * i) + 0.05 * dist(gen);
    const double us = s.Step(y, r), up = p.Step(y, r);
    REQUIRE(up == Approx(us).epsilon(1e-12).margin(1e-12));
  }
}

/// Saturated phase (e = 1 for 5 s, u_max = 1), then e = -0.5: returns {max |integral| while
/// saturated, seconds until u leaves the upper limit}.
std::pair<double, double> Windup(const std::string& mode) {
  const double h = 0.01;
  Pid* pid = nullptr;
  auto c = std::make_unique<Pid>(ReadParams<PidParams>(
      "k = 1\nti = 1\nu_min = -1\nu_max = 1\nanti_windup = \"" + mode + "\"\n"));
  pid = c.get();
  Driver d(std::move(c), JointSetup(h));
  double max_i = 0;
  for (int i = 0; i < 500; ++i) {
    REQUIRE(d.Step(0, 1) == 1);
    max_i = std::max(max_i, std::abs(pid->integral(0)));
  }
  for (int i = 0; i < 5000; ++i) {
    if (d.Step(1.5, 1) < 1) return {max_i, i * h};
  }
  return {max_i, 1e9};
}

TEST_CASE("pid: anti-windup bounds the integrator and speeds up recovery", "[pid]") {
  const auto [i_none, t_none] = Windup("none");
  const auto [i_back, t_back] = Windup("back_calculation");
  const auto [i_clamp, t_clamp] = Windup("clamping");
  // Without anti-windup the integrator reaches ≈ K/T_i · 5 s = 5.
  REQUIRE(i_none == Approx(5).epsilon(0.01));
  // Back-calculation settles at v = u_max + T_t/T_i (T_t = T_i): integral 1.
  REQUIRE(i_back <= 1.0 + 1e-9);
  // Clamping stops integrating once K e + I exceeds u_max.
  REQUIRE(i_clamp <= 0.011);
  REQUIRE(t_none > 6);  // (5 - 0.5 - 1)/0.5 = 7 s
  REQUIRE(t_back < 0.1 * t_none);
  REQUIRE(t_clamp < 0.1 * t_none);
}

TEST_CASE("pid: output limits and the command channel's range saturate u", "[pid]") {
  Driver d = MakePid("k = 10\nu_min = -1\nu_max = 2\n");
  REQUIRE(d.Step(0, 1) == 2);
  REQUIRE(d.Step(0, -1) == -1);
  ControllerSetup s = JointSetup(0.01);
  ControllerSetup bounded;
  bounded.period = 0.01;
  bounded.measurements = s.measurements;
  bounded.references = s.references;
  bounded.commands.Add(Channel{"u/joint1/torque", "N*m", -0.5, 0.5, "actuator"});
  Driver c(std::make_unique<Pid>(ReadParams<PidParams>("k = 10\nu_max = 2\n")), bounded);
  REQUIRE(c.Step(0, 1) == 0.5);
  REQUIRE(c.Step(0, -1) == -0.5);
}

TEST_CASE("pid: per-loop arrays and scalars", "[pid]") {
  Driver a = MakePid("k = [1, 2]\nb = [1, 0.5]\n", 0.01, 2);
  a.r() << 1, 1;
  a.y() << 0.25, 0.25;
  const Eigen::VectorXd u = a.StepVectors();
  REQUIRE(u[0] == Approx(0.75));
  REQUIRE(u[1] == Approx(2 * (0.5 - 0.25)));
  Driver s = MakePid("k = 3\n", 0.01, 2);
  s.r() << 1, 2;
  const Eigen::VectorXd v = s.StepVectors();
  REQUIRE(v[0] == Approx(3));
  REQUIRE(v[1] == Approx(6));
}

TEST_CASE("pid: explicit loops bind the named channels", "[pid]") {
  ControllerSetup s = JointSetup(0.01, 2);
  Driver d(std::make_unique<Pid>(ReadParams<PidParams>(R"(
k = 2
[[loops]]
measurement = "y/joint2/angle"
reference = "r/joint1/angle"
command = "u/joint2/torque"
)")),
           s);
  d.r() << 1, 5;
  d.y() << 7, 0.5;
  const Eigen::VectorXd u = d.StepVectors();
  REQUIRE(u[0] == 0);  // not driven by any loop
  REQUIRE(u[1] == Approx(2 * (1 - 0.5)));
}

TEST_CASE("pid: the effective table reads back as the same form", "[pid]") {
  const PidParams p = ReadParams<PidParams>("kp = 2\nkd = 0.1\n");
  REQUIRE(p.Parallel());
  REQUIRE(p.ki == std::vector<double>{0.0});
  const toml::table t = TomlWriter::ToTable(p);
  REQUIRE(t.contains("kp"));
  REQUIRE(t.contains("ki"));
  REQUIRE_FALSE(t.contains("k"));
  REQUIRE_FALSE(t.contains("ti"));
  PidParams q;
  TomlReader::ReadStruct(t, "controller.params", "effective", &q);
  REQUIRE(q.Parallel());
  REQUIRE(q.kd == std::vector<double>{0.1});
  const toml::table s = TomlWriter::ToTable(ReadParams<PidParams>("k = 2\n"));
  REQUIRE(s.contains("k"));
  REQUIRE_FALSE(s.contains("kp"));
}

/// The message of the ConfigError thrown by `f`, or "" if none.
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST_CASE("pid: bad parameters throw ConfigError naming the key", "[pid]") {
  using Catch::Matchers::Contains;
  // Wrong array length for two loops.
  REQUIRE_THAT(ErrorOf([] { MakePid("k = [1, 2, 3]\n", 0.01, 2); }),
               Contains("controller.params.k:") && Contains("3 values"));
  REQUIRE_THAT(ErrorOf([] { MakePid("u_max = [1, 2, 3]\n", 0.01, 2); }),
               Contains("controller.params.u_max"));
  // Both gain forms.
  REQUIRE_THAT(ErrorOf([] { ReadParams<PidParams>("k = 1\nkp = 2\n"); }),
               Contains("controller.params.k") && Contains("controller.params.kp"));
  // Negative filter N, negative T_i.
  REQUIRE_THAT(ErrorOf([] { ReadParams<PidParams>("n = -1\n"); }),
               Contains("controller.params.n") && Contains("out of range"));
  REQUIRE_THAT(ErrorOf([] { ReadParams<PidParams>("ti = [1, -1]\n"); }),
               Contains("controller.params.ti[1]"));
  REQUIRE_THAT(ErrorOf([] { ReadParams<PidParams>("anti_windup = \"soft\"\n"); }),
               Contains("controller.params.anti_windup") && Contains("clamping"));
  REQUIRE_THAT(ErrorOf([] { ReadParams<PidParams>("kk = 1\n"); }),
               Contains("controller.params.kk") && Contains("known keys"));
  REQUIRE_THAT(ErrorOf([] { MakePid("u_min = 1\nu_max = 0\n"); }),
               Contains("u_min") && Contains("u_max"));
  REQUIRE_THAT(ErrorOf([] { MakePid("kd = 1\n"); }), Contains("controller.params.kd"));
}

TEST_CASE("pid: Reset clears integrator, filter and past samples", "[pid]") {
  Driver d = MakePid("k = 1\nti = 0.3\ntd = 0.05\nc = 1\nu_max = 0.8\n");
  std::vector<double> first;
  for (int i = 0; i < 100; ++i) first.push_back(d.Step(0.01 * i, 1));
  d.controller().Reset();
  for (int i = 0; i < 100; ++i) REQUIRE(d.Step(0.01 * i, 1) == first[i]);
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

/// Two joint loops plus gravity-torque measurements y/joint<i>/gravity_torque.
ControllerSetup GravitySetup(double period) {
  ControllerSetup s = test::JointSetup(period, 2);
  s.measurements.Add(test::Ch("y/joint1/gravity_torque", "N*m"));
  s.measurements.Add(test::Ch("y/joint2/gravity_torque", "N*m"));
  return s;
}

TEST_CASE("pid: feedforward adds the channel's value to the output before saturation",
          "[pid]") {
  const std::string gains = "kp = 0.9\nkd = 0.05\nki = 0.4\ntt = 0.1\n";
  test::Driver plain(std::make_unique<Pid>(test::ReadParams<PidParams>(gains)),
                     GravitySetup(0.001));
  test::Driver fed(std::make_unique<Pid>(test::ReadParams<PidParams>(
                       gains + "feedforward = [\"y/joint2/gravity_torque\", \"\"]\n")),
                   GravitySetup(0.001));
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> dist(-1, 1);
  for (int k = 0; k < 300; ++k) {
    Eigen::Vector4d y;
    y << dist(gen), dist(gen), dist(gen), dist(gen);
    const Eigen::Vector2d r(dist(gen), dist(gen));
    plain.y() = y;
    plain.r() = r;
    fed.y() = y;
    fed.r() = r;
    const Eigen::VectorXd up = plain.StepVectors();
    const Eigen::VectorXd uf = fed.StepVectors();
    // Loop 0 gets y/joint2/gravity_torque (y[3]); loop 1 has none.
    REQUIRE(uf[0] - up[0] == Approx(y[3]).margin(1e-12));
    REQUIRE(uf[1] == up[1]);
  }
}

TEST_CASE("pid: the saturation and anti-windup see PID + feedforward", "[pid]") {
  ControllerSetup s = GravitySetup(0.01);
  test::Driver d(std::make_unique<Pid>(test::ReadParams<PidParams>(
                     "k = 1\nti = 0.1\nu_max = 1\nu_min = -1\nanti_windup = \"clamping\"\n"
                     "feedforward = [\"y/joint1/gravity_torque\", \"y/joint2/gravity_torque\"]\n")),
                 s);
  // Loop 0: PID part 0.5 plus feedforward 0.8 = 1.3 saturates at 1; with a positive error the
  // clamping holds the integrator at 0.
  d.r() << 0.5, 0;
  d.y() << 0, 0, 0.8, -0.3;
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd u = d.StepVectors();
    REQUIRE(u[0] == 1);
    REQUIRE(u[1] == Approx(-0.3).margin(1e-15));
  }
  REQUIRE(static_cast<Pid&>(d.controller()).integral(0) == 0);
}

TEST_CASE("pid: unknown feedforward channel or a wrong count is a ConfigError", "[pid]") {
  using Catch::Matchers::Contains;
  const auto make = [](const std::string& toml) {
    test::Driver d(std::make_unique<Pid>(test::ReadParams<PidParams>(toml)), GravitySetup(0.01));
  };
  REQUIRE_THAT(ErrorOf([&] { make("feedforward = [\"y/joint1/gravity\", \"\"]\n"); }),
               Contains("controller.params.feedforward[0]") && Contains("y/joint1/gravity") &&
                   Contains("y/joint1/angle") && Contains("y/joint2/gravity_torque"));
  REQUIRE_THAT(ErrorOf([&] { make("feedforward = \"y/joint1/gravity_torque\"\n"); }),
               Contains("controller.params.feedforward") && Contains("2 loop"));
  // A single string for a single loop.
  test::Driver one(std::make_unique<Pid>(test::ReadParams<PidParams>(
                       "k = 2\nfeedforward = \"y/joint1/gravity_torque\"\n")),
                   [] {
                     ControllerSetup s = test::JointSetup(0.01, 1);
                     s.measurements.Add(test::Ch("y/joint1/gravity_torque", "N*m"));
                     return s;
                   }());
  one.y() << 0.1, 0.25;
  one.r() << 0.6;
  REQUIRE(one.StepVectors()[0] == Approx(2 * 0.5 + 0.25));
}

}  // namespace
}  // namespace lb
