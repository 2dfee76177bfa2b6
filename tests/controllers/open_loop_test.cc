#include "controllers/open_loop/open_loop.h"

#include <catch2/catch.hpp>

#include "bench/core/error.h"
#include "tests/controllers/controller_test_util.h"

namespace lb {
namespace {

using test::Ch;
using test::Driver;
using test::ReadParams;

ControllerSetup TorqueSetup() {
  ControllerSetup s;
  s.period = 0.01;
  s.references.Add(Ch("r/joint2/torque", "N*m"));
  s.references.Add(Ch("r/joint1/angle", "rad"));
  s.references.Add(Ch("r/joint1/torque", "N*m"));
  s.commands.Add(Ch("u/joint1/torque", "N*m"));
  s.commands.Add(Ch("u/joint2/torque", "N*m"));
  return s;
}

TEST_CASE("open_loop: each command copies its reference, scaled and offset", "[open_loop]") {
  Driver d(std::make_unique<OpenLoop>(
               ReadParams<OpenLoopParams>("scale = [2, -1]\noffset = [0.5, 0]\n")),
           TorqueSetup());
  d.r() << 3, 100, 1.5;  // r/joint2/torque, r/joint1/angle, r/joint1/torque
  const Eigen::VectorXd u = d.StepVectors();
  REQUIRE(u[0] == Approx(2 * 1.5 + 0.5));
  REQUIRE(u[1] == Approx(-3));
  Driver plain(std::make_unique<OpenLoop>(OpenLoopParams{}), TorqueSetup());
  plain.r() << 3, 100, 1.5;
  REQUIRE(plain.StepVectors() == Eigen::Vector2d(1.5, 3));
}

TEST_CASE("open_loop: a command without a matching reference is an error", "[open_loop]") {
  ControllerSetup s = TorqueSetup();
  s.commands.Add(Ch("u/joint3/force", "N"));
  OpenLoop c{OpenLoopParams{}};
  REQUIRE_THROWS_WITH(c.Configure(s), Catch::Contains("r/joint3/force") &&
                                          Catch::Contains("u/joint3/force") &&
                                          Catch::Contains("r/joint1/angle"));
  REQUIRE_THROWS_WITH(
      OpenLoop(ReadParams<OpenLoopParams>("scale = [1, 2, 3]\n")).Configure(TorqueSetup()),
      Catch::Contains("controller.params.scale"));
}

TEST_CASE("open_loop: damping subtracts D times the measurement's backward-difference rate",
          "[open_loop]") {
  ControllerSetup s = TorqueSetup();
  s.measurements.Add(Ch("y/joint1/angle", "rad"));
  s.measurements.Add(Ch("y/joint2/angle", "rad"));
  // Joint 1 damped by 4 on its angle, joint 2 not.
  Driver d(std::make_unique<OpenLoop>(ReadParams<OpenLoopParams>(
               "damping_measurement = [\"y/joint1/angle\", \"\"]\ndamping = [4, 0]\n")),
           s);
  d.r() << 3, 100, 1.5;
  d.y() << 0.2, 7;
  // No kick at the first sample: the past value is the first one.
  CHECK(d.StepVectors() == Eigen::Vector2d(1.5, 3));
  d.y() << 0.25, 9;
  const Eigen::VectorXd u = d.StepVectors();
  CHECK(u[0] == Approx(1.5 - 4 * (0.25 - 0.2) / 0.01).epsilon(1e-14));
  CHECK(u[1] == 3);
  // Reset forgets the past sample.
  d.controller().Reset();
  d.y() << 1.0, 0;
  CHECK(d.StepVectors()[0] == 1.5);
  // One measurement per command, each a measurement of the model.
  CHECK_THROWS_WITH(
      OpenLoop(ReadParams<OpenLoopParams>("damping_measurement = [\"y/joint1/angle\"]\n"))
          .Configure(s),
      Catch::Contains("damping_measurement") && Catch::Contains("1 channel(s) given for 2"));
  CHECK_THROWS_WITH(
      OpenLoop(ReadParams<OpenLoopParams>("damping_measurement = [\"y/joint9/angle\", \"\"]\n"))
          .Configure(s),
      Catch::Contains("y/joint9/angle") && Catch::Contains("y/joint2/angle"));
}

}  // namespace
}  // namespace lb
