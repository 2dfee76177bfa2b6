#include "models/registry.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

#include "models/engine_dynamics.h"
#include "models/engines.h"
#include "models/haptic_arm/haptic_arm.h"
#include "models/haptic_1dof/haptic_1dof.h"
#include "models/kinematics.h"
#include "models/lti/lti.h"
#include "models/mass_spring/mass_spring.h"
#include "models/quarter_car/quarter_car.h"
#include "models/scara/scara.h"
#include "models/two_mass/two_mass.h"

namespace lb {

std::vector<ModelEntry> ModelRegistry() {
  return {
      ScaraModelEntry(),
      LtiModelEntry(),
      TwoMassModelEntry(),
      MassSpringModelEntry(),
      QuarterCarModelEntry(),
      HapticArmModelEntry(),
      Haptic1DofModelEntry(),
  };
}

ModelEntry FindModel(const std::string& name) {
  std::string names;
  for (ModelEntry& e : ModelRegistry()) {
    if (e.name == name) return e;
    names += (names.empty() ? "" : ", ") + e.name;
  }
  throw ConfigError("unknown model type '" + name + "'; models are: " + names);
}

std::vector<std::string> ModelEngines(const ModelEntry& model) {
  if (!model.spec) return {kReferenceEngine};
  std::vector<std::string> engines;
  for (const EngineEntry& e : EngineRegistry()) engines.push_back(e.name);
  if (model.reference) engines.push_back(kReferenceEngine);
  return engines;
}

std::unique_ptr<Model> MakeModel(const ModelEntry& model, const toml::table& params,
                                 const ModelBuild& build) {
  const std::vector<std::string> engines = ModelEngines(model);
  if (std::find(engines.begin(), engines.end(), build.engine) == engines.end()) {
    throw ConfigError(fmt::format("model '{}' has no engine '{}'; its engines are: {}",
                                  model.name, build.engine, fmt::join(engines, ", ")));
  }
  if (!model.spec) return model.make(params, build);
  ModelSpec spec = model.spec(params);
  AssembleClosures(&spec);  // validates; solves the dependent joints' initial state
  std::unique_ptr<Dynamics> dynamics;
  if (build.engine == kReferenceEngine) {
    dynamics = model.reference(params, spec, build.step);
  } else {
    dynamics = std::make_unique<EngineDynamics>(
        spec, MakePlant(build.engine, spec, build.engine_options, build.step));
  }
  return std::make_unique<MultibodyModel>(std::move(spec), std::move(dynamics), build.seed);
}

std::optional<ModelSpec> ModelSpecOf(const ModelEntry& model, const toml::table& params) {
  if (!model.spec) return std::nullopt;
  ModelSpec spec = model.spec(params);
  AssembleClosures(&spec);
  return spec;
}

}  // namespace lb
