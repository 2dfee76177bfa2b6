#include "models/engines.h"

#include <fmt/format.h>

#include "bench/core/error.h"

namespace lb {

std::vector<EngineEntry> EngineRegistry() {
  return {
      {"bullet",
       "Bullet btMultiBody, Featherstone reduced coordinates (float64), semi-implicit Euler",
       /*joint_armature=*/true,
       [](const ModelSpec& spec, const EngineOptions& o, double h) {
         return MakeBulletPlant(spec, o.bullet, h);
       }},
      {"ode", "ODE dWorldStep, maximal coordinates with joint constraints (double), semi-implicit Euler",
       /*joint_armature=*/true,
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

std::unique_ptr<Plant> MakePlant(const std::string& engine, const ModelSpec& spec,
                                 const EngineOptions& options, double step) {
  const EngineEntry e = FindEngine(engine);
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
  return e.make(spec, options, step);
}

}  // namespace lb
