#include "models/engines.h"

#include <fmt/format.h>

#include "bench/core/error.h"

namespace lb {

std::vector<EngineEntry> EngineRegistry() {
  return {
      {"bullet",
       "Bullet btMultiBody, Featherstone reduced coordinates (float64), semi-implicit Euler",
       /*joint_armature=*/true, /*loop_closures=*/true,
       [](const ModelSpec& spec, const EngineOptions& o, double h) {
         return MakeBulletPlant(spec, o.bullet, h);
       }},
      {"ode", "ODE dWorldStep, maximal coordinates with joint constraints (double), semi-implicit Euler",
       /*joint_armature=*/true, /*loop_closures=*/true,
       [](const ModelSpec& spec, const EngineOptions& o, double h) {
         return MakeOdePlant(spec, o.ode, h);
       }},
  };
}

EngineEntry FindEngine(const std::string& name) {
  std::string names;
  for (EngineEntry& e : EngineRegistry()) {
    if (e.name == name) return e;
    names += (names.empty() ? "" : ", ") + e.name;
  }
  throw ConfigError(fmt::format("unknown engine '{}'; engines are: {} (and '{}', a model's "
                                "analytic reference)",
                                name, names, kReferenceEngine));
}

void RequireEngineFeatures(const EngineEntry& e, const ModelSpec& spec) {
  if (!e.loop_closures && !spec.closures.empty()) {
    std::string names, able;
    for (const ClosureSpec& c : spec.closures) {
      names += (names.empty() ? "'" : ", '") + c.name + "'";
    }
    for (const EngineEntry& other : EngineRegistry()) {
      if (other.loop_closures) able += (able.empty() ? "" : ", ") + other.name;
    }
    throw ConfigError(fmt::format(
        "model '{}' is a closed chain (loop closure {}); engine '{}' cannot close a kinematic "
        "loop and does not open it silently: set physics.engine to an engine that can ({}) or "
        "to '{}' (the model's analytic reference)",
        spec.name, names, e.name, able.empty() ? "none" : able, kReferenceEngine));
  }
  if (!e.joint_armature) {
    for (const JointSpec& j : spec.joints) {
      if (j.armature > 0) {
        throw ConfigError(fmt::format(
            "model '{}': joint '{}' has an armature (reflected rotor inertia) of {:g} {}; "
            "engine '{}' has no joint armature: set the model's rotor inertia to 0 or use the "
            "engine '{}'",
            spec.name, j.name, j.armature,
            j.type == JointType::kRevolute ? "kg*m^2" : "kg", e.name, kReferenceEngine));
      }
    }
  }
}

std::unique_ptr<Plant> MakePlant(const std::string& engine, const ModelSpec& spec,
                                 const EngineOptions& options, double step) {
  const EngineEntry e = FindEngine(engine);
  RequireEngineFeatures(e, spec);
  return e.make(spec, options, step);
}

}  // namespace lb
