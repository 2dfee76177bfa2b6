#pragma once
/// Running a plan (bench/cluster/plan.h) in shards and merging them: the plan kinds (sweep,
/// study, montecarlo), `loopbench shard` and `loopbench collect`.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bench/cluster/plan.h"
#include "bench/run/exit_codes.h"
#include "bench/run/sweep.h"
#include "bench/study/study.h"

namespace lb {

/// A plan opened to run: its kind's items and outputs. Both a local run and the shards of a
/// cluster run go through the same functions, so that collect writes the bytes a local run
/// writes.
class PlanRunner {
 public:
  virtual ~PlanRunner() = default;
  /// Runs the items [first, last) on `jobs` threads (0 = AvailableCores()), their run folders
  /// under the plan's folder, and returns their rows in item order: any text WriteOutputs
  /// reads back. An item's error is kept in its row, not thrown.
  virtual std::vector<std::string> RunItems(size_t first, size_t last, int jobs, bool quiet) = 0;
  /// Writes the kind's outputs into the plan's folder from every item's row, in item order,
  /// prints the verdicts line and returns the exit code.
  virtual int WriteOutputs(const std::vector<std::string>& rows) = 0;
};

/// A PlanRunner of independent items (a sweep point, a Monte Carlo sample): RunItems runs
/// RunItem for each, in parallel, with a progress line each.
class ItemPlanRunner : public PlanRunner {
 public:
  /// Runs item `item` (its run folder under the plan's folder) and returns its row; `line`
  /// (if not null) receives its progress line. Called from several threads at once.
  virtual std::string RunItem(size_t item, std::string* line) = 0;
  std::vector<std::string> RunItems(size_t first, size_t last, int jobs, bool quiet) override;
};

/// One kind of plan: its name (Plan::kind) and how a plan of it is opened from its body.
struct PlanKind {
  std::string name;
  std::function<std::unique_ptr<PlanRunner>(const Plan&)> open;
};

/// The plan kinds: sweep (bench/cluster/sweep_plan.cc), ... Throws ConfigError naming the plan
/// and the kinds there are for another name.
const PlanKind& FindPlanKind(const Plan& plan);

/// The options of `--backend slurm`.
struct ClusterOptions {
  SlurmSettings slurm;
  bool submit = true;  ///< false (--no-submit): write the plan and the script only.
};

/// The sweep of `options` as a plan of kind "sweep" (every point loaded first, as RunSweep):
/// folder OUT/<scenario>/sweep (absolute), its items the grid's points x engines.
Plan SweepClusterPlan(const SweepOptions& options, const SlurmSettings& slurm);

/// Writes `plan` into a fresh plan.folder (plan.json, the job script, shards/ and logs/; the
/// folder built beside and swapped in whole, as every output folder) and, unless
/// !options.submit, submits its job array (sbatch). Prints what it wrote, the job id and the
/// `loopbench collect` command to run when the job has ended. Throws ConfigError (exit 2) when
/// sbatch is not on PATH (checked first, before anything is written) or fails.
int SubmitPlanCommand(Plan plan, const ClusterOptions& options);

/// The absolute path of the running loopbench (/proc/self/exe): what the array tasks run.
std::string SelfExecutable();

/// A study plan's header (a `kind` plan of a study file): version, kind, name, the study file
/// (absolute) and its hash, the overrides, the folder OUT/<study name>, this binary, the
/// working directory and the Slurm settings; item_count and body are the caller's.
Plan StudyPlanHeader(const std::string& kind, const std::string& study_name,
                     const std::string& study_path, const std::vector<std::string>& overrides,
                     const std::string& out_dir, const SlurmSettings& slurm);

/// ConfigError for --tasks-per-job or --cpus-per-task < 1, or a --partition or --time-limit
/// holding spaces or quotes.
void CheckSlurmSettings(const SlurmSettings& slurm);

/// Writes the plan's files into `dir` (its folder, or the stage that will be its folder):
/// plan.json (sets plan->path to plan.folder/plan.json and plan->text_hash), job.sbatch,
/// shards/ and logs/.
void WritePlanFiles(Plan* plan, const std::string& dir);

/// Prints what the written plan holds and, unless !options.submit, submits its job array and
/// prints the job id and the collect command. 0 once done.
int SubmitWrittenPlan(const Plan& plan, const ClusterOptions& options);

/// `loopbench study <study.toml> --backend slurm`: RunStudy obtains every controller once (on
/// this machine), then writes the plan instead of running the grid (the tuned controllers'
/// [controller] TOML text in it, so no shard tunes again) and submits it. Layout "step" only:
/// ConfigError (exit 2) for another layout. A study with [montecarlo] becomes a plan of kind
/// "montecarlo" instead (bench/cluster/montecarlo_plan.cc): the Monte Carlo plan (conditions,
/// the controllers obtained once per condition, every item with its seed and draws) in the
/// body, tune/ and study.toml written with the plan.
int StudyClusterCommand(const StudyOptions& options, const ClusterOptions& cluster);

/// `loopbench shard <plan> --index N`: runs shard N's items (on `jobs` threads, 0 =
/// AvailableCores(): SLURM_CPUS_PER_TASK in a job) into the plan's folder and writes their rows
/// to shards/<N>.rows whole or not at all. 0 once written (the items' verdicts are collect's);
/// 2 for a plan ReadPlan refuses or N out of range (the message names the range).
int ShardCommand(const std::string& plan_path, long long index, int jobs, bool quiet);

/// `loopbench collect <folder>`: 1 with the missing shards' indices and the --resume hint if
/// any shard file is missing; else merges every shard's rows into the outputs a local run
/// writes (sweep.csv, sweep.md, sweep.json; study: table.csv, ...), byte-identical, and returns
/// their verdicts' exit code. With `resume`, the missing shards (if any) are submitted again
/// instead (sbatch --array=<their indices>), 0 once submitted.
int CollectCommand(const std::string& folder, bool resume);

}  // namespace lb
