#pragma once
/// The engine table: every physics engine a multibody model can be realised on, in one place
/// (models/engines.cc). Models never name an engine; the runner, the CLI and the tests read
/// this table. Besides the engines, every multibody model may have its own analytic reference
/// realisation, run as the engine `reference` (kReferenceEngine).

#include <fmt/format.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "bench/core/error.h"
#include "models/kinematics.h"
#include "models/model_spec.h"
#include "models/plant.h"

namespace lb {

/// The name of a model's analytic reference realisation.
inline constexpr const char* kReferenceEngine = "reference";

struct EngineEntry {
  std::string name;     ///< `physics.engine` and `--engine`: "bullet", "ode".
  std::string summary;  ///< One line for `loopbench list`.
  /// True if it integrates a joint's `armature` (reflected rotor inertia), exactly, by
  /// ArmatureFoldedSpec (it still refuses an armature that cannot be folded exactly); an engine
  /// that does not refuses a spec with a nonzero armature.
  bool joint_armature = false;
  /// True if it closes kinematic loops (ClosureSpec: point and hinge closures); an engine that
  /// does not refuses a spec with closures, naming them, rather than open the loop silently.
  bool loop_closures = false;
  /// Builds the engine's plant from a spec (the spec's closures included). Throws ConfigError
  /// for anything the engine cannot represent, naming it and the alternative.
  std::function<std::unique_ptr<Plant>(const ModelSpec& spec, const EngineOptions& options,
                                       double step)>
      make;
};

/// Two joint axes count as perpendicular when |a_k . a_i| <= this (world frame, unit axes).
inline constexpr double kArmatureAxisTolerance = 1e-12;

/// `spec` with every joint armature folded into its body's inertia, for an engine that has no
/// joint armature of its own (`engine` names it in errors). The armature J (kg*m^2) of a
/// revolute joint i is MuJoCo's: the mass matrix gains J on M_ii and nothing else. Body i's
/// angular velocity is w_i = sum_k a_k v_k over the revolute joints k on its path to the world
/// (i included, world-frame unit axes a_k). If every such a_k (k != i) is perpendicular to a_i
/// in every configuration, w_i . a_i = v_i, so adding J a_i a_i^T (a_i in the body frame) to
/// body i's inertia about its COM adds exactly 1/2 J v_i^2 to the kinetic energy: the
/// Lagrangian, and so the engine's equations of motion, are those of M + diag(J), gyroscopic
/// terms included. The perpendicularity is checked at q = 0 and at 8 configurations drawn from
/// a fixed seed (revolute coordinates uniform in [-pi, pi], prismatic in [-1, 1] m), to
/// kArmatureAxisTolerance. Throws ConfigError, naming the model, the joint, why and the way out
/// (the reference engine), for an armature that cannot be folded exactly: on a prismatic joint
/// (the body's mass would grow in every direction), on a dependent joint (its coordinate is
/// not free), or on a revolute joint whose axis is not perpendicular to a revolute ancestor's.
/// The returned spec has the folded inertias and every armature 0.
inline ModelSpec ArmatureFoldedSpec(const ModelSpec& spec, std::string_view engine) {
  ModelSpec folded = spec;
  bool any = false;
  for (const JointSpec& j : spec.joints) any = any || j.armature > 0;
  if (!any) return folded;
  const int n = spec.num_joints();
  std::vector<Eigen::VectorXd> configurations(1, Eigen::VectorXd::Zero(n));
  std::mt19937_64 rng(0x5eed'a7e1ull);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int c = 0; c < 8; ++c) {
    Eigen::VectorXd q(n);
    for (int k = 0; k < n; ++k) {
      q[k] = unit(rng) * (spec.joints[k].type == JointType::kRevolute ? std::numbers::pi : 1.0);
    }
    configurations.push_back(q);
  }
  std::vector<std::vector<Pose>> poses;
  for (const Eigen::VectorXd& q : configurations) poses.push_back(ForwardKinematics(spec, q));
  auto refuse = [&](const JointSpec& j, const std::string& why) {
    return ConfigError(fmt::format(
        "model '{}': joint '{}' has an armature (reflected rotor inertia) of {:g} {}; engine '{}' "
        "realises an armature only by folding it into the body inertia, which is exact for a "
        "free revolute joint whose axis is perpendicular to every revolute joint between it and "
        "the world, and {}: set the joint's rotor inertia to 0 or use the engine '{}'",
        spec.name, j.name, j.armature, j.type == JointType::kRevolute ? "kg*m^2" : "kg", engine,
        why, kReferenceEngine));
  };
  for (int i = 0; i < n; ++i) {
    const JointSpec& j = spec.joints[i];
    if (!(j.armature > 0)) continue;
    if (j.type != JointType::kRevolute) {
      throw refuse(j, "this joint is prismatic (the fold would add the mass in every direction)");
    }
    if (j.dependent) {
      throw refuse(j, "this joint is dependent (its coordinate follows from the loop closures)");
    }
    for (int k = j.parent; k >= 0; k = spec.joints[k].parent) {
      const JointSpec& ancestor = spec.joints[k];
      if (ancestor.type != JointType::kRevolute) continue;
      for (const std::vector<Pose>& p : poses) {
        // A joint's axis is fixed in its body's frame (the body turns about it).
        const Eigen::Vector3d a_i = p[i].orientation * j.axis;
        const Eigen::Vector3d a_k = p[k].orientation * ancestor.axis;
        const double cosine = a_i.dot(a_k);
        if (std::abs(cosine) > kArmatureAxisTolerance) {
          throw refuse(j, fmt::format("its axis is not perpendicular to the axis of its revolute "
                                      "ancestor '{}' (cosine {:.3g})",
                                      ancestor.name, cosine));
        }
      }
    }
    folded.bodies[i].inertia += j.armature * j.axis * j.axis.transpose();
    folded.joints[i].armature = 0;
  }
  return folded;
}

/// Every engine, in table order.
std::vector<EngineEntry> EngineRegistry();
/// The engine called `name`; throws ConfigError listing the engines that exist.
EngineEntry FindEngine(const std::string& name);

/// Throws ConfigError if `spec` uses what `engine` does not model (a loop closure, an armature
/// without the fold), naming the element, the engine and the engines or realisation that do.
void RequireEngineFeatures(const EngineEntry& engine, const ModelSpec& spec);

/// The plant of `spec` on `engine` with the physics step h (s). Throws ConfigError: an unknown
/// engine (the table's names listed), a feature the engine does not model (naming the joint,
/// the engine and what to do), or the engine's own build errors.
std::unique_ptr<Plant> MakePlant(const std::string& engine, const ModelSpec& spec,
                                 const EngineOptions& options, double step);

}  // namespace lb
