// Encoder kinematics in Measure and Truth allocate nothing (architecture rule 6), through a
// closure (the sensitivity solve) and on a tree.

#include <catch2/catch.hpp>
#include <string>

#include "models/sensors.h"
#include "tests/common/alloc_counter.h"
#include "tests/sensors/arm_specs.h"

namespace lb {
namespace {

EncoderKinematicsSpec Reading(const std::string& channel, const std::string& truth,
                              EncoderKinematicsQuantity quantity, int body, int joint,
                              const Eigen::Vector3d& axis) {
  EncoderKinematicsSpec e;
  e.channel = channel;
  e.truth = truth;
  e.quantity = quantity;
  e.body = body;
  e.point = Eigen::Vector3d(0, 0, 0.16);
  e.axis = axis;
  e.joint = joint;
  e.noise_std = 1e-6;
  return e;
}

TEST_CASE("encoder kinematics: Measure and Truth do not allocate", "[sensors][alloc]") {
  for (bool closed : {true, false}) {
    INFO((closed ? "parallelogram arm" : "2-link arm"));
    ModelSpec spec = closed ? testing::ParallelogramArm(0.1, 0.2, -0.3) : testing::TwoLinkArm();
    const int body = closed ? 3 : 1;
    const int joint = closed ? 2 : 1;
    const std::string name = spec.joints[joint].name;
    spec.sensors = {
        JointSensorSpec{"y/" + name + "/angle", joint, SensorQuantity::kPosition, 4096, 11.2, 0},
        Reading("y/tip/x", "x/tip_true/x", EncoderKinematicsQuantity::kPointPosition, body, 0,
                Eigen::Vector3d::UnitX()),
        Reading("y/tip/jacobian_y_" + name, "", EncoderKinematicsQuantity::kPointJacobian, body,
                joint, Eigen::Vector3d::UnitY()),
        Reading("y/" + name + "/gravity_torque", "x/" + name + "/gravity_torque",
                EncoderKinematicsQuantity::kGravityTorque, 0, joint, Eigen::Vector3d::UnitX())};
    spec.Validate();
    Sensors sensors(spec, 1e-3, 5);
    Eigen::VectorXd q = InitialPositions(spec), v = Eigen::VectorXd::Zero(spec.num_joints());
    Eigen::VectorXd y(sensors.layout().size()), x(sensors.truth_layout().size());
    sensors.Measure({&q, &v}, y);  // warm up
    testing::allocations = 0;
    testing::count_allocations = true;
    for (int k = 0; k < 100; ++k) {
      q[joint] += 1e-4;
      sensors.CountStep();
      sensors.Measure({&q, &v}, y);
      sensors.Truth({&q, &v}, x);
    }
    testing::count_allocations = false;
    CHECK(testing::allocations == 0);
    CHECK(y.allFinite());
    CHECK(x.allFinite());
  }
}

}  // namespace
}  // namespace lb
