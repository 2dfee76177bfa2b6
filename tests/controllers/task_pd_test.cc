#include "controllers/task_pd/task_pd.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "bench/core/error.h"
#include "tests/controllers/controller_test_util.h"

namespace lb {
namespace {

using Catch::Matchers::Contains;
using test::Ch;
using test::Driver;
using test::ReadParams;

/// The haptic arm's controller channels: y = [tip x, y, z (0-2), jacobian_<a>_joint<j>
/// (3 + 3a + j-1), gravity_torque of joint j (12 + j-1)], r = tip x, y, z, u = joint torques.
ControllerSetup ArmSetup(double period) {
  ControllerSetup s;
  s.period = period;
  for (const char* a : {"x", "y", "z"}) s.measurements.Add(Ch(std::string("y/tip/") + a, "m"));
  for (const char* a : {"x", "y", "z"}) {
    for (int j = 1; j <= 3; ++j) {
      s.measurements.Add(Ch(fmt::format("y/tip/jacobian_{}_joint{}", a, j), "m/rad"));
    }
  }
  for (int j = 1; j <= 3; ++j) {
    s.measurements.Add(Ch(fmt::format("y/joint{}/gravity_torque", j), "N*m"));
  }
  for (const char* a : {"x", "y", "z"}) s.references.Add(Ch(std::string("r/tip/") + a, "m"));
  for (int j = 1; j <= 3; ++j) s.commands.Add(Ch(fmt::format("u/joint{}/torque", j), "N*m"));
  return s;
}

Driver MakeTaskPd(const std::string& toml, double period = 0.001) {
  return Driver(std::make_unique<TaskPd>(ReadParams<TaskPdParams>(toml)), ArmSetup(period));
}

/// The ConfigError message of `f`, or "".
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST_CASE("task_pd: tau = J^T kp (r - x) against a hand computation", "[task_pd]") {
  Driver d = MakeTaskPd("kp = [100, 200, 300]\nkd = 0\n");
  // A fixed, non-symmetric Jacobian (m/rad), row a = task axis, column j = joint.
  const double jac[3][3] = {{0.1, -0.02, 0.03}, {0.0, 0.15, -0.05}, {0.2, 0.01, 0.12}};
  for (int a = 0; a < 3; ++a) {
    for (int j = 0; j < 3; ++j) d.y()[3 + 3 * a + j] = jac[a][j];
  }
  d.y().head(3) << 0.01, -0.02, 0.005;
  d.r() << 0.02, 0.0, -0.005;
  // F = (100*0.01, 200*0.02, 300*(-0.01)) = (1, 4, -3) N.
  // tau_1 = 0.1*1 + 0*4 + 0.2*(-3) = -0.5; tau_2 = -0.02 + 0.6 - 0.03 = 0.55;
  // tau_3 = 0.03 - 0.2 - 0.36 = -0.53 (N*m).
  const Eigen::VectorXd u = d.StepVectors();
  REQUIRE(u[0] == Approx(-0.5).margin(1e-14));
  REQUIRE(u[1] == Approx(0.55).margin(1e-14));
  REQUIRE(u[2] == Approx(-0.53).margin(1e-14));
  auto& c = static_cast<TaskPd&>(d.controller());
  REQUIRE(c.force(0) == Approx(1));
  REQUIRE(c.force(1) == Approx(4));
  REQUIRE(c.force(2) == Approx(-3));
}

TEST_CASE("task_pd: the damping acts on the backward difference of the position", "[task_pd]") {
  const double h = 0.002, kd = 3;
  Driver d = MakeTaskPd("kp = 0\nkd = 3\n", h);
  // Identity Jacobian: u = F.
  for (int a = 0; a < 3; ++a) d.y()[3 + 3 * a + a] = 1;
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> dist(-0.05, 0.05);
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d x(dist(gen), dist(gen), dist(gen));
    d.y().head(3) = x;
    const Eigen::VectorXd u = d.StepVectors();
    for (int a = 0; a < 3; ++a) {
      // No velocity at the first sample.
      const double v = k == 0 ? 0.0 : (x[a] - prev[a]) / h;
      REQUIRE(u[a] == Approx(-kd * v).margin(1e-9));
    }
    prev = x;
  }
}

TEST_CASE("task_pd: the velocity filter is a first-order lag of time constant tau", "[task_pd]") {
  const double h = 0.001, tau = 0.02, kd = 2, speed = 0.1;
  Driver d = MakeTaskPd("kp = 0\nkd = 2\nvelocity_filter = 0.02\n", h);
  for (int a = 0; a < 3; ++a) d.y()[3 + 3 * a + a] = 1;
  // A ramp x = speed t along x starting at sample 1: the filtered velocity approaches speed as
  // 1 - a^k with a = tau/(tau + h), i.e. about 1 - exp(-t/tau).
  d.StepVectors();
  const double a = tau / (tau + h);
  for (int k = 1; k <= 200; ++k) {
    d.y()[0] = speed * h * k;
    const double u = d.StepVectors()[0];
    REQUIRE(-u / kd == Approx(speed * (1 - std::pow(a, k))).epsilon(1e-9));
    REQUIRE(-u / kd == Approx(speed * (1 - std::exp(-k * h / tau))).margin(0.03 * speed));
  }
}

TEST_CASE("task_pd: gravity compensation adds y/<joint>/gravity_torque", "[task_pd]") {
  Driver plain = MakeTaskPd("kp = 150\nkd = 1\n");
  Driver grav = MakeTaskPd("kp = 150\nkd = 1\ngravity_compensation = true\n");
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> dist(-0.2, 0.2);
  for (int k = 0; k < 100; ++k) {
    for (int i = 0; i < 15; ++i) plain.y()[i] = dist(gen);
    for (int i = 0; i < 3; ++i) plain.r()[i] = dist(gen);
    grav.y() = plain.y();
    grav.r() = plain.r();
    const Eigen::VectorXd up = plain.StepVectors();
    const Eigen::VectorXd ug = grav.StepVectors();
    for (int j = 0; j < 3; ++j) REQUIRE(ug[j] - up[j] == Approx(plain.y()[12 + j]).margin(1e-12));
  }
}

TEST_CASE("task_pd: the force limit scales F to |F| = force_limit, keeping its direction",
          "[task_pd]") {
  Driver d = MakeTaskPd("kp = 1000\nkd = 0\nforce_limit = 2\n");
  for (int a = 0; a < 3; ++a) d.y()[3 + 3 * a + a] = 1;
  d.r() << 0.003, -0.004, 0;  // F = (3, -4, 0) N, |F| = 5
  const Eigen::VectorXd u = d.StepVectors();
  REQUIRE(u[0] == Approx(1.2));
  REQUIRE(u[1] == Approx(-1.6));
  REQUIRE(u[2] == 0);
  d.r() << 0.001, 0, 0;  // |F| = 1 < 2: unchanged
  REQUIRE(d.StepVectors()[0] == Approx(1));
}

TEST_CASE("task_pd: identity Jacobian and a subset of commands", "[task_pd]") {
  ControllerSetup s;
  s.period = 0.01;
  s.measurements.Add(Ch("y/handle/position", "m"));
  s.references.Add(Ch("r/handle/position", "m"));
  s.commands.Add(Ch("u/handle/force", "N"));
  Driver d(std::make_unique<TaskPd>(ReadParams<TaskPdParams>(R"(
position = "y/handle/position"
reference = "r/handle/position"
jacobian = ""
kp = 50
kd = 0
)")),
           s);
  d.y() << 0.01;
  d.r() << 0.03;
  REQUIRE(d.StepVectors()[0] == Approx(1.0));
  // Only joint2 driven on the arm: the others stay 0.
  Driver e = MakeTaskPd("kp = 100\nkd = 0\ncommands = [\"u/joint2/torque\"]\n");
  for (int i = 3; i < 12; ++i) e.y()[i] = 0.1;
  e.r() << 0.01, 0.01, 0.01;
  const Eigen::VectorXd u = e.StepVectors();
  REQUIRE(u[0] == 0);
  REQUIRE(u[1] == Approx(0.3));
  REQUIRE(u[2] == 0);
}

TEST_CASE("task_pd: Reset clears the velocity state", "[task_pd]") {
  Driver d = MakeTaskPd("kp = 30\nkd = 2\nvelocity_filter = 0.01\n");
  for (int i = 3; i < 12; ++i) d.y()[i] = 0.05 * i;
  std::vector<double> first;
  for (int k = 0; k < 50; ++k) {
    d.y()[0] = 0.001 * k * k;
    first.push_back(d.StepVectors()[1]);
  }
  d.controller().Reset();
  for (int k = 0; k < 50; ++k) {
    d.y()[0] = 0.001 * k * k;
    REQUIRE(d.StepVectors()[1] == first[k]);
  }
}

TEST_CASE("task_pd: bad channel names are ConfigErrors listing what exists", "[task_pd]") {
  REQUIRE_THAT(ErrorOf([] { MakeTaskPd("position = [\"y/tip/x\", \"y/tip/q\", \"y/tip/z\"]\n"); }),
               Contains("controller.params.position[1]") && Contains("y/tip/q") &&
                   Contains("y/tip/jacobian_x_joint1"));
  REQUIRE_THAT(ErrorOf([] { MakeTaskPd("reference = [\"r/tip/x\", \"r/tip/y\", \"r/a/z\"]\n"); }),
               Contains("controller.params.reference[2]") && Contains("r/tip/z"));
  REQUIRE_THAT(ErrorOf([] { MakeTaskPd("jacobian = \"y/tip/J\"\n"); }),
               Contains("y/tip/J_x_joint1") && Contains("y/tip/jacobian_x_joint1"));
  REQUIRE_THAT(ErrorOf([] { MakeTaskPd("commands = [\"u/joint4/torque\"]\n"); }),
               Contains("controller.params.commands[0]") && Contains("u/joint1/torque"));
  REQUIRE_THAT(ErrorOf([] { MakeTaskPd("reference = [\"r/tip/x\"]\n"); }),
               Contains("controller.params.reference"));
  REQUIRE_THAT(ErrorOf([] { MakeTaskPd("kp = [1, 2]\n"); }),
               Contains("controller.params.kp") && Contains("2 values"));
  // Gravity compensation without gravity channels.
  ControllerSetup s = ArmSetup(0.001);
  ControllerSetup no_gravity = s;
  no_gravity.measurements = SignalLayout();
  for (int i = 0; i < 12; ++i) no_gravity.measurements.Add(s.measurements[i]);
  REQUIRE_THAT(
      ErrorOf([&] {
        Driver d(
            std::make_unique<TaskPd>(ReadParams<TaskPdParams>("gravity_compensation = true\n")),
            no_gravity);
      }),
      Contains("controller.params.gravity_compensation") && Contains("y/joint1/gravity_torque"));
  REQUIRE_THAT(ErrorOf([] { ReadParams<TaskPdParams>("kd = -1\n"); }),
               Contains("controller.params.kd"));
}

}  // namespace
}  // namespace lb
