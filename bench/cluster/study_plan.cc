// The plan kind "study": a `loopbench study` (layout = "step") as a plan (bench/cluster/
// cluster.h). RunStudy itself plans, runs each shard and tabulates the collected rows, through
// its grid hook (bench/cluster/study_grid.h): the controllers are obtained once, when the plan
// is written, and carried in it (their [controller] TOML text), so no shard tunes again.

#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

#include "bench/cluster/cluster.h"
#include "bench/cluster/slurm.h"
#include "bench/cluster/study_grid.h"
#include "bench/core/error.h"
#include "bench/core/params.h"
#include "bench/core/version.h"
#include "bench/record/recorder.h"
#include "bench/study/study.h"

namespace lb {

namespace fs = std::filesystem;

namespace {

/// Sets the thread's study grid hook for one scope.
class HookScope {
 public:
  explicit HookScope(StudyGridHook* hook) { g_study_grid_hook = hook; }
  ~HookScope() { g_study_grid_hook = nullptr; }
  HookScope(const HookScope&) = delete;
  HookScope& operator=(const HookScope&) = delete;
};

std::string NumberText(double v) { return fmt::format("{}", v); }
double NumberOf(const nlohmann::ordered_json& j) {
  return std::strtod(j.get<std::string>().c_str(), nullptr);
}

/// The controller as TOML text: type, period, delay_steps and the effective params table.
std::string ControllerText(const ControllerSection& c) {
  toml::table t;
  t.insert("type", c.type);
  t.insert("period", c.period);
  t.insert("delay_steps", static_cast<int64_t>(c.delay_steps));
  t.insert("params", c.params);
  return TomlToString(t);
}

ControllerSection ControllerOf(const std::string& text, const std::string& where) {
  toml::table t;
  try {
    t = toml::parse(std::string_view(text), std::string_view(where));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}: a tuned controller is not TOML: {}", where, e.what()));
  }
  ControllerSection c;
  const auto type = t["type"].value<std::string>();
  const auto period = t["period"].value<double>();
  const auto delay = t["delay_steps"].value<int64_t>();
  const toml::table* params = t["params"].as_table();
  if (!type || !period || !delay || !params) {
    throw ConfigError(
        fmt::format("{}: a tuned controller lacks type, period, delay_steps or "
                    "params: {}",
                    where, text));
  }
  c.type = *type;
  c.period = *period;
  c.delay_steps = static_cast<int>(*delay);
  c.params = *params;
  return c;
}

nlohmann::ordered_json TunedJson(const StudyTuned& t) {
  return {{"ok", t.ok},
          {"error", t.error},
          {"summary", t.summary},
          {"json", t.json},
          {"controller", ControllerText(t.tuned.controller)},
          {"provenance", t.tuned.provenance}};
}

StudyTuned TunedOf(const nlohmann::ordered_json& j, const std::string& where) {
  StudyTuned t;
  t.ok = j.at("ok").get<bool>();
  t.error = j.at("error").get<std::string>();
  t.summary = j.at("summary").get<std::string>();
  t.json = j.at("json");
  t.tuned.controller = ControllerOf(j.at("controller").get<std::string>(), where);
  t.tuned.provenance = j.at("provenance").get<std::vector<std::string>>();
  return t;
}

/// A run's row: what the tables, study.json and the verdicts take from it (its record is read
/// back from its signals.csv).
std::string StudyRunRow(const StudyRun& r) {
  const StudyMetrics& m = r.metrics;
  const nlohmann::ordered_json row = {{"error", r.error},
                                      {"internal", r.internal},
                                      {"diverged", r.result.diverged},
                                      {"diverged_at", NumberText(r.result.diverged_at)},
                                      {"diverged_channel", r.result.diverged_channel},
                                      {"status", m.status},
                                      {"classification", m.classification},
                                      {"overshoot", NumberText(m.overshoot)},
                                      {"settling_time", NumberText(m.settling_time)},
                                      {"e_ss", NumberText(m.e_ss)},
                                      {"iae", NumberText(m.iae)},
                                      {"peak_to_peak", NumberText(m.peak_to_peak)},
                                      {"swing", NumberText(m.swing)},
                                      {"band", NumberText(m.band)},
                                      {"resolution", NumberText(m.resolution)}};
  return row.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void ApplyStudyRunRow(const std::string& text, StudyRun* r) {
  try {
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
    r->error = j.at("error").get<std::string>();
    r->internal = j.at("internal").get<bool>();
    r->result.diverged = j.at("diverged").get<bool>();
    r->result.diverged_at = NumberOf(j.at("diverged_at"));
    r->result.diverged_channel = j.at("diverged_channel").get<std::string>();
    StudyMetrics& m = r->metrics;
    m.status = j.at("status").get<std::string>();
    m.classification = j.at("classification").get<std::string>();
    m.overshoot = NumberOf(j.at("overshoot"));
    m.settling_time = NumberOf(j.at("settling_time"));
    m.e_ss = NumberOf(j.at("e_ss"));
    m.iae = NumberOf(j.at("iae"));
    m.peak_to_peak = NumberOf(j.at("peak_to_peak"));
    m.swing = NumberOf(j.at("swing"));
    m.band = NumberOf(j.at("band"));
    m.resolution = NumberOf(j.at("resolution"));
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("not a study row ({}): {}", e.what(), text.substr(0, 200)));
  }
}

class StudyRunner : public PlanRunner {
 public:
  StudyRunner(Plan plan, StudyOptions options, std::vector<StudyTuned> tuned)
      : plan_(std::move(plan)), options_(std::move(options)), tuned_(std::move(tuned)) {}

  std::vector<std::string> RunItems(size_t first, size_t last, int jobs, bool quiet) override {
    StudyGridHook hook;
    hook.mode = StudyGridHook::Mode::kShard;
    hook.tuned = tuned_;
    hook.first = first;
    hook.last = last;
    hook.folder = plan_.folder;
    std::vector<std::string> rows;
    hook.ran = [&](const std::vector<StudyRun>& runs) {
      CheckCount(runs.size());
      for (size_t i = first; i < last; ++i) rows.push_back(StudyRunRow(runs[i]));
    };
    StudyOptions o = options_;
    o.jobs = jobs;
    o.quiet = quiet;
    HookScope scope(&hook);
    RunStudy(o);
    if (rows.size() != last - first) {
      throw ConfigError(fmt::format("{}: the study ran {} of items {} to {}", plan_.path,
                                    rows.size(), first, last - 1));
    }
    return rows;
  }

  int WriteOutputs(const std::vector<std::string>& rows) override {
    StudyGridHook hook;
    hook.mode = StudyGridHook::Mode::kCollect;
    hook.tuned = tuned_;
    hook.collect = [&](std::vector<StudyRun>* runs, const std::string& stage_dir) {
      CheckCount(runs->size());
      for (size_t i = 0; i < runs->size(); ++i) {
        StudyRun& r = (*runs)[i];
        ApplyStudyRunRow(rows.at(i), &r);
        if (r.error.empty()) {
          r.result.recording = ReadCsv(plan_.folder + "/" + r.folder + "/signals.csv");
        }
      }
      // The plan folder's files into the stage that replaces it (hard links: the originals
      // stay until the stage is committed).
      for (const char* name :
           {"runs", "shards", "logs", "plan.json", "job.sbatch", "slurm_jobs.txt"}) {
        const fs::path from = fs::path(plan_.folder) / name;
        if (!fs::exists(from)) continue;
        fs::copy(from, fs::path(stage_dir) / name,
                 fs::copy_options::recursive | fs::copy_options::create_hard_links);
      }
    };
    HookScope scope(&hook);
    return RunStudy(options_).exit_code;
  }

 private:
  void CheckCount(size_t runs) const {
    if (runs != plan_.item_count) {
      throw ConfigError(fmt::format("{}: the study now has {} runs, the plan {}", plan_.path, runs,
                                    plan_.item_count));
    }
  }
  Plan plan_;
  StudyOptions options_;
  std::vector<StudyTuned> tuned_;
};

}  // namespace

int MonteCarloClusterCommand(const Study& study, const StudyOptions& options,
                             const ClusterOptions& cluster);  // montecarlo_plan.cc

std::unique_ptr<PlanRunner> OpenStudyPlan(const Plan& plan) {
  StudyOptions o;
  o.overrides = plan.overrides;
  std::vector<StudyTuned> tuned;
  try {
    const nlohmann::ordered_json& b = plan.body;
    o.study_path = b.at("study_shown").get<std::string>();
    o.out_dir = b.at("out_dir").get<std::string>();
    for (const auto& t : b.at("tuned")) tuned.push_back(TunedOf(t, plan.path));
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: body: not a study plan's ({})", plan.path, e.what()));
  }
  return std::make_unique<StudyRunner>(plan, std::move(o), std::move(tuned));
}

int StudyClusterCommand(const StudyOptions& options, const ClusterOptions& cluster) {
  CheckSlurmSettings(cluster.slurm);
  if (cluster.submit) RequireSbatch();
  const Study loaded = LoadStudy(options.study_path);
  if (loaded.montecarlo.samples > 0) return MonteCarloClusterCommand(loaded, options, cluster);
  if (loaded.layout != "step") {
    throw ConfigError(
        fmt::format("{}: layout = \"{}\": --backend slurm runs studies of "
                    "layout = \"step\" (so far); use --backend local",
                    loaded.Where("layout"), loaded.layout));
  }
  Plan plan;
  StudyGridHook hook;
  hook.mode = StudyGridHook::Mode::kPlan;
  hook.write_plan = [&](const Study& study, const std::vector<StudyTuned>& tuned,
                        const std::vector<StudyRun>& runs, const std::string& stage_dir) {
    if (runs.empty()) {
      throw ConfigError(
          fmt::format("{}: no controller could be obtained, so the study has no "
                      "run to plan; run it with --backend local to see why",
                      options.study_path));
    }
    plan = StudyPlanHeader("study", study.name, options.study_path, options.overrides,
                           options.out_dir, cluster.slurm);
    plan.item_count = runs.size();
    nlohmann::ordered_json tuned_json = nlohmann::ordered_json::array();
    for (const StudyTuned& t : tuned) tuned_json.push_back(TunedJson(t));
    nlohmann::ordered_json items = nlohmann::ordered_json::array();
    for (const StudyRun& r : runs) items.push_back({{"folder", r.folder}});
    plan.body = {{"study_shown", options.study_path},
                 {"out_dir", options.out_dir},
                 {"tuned", std::move(tuned_json)},
                 {"items", std::move(items)}};
    WritePlanFiles(&plan, stage_dir);
  };
  {
    HookScope scope(&hook);
    RunStudy(options);
  }
  if (plan.path.empty()) {
    throw std::logic_error(options.study_path +
                           ": RunStudy wrote no plan (a study kind it dispatches elsewhere, "
                           "e.g. Monte Carlo, plugs in as a plan kind of its own)");
  }
  return SubmitWrittenPlan(plan, cluster);
}

}  // namespace lb
