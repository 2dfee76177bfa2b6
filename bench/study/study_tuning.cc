// Obtaining a study's controllers (bench/study/study.h): a given [controller] file, or a tuner
// of the table (bench/tune/tuners.h) run once on the nominal base.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <fstream>
#include <sstream>

#include "bench/core/error.h"
#include "bench/study/study_steps.h"

namespace lb {
namespace {

/// The `--set` overrides of the model (model.*): they also apply to an experiment scenario, so
/// a variant of the plant (e.g. model.params.shaft_stiffness=0.634, the 40 Hz stage) is
/// identified as it is controlled.
std::vector<std::string> ModelOverrides(const std::vector<std::string>& overrides) {
  std::vector<std::string> out;
  for (const std::string& o : overrides) {
    if (o.rfind("model.", 0) == 0) out.push_back(o);
  }
  return out;
}

/// The tuner's `scenario` setting, if it has one.
const TunerSetting* ScenarioSetting(const TunerEntry& tuner) {
  for (const TunerSetting& s : tuner.settings) {
    if (s.scenario) return &s;
  }
  return nullptr;
}

}  // namespace

StudyTuned GivenController(const StudyController& c, const Scenario& base,
                           const std::string& where) {
  const std::string& path = c.controller;
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the controller file '{}'", where, path));
  std::stringstream text;
  text << in.rdbuf();
  toml::table root;
  try {
    root = toml::parse(std::string_view(text.str()), std::string_view(path));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  // Strict: the file holds a [controller] table and nothing else.
  const toml::node* ctrl = root.get("controller");
  if (!ctrl || !ctrl->is_table()) {
    throw ConfigError(
        fmt::format("{}: {}: expected a [controller] table (type, period, params), as "
                    "`loopbench tune` writes it",
                    where, path));
  }
  for (const auto& [k, node] : root) {
    if (k.str() != "controller") {
      throw ConfigError(
          fmt::format("{}: unknown key '{}'; a controller file holds only [controller]",
                      WhereIs(path, node.source()), std::string(k.str())));
    }
  }
  StudyTuned t;
  try {
    std::map<std::string, std::string> locations;
    t.tuned.controller = ReadControllerSection(ctrl->as_table(), root.source(), path, &locations);
    WithController(base, t.tuned.controller, path);  // it installs on the base
  } catch (const ConfigError& e) {
    throw ConfigError(
        fmt::format("{}: controller '{}' ({}): {}", where, c.label, c.controller, e.what()));
  }
  t.tuned.provenance = {"given: " + path};
  t.ok = true;
  // The tune column says "given"; the summary says what the file holds, as for tune = "scenario"
  // (study.cc).
  const double period = t.tuned.controller.period;  // s; 0 = every physics step
  t.summary = fmt::format("`{}` {} (from {})", t.tuned.controller.type,
                          period > 0 ? fmt::format("every {:g} s", period) : "every physics step",
                          c.controller);
  t.json = {{"tune", "given"}, {"file", c.controller}};
  return t;
}

StudyTuned TuneStudyController(const StudyController& c, const Scenario& base,
                               const std::vector<std::string>& overrides,
                               const std::function<void(const std::string&)>& say) {
  StudyTuned t;
  try {
    const TunerEntry& tuner = FindTuner(c.tune);
    const TunerSetting* on = ScenarioSetting(tuner);
    const Scenario experiment =
        on ? LoadScenario(c.settings.at(on->key), ModelOverrides(overrides)) : base;
    TuneRequest request;
    request.scenario = &experiment;
    request.settings = c.settings;
    request.options = c.options;
    request.progress = say;
    TuneOutcome outcome = tuner.tune(request);
    WithController(base, outcome.tuned.controller);  // the controller installs on the base
    t.ok = true;
    t.tuned = std::move(outcome.tuned);
    t.summary = std::move(outcome.summary);
    t.json = std::move(outcome.json);
    t.json["tune"] = c.tune;
    if (on) t.json[on->key] = c.settings.at(on->key);
    t.json["options"] = c.options;
  } catch (const ConfigError& e) {
    t = StudyTuned{};
    t.error = e.what();
    t.json = {{"tune", c.tune}, {"error", t.error}};
  }
  return t;
}

std::string HowObtained(const StudyController& c) {
  std::string how;
  if (c.tune == "given") {
    how = fmt::format("given: `{}`", c.controller);
  } else if (c.tune == "scenario") {
    // A `set` entry may replace the block or its parameters: then it is not the scenario's own.
    bool replaced = false;
    for (const std::string& o : c.set) replaced |= o.rfind("controller", 0) == 0;
    how = replaced ? "the case scenario's [controller] as its `set` entries make it"
                   : "the case scenario's own [controller]";
  } else {
    how = fmt::format("`tune {}`", c.tune);
    const TunerSetting* on = nullptr;
    for (const TunerSetting& s : FindTuner(c.tune).settings) {
      if (s.scenario) {
        on = &s;
      } else {
        how += fmt::format(", {} {}", s.key, c.settings.at(s.key));
      }
    }
    how += on ? fmt::format(" on `{}`", c.settings.at(on->key)) : std::string(", on the base");
  }
  if (!c.options.empty()) how += fmt::format(" ({})", fmt::join(c.options, ", "));
  if (!c.set.empty()) how += fmt::format("; set {}", fmt::join(c.set, ", "));
  if (!c.tune_set.empty()) how += fmt::format("; tuned with {}", fmt::join(c.tune_set, ", "));
  return how;
}

}  // namespace lb
