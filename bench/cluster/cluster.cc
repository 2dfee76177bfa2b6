#include "bench/cluster/cluster.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/stat.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "bench/cluster/slurm.h"
#include "bench/core/error.h"
#include "bench/record/recorder.h"
#include "bench/run/golden.h"
#include "bench/run/staged_output.h"

namespace lb {

namespace fs = std::filesystem;

std::unique_ptr<PlanRunner> OpenSweepPlan(const Plan& plan);       // sweep_plan.cc
std::unique_ptr<PlanRunner> OpenStudyPlan(const Plan& plan);       // study_plan.cc
std::unique_ptr<PlanRunner> OpenMonteCarloPlan(const Plan& plan);  // montecarlo_plan.cc

namespace {

/// The plan kinds. A kind is one entry: its name and how its plan body is opened.
const std::vector<PlanKind>& PlanKinds() {
  static const std::vector<PlanKind> kinds = {
      {"sweep", OpenSweepPlan},
      {"study", OpenStudyPlan},
      {"montecarlo", OpenMonteCarloPlan},
  };
  return kinds;
}

/// The items run, and their outputs are written, where the plan was written from: a path as
/// given on the command line means what it meant there.
void EnterWorkingDirectory(const Plan& plan) {
  std::error_code ec;
  fs::current_path(plan.working_directory, ec);
  if (ec) {
    throw ConfigError(fmt::format("{}: cannot enter working_directory {}: {}", plan.path,
                                  plan.working_directory, ec.message()));
  }
}

}  // namespace

const PlanKind& FindPlanKind(const Plan& plan) {
  std::vector<std::string> names;
  for (const PlanKind& k : PlanKinds()) {
    if (k.name == plan.kind) return k;
    names.push_back(k.name);
  }
  throw ConfigError(fmt::format("{}: kind = \"{}\": not a plan kind of this loopbench; kinds: {}",
                                plan.path, plan.kind, fmt::join(names, ", ")));
}

std::vector<std::string> ItemPlanRunner::RunItems(size_t first, size_t last, int jobs, bool quiet) {
  std::vector<std::string> rows(last - first);
  std::atomic<size_t> done{0};
  std::mutex print;
  ParallelFor(rows.size(), jobs, [&](size_t k) {
    std::string line;
    rows[k] = RunItem(first + k, &line);
    const size_t d = ++done;
    if (!quiet) {
      std::lock_guard<std::mutex> lock(print);
      fmt::print("[{}/{}] item {}: {}\n", d, rows.size(), first + k, line);
      std::fflush(stdout);
    }
  });
  return rows;
}

/// The absolute path of the running loopbench.
Plan StudyPlanHeader(const std::string& kind, const std::string& study_name,
                     const std::string& study_path, const std::vector<std::string>& overrides,
                     const std::string& out_dir, const SlurmSettings& slurm) {
  Plan plan;
  plan.version = LoopbenchVersion();
  plan.kind = kind;
  plan.name = study_name;
  plan.input_file = fs::absolute(study_path).lexically_normal().string();
  plan.input_hash = FileHash(plan.input_file, "the study");
  plan.overrides = overrides;
  plan.folder = (fs::absolute(out_dir) / study_name).lexically_normal().string();
  plan.binary = SelfExecutable();
  plan.working_directory = fs::current_path().string();
  plan.slurm = slurm;
  return plan;
}

std::string SelfExecutable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw ConfigError("cannot find the running loopbench binary (/proc/self/exe)");
  return p.string();
}

void CheckSlurmSettings(const SlurmSettings& slurm) {
  if (slurm.tasks_per_job < 1) {
    throw ConfigError(fmt::format("--tasks-per-job {}: must be >= 1 (items per array task)",
                                  slurm.tasks_per_job));
  }
  if (slurm.cpus_per_task < 1) {
    throw ConfigError(fmt::format("--cpus-per-task {}: must be >= 1", slurm.cpus_per_task));
  }
  const auto check_word = [](const char* what, const std::string& value) {
    if (value.find_first_of(" \t\n\r'\"") != std::string::npos) {
      throw ConfigError(fmt::format("{} '{}': must not hold spaces or quotes", what, value));
    }
  };
  check_word("--partition", slurm.partition);
  check_word("--time-limit", slurm.time_limit);
}

void WritePlanFiles(Plan* plan, const std::string& dir) {
  plan->path = plan->folder + "/plan.json";
  const std::string text = PlanText(*plan);
  WriteFileDurably(dir + "/plan.json", text);
  plan->text_hash = Fnv1a64Hex(text);
  WriteFileDurably(dir + "/job.sbatch", SbatchScript(*plan));
  ::chmod((dir + "/job.sbatch").c_str(), 0755);
  fs::create_directories(dir + "/shards");
  fs::create_directories(dir + "/logs");
}

int SubmitWrittenPlan(const Plan& plan, const ClusterOptions& options) {
  fmt::print("wrote {} and {}: {} items in {} array tasks of {} item(s), {} CPU(s) each\n",
             plan.path, SbatchScriptPath(plan), plan.item_count, plan.ShardCount(),
             plan.slurm.tasks_per_job, plan.slurm.cpus_per_task);
  // Slurm's default MaxArraySize is 1001 (indices 0-1000); a larger array is refused by sbatch
  // on a cluster with the default, so say how to stay under it.
  constexpr size_t kDefaultMaxArraySize = 1001;
  if (plan.ShardCount() > kDefaultMaxArraySize) {
    const size_t per = (plan.item_count + kDefaultMaxArraySize - 1) / kDefaultMaxArraySize;
    fmt::print(
        "warning: {} array tasks: Slurm's default MaxArraySize is {} (a cluster may allow "
        "more: scontrol show config | grep MaxArraySize); --tasks-per-job {} or more stays "
        "under it\n",
        plan.ShardCount(), kDefaultMaxArraySize, per);
  }
  if (!options.submit) {
    fmt::print(
        "not submitted (--no-submit): submit with `sbatch {}`, or run the shards by hand "
        "(`loopbench shard {} --index N`, N = 0 .. {}); then: loopbench collect {}\n",
        SbatchScriptPath(plan), plan.path, plan.ShardCount() - 1, plan.folder);
    return kExitOk;
  }
  const std::string id = SubmitShards(plan, {});
  fmt::print("submitted job {} (array tasks 0-{})\n", id, plan.ShardCount() - 1);
  fmt::print("when it has ended (squeue -j {} lists nothing): loopbench collect {}\n", id,
             plan.folder);
  return kExitOk;
}

int SubmitPlanCommand(Plan plan, const ClusterOptions& options) {
  if (options.submit) RequireSbatch();
  {
    StagedOutput stage(plan.folder);
    WritePlanFiles(&plan, stage.dir().string());
    stage.Commit();
  }
  return SubmitWrittenPlan(plan, options);
}

int ShardCommand(const std::string& plan_path, long long index, int jobs, bool quiet) {
  const Plan plan = ReadPlan(PlanPath(plan_path));
  if (index < 0 || static_cast<unsigned long long>(index) >= plan.ShardCount()) {
    throw ConfigError(
        fmt::format("{}: --index {} is out of range: the plan has {} shard(s), "
                    "--index 0 to {}",
                    plan.path, index, plan.ShardCount(), plan.ShardCount() - 1));
  }
  const size_t n = static_cast<size_t>(index);
  EnterWorkingDirectory(plan);
  std::unique_ptr<PlanRunner> runner = FindPlanKind(plan).open(plan);
  const std::pair<size_t, size_t> range = plan.ShardItems(n);
  const size_t first = range.first, last = range.second;
  const std::vector<std::string> rows = runner->RunItems(first, last, jobs, quiet);
  WriteShard(plan, n, rows);
  if (!quiet) {
    fmt::print("shard {}: items {} to {} -> {}\n", n, first, last - 1, plan.ShardFile(n));
  }
  return kExitOk;
}

int CollectCommand(const std::string& folder, bool resume) {
  const Plan plan = ReadPlan(PlanPath(folder));
  const std::vector<size_t> missing = MissingShards(plan);
  if (!missing.empty()) {
    const std::vector<std::string> queued = QueuedJobs(plan);
    if (!queued.empty()) {
      // Their shards may yet be written: neither merge nor submit them twice.
      fmt::print(
          "{} of {} shard(s) missing: {}, and Slurm still lists job(s) {} of this plan "
          "(squeue): wait until they have ended, then run loopbench collect {}{}\n",
          missing.size(), plan.ShardCount(), fmt::join(missing, ", "), fmt::join(queued, ", "),
          plan.folder, resume ? " --resume" : "");
      Verdicts v;
      v.Fail(plan.folder, fmt::format("shards missing: {} (job(s) {} still queued)",
                                      ArrayList(missing), fmt::join(queued, ", ")));
      fmt::print("{}\n", v.SummaryLine());
      return v.exit_code();
    }
    if (resume) {
      const std::string id = SubmitShards(plan, missing);
      fmt::print("resubmitted the {} missing shard(s) {} of {} as job {}\n", missing.size(),
                 ArrayList(missing), plan.ShardCount(), id);
      fmt::print("when it has ended (squeue -j {} lists nothing): loopbench collect {}\n", id,
                 plan.folder);
      return kExitOk;
    }
    fmt::print(
        "{} of {} shard(s) missing: {} (their array tasks have not written their rows: still "
        "pending or running, cancelled, failed or out of time; see squeue, sacct and {}/logs/)\n"
        "resubmit only those: loopbench collect {} --resume\n",
        missing.size(), plan.ShardCount(), fmt::join(missing, ", "), plan.folder, plan.folder);
    Verdicts v;
    v.Fail(plan.folder, fmt::format("shards missing: {}", ArrayList(missing)));
    fmt::print("{}\n", v.SummaryLine());
    return v.exit_code();
  }
  EnterWorkingDirectory(plan);
  std::unique_ptr<PlanRunner> runner = FindPlanKind(plan).open(plan);
  std::vector<std::string> rows;
  rows.reserve(plan.item_count);
  for (size_t i = 0; i < plan.ShardCount(); ++i) {
    std::vector<std::string> shard = ReadShard(plan, i);
    for (std::string& r : shard) rows.push_back(std::move(r));
  }
  fmt::print("collecting {} shard(s), {} items, into {}\n", plan.ShardCount(), rows.size(),
             plan.folder);
  return runner->WriteOutputs(rows);
}

}  // namespace lb
