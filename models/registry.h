#pragma once
/// The explicit model registry: one table in models/registry.cc. Adding a model is a folder
/// models/<name>/ (params, spec, analytic reference, README), one line in that table and its
/// open-loop scenario bench/scenarios/<name>_open_loop.toml (README.md, "Adding a model").

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "bench/core/model_metric.h"
#include "bench/core/params.h"
#include "models/dynamics.h"
#include "models/model.h"
#include "models/plant.h"

namespace lb {

/// What building a model needs besides its parameters (engines never see scenarios).
struct ModelBuild {
  std::string engine;            ///< An engine of the engine table, or "reference".
  double step = 1e-3;            ///< Physics step h (s).
  EngineOptions engine_options;
  uint64_t seed = 0;             ///< Scenario seed for noise streams.
};

struct ModelEntry {
  std::string name;     ///< TOML `model.type`.
  std::string summary;  ///< One line for `loopbench list`.
  /// Every parameter with its default.
  std::function<std::vector<ParamRow>()> describe;
  /// Reads `params` strictly (null = defaults), validates, returns the full effective table.
  std::function<toml::table(const toml::table* params, const std::string& path,
                            const std::string& file)>
      expand;

  // A multibody model gives `spec` (and, if it has one, `reference`); it is then realised on
  // every engine of the engine table and on its reference.

  /// The spec (bodies, joints with their initial state, force elements, actuators, sensors,
  /// points, visuals) from an expanded table.
  std::function<ModelSpec(const toml::table& params)> spec;
  /// The analytic reference realisation with the physics step h, written from the model's
  /// equations (models/dynamics.h); `spec` is the model's spec for layouts and poses.
  std::function<std::unique_ptr<Dynamics>(const toml::table& params, const ModelSpec& spec,
                                          double step)>
      reference;
  /// `model.params` overrides ("key=value", TOML values) that switch every dissipative element
  /// and energy source off (friction, dampers, back-EMF...): the conformance suite checks that
  /// every realisation conserves energy with them.
  std::vector<std::string> conservative;
  /// The model's own metrics (bench/core/model_metric.h) for an expanded parameter table, added
  /// to every run's summary.json (e.g. the quarter car's ride and road-holding figures); null =
  /// none.
  std::function<std::vector<ModelMetric>(const toml::table& params)> metrics;

  /// A model without bodies (e.g. lti) builds itself instead, for the engine "reference" only.
  std::function<std::unique_ptr<Model>(const toml::table& params, const ModelBuild& build)> make;
};

/// Every registered model, in table order.
std::vector<ModelEntry> ModelRegistry();
/// The entry called `name`; throws ConfigError listing the names that exist.
ModelEntry FindModel(const std::string& name);

/// The engines (realisations) `model` can be run on: every engine of the engine table and
/// "reference" for a multibody model (the reference only if it has one); "reference" alone
/// for a model without bodies.
std::vector<std::string> ModelEngines(const ModelEntry& model);

/// Builds `model` from an expanded parameter table for `build.engine`. Throws ConfigError
/// (an engine the model does not have lists the ones it has).
std::unique_ptr<Model> MakeModel(const ModelEntry& model, const toml::table& params,
                                 const ModelBuild& build);

/// The spec of `model` for an expanded parameter table, without building any engine; empty for
/// a model without bodies (lti).
std::optional<ModelSpec> ModelSpecOf(const ModelEntry& model, const toml::table& params);

/// Expand helper shared by entries: strict read + Validate + write back.
template <class P>
toml::table ExpandParams(const toml::table* params, const std::string& path,
                         const std::string& file) {
  P p;
  toml::table empty;
  TomlReader::ReadStruct(params ? *params : empty, path, file, &p);
  return TomlWriter::ToTable(p);
}

/// Expand helper of a model with parameter sets: reads `parameter_set` first (`sets[0]` if not
/// given; one of `sets`), starts from `from_set(set)`, then reads every key given strictly, so a
/// key beside the set overrides the set's value.
template <class P>
toml::table ExpandParamsFromSet(const toml::table* params, const std::string& path,
                                const std::string& file, const std::vector<std::string>& sets,
                                P (*from_set)(const std::string&)) {
  toml::table empty;
  const toml::table& table = params ? *params : empty;
  std::string set = sets.front();
  {
    TomlReader reader(&table, path, file, table.source());
    reader.VisitEnum("parameter_set", &set, sets, "parameter set");
  }
  P p = from_set(set);
  TomlReader::ReadStruct(table, path, file, &p);
  return TomlWriter::ToTable(p);
}

/// Reads an expanded table back into P.
template <class P>
P ParamsFromTable(const toml::table& params) {
  P p;
  TomlReader::ReadStruct(params, "model.params", "(effective scenario)", &p);
  return p;
}

}  // namespace lb
