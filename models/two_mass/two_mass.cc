#include "models/two_mass/two_mass.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "bench/core/error.h"

namespace lb {

void TwoMassParams::Validate() const {
  if (load_static < load_coulomb) {
    throw ConfigError(fmt::format(
        "load_static ({:g} N*m) must be >= load_coulomb ({:g} N*m): the breakaway level of "
        "the LuGre friction is at least its Coulomb level",
        load_static, load_coulomb));
  }
  if (motor_static < motor_coulomb) {
    throw ConfigError(fmt::format(
        "motor_static ({:g} N*m) must be >= motor_coulomb ({:g} N*m): the breakaway level of "
        "the LuGre friction is at least its Coulomb level",
        motor_static, motor_coulomb));
  }
  if (load_coulomb == 0 && load_static > 0) {
    throw ConfigError(fmt::format(
        "load_static = {:g} N*m needs load_coulomb > 0 (LuGre with Fc = 0 has no sliding "
        "friction level); set load_static = 0 to remove the load friction",
        load_static));
  }
  if (motor_coulomb == 0 && motor_static > 0) {
    throw ConfigError(fmt::format(
        "motor_static = {:g} N*m needs motor_coulomb > 0 (LuGre with Fc = 0 has no sliding "
        "friction level); set motor_static = 0 to remove the motor friction",
        motor_static));
  }
  if (initial_angles.size() != 2) {
    throw ConfigError(fmt::format(
        "initial_angles: needs 2 values [theta_m, theta_l] in rad, got {}", initial_angles.size()));
  }
  if (initial_rates.size() != 2) {
    throw ConfigError(fmt::format(
        "initial_rates: needs 2 values [omega_m, omega_l] in rad/s, got {}", initial_rates.size()));
  }
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(initial_angles[i]) || !std::isfinite(initial_rates[i])) {
      throw ConfigError(fmt::format("initial_angles/initial_rates[{}] must be finite", i));
    }
  }
}

double ShaftFrequencyHz(const TwoMassParams& p) {
  const double jl = p.EffectiveLoadInertia();
  return std::sqrt(p.shaft_stiffness * (1 / p.motor_inertia + 1 / jl)) / (2 * std::numbers::pi);
}

ModelSpec BuildTwoMassSpec(const TwoMassParams& p) {
  ModelSpec s;
  s.name = "two_mass";
  // Both joints turn about the vertical z axis through the origin; gravity acts along the
  // axes and gives no torque (the hinges carry the weight).
  s.gravity = Eigen::Vector3d(0, 0, -9.81);
  constexpr double kMotorHeight = 0.06;  // m, motor joint frame above the floor (visual)
  constexpr double kLoadHeight = 0.26;   // m, load joint frame on the same axis (visual)
  // The masses only load the hinges (COM on the axis); 0.1 kg is a plausible rotor/disc.
  constexpr double kMass = 0.1;
  const double jl = p.EffectiveLoadInertia();
  // A disc about z: Izz = J; the transverse moments (0.6 J) only need the triangle inequality.
  auto inertia = [](double izz) {
    return Eigen::DiagonalMatrix<double, 3>(0.6 * izz, 0.6 * izz, izz).toDenseMatrix();
  };
  s.bodies.push_back({"motor", kMass, Eigen::Vector3d::Zero(), inertia(p.motor_inertia)});
  s.bodies.push_back({"load", kMass, Eigen::Vector3d::Zero(), inertia(jl)});

  JointSpec jm;
  jm.name = "motor";
  jm.parent = -1;
  jm.origin.position = Eigen::Vector3d(0, 0, kMotorHeight);
  JointSpec jload;
  jload.name = "load";
  jload.parent = -1;
  jload.origin.position = Eigen::Vector3d(0, 0, kLoadHeight);
  s.joints = {jm, jload};
  constexpr int kMotor = 0, kLoad = 1;
  for (int j = 0; j < 2; ++j) {
    s.joints[j].initial = p.initial_angles[j];
    s.joints[j].initial_rate = p.initial_rates[j];
  }

  // Shaft (eq. 24): T_s = K_s (theta_m - theta_l) + B_s (omega_m - omega_l), -T_s on the motor,
  // +T_s on the load.
  s.forces.push_back(JointCoupling{kMotor, kLoad, p.shaft_stiffness, p.shaft_damping});
  if (p.motor_viscous > 0) s.forces.push_back(ViscousFriction{kMotor, p.motor_viscous});
  if (p.load_viscous > 0) s.forces.push_back(ViscousFriction{kLoad, p.load_viscous});
  auto lugre = [&](int joint, double fc, double fs) {
    LuGreFriction f;
    f.joint = joint;
    f.coulomb_force = fc;
    f.static_force = fs;
    f.stribeck_velocity = p.stribeck_velocity;
    f.sigma0 = p.friction_sigma0;
    f.sigma1 = p.friction_sigma1;
    f.sigma2 = 0;  // viscous friction is B_m, B_l above
    return f;
  };
  if (p.LoadFriction()) {
    s.forces.push_back(lugre(kLoad, p.load_coulomb, p.load_static));
  }
  if (p.MotorFriction()) {
    s.forces.push_back(lugre(kMotor, p.motor_coulomb, p.motor_static));
  }
  // Load torque disturbance, positive about +z (T_l of eq. 23 is -w/load/torque).
  s.forces.push_back(JointEffortInput{kLoad, "w/load/torque"});

  // The drive: voltage into the DC motor circuit (eq. 22) on the motor joint, direct drive,
  // named for what it drives; a controller positioning the load names the loop
  // y/load/angle -> u/motor/voltage explicitly (README.md, "Channels").
  ActuatorSpec a;
  a.joint = kMotor;
  a.command = "u/motor/voltage";
  a.gear = 1;
  DcMotor m;
  m.resistance = p.resistance;
  m.inductance = p.inductance;
  m.torque_constant = p.torque_constant;
  m.back_emf_constant = p.back_emf_constant;
  m.voltage_limit = p.voltage_limit;
  a.type = m;
  s.actuators.push_back(a);

  s.sensors.push_back(JointSensorSpec{"y/load/angle", kLoad, SensorQuantity::kPosition,
                                      p.load_encoder_counts, 1, 0});
  s.sensors.push_back(JointSensorSpec{"y/load/rate", kLoad, SensorQuantity::kRateEstimate,
                                      p.load_encoder_counts, 1, 0});
  if (p.motor_encoder) {
    s.sensors.push_back(JointSensorSpec{"y/motor/angle", kMotor, SensorQuantity::kPosition,
                                        p.motor_encoder_counts, 1, 0});
    s.sensors.push_back(JointSensorSpec{"y/motor/rate", kMotor, SensorQuantity::kRateEstimate,
                                        p.motor_encoder_counts, 1, 0});
  }

  // Visuals: a motor housing on the floor, the rotor, a thin shaft, the load disc with a mark
  // so that its rotation shows.
  const Eigen::Vector4d kHousing(0.25, 0.27, 0.30, 1), kRotor(0.85, 0.45, 0.10, 1),
      kShaft(0.75, 0.75, 0.78, 1), kLoadDisc(0.15, 0.45, 0.80, 1), kMark(0.95, 0.95, 0.95, 1);
  const double disc_scale = std::cbrt(p.load_inertia_scale);
  s.visuals = {
      MakeVisual(-1, Shape::kCylinder, {0.03, 0.03, kMotorHeight - 0.01},
                 {0, 0, (kMotorHeight - 0.01) / 2}, kHousing),
      MakeVisual(kMotor, Shape::kBox, {0.05, 0.012, 0.012}, {0, 0, 0.006}, kRotor),
      MakeVisual(kLoad, Shape::kCylinder, {0.003, 0.003, kLoadHeight - kMotorHeight},
                 {0, 0, -(kLoadHeight - kMotorHeight) / 2}, kShaft),
      MakeVisual(kLoad, Shape::kCylinder, {0.04, 0.04, 0.015 * disc_scale}, {0, 0, 0},
                 kLoadDisc),
      MakeVisual(kLoad, Shape::kBox, {0.035, 0.006, 0.004}, {0.02, 0, 0.008 * disc_scale + 0.002},
                 kMark),
  };
  return s;
}

ModelEntry TwoMassModelEntry() {
  ModelEntry e;
  e.name = "two_mass";
  e.summary =
      "two-mass rotary stage of Yakub et al. (2012) (DC motor, 9.9 Hz soft shaft, LuGre friction, "
      "10,000-count load encoder)";
  e.describe = [] { return Describer::Describe(TwoMassParams{}); };
  e.expand = ExpandParams<TwoMassParams>;
  e.spec = [](const toml::table& table) {
    return BuildTwoMassSpec(ParamsFromTable<TwoMassParams>(table));
  };
  e.reference = [](const toml::table& table, const ModelSpec& spec, double step) {
    return MakeTwoMassReference(ParamsFromTable<TwoMassParams>(table), spec, step);
  };
  e.conservative = {"friction = \"none\"", "motor_viscous = 0.0", "load_viscous = 0.0",
                    "shaft_damping = 0.0", "back_emf_constant = 0.0"};
  return e;
}

}  // namespace lb
