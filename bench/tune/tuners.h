#pragma once
/// The tuner table: every tuner that `loopbench tune <name>` and a study's
/// `tune = "<name>"` can run, one line each in bench/tune/tuners.cc. An entry names the tuner,
/// lists the settings a study entry gives it (pid: `rule`; nctf: `experiment`), describes its
/// options (one Serialize: `--tune key=value`, a study's `options`, listings), and maps a
/// scenario and options to a tuned controller (type + params + tune.json). Adding a tunable
/// controller is a line here plus its tuner files; the study and the CLI look tuners up.

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "bench/scenario/scenario.h"
#include "bench/tune/tune_options.h"
#include "bench/tune/tuned_controller.h"

namespace lb {

/// A setting of a tuner besides its options: a key of a study's [[controllers]] entry.
struct TunerSetting {
  std::string key;       ///< e.g. "rule", "experiment".
  std::string doc;       ///< Meaning, for listings and for the message when it is missing.
  std::string fallback;  ///< Default value; "" = required.
  /// The value names the scenario the tuner experiments on (a file, relative to the study
  /// file), instead of the study's base scenario.
  bool scenario = false;
  /// Throws ConfigError for a value the tuner does not know (e.g. a rule); may be empty.
  std::function<void(const std::string&)> check;
};

/// One tuning as the study asks for it.
struct TuneRequest {
  /// What the tuner experiments on: the study's base, or the scenario its `scenario` setting
  /// names (loaded by the caller).
  const Scenario* scenario = nullptr;
  std::map<std::string, std::string> settings;  ///< Every setting of the entry (defaults in).
  std::vector<std::string> options;             ///< "key=value" assignments.
  std::function<void(const std::string&)> progress;  ///< One call per progress line; may be empty.
};

/// What one tuning produced.
struct TuneOutcome {
  TunedController tuned;        ///< type, period, latency, params, provenance.
  std::string summary;          ///< One line: the tuned numbers (terminal, table.md).
  nlohmann::ordered_json json;  ///< tune.json without the command's verification runs.
};

/// `loopbench tune <name> <scenario> [--<setting> v] [--tune key=value]... [--set a.b=v]...`.
struct TuneCommand {
  std::string scenario_path;
  std::vector<std::string> overrides;           ///< --set
  std::map<std::string, std::string> settings;  ///< e.g. rule (defaults filled in)
  std::vector<std::string> options;             ///< --tune
  std::string out_dir = "out";
};

struct TunerEntry {
  std::string name;     ///< `loopbench tune <name>`, a study's `tune = "<name>"`.
  std::string summary;  ///< One line for listings.
  std::vector<TunerSetting> settings;
  /// Every option (`tune.<key>`) with its default, unit, meaning and allowed range.
  std::function<std::vector<ParamRow>()> describe;
  /// Parses and checks "key=value" options; throws ConfigError naming tune.<key>.
  std::function<void(const std::vector<std::string>&)> check_options;
  /// Checks "key=value" options against the scenario the tuner will experiment on, before
  /// anything runs (pid: the loops `tune.loops` names exist); may be empty. Throws ConfigError.
  std::function<void(const std::vector<std::string>&, const Scenario&)> check_on_scenario;
  /// Tunes once (a study's tuning): progress lines, no files.
  std::function<TuneOutcome(const TuneRequest&)> tune;
  /// The CLI command: tunes, prints, writes OUT/<scenario>/tune_<name>/ (controller.toml,
  /// tune.json, the tuner's artefacts and verification runs); returns the exit code (0, or 1
  /// when a verification run diverges or fails); ConfigError propagates (exit 2).
  std::function<int(const TuneCommand&)> command;
};

/// Every tuner, in table order.
const std::vector<TunerEntry>& TunerRegistry();
/// The entry called `name`, or null.
const TunerEntry* FindTunerEntry(const std::string& name);
/// The entry called `name`; throws ConfigError listing the names that exist.
const TunerEntry& FindTuner(const std::string& name);
/// The names of TunerRegistry(), in table order.
std::vector<std::string> TunerNames();

/// `given` with every missing setting of `settings` at its default; throws ConfigError naming
/// `tuner` for a missing required one, a key the tuner does not have, or a value its check
/// rejects.
std::map<std::string, std::string> CompleteSettings(const std::string& tuner,
                                                    const std::vector<TunerSetting>& settings,
                                                    std::map<std::string, std::string> given);

/// An entry whose options struct is O: `tune(request, options)` and `command(cmd, options)`
/// get the options parsed by ParseTuneOptions<O> and the settings completed (a command's
/// `scenario` setting is its scenario argument).
template <class O>
TunerEntry MakeTunerEntry(std::string name, std::string summary,
                          std::vector<TunerSetting> settings,
                          std::function<TuneOutcome(const TuneRequest&, const O&)> tune,
                          std::function<int(const TuneCommand&, const O&)> command) {
  TunerEntry e;
  e.name = std::move(name);
  e.summary = std::move(summary);
  e.settings = std::move(settings);
  e.describe = [] { return DescribeTuneOptions<O>(); };
  e.check_options = [](const std::vector<std::string>& a) { ParseTuneOptions<O>(a); };
  e.tune = [tune, tuner = e.name, known = e.settings](const TuneRequest& request) {
    TuneRequest r = request;
    r.settings = CompleteSettings(tuner, known, request.settings);
    return tune(r, ParseTuneOptions<O>(request.options));
  };
  e.command = [command, tuner = e.name, known = e.settings](const TuneCommand& cmd) {
    const O options = ParseTuneOptions<O>(cmd.options);
    TuneCommand c = cmd;
    for (const TunerSetting& s : known) {
      if (s.scenario && !c.settings.count(s.key)) c.settings[s.key] = cmd.scenario_path;
    }
    c.settings = CompleteSettings(tuner, known, c.settings);
    return command(c, options);
  };
  return e;
}

}  // namespace lb
