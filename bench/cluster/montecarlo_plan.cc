// The plan kind "montecarlo": a `loopbench study` with [montecarlo] as a plan (bench/cluster/
// cluster.h). The plan is the Monte Carlo plan itself (MonteCarloPlanJson: conditions, the
// controllers obtained once when the plan is written, as TOML text, and every item with its seed
// and draws), so no shard tunes again; an item's row is RunMonteCarloItem's cells and collect
// writes the outputs with WriteMonteCarloOutputs from the rows, as the local study does
// (bench/study/montecarlo.h).

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <utility>

#include "bench/cluster/cluster.h"
#include "bench/cluster/slurm.h"
#include "bench/core/error.h"
#include "bench/core/params.h"
#include "bench/core/version.h"
#include "bench/record/recorder.h"
#include "bench/run/evaluate.h"
#include "bench/run/staged_output.h"
#include "bench/study/montecarlo.h"
#include "bench/tune/tuned_controller.h"

namespace lb {

namespace fs = std::filesystem;

namespace {

/// An item's cells as one row text: a JSON array of strings.
std::string CellsText(const std::vector<std::string>& cells) {
  return nlohmann::json(cells).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::vector<std::string> CellsOf(const std::string& text, const std::string& where) {
  try {
    return nlohmann::json::parse(text).get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(
        fmt::format("{}: not a Monte Carlo row ({}): {}", where, e.what(), text.substr(0, 200)));
  }
}

/// The verdicts of a Monte Carlo study, as the local run (RunMonteCarloStudy) judges them: one
/// per controller obtained per condition, one per item run, a failure per item that could not
/// run and for failed plots.
Verdicts MonteCarloVerdicts(const MonteCarloPlan& plan, const MonteCarloOutputs& o) {
  Verdicts verdicts;
  for (size_t ci = 0; ci < plan.conditions.size(); ++ci) {
    for (size_t k = 0; k < plan.controllers.size(); ++k) {
      const MonteCarloTuned& t = plan.tuned[ci][k];
      verdicts.Judge(t.ok,
                     fmt::format("{}/tune/{}/{}", plan.study_name, plan.conditions[ci].id,
                                 plan.controllers[k]),
                     "could not be obtained (its samples not run): " + t.error);
    }
  }
  for (size_t i = 0; i < o.ran; ++i) verdicts.Pass();
  for (const auto& [where, what] : o.internal) verdicts.Internal(where, what);
  for (const auto& [where, what] : o.failures) verdicts.Fail(where, "could not run: " + what);
  verdicts.Judge(o.plot_error.empty(), plan.study_name + "/plots", "plots failed: " + o.plot_error);
  return verdicts;
}

class MonteCarloRunner : public ItemPlanRunner {
 public:
  MonteCarloRunner(MonteCarloPlan plan, std::string folder)
      : plan_(std::move(plan)), folder_(std::move(folder)) {}

  std::string RunItem(size_t item, std::string* line) override {
    const std::vector<std::string> cells = RunMonteCarloItem(plan_, item);
    if (line) {
      const MonteCarloItem& it = plan_.items[item];
      // Cells: condition, sample, the parameter columns, controller, status, ...
      const size_t status = 3 + plan_.columns.size();
      *line = fmt::format("{} sample {} {}: {}", plan_.conditions[it.condition].label, it.sample,
                          plan_.controllers[it.controller],
                          status < cells.size() ? cells[status] : std::string("?"));
    }
    return CellsText(cells);
  }

  int WriteOutputs(const std::vector<std::string>& rows) override {
    if (rows.size() != plan_.items.size()) {
      throw ConfigError(fmt::format("{}: {} rows for the plan's {} items", folder_, rows.size(),
                                    plan_.items.size()));
    }
    std::vector<std::vector<std::string>> cells;
    cells.reserve(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      cells.push_back(CellsOf(rows[i], fmt::format("{} (item {})", folder_, i)));
    }
    std::mutex print_mutex;
    const auto say = [&](const std::string& line) {
      std::lock_guard<std::mutex> lock(print_mutex);
      fmt::print("{}\n", line);
      std::fflush(stdout);
    };
    const MonteCarloOutputs o = WriteMonteCarloOutputs(plan_, cells, folder_, say);
    const Verdicts verdicts = MonteCarloVerdicts(plan_, o);
    fmt::print("\n{}\n", o.summary_md);
    fmt::print("wrote {}/samples.csv, stats.csv, plots/ and summary.md ({} items)\n", folder_,
               rows.size());
    fmt::print(
        "results: {} of {} samples unstable or diverged, {} not settled (results of the "
        "comparison, not failed verdicts)\n",
        o.unstable, rows.size(), o.not_settled);
    fmt::print("{}\n", verdicts.SummaryLine());
    return verdicts.exit_code();
  }

 private:
  MonteCarloPlan plan_;
  std::string folder_;
};

}  // namespace

std::unique_ptr<PlanRunner> OpenMonteCarloPlan(const Plan& plan) {
  nlohmann::json body;
  try {
    body = nlohmann::json::parse(plan.body.at("montecarlo").dump());
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: body: not a Monte Carlo plan's ({})", plan.path, e.what()));
  }
  MonteCarloPlan mc = MonteCarloPlanFromJson(body, plan.path);
  if (mc.items.size() != plan.item_count) {
    throw ConfigError(fmt::format("{}: items = {}, but the body lists {}", plan.path,
                                  plan.item_count, mc.items.size()));
  }
  return std::make_unique<MonteCarloRunner>(std::move(mc), plan.folder);
}

int MonteCarloClusterCommand(const Study& study, const StudyOptions& options,
                             const ClusterOptions& cluster) {
  const auto say = [&](const std::string& line) {
    if (options.quiet) return;
    fmt::print("{}\n", line);
    std::fflush(stdout);
  };
  std::vector<std::vector<StudyTuned>> tuned;
  // Loads and checks everything and obtains every controller here, once: the plan carries them.
  const MonteCarloPlan mc = BuildMonteCarloPlan(study, options, say, &tuned);
  if (mc.items.empty()) {
    throw ConfigError(
        fmt::format("{}: the Monte Carlo study has no item to plan", options.study_path));
  }
  Plan plan = StudyPlanHeader("montecarlo", study.name, options.study_path, options.overrides,
                              options.out_dir, cluster.slurm);
  plan.item_count = mc.items.size();
  plan.body = {{"study_shown", options.study_path},
               {"out_dir", options.out_dir},
               {"montecarlo", MonteCarloPlanJson(mc)}};
  {
    StagedOutput stage(plan.folder);
    const std::string dir = stage.dir().string();
    // tune/ and study.toml as the local study writes them (RunMonteCarloStudy).
    for (size_t ci = 0; ci < mc.conditions.size(); ++ci) {
      for (size_t k = 0; k < mc.controllers.size(); ++k) {
        const StudyTuned& t = tuned[ci][k];
        const std::string td =
            dir + "/tune/" + mc.conditions[ci].id + "/" + PathComponent(mc.controllers[k]);
        fs::create_directories(td);
        if (t.ok && study.controllers[k].tune != "scenario") WriteControllerFile(t.tuned, td);
        nlohmann::ordered_json j = JsonVersionFields();
        j["label"] = mc.controllers[k];
        j["condition"] = mc.conditions[ci].label;
        j["ok"] = t.ok;
        j.update(t.json);
        WriteFileAtomically(td + "/tune.json", j.dump(2) + "\n");
      }
    }
    WriteFileAtomically(dir + "/study.toml",
                        "# The effective study (defaults written out, paths resolved).\n" +
                            TomlToString(TomlWriter::ToTable(study)));
    WritePlanFiles(&plan, dir);
    stage.Commit();
  }
  return SubmitWrittenPlan(plan, cluster);
}

}  // namespace lb
