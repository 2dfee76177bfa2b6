#pragma once
/// The two-link SCARA of Lee (2008), Sec. 6 (horizontal), and the same arm in a vertical plane
/// (gravity in the plane of motion) for the planar robot of Cruz Tolentino et al. (2012), §3.2
/// (see README.md).

#include <memory>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "models/model_spec.h"
#include "models/plant.h"
#include "models/registry.h"

namespace lb {

/// The parameter sets of model.params.parameter_set.
inline std::vector<std::string> ScaraParameterSets() { return {"lee_2008", "vertical_lab_arm"}; }

/// The planes the arm can move in (model.params.plane).
inline std::vector<std::string> ScaraPlanes() { return {"horizontal", "vertical"}; }

/// m/s^2, the gravitational acceleration of every SCARA spec and of the reference.
inline constexpr double kScaraGravity = 9.81;

/// SCARA parameters. Defaults (set lee_2008): Lee (2008), Sec. 6, as read in README.md. Both
/// joints revolute about the spec's z axis. plane = "horizontal": gravity along the joint axes
/// (-z), no gravity torque. plane = "vertical": gravity along -y, in the plane of motion, so
/// G(q) acts (angles measured from +x, +y up).
struct ScaraParams {
  std::string parameter_set = "lee_2008";  ///< lee_2008 | vertical_lab_arm.
  std::string plane = "horizontal";        ///< horizontal | vertical (gravity in the plane).
  double l1 = 0.35;          ///< m, link 1 length (joint 1 to joint 2).
  double l2 = 0.20;          ///< m, link 2 length (joint 2 to the tool).
  double m1 = 11.17;         ///< kg, link 1 mass.
  double m2 = 6.82;          ///< kg, link 2 mass.
  double i1 = 1.03;          ///< kg*m^2, link 1 inertia about its COM (vertical axis).
  double i2 = 0.224;         ///< kg*m^2, link 2 inertia about its COM (vertical axis).
  double lc1 = 0.30;         ///< m, joint 1 to link 1 COM.
  double lc2 = 0.28;         ///< m, joint 2 to link 2 COM (> l2 as printed in the paper).
  double payload_mass = 0;   ///< kg, point mass at the tool (l2 from joint 2).
  double gear1 = 100;        ///< Harmonic drive ratio of joint 1 (motor turns per joint turn).
  double gear2 = 80;         ///< Harmonic drive ratio of joint 2.
  double rotor_inertia1 = 0; ///< kg*m^2, motor rotor inertia of joint 1 (motor side).
  double rotor_inertia2 = 0; ///< kg*m^2, motor rotor inertia of joint 2 (motor side).
  double viscous1 = 0;       ///< N*m*s/rad, viscous friction at joint 1.
  double viscous2 = 0;       ///< N*m*s/rad, viscous friction at joint 2.
  double coulomb1 = 0;       ///< N*m, Coulomb friction at joint 1.
  double coulomb2 = 0;       ///< N*m, Coulomb friction at joint 2.
  double torque_limit1 = 1e3;  ///< N*m, joint 1 torque limit.
  double torque_limit2 = 1e3;  ///< N*m, joint 2 torque limit.
  int resolver_counts = 4096;  ///< counts/rev of the motor-side resolvers (0 = exact angle).
  double angle_noise = 0;    ///< rad, std of white noise on the measured joint angles.
  double angle_noise_bound = 0;  ///< rad, half-width of uniform white noise on measured angles.
  double rate_noise = 0;     ///< rad/s, std of white noise on the measured joint rates.
  std::vector<double> initial_angles{0.0, 0.0};  ///< rad, q(0).
  std::vector<double> initial_rates{0.0, 0.0};   ///< rad/s, q'(0).

  template <class A>
  void Serialize(A* a) {
    a->VisitEnum("parameter_set", &parameter_set, ScaraParameterSets(),
                 "the set the other keys start from: lee_2008 (the horizontal SCARA of Lee 2008, "
                 "Sec. 6) or vertical_lab_arm (a small two-servo arm in a vertical plane, "
                 "README.md); a key given beside it overrides the set");
    a->VisitEnum("plane", &plane, ScaraPlanes(),
                 "plane of motion: horizontal (gravity along the joint axes, no gravity torque) "
                 "or vertical (gravity along -y, in the plane of motion)");
    a->Visit("l1", &l1, "m", "link 1 length, joint 1 to joint 2", Positive());
    a->Visit("l2", &l2, "m", "link 2 length, joint 2 to the tool", Positive());
    a->Visit("m1", &m1, "kg", "link 1 mass", Positive());
    a->Visit("m2", &m2, "kg", "link 2 mass", Positive());
    a->Visit("i1", &i1, "kg*m^2", "link 1 inertia about its COM, vertical axis", Positive());
    a->Visit("i2", &i2, "kg*m^2", "link 2 inertia about its COM, vertical axis", Positive());
    a->Visit("lc1", &lc1, "m", "joint 1 to link 1 COM", NonNegative());
    a->Visit("lc2", &lc2, "m", "joint 2 to link 2 COM", NonNegative());
    a->Visit("payload_mass", &payload_mass, "kg", "point mass at the tool", NonNegative());
    a->Visit("gear1", &gear1, "-", "joint 1 gear ratio (motor turns per joint turn)", Positive());
    a->Visit("gear2", &gear2, "-", "joint 2 gear ratio", Positive());
    a->Visit("rotor_inertia1", &rotor_inertia1, "kg*m^2",
             "joint 1 rotor inertia, motor side (reflected gear1^2 times; reference only)",
             NonNegative());
    a->Visit("rotor_inertia2", &rotor_inertia2, "kg*m^2",
             "joint 2 rotor inertia, motor side (reflected gear2^2 times; reference only)",
             NonNegative());
    a->Visit("viscous1", &viscous1, "N*m*s/rad", "joint 1 viscous friction", NonNegative());
    a->Visit("viscous2", &viscous2, "N*m*s/rad", "joint 2 viscous friction", NonNegative());
    a->Visit("coulomb1", &coulomb1, "N*m", "joint 1 Coulomb friction (stick-slip)", NonNegative());
    a->Visit("coulomb2", &coulomb2, "N*m", "joint 2 Coulomb friction (stick-slip)", NonNegative());
    a->Visit("torque_limit1", &torque_limit1, "N*m", "joint 1 torque limit", Positive());
    a->Visit("torque_limit2", &torque_limit2, "N*m", "joint 2 torque limit", Positive());
    a->Visit("resolver_counts", &resolver_counts, "counts/rev",
             "motor-side resolver counts; joint resolution 2*pi/(counts*gear); 0 = exact",
             Range(0, 1e9));
    a->Visit("angle_noise", &angle_noise, "rad", "std of white noise on measured angles",
             NonNegative());
    a->Visit("angle_noise_bound", &angle_noise_bound, "rad",
             "half-width of uniform white noise on measured angles (adds to angle_noise)",
             NonNegative());
    a->Visit("rate_noise", &rate_noise, "rad/s", "std of white noise on measured rates",
             NonNegative());
    a->Visit("initial_angles", &initial_angles, "rad", "joint angles at t = 0 [q1, q2]");
    a->Visit("initial_rates", &initial_rates, "rad/s", "joint rates at t = 0 [q1', q2']");
  }
  void Validate() const;
};

/// The spec all engines build from: 2 bodies, 2 revolute joints about z, torque actuators,
/// resolver angle and rate sensors, the tool point, friction elements, visuals.
ModelSpec BuildScaraSpec(const ScaraParams& p);

/// The hand-derived M(q) q'' + C(q, q') q' + G(q) = tau integrated with classical RK4, written
/// from the closed-form equations (independent of the spec).
std::unique_ptr<Plant> MakeScaraReferencePlant(const ScaraParams& p, double step);

/// Closed-form joint-space inertia matrix (incl. payload and reflected rotor inertia).
Eigen::Matrix2d ScaraMassMatrix(const ScaraParams& p, double q2);

/// Closed-form gravity torque G(q) (N*m; incl. payload): zero for plane = "horizontal"; for
/// "vertical" G1 = (m1 lc1 + (m2 + mp) l1) g cos q1 + (m2 lc2 + mp l2) g cos(q1 + q2),
/// G2 = (m2 lc2 + mp l2) g cos(q1 + q2).
Eigen::Vector2d ScaraGravityTorque(const ScaraParams& p, const Eigen::Vector2d& q);

/// The parameters of the set `name` (ScaraParameterSets()); throws ConfigError listing the sets.
ScaraParams ScaraParameterSet(const std::string& name);

ModelEntry ScaraModelEntry();

}  // namespace lb
