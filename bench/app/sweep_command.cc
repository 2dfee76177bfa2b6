// `loopbench sweep`: a grid of scenario variants, run in parallel (bench/run/sweep.h).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <string>
#include <vector>

#include "bench/app/commands.h"
#include "bench/cluster/cluster.h"
#include "bench/cluster/slurm.h"
#include "bench/core/error.h"
#include "bench/run/sweep.h"

namespace lb {
namespace {

/// The grid: the --vary axes, or the scenario's [sweep] vary list without them. Throws
/// ConfigError when both are empty.
SweepOptions SweepOptionsOf(const SweepArgs& args) {
  SweepOptions o;
  o.scenario_path = args.scenario_path;
  o.overrides = args.overrides;
  const Scenario base = LoadScenario(args.scenario_path, args.overrides);
  const std::vector<std::string>& varies = args.varies.empty() ? base.sweep.vary : args.varies;
  if (varies.empty()) {
    throw ConfigError(args.scenario_path +
                      ": nothing to sweep: give --vary key=v1,v2,... or a [sweep] vary list "
                      "in the scenario");
  }
  for (const std::string& v : varies) o.axes.push_back(ParseVary(v));
  if (!args.engine.empty()) o.engines = EnginesFor(base, args.engine);
  o.out_dir = args.out_dir;
  o.jobs = args.jobs;
  return o;
}

}  // namespace

void CheckBackendArgs(const BackendArgs& args, int jobs) {
  if (args.backend != "local" && args.backend != "slurm") {
    throw ConfigError(
        fmt::format("--backend '{}': expected local (this machine, the default) "
                    "or slurm (a Slurm job array)",
                    args.backend));
  }
  if (args.backend == "local" && !args.slurm_only_given.empty()) {
    throw ConfigError(fmt::format("{}: only with --backend slurm (the backend is local)",
                                  fmt::join(args.slurm_only_given, ", ")));
  }
  if (args.backend == "slurm" && jobs != 0) {
    throw ConfigError(fmt::format(
        "--jobs {}: not with --backend slurm: each array task runs its shard on the cores of its "
        "allocation (SLURM_CPUS_PER_TASK); give --cpus-per-task instead",
        jobs));
  }
}

int SweepCommand(const SweepArgs& args) {
  CheckBackendArgs(args.backend, args.jobs);
  if (args.backend.backend == "slurm") {
    ClusterOptions cluster;
    cluster.slurm.partition = args.backend.partition;
    cluster.slurm.time_limit = args.backend.time_limit;
    cluster.slurm.tasks_per_job = args.backend.tasks_per_job;
    cluster.slurm.cpus_per_task = args.backend.cpus_per_task;
    cluster.submit = !args.backend.no_submit;
    if (cluster.submit) RequireSbatch();  // before the grid is loaded or anything written
    return SubmitPlanCommand(SweepClusterPlan(SweepOptionsOf(args), cluster.slurm), cluster);
  }
  const Verdicts verdicts = RunSweep(SweepOptionsOf(args));
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace lb
