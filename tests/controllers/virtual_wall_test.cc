// `virtual_wall` (controllers/virtual_wall): the sampled force law K p + B (p_k - p_{k-1})/T,
// one-sidedness (zero force, damping included, while p <= 0; the entry difference from
// max(p_{k-1}, 0)), the pure delay of d samples, the J^T mapping with a fixed Jacobian, gravity
// compensation, the command range, and bad parameters.

#include "controllers/virtual_wall/virtual_wall.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "bench/core/error.h"
#include "tests/controllers/controller_test_util.h"

namespace lb {
namespace {

using test::Ch;
using test::Driver;
using test::ReadParams;

/// 1-DOF: y/handle/position, y/handle/velocity; u/handle/force.
ControllerSetup OneDofSetup(double period = 0.001) {
  ControllerSetup s;
  s.period = period;
  s.measurements.Add(Ch("y/handle/velocity", "m/s"));
  s.measurements.Add(Ch("y/handle/position", "m"));
  s.commands.Add(Ch("u/handle/force", "N"));
  return s;
}

std::unique_ptr<Controller> Make(const std::string& text) {
  return std::make_unique<VirtualWall>(ReadParams<VirtualWallParams>(text));
}

constexpr const char* kOneDof =
    "position = ['y/handle/position']\nnormal = [-1.0]\npoint = [0.01]\njacobian = ''\n";

/// One 1-DOF sample at position x; returns the force.
double At(Driver* d, double x) {
  d->y()[1] = x;
  return d->StepVectors()[0];
}

TEST_CASE("virtual_wall: spring-damper law on the penetration", "[virtual_wall]") {
  // Wall at x0 = 0.01 m pushing toward -x (normal -1): penetration p = (0.01 - x)(-1) = x - 0.01.
  const double T = 0.001, K = 2000, B = 1.5;
  Driver d(Make(std::string(kOneDof) + "stiffness = 2000.0\ndamping = 1.5\n"), OneDofSetup(T));
  // First sample inside: no p_{k-1}, the difference is 0; F = K p along -x.
  REQUIRE(At(&d, 0.013) == Approx(-(K * 0.003)).epsilon(1e-12));
  // Next samples: K p + B (p_k - p_{k-1}) / T.
  REQUIRE(At(&d, 0.014) == Approx(-(K * 0.004 + B * 0.001 / T)).epsilon(1e-12));
  REQUIRE(At(&d, 0.0125) == Approx(-(K * 0.0025 + B * (-0.0015) / T)).epsilon(1e-12));
}

TEST_CASE("virtual_wall: one-sided, and the entry difference starts from 0", "[virtual_wall]") {
  const double T = 0.002, K = 1000, B = 3;
  Driver d(Make(std::string(kOneDof) + "stiffness = 1000.0\ndamping = 3.0\n"), OneDofSetup(T));
  REQUIRE(At(&d, 0.0) == 0.0);    // free side, p = -0.01
  REQUIRE(At(&d, 0.005) == 0.0);  // approaching (damping would be nonzero): still 0
  REQUIRE(At(&d, 0.01) == 0.0);   // p = 0 exactly: 0
  // Entry: p_{k-1} = max(0, 0) -> the difference is p_k.
  REQUIRE(At(&d, 0.011) == Approx(-(K * 0.001 + B * 0.001 / T)).epsilon(1e-12));
  // Leave: zero even though the damping term of the exit would pull.
  REQUIRE(At(&d, 0.0099) == 0.0);
  // Enter again from far outside: p_{k-1} = -0.02 is clamped to 0.
  REQUIRE(At(&d, -0.01) == 0.0);
  REQUIRE(At(&d, 0.012) == Approx(-(K * 0.002 + B * 0.002 / T)).epsilon(1e-12));
}

TEST_CASE("virtual_wall: a d-sample delay shifts the force sequence", "[virtual_wall]") {
  const std::vector<double> x = {0.0, 0.011, 0.013, 0.016, 0.012, 0.005, 0.02, 0.02};
  const auto run = [&](int d) {
    Driver dr(Make(std::string(kOneDof) +
                   "stiffness = 800.0\ndamping = 0.7\ndelay_samples = " + std::to_string(d) + "\n"),
              OneDofSetup());
    std::vector<double> f;
    for (double xi : x) f.push_back(At(&dr, xi));
    return f;
  };
  const std::vector<double> f0 = run(0);
  REQUIRE(f0[2] != 0.0);
  for (int d : {1, 3}) {
    INFO("d = " << d);
    const std::vector<double> fd = run(d);
    for (size_t k = 0; k < x.size(); ++k) {
      REQUIRE(fd[k] == (static_cast<int>(k) < d ? 0.0 : f0[k - d]));
    }
  }
}

TEST_CASE("virtual_wall: tau = J^T n F with a fixed Jacobian, and gravity", "[virtual_wall]") {
  ControllerSetup s;
  s.period = 0.001;
  const char* axes = "xyz";
  for (const char* q : {"x", "y", "z"}) s.measurements.Add(Ch(std::string("y/tip/") + q, "m"));
  // J (3 x 2): rows x, y, z; columns joint1, joint2.
  const double J[3][2] = {{0.1, -0.02}, {0.03, 0.15}, {-0.05, 0.07}};
  for (int a = 0; a < 3; ++a) {
    for (int j = 0; j < 2; ++j) {
      s.measurements.Add(Ch(fmt::format("y/tip/jacobian_{}_joint{}", axes[a], j + 1), "m/rad"));
    }
  }
  s.measurements.Add(Ch("y/joint1/gravity_torque", "N*m"));
  s.measurements.Add(Ch("y/joint2/gravity_torque", "N*m"));
  s.commands.Add(Ch("u/joint1/torque", "N*m"));
  s.commands.Add(Ch("u/joint2/torque", "N*m"));
  const double n[3] = {0.6, 0.0, 0.8};
  const std::string params =
      "normal = [0.6, 0.0, 0.8]\npoint = [0.0, 0.0, 0.02]\nstiffness = 400.0\n";
  for (bool gravity : {false, true}) {
    INFO("gravity " << gravity);
    Driver d(Make(params + (gravity ? "gravity_compensation = true\n" : "")), s);
    Eigen::VectorXd& y = d.y();
    y.setZero();
    y[0] = 0.001;
    y[1] = 0.5;
    y[2] = 0.01;  // p = (0 - 0.001) 0.6 + (0.02 - 0.01) 0.8 = 0.0074
    for (int a = 0; a < 3; ++a) {
      for (int j = 0; j < 2; ++j) y[3 + 2 * a + j] = J[a][j];
    }
    y[9] = 0.25;
    y[10] = -0.125;
    const Eigen::VectorXd u = d.StepVectors();
    const double F = 400 * 0.0074;
    for (int j = 0; j < 2; ++j) {
      double tau = 0;
      for (int a = 0; a < 3; ++a) tau += J[a][j] * n[a] * F;
      if (gravity) tau += y[9 + j];
      REQUIRE(u[j] == Approx(tau).epsilon(1e-12));
    }
  }
  // A missing Jacobian entry is named.
  ControllerSetup bad = s;
  bad.measurements = SignalLayout();
  for (const Channel& c : s.measurements.channels()) {
    if (c.name != "y/tip/jacobian_z_joint2") bad.measurements.Add(c);
  }
  REQUIRE_THROWS_WITH(Make(params)->Configure(bad), Catch::Contains("y/tip/jacobian_z_joint2"));
}

TEST_CASE("virtual_wall: the command range clamps the force", "[virtual_wall]") {
  ControllerSetup s = OneDofSetup();
  Channel f = Ch("u/handle/force", "N");
  f.min = -2;
  f.max = 2;
  s.commands = SignalLayout();
  s.commands.Add(f);
  Driver d(Make(std::string(kOneDof) + "stiffness = 1000.0\n"), s);
  REQUIRE(At(&d, 0.02) == -2.0);
}

TEST_CASE("virtual_wall: bad parameters are errors naming the key", "[virtual_wall]") {
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("normal = [1.0, 0.0]\n"),
                      Catch::Contains("normal") && Catch::Contains("expected 3"));
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("normal = [0.0, 0.0, 2.0]\n"),
                      Catch::Contains("unit vector"));
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("point = [0.0]\n"), Catch::Contains("point"));
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("position = []\nnormal = []\npoint = []\n"),
                      Catch::Contains("1 to 3"));
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("stiffness = -1.0\n"),
                      Catch::Contains("controller.params.stiffness"));
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("delay_samples = -1\n"),
                      Catch::Contains("controller.params.delay_samples"));
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("delay_samples = 1.5\n"),
                      Catch::Contains("controller.params.delay_samples"));
  REQUIRE_THROWS_WITH(ReadParams<VirtualWallParams>("stifness = 1.0\n"),
                      Catch::Contains("controller.params.stifness"));
  // Direct force with two commands for one position channel.
  ControllerSetup s = OneDofSetup();
  s.commands.Add(Ch("u/other/force", "N"));
  REQUIRE_THROWS_WITH(Make(kOneDof)->Configure(s), Catch::Contains("one command per position"));
  // A position channel that does not exist is named.
  REQUIRE_THROWS_WITH(Make("position = ['y/handle/x']\nnormal = [1.0]\npoint = [0.0]\n"
                           "jacobian = ''\n")
                          ->Configure(OneDofSetup()),
                      Catch::Contains("y/handle/x"));
}

}  // namespace
}  // namespace lb
