// `loopbench list`: what the registries hold and which scenarios are shipped.

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "bench/app/commands.h"
#include "bench/core/error.h"
#include "bench/scenario/scenario.h"
#include "controllers/plugin/plugin_controller.h"
#include "controllers/registry.h"
#include "models/engines.h"
#include "models/registry.h"

namespace lb {

namespace fs = std::filesystem;

namespace {

/// Where the shipped scenarios are looked for, and why there.
struct ScenarioLookup {
  fs::path dir;
  std::string why;  ///< How `dir` was chosen, for the message when it holds no scenario.
};

/// The folder of the running executable (/proc/self/exe: links resolved), or empty.
fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

/// $LOOPBENCH_SCENARIOS if set and not empty; else, for the binary in its build folder only,
/// the source tree's bench/scenarios; else the install's data folder relative to the executable
/// (<bin>/LB_DATA_FROM_BIN/scenarios: P/bin/loopbench -> P/share/loopbench/scenarios), which
/// ShippedScenarios reports if it does not exist.
ScenarioLookup LookUpScenarioDir() {
  if (const char* env = std::getenv("LOOPBENCH_SCENARIOS"); env != nullptr && *env != '\0') {
    return {env, "named by LOOPBENCH_SCENARIOS"};
  }
  const fs::path exe_dir = ExecutableDir();
  std::error_code ec;
  if (!exe_dir.empty() && fs::equivalent(exe_dir, LB_BUILD_BIN_DIR, ec)) {
    return {LB_SOURCE_SCENARIO_DIR, "the source tree's, for the binary in its build folder"};
  }
  if (exe_dir.empty()) {
    return {fs::path(LB_DATA_FROM_BIN) / "scenarios",
            "the executable's own folder is unknown: /proc/self/exe does not read"};
  }
  return {(exe_dir / LB_DATA_FROM_BIN / "scenarios").lexically_normal(),
          fmt::format("the install's, {}/scenarios from the executable's folder {}; only the "
                      "binary in its build folder reads the source tree's bench/scenarios",
                      LB_DATA_FROM_BIN, exe_dir.string())};
}

}  // namespace

std::string ScenarioDir() { return LookUpScenarioDir().dir.string(); }

std::vector<fs::path> ShippedScenarios() {
  const ScenarioLookup where = LookUpScenarioDir();
  std::vector<fs::path> out;
  std::error_code ec;
  const bool exists = fs::is_directory(where.dir, ec);
  if (exists) {
    for (const auto& e : fs::directory_iterator(where.dir)) {
      if (e.path().extension() == ".toml") out.push_back(e.path());
    }
  }
  if (out.empty()) {
    throw ConfigError(fmt::format(
        "no shipped scenario: {} {} ({}); set LOOPBENCH_SCENARIOS to a folder of scenario "
        "files (an install has them in <prefix>/share/loopbench/scenarios)",
        where.dir.string(), exists ? "holds no *.toml file" : "does not exist", where.why));
  }
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

/// What `loopbench list` shows.
struct Listing {
  struct Model {
    std::string name, summary;
    std::vector<std::string> engines;
  };
  struct Engine {
    std::string name, summary;
  };
  struct Controller {
    std::string name, summary;
  };
  struct ScenarioFile {
    std::string name;         ///< The file name without .toml.
    std::string description;  ///< First line of its description, or why it does not load.
  };
  std::vector<Model> models;
  std::vector<Engine> engines;
  std::vector<Controller> controllers;
  std::string scenario_dir;
  std::vector<ScenarioFile> scenarios;
};

Listing CollectListing() {
  Listing l;
  for (const ModelEntry& m : ModelRegistry())
    l.models.push_back({m.name, m.summary, ModelEngines(m)});
  for (const EngineEntry& e : EngineRegistry()) l.engines.push_back({e.name, e.summary});
  l.engines.push_back({kReferenceEngine,
                       "the model's own analytic reference, written from its equations (RK4 "
                       "or an exact discretisation)"});
  for (const ControllerEntry& c : ControllerRegistry())
    l.controllers.push_back({c.name, c.summary});
  const ControllerEntry plugin = PluginControllerEntry();
  l.controllers.push_back({plugin.name, plugin.summary});
  l.scenario_dir = ScenarioDir();
  for (const fs::path& p : ShippedScenarios()) {
    std::string desc;
    try {
      desc = LoadScenario(p.string()).description;
    } catch (const std::exception& e) {
      desc = std::string("(does not load: ") + e.what() + ")";
    }
    l.scenarios.push_back({p.stem().string(), desc.substr(0, desc.find('\n'))});
  }
  return l;
}

void PrintListing(const Listing& l) {
  fmt::print("models:\n");
  for (const Listing::Model& m : l.models) {
    fmt::print("  {:<14} {}  [engines: {}]\n", m.name, m.summary, fmt::join(m.engines, ", "));
  }
  fmt::print("engines:\n");
  for (const Listing::Engine& e : l.engines) fmt::print("  {:<14} {}\n", e.name, e.summary);
  fmt::print("controllers:\n");
  for (const Listing::Controller& c : l.controllers) fmt::print("  {:<14} {}\n", c.name, c.summary);
  fmt::print("scenarios ({}):\n", l.scenario_dir);
  for (const Listing::ScenarioFile& s : l.scenarios) {
    fmt::print("  {:<28} {}\n", s.name, s.description);
  }
}

}  // namespace

int ListCommand() {
  PrintListing(CollectListing());
  return 0;
}

}  // namespace lb
