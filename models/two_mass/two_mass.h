#pragma once
/// The two-mass rotary positioning stage of the NCTF chapter (Yakub et al. 2012): a DC motor
/// (eq. 22) drives a load through a soft torsional shaft (eqs. 23-25), with LuGre friction and a
/// 10,000-count load encoder. Equations, parameters, sources and the chapter's inconsistencies:
/// models/two_mass/README.md.

#include <memory>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "models/dynamics.h"
#include "models/model.h"
#include "models/model_spec.h"
#include "models/registry.h"

namespace lb {

/// Two-mass parameters. Defaults: Table 1 of Yakub et al. (2012); values the
/// chapter does not give (shaft damping, voltage limit, LuGre bristle constants, stiction
/// level, motor encoder) are chosen and documented in README.md.
struct TwoMassParams {
  double motor_inertia = 17.16e-6;   ///< kg*m^2, J_m (Table 1).
  double load_inertia = 24.17e-6;    ///< kg*m^2, J_l before scaling (Table 1).
  double load_inertia_scale = 1;     ///< -, J_l multiplier: 1, 2, 5, 10 in Table 4.
  double shaft_stiffness = 0.039;    ///< N*m/rad, K_s (Table 1; 0.634 gives 40 Hz).
  double shaft_damping = 2.5e-5;     ///< N*m*s/rad, B_s (chosen: zeta = 0.02 at Table 1).
  double motor_viscous = 8.35e-6;    ///< N*m*s/rad, B_m (Table 1).
  double load_viscous = 8.35e-6;     ///< N*m*s/rad, B_l (Table 1).
  double resistance = 5.5;           ///< Ohm, R (Table 1).
  double inductance = 0.85e-3;       ///< H, L (Table 1).
  double torque_constant = 0.041;    ///< N*m/A, K_t (Table 1).
  double back_emf_constant = 0.041;  ///< V*s/rad, K_b (Table 1).
  double voltage_limit = 12;         ///< V, drive saturation |V| (chosen).
  double load_coulomb = 0.0027;      ///< N*m, LuGre Fc on the load (Table 1 tau_f).
  double load_static = 0.0027;       ///< N*m, LuGre Fs on the load (>= Fc; chosen = Fc).
  double motor_coulomb = 0;          ///< N*m, LuGre Fc on the motor (0 = none).
  double motor_static = 0;           ///< N*m, LuGre Fs on the motor (>= Fc).
  std::string friction = "lugre";    ///< "lugre" | "none" (no LuGre element anywhere).
  double stribeck_velocity = 0.01;   ///< rad/s, LuGre vs (matters when Fs > Fc).
  double friction_sigma0 = 50;       ///< N*m/rad, LuGre bristle stiffness (chosen).
  double friction_sigma1 = 0.07;     ///< N*m*s/rad, LuGre bristle damping (chosen).
  int load_encoder_counts = 10000;   ///< counts/rev of the load encoder; 0 = exact angle.
  bool motor_encoder = false;        ///< Adds y/motor/angle and y/motor/rate.
  int motor_encoder_counts = 10000;  ///< counts/rev of the motor encoder; 0 = exact angle.
  std::vector<double> initial_angles{0.0, 0.0};  ///< rad, [theta_m, theta_l] at t = 0.
  std::vector<double> initial_rates{0.0, 0.0};   ///< rad/s, [omega_m, omega_l] at t = 0.

  template <class A>
  void Serialize(A* a) {
    a->Visit("motor_inertia", &motor_inertia, "kg*m^2", "J_m, motor rotor inertia (Table 1)",
             Positive());
    a->Visit("load_inertia", &load_inertia, "kg*m^2",
             "J_l, load inertia before load_inertia_scale (Table 1; Table 4 prints 14.17e-6)",
             Positive());
    a->Visit("load_inertia_scale", &load_inertia_scale, "-",
             "multiplies load_inertia: the Table 4 robustness variants 1, 2, 5, 10", Positive());
    a->Visit("shaft_stiffness", &shaft_stiffness, "N*m/rad",
             "K_s, torsional shaft stiffness (Table 1: 9.9 Hz; 0.634 puts the resonance at the "
             "40 Hz of the text)",
             Positive());
    a->Visit("shaft_damping", &shaft_damping, "N*m*s/rad",
             "B_s, shaft inner damping (not in the chapter; 2.5e-5 = damping ratio 0.02 of the "
             "Table 1 shaft mode)",
             NonNegative());
    a->Visit("motor_viscous", &motor_viscous, "N*m*s/rad", "B_m, motor viscous friction",
             NonNegative());
    a->Visit("load_viscous", &load_viscous, "N*m*s/rad", "B_l, load viscous friction",
             NonNegative());
    a->Visit("resistance", &resistance, "Ohm", "R, armature resistance", Positive());
    a->Visit("inductance", &inductance, "H", "L, armature inductance", Positive());
    a->Visit("torque_constant", &torque_constant, "N*m/A", "K_t, motor torque constant",
             Positive());
    a->Visit("back_emf_constant", &back_emf_constant, "V*s/rad",
             "K_b, back-EMF constant (0 = no back-EMF, e.g. for a blocked-rotor test)",
             NonNegative());
    a->Visit("voltage_limit", &voltage_limit, "V",
             "drive saturation: u/motor/voltage is clamped to +-this (not in the chapter)",
             Positive());
    a->Visit("load_coulomb", &load_coulomb, "N*m",
             "LuGre Coulomb level Fc at the load (Table 1 frictional torque); 0 = no LuGre "
             "element on the load",
             NonNegative());
    a->Visit("load_static", &load_static, "N*m",
             "LuGre breakaway level Fs >= Fc at the load (not in the chapter; = Fc)",
             NonNegative());
    a->Visit("motor_coulomb", &motor_coulomb, "N*m",
             "LuGre Coulomb level Fc at the motor; 0 = no LuGre element on the motor",
             NonNegative());
    a->Visit("motor_static", &motor_static, "N*m", "LuGre breakaway level Fs >= Fc at the motor",
             NonNegative());
    a->VisitEnum("friction", &friction, {"lugre", "none"},
                 "Coulomb/stiction model: lugre (LuGre elements where *_coulomb > 0) or none "
                 "(viscous friction only)");
    a->Visit("stribeck_velocity", &stribeck_velocity, "rad/s",
             "LuGre Stribeck velocity vs (both elements)", Positive());
    a->Visit("friction_sigma0", &friction_sigma0, "N*m/rad",
             "LuGre bristle stiffness sigma0 (both elements; presliding Fs/sigma0 = 5.4e-5 rad, "
             "0.09 counts)",
             Positive());
    a->Visit("friction_sigma1", &friction_sigma1, "N*m*s/rad",
             "LuGre bristle damping sigma1 (both elements; 2 sqrt(sigma0 J_l) = critical on the "
             "Table 1 load)",
             NonNegative());
    a->Visit("load_encoder_counts", &load_encoder_counts, "counts/rev",
             "load encoder resolution (10000 ppr, Nemicon); 0 = exact angle", Range(0, 1e9));
    a->Visit("motor_encoder", &motor_encoder, "-",
             "true: a motor encoder adds y/motor/angle and y/motor/rate (estimate)");
    a->Visit("motor_encoder_counts", &motor_encoder_counts, "counts/rev",
             "motor encoder resolution (not in the chapter); 0 = exact angle", Range(0, 1e9));
    a->Visit("initial_angles", &initial_angles, "rad",
             "[theta_m, theta_l] at t = 0 (a difference is an initial shaft twist)");
    a->Visit("initial_rates", &initial_rates, "rad/s", "[omega_m, omega_l] at t = 0");
  }
  /// Cross-field checks (Fs >= Fc, two initial angles/rates); throws ConfigError naming keys.
  void Validate() const;

  /// True if a LuGre element sits on the load / the motor.
  bool LoadFriction() const { return friction == "lugre" && load_coulomb > 0; }
  bool MotorFriction() const { return friction == "lugre" && motor_coulomb > 0; }
  /// J_l after scaling (kg*m^2).
  double EffectiveLoadInertia() const { return load_inertia * load_inertia_scale; }
};

/// Undamped shaft (anti-)resonance of the free-free two-mass system,
/// f = (1/2pi) sqrt(K_s (1/J_m + 1/J_l)) in Hz.
double ShaftFrequencyHz(const TwoMassParams& p);

/// The spec the engines build from: bodies "motor" and "load" on two coaxial revolute joints
/// about world z (both parent -1), shaft JointCoupling, viscous and LuGre friction, the DC motor
/// actuator on the motor joint commanded by u/motor/voltage, the load-torque disturbance
/// w/load/torque (JointEffortInput), the load encoder and its rate estimate, visuals.
ModelSpec BuildTwoMassSpec(const TwoMassParams& p);

/// The analytic reference realisation: the hand-derived electromechanical equations (eqs. 22-25
/// plus LuGre) in the states (theta_m, theta_l, omega_m, omega_l, i, z_l, z_m), classical RK4
/// with as many sub-steps per physics step as the electrical pole and the LuGre bristles need.
/// It integrates the motor circuit, the shaft and the friction itself (its own saturation
/// too), independently of the shared actuator and force-element code the engines use; `spec`
/// (BuildTwoMassSpec(p)) gives only the channel layouts.
std::unique_ptr<Dynamics> MakeTwoMassReference(const TwoMassParams& p, const ModelSpec& spec,
                                               double step);

ModelEntry TwoMassModelEntry();

}  // namespace lb
