#pragma once
/// A one-degree-of-freedom haptic device: a handle of mass m on a prismatic joint along world x
/// with physical damping b, an ideal force actuator and a linear encoder, optionally held by a
/// velocity-source user (a stiff grip spring-damper whose anchor moves with a displacement
/// disturbance):
///
///   m x'' = F - b x' - F_c sign(x') + f_ext + F_h,
///   F_h = -k_g (x - x_a - w) - c_g (x' - w')          (user = "velocity"; 0 with "none")
///
/// the device of Colgate & Schenkel ("Passivity of a class of sampled-data systems: application
/// to haptic interfaces", J. Robotic Systems 14(1), 1997) on which a sampled virtual wall is
/// passive iff b > K T / 2 + |B|. Equations, the passivity bound, the energy per cycle and the
/// parameters: models/haptic_1dof/README.md.

#include <limits>
#include <memory>
#include <string>

#include "bench/core/params.h"
#include "models/dynamics.h"
#include "models/model_spec.h"
#include "models/registry.h"

namespace lb {

/// haptic_1dof parameters. Defaults: a 0.2 kg handle with b = 2 N*s/m (so a wall sampled at
/// 1 kHz is passive below K = 2 b / T = 4000 N/m), exact position, no user.
struct Haptic1DofParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  double mass = 0.2;              ///< kg, m: handle and everything moving with it.
  double damping = 2.0;           ///< N*s/m, b: viscous friction of the device.
  double coulomb_friction = 0.0;  ///< N, F_c: Coulomb (Karnopp stick-slip) friction level.
  double force_limit = kInf;      ///< N, |F| of the force actuator; inf = none.
  int encoder_counts = 0;         ///< counts/m of the linear encoder; 0 = exact position.
  double initial_position = 0.0;  ///< m, x(0).
  double initial_velocity = 0.0;  ///< m/s, x'(0).
  std::string user = "none";      ///< "velocity" (a stiff grip driven by w/user/displacement).
  double user_stiffness = 1e6;    ///< N/m, k_g: grip stiffness.
  double user_damping = 600.0;    ///< N*s/m, c_g: grip damping (zeta = 0.67 with m, k_g).

  template <class A>
  void Serialize(A* a) {
    a->Visit("mass", &mass, "kg", "m, the handle's moving mass", Positive());
    a->Visit("damping", &damping, "N*s/m", "b, viscous friction of the device", NonNegative());
    a->Visit("coulomb_friction", &coulomb_friction, "N",
             "F_c, Coulomb friction (Karnopp stick-slip, static = kinetic level); 0 = none",
             NonNegative());
    a->Visit("force_limit", &force_limit, "N", "force actuator saturation |F|; inf = none",
             {0, kInf, true, false});
    a->Visit("encoder_counts", &encoder_counts, "counts/m",
             "linear encoder on x (y/handle/position, floor quantisation); 0 = exact position",
             Range(0, 1e9));
    a->Visit("initial_position", &initial_position, "m", "x at t = 0");
    a->Visit("initial_velocity", &initial_velocity, "m/s", "x' at t = 0");
    a->VisitEnum("user", &user, {"none", "velocity"},
                 "\"velocity\": a velocity-source user, a grip spring-damper k_g, c_g from the "
                 "handle to the anchor x_a + w (x_a = initial_position, w = "
                 "w/user/displacement), truth x/user/load; \"none\": no user");
    a->Visit("user_stiffness", &user_stiffness, "N/m",
             "k_g, grip stiffness of the velocity-source user", Positive());
    a->Visit("user_damping", &user_damping, "N*s/m",
             "c_g, grip damping of the velocity-source user", NonNegative());
  }
  /// Finite initial state; throws ConfigError naming the key.
  void Validate() const;
};

/// The spec: body "handle" on the prismatic joint "handle" along world x (gravity off: the
/// device is horizontal), ViscousFriction b, CoulombFriction F_c if > 0, the disturbance force
/// w/handle/force (JointEffortInput, N, a constant push for free-bounce tests), the EffortSource
/// u/handle/force, sensors y/handle/position (encoder) and y/handle/velocity (kRateEstimate, the
/// backward difference of the encoder between controller samples); with
/// user = "velocity" the DrivenSpring "user" on w/user/displacement (truth x/user/load).
ModelSpec BuildHaptic1DofSpec(const Haptic1DofParams& p);

/// The analytic reference: the linear equation (F_c = 0) with F, f_ext, w and w' held over each
/// step, advanced by its exact discretisation (matrix exponential); written from the equation,
/// not from the spec's force elements. Throws ConfigError for coulomb_friction > 0 (nonlinear:
/// run it on an engine).
std::unique_ptr<Dynamics> MakeHaptic1DofReference(const Haptic1DofParams& p, const ModelSpec& spec,
                                                  double step);

ModelEntry Haptic1DofModelEntry();

}  // namespace lb
