// `loopbench bless` and `loopbench check`: golden trajectories (README "Regression"). bless runs
// a scenario and stores its trajectory per engine as the reference; check runs it again (or reads
// a finished run folder) and compares every stored channel with the csv-compare tube, or with
// --against the mapped channels with an external CSV (bench/run/external_reference.h).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <utility>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/app/commands.h"
#include "bench/core/error.h"
#include "bench/record/recorder.h"
#include "bench/run/evaluate.h"
#include "bench/run/exit_codes.h"
#include "bench/run/external_reference.h"
#include "bench/run/golden.h"
#include "bench/run/runner.h"
#include "bench/run/staged_output.h"

namespace lb {
namespace {

namespace fs = std::filesystem;

std::string ReferencesOf(const std::string& given) {
  return given.empty() ? DefaultReferenceDir(ScenarioDir()) : given;
}

/// The scenario with rendering off: a reference and a check need the trajectory only.
Scenario LoadForTrajectory(const std::string& path, std::vector<std::string> overrides) {
  overrides.push_back("render.enabled=false");
  return LoadScenario(path, overrides);
}

std::string Describe(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "-"; }

/// What `check` checks: a scenario file, or a finished run folder's recording.
struct CheckTarget {
  bool is_run_folder = false;
  std::string toml_path;
  Recording folder_recording;  ///< signals.csv, with summary.json's units when it has them.
  bool has_summary = false;    ///< The run folder has a summary.json.
  std::string summary_status;  ///< summary.json "status" (ok | failed_checks | diverged).
  double diverged_at = 0;      ///< s, summary.json "diverged_at" of a diverged run.
};

/// Reads a run folder's summary.json (as `loopbench run` writes it) into `t`: the status
/// (whether the run diverged, and when) and each channel's unit. Throws ConfigError naming the
/// file and key when it is there but not what `loopbench run` writes.
void ReadFolderSummary(const std::string& folder, CheckTarget* t) {
  const std::string path = folder + "/summary.json";
  if (!fs::exists(path)) return;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    throw ConfigError(path + ": not valid JSON; expected the summary.json `loopbench run` "
                             "writes (re-run the scenario, or remove the file to check the "
                             "recording alone)");
  }
  if (!j.contains("status") || !j["status"].is_string()) {
    throw ConfigError(path + ": no string \"status\" (expected ok, failed_checks or diverged, "
                             "as `loopbench run` writes it)");
  }
  t->has_summary = true;
  t->summary_status = j["status"].get<std::string>();
  if (t->summary_status != "ok" && t->summary_status != "failed_checks" &&
      t->summary_status != "diverged") {
    throw ConfigError(fmt::format("{}: \"status\": \"{}\" is not one `loopbench run` writes "
                                  "(allowed: ok, failed_checks, diverged)",
                                  path, t->summary_status));
  }
  if (t->summary_status == "diverged") {
    if (!j.contains("diverged_at") || !j["diverged_at"].is_number()) {
      throw ConfigError(path + ": status \"diverged\" without a number \"diverged_at\" (s)");
    }
    t->diverged_at = j["diverged_at"].get<double>();
  }
  if (j.contains("units") && j["units"].is_object()) {
    for (Channel& c : t->folder_recording.channels) {
      const auto it = j["units"].find(c.name);
      if (it != j["units"].end() && it->is_string()) c.unit = it->get<std::string>();
    }
  }
}

CheckTarget ReadTarget(const GoldenArgs& args) {
  CheckTarget t;
  t.is_run_folder = fs::is_directory(args.target);
  t.toml_path = args.target;
  if (t.is_run_folder) {
    t.toml_path = args.target + "/scenario.toml";
    const std::string csv_path = args.target + "/signals.csv";
    if (!fs::exists(t.toml_path) || !fs::exists(csv_path)) {
      throw ConfigError(args.target +
                        ": not a run folder (needs scenario.toml and signals.csv, as "
                        "`loopbench run` writes them) nor a scenario file");
    }
    if (!args.engine.empty()) {
      throw ConfigError(args.target + ": --engine applies to a scenario file; a run folder "
                                      "is checked on the engine it ran on");
    }
    if (!args.overrides.empty()) {
      throw ConfigError(fmt::format(
          "{}: --set {} applies to a scenario file; a run folder is checked as it ran (its "
          "recording cannot change). Check the scenario file with the override instead, e.g. "
          "`loopbench check <scenario>.toml --set {}`",
          args.target, fmt::join(args.overrides, " "), args.overrides.front()));
    }
    t.folder_recording = ReadCsv(csv_path);
    ReadFolderSummary(args.target, &t);
  }
  return t;
}

/// Whether a run folder's run diverged: its summary.json says so; without one (a folder not
/// written by `loopbench run`, or edited), the only early end `loopbench run` has is a
/// divergence, so a recording that ends more than one row before the folder's own scenario
/// duration is taken as diverged there, and one that reaches it as not diverged.
void FolderDivergence(const CheckTarget& t, const Scenario& s, RunResult* run) {
  if (t.has_summary) {
    run->diverged = t.summary_status == "diverged";
    run->diverged_at = t.diverged_at;
    return;
  }
  const Recording& rec = run->recording;
  const std::size_t n = rec.rows();
  const double last_spacing = n >= 2 ? rec.time[n - 1] - rec.time[n - 2] : 0;
  run->diverged = n > 0 && rec.time.back() + last_spacing <
                               s.duration - 1e-9 * std::max(1.0, s.duration);
  run->diverged_at = rec.time.empty() ? 0 : rec.time.back();
}

/// Says what a run folder without summary.json means for the check.
void NoteMissingSummary(const CheckTarget& t, const RunResult& run) {
  if (!t.is_run_folder || t.has_summary) return;
  fmt::print("  note: no summary.json in the run folder: channel units unknown; {}\n",
             run.diverged ? fmt::format("the recording ends at t = {:g} s, before the "
                                        "scenario's duration, so the run is taken as diverged",
                                        run.diverged_at)
                          : std::string("the recording reaches the scenario's duration, so the "
                                        "run is taken as not diverged"));
}

/// Refuses an --out whose <scenario> folder (which check replaces) holds the run folder.
void RefuseOutAroundFolder(const GoldenArgs& args, const std::string& scenario) {
  const fs::path target = fs::weakly_canonical(fs::path(args.out_dir) / scenario);
  const fs::path folder = fs::weakly_canonical(args.target);
  const fs::path rel = folder.lexically_relative(target);
  if (!rel.empty() && rel.native().rfind("..", 0) != 0) {
    throw ConfigError(fmt::format("{}: the run folder lies inside the output folder {} that "
                                  "check replaces; give another --out",
                                  args.target, target.string()));
  }
}

/// The tube size: --tolerance for every channel, else the scenario's [report]
/// regression_tolerance and its regression_channel_tolerance exceptions.
RegressionTolerance ToleranceOf(const GoldenArgs& args, const Scenario& s) {
  if (!args.tolerance_given) {
    return {s.report.regression_tolerance, s.report.regression_channel_tolerance};
  }
  if (!(args.tolerance > 0 && std::isfinite(args.tolerance))) {
    throw ConfigError(fmt::format("--tolerance {}: expected a finite relative tube size > 0 "
                                  "(e.g. 0.002 same build, 0.05 against a hardware log)",
                                  args.tolerance));
  }
  return {args.tolerance, {}};
}

/// Prints one engine's outcome and judges it.
void Judge(const EngineRegression& r, const std::string& scenario,
           const RegressionTolerance& tolerance, Verdicts* verdicts) {
  int outside = 0;
  std::vector<std::string> failed;
  for (const ChannelRegression& c : r.channels) {
    if (c.passed) continue;
    ++outside;
    failed.push_back(fmt::format("{} at t = {} s by {:.3g} {}", c.channel, Describe(c.at_time),
                                 c.max_excursion, c.unit));
  }
  fmt::print("  {}: {} ({}/{} channels in the {} tube)\n", r.engine, r.passed ? "pass" : "FAIL",
             r.channels.size() - outside, r.channels.size(), tolerance.Describe());
  for (const std::string& w : r.warnings) fmt::print("    warning: {}\n", w);
  for (const std::string& f : failed) fmt::print("    outside: {}\n", f);
  std::string why = fmt::format("{} of {} channels outside the {} tube: {}", outside,
                                r.channels.size(), tolerance.Describe(), fmt::join(failed, "; "));
  if (r.diverged) why = fmt::format("the run diverged at t = {:g} s; ", r.diverged_at) + why;
  verdicts->Judge(r.passed, fmt::format("{}/regression {}", scenario, r.engine), why);
}

/// `check --against FILE`: the mapped channels compared with an external CSV.
int CheckAgainst(const GoldenArgs& args) {
  if (!args.references_dir.empty()) {
    throw ConfigError(fmt::format("--references {} and --against {}: give one (stored "
                                  "references, or an external CSV)",
                                  args.references_dir, args.against));
  }
  ExternalOptions options;
  options.file = args.against;
  options.maps = args.maps;
  options.time_column = args.time_column;
  options.time_offset = args.time_offset;
  options.allow_partial = args.allow_partial;
  // The file and the map first: a bad one is an input error before anything runs.
  const ExternalReference ext = ReadExternalReference(options);
  CheckTarget target = ReadTarget(args);
  const Scenario s = LoadForTrajectory(target.toml_path, args.overrides);
  const RegressionTolerance tolerance = ToleranceOf(args, s);
  const std::vector<std::string> engines =
      target.is_run_folder ? std::vector<std::string>{s.physics.engine}
                           : EnginesFor(s, args.engine);
  if (target.is_run_folder) RefuseOutAroundFolder(args, s.name);
  StagedOutput stage(args.out_dir + "/" + s.name);
  const std::string out = stage.dir().string();
  fmt::print("{}: {} against the external reference {}\n", s.name,
             target.is_run_folder ? args.target : s.source_file, args.against);
  std::vector<std::unique_ptr<RunResult>> runs;
  std::vector<std::unique_ptr<ExternalComparison>> comparisons;
  std::vector<EngineRegression> results;
  Verdicts verdicts;
  for (const std::string& e : engines) {
    auto run = std::make_unique<RunResult>();
    if (target.is_run_folder) {
      run->engine = e;
      run->recording = std::move(target.folder_recording);
      FolderDivergence(target, s, run.get());
      NoteMissingSummary(target, *run);
    } else {
      *run = RunScenario(s, e);
      WriteRunFolder(s, Evaluate(s, *run), out + "/" + e);
    }
    // One tube for every mapped channel: the per-channel exceptions describe the stored
    // references' channels, not an external file's.
    auto cmp =
        std::make_unique<ExternalComparison>(CompareWithExternal(ext, *run, tolerance.overall));
    Judge(cmp->regression, s.name, RegressionTolerance{tolerance.overall, {}}, &verdicts);
    results.push_back(cmp->regression);
    comparisons.push_back(std::move(cmp));
    runs.push_back(std::move(run));
  }
  std::vector<const RunResult*> run_ptrs;
  std::vector<const StoredReference*> ref_ptrs;
  for (const auto& r : runs) run_ptrs.push_back(r.get());
  for (const auto& c : comparisons) ref_ptrs.push_back(&c->reference);
  const std::vector<std::string> plots = WriteRegression(results, run_ptrs, ref_ptrs, s.name, out);
  if (!plots.empty()) fmt::print("  {} plot files of failing channels\n", plots.size());
  stage.Commit();
  fmt::print("  -> {}/regression.md\n", stage.target().string());
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace

int BlessCommand(const GoldenArgs& args) {
  const Scenario s = LoadForTrajectory(args.target, args.overrides);
  const std::string dir = ReferencesOf(args.references_dir);
  const std::vector<std::string> engines = EnginesFor(s, args.engine);
  fmt::print("{}: {} into {}/{}/\n", s.name, s.source_file, dir, s.name);
  if (!args.overrides.empty()) {
    fmt::print("  overrides: --set {} (blessed into the reference: a plain `check` of the "
               "file no longer matches its hash)\n",
               fmt::join(args.overrides, " --set "));
  }
  // Every engine runs and is prepared first: a later engine that diverges (exit 2) leaves
  // every earlier reference as it was.
  std::vector<PreparedReference> prepared;
  for (const std::string& e : engines) {
    const RunResult run = RunScenario(s, e);
    prepared.push_back(PrepareReference(dir, s, run));
  }
  for (PreparedReference& p : prepared) CommitReference(&p);
  for (const PreparedReference& p : prepared) {
    const std::vector<ChannelChange>& changes = p.changes;
    std::map<std::string, int> counts;
    for (const ChannelChange& c : changes) ++counts[c.status];
    std::vector<std::string> parts;
    if (!p.previous_error.empty()) {
      parts.push_back("previous reference unreadable: " + p.previous_error);
    } else {
      for (const auto& [status, n] : counts) parts.push_back(fmt::format("{} {}", n, status));
    }
    fmt::print("  {}: blessed {} ({} channels: {})\n", p.info.engine, p.csv_path,
               changes.size(), fmt::join(parts, ", "));
    if (!p.previous_scenario_hash.empty() && p.previous_scenario_hash != p.info.scenario_hash) {
      fmt::print("    scenario hash {} differs from the previous bless's {} (of {}): the "
                 "effective scenario changed\n",
                 p.info.scenario_hash, p.previous_scenario_hash, p.previous_date);
    }
    for (const ChannelChange& c : changes) {
      if (c.status == "changed") {
        fmt::print("    {:<32} changed: max |diff| {:.4g}{} at t = {} s\n", c.channel,
                   c.max_abs_difference, c.unit.empty() ? "" : " " + c.unit,
                   Describe(c.at_time));
      } else if (c.status != "unchanged" && p.previous_error.empty()) {
        fmt::print("    {:<32} {}\n", c.channel, c.status);
      }
    }
  }
  fmt::print("verdicts: {} engine(s) blessed\n", engines.size());
  return kExitOk;
}

int CheckCommand(const GoldenArgs& args) {
  if (!args.against.empty()) return CheckAgainst(args);
  for (const auto& [given, name] : {std::pair{!args.maps.empty(), "--map"},
                                    std::pair{!args.time_column.empty(), "--time-column"},
                                    std::pair{args.time_offset_given, "--time-offset"},
                                    std::pair{args.allow_partial, "--allow-partial"}}) {
    if (given) {
      throw ConfigError(fmt::format("{}: applies with --against FILE.csv only (an external "
                                    "reference); the stored references need no map",
                                    name));
    }
  }
  const std::string dir = ReferencesOf(args.references_dir);
  CheckTarget check_target = ReadTarget(args);
  const bool is_run_folder = check_target.is_run_folder;
  const std::string& toml_path = check_target.toml_path;
  Recording& folder_recording = check_target.folder_recording;
  const Scenario s = LoadForTrajectory(toml_path, args.overrides);
  std::vector<std::string> engines;
  if (is_run_folder) {
    engines = {s.physics.engine};
  } else if (args.engine.empty()) {
    engines = StoredEngines(dir, s.name);
    if (engines.empty()) {
      throw ConfigError(fmt::format("{}/{}/: no stored reference of scenario '{}' (run "
                                    "`loopbench bless {}` first)",
                                    dir, s.name, s.name, args.target));
    }
  } else {
    engines = EnginesFor(s, args.engine);
  }
  // Read every reference first: a bad one is an input error before anything runs.
  std::vector<std::unique_ptr<StoredReference>> refs;
  for (const std::string& e : engines) {
    refs.push_back(std::make_unique<StoredReference>(ReadReference(dir, s.name, e)));
  }
  const RegressionTolerance tolerance = ToleranceOf(args, s);
  if (is_run_folder) RefuseOutAroundFolder(args, s.name);
  StagedOutput stage(args.out_dir + "/" + s.name);
  const std::string out = stage.dir().string();
  fmt::print("{}: {} against {}/{}/\n", s.name, is_run_folder ? args.target : s.source_file, dir,
             s.name);
  std::vector<std::unique_ptr<RunResult>> runs;
  std::vector<EngineRegression> results;
  Verdicts verdicts;
  for (std::size_t i = 0; i < engines.size(); ++i) {
    auto run = std::make_unique<RunResult>();
    if (is_run_folder) {
      run->engine = engines[i];
      run->recording = std::move(folder_recording);
      FolderDivergence(check_target, s, run.get());
      NoteMissingSummary(check_target, *run);
    } else {
      *run = RunScenario(s, engines[i]);
      const Summary summary = Evaluate(s, *run);
      WriteRunFolder(s, summary, out + "/" + engines[i]);
    }
    EngineRegression r =
        CompareWithStored(*refs[i], *run, ScenarioHash(s, engines[i]), tolerance);
    Judge(r, s.name, tolerance, &verdicts);
    results.push_back(std::move(r));
    runs.push_back(std::move(run));
  }
  std::vector<const RunResult*> run_ptrs;
  std::vector<const StoredReference*> ref_ptrs;
  for (const auto& r : runs) run_ptrs.push_back(r.get());
  for (const auto& r : refs) ref_ptrs.push_back(r.get());
  const std::vector<std::string> plots =
      WriteRegression(results, run_ptrs, ref_ptrs, s.name, out);
  if (!plots.empty()) fmt::print("  {} plot files of failing channels\n", plots.size());
  stage.Commit();
  fmt::print("  -> {}/regression.md\n", stage.target().string());
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace lb
