// Plans, shards and collect (bench/cluster) without a Slurm: the shards of a `--no-submit`
// plan run here, in this process or as `loopbench shard`, and collect must give the bytes of
// the local sweep; bad plans, indices and a missing sbatch are usage errors (exit 2).

#include "bench/cluster/cluster.h"

#include <sched.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/cluster/plan.h"
#include "bench/cluster/slurm.h"
#include "bench/core/error.h"
#include "bench/run/sweep.h"
#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;

/// The CPUs of this process's affinity mask.
int AffinityCount() {
  cpu_set_t set;
  CPU_ZERO(&set);
  REQUIRE(sched_getaffinity(0, sizeof set, &set) == 0);
  return CPU_COUNT(&set);
}

/// Sets (or, with nullptr, unsets) SLURM_CPUS_PER_TASK for one scope.
class SlurmCpusEnv {
 public:
  explicit SlurmCpusEnv(const char* value) {
    const char* old = std::getenv("SLURM_CPUS_PER_TASK");
    had_ = old != nullptr;
    if (had_) old_ = old;
    if (value) {
      setenv("SLURM_CPUS_PER_TASK", value, 1);
    } else {
      unsetenv("SLURM_CPUS_PER_TASK");
    }
  }
  ~SlurmCpusEnv() {
    if (had_) {
      setenv("SLURM_CPUS_PER_TASK", old_.c_str(), 1);
    } else {
      unsetenv("SLURM_CPUS_PER_TASK");
    }
  }

 private:
  bool had_ = false;
  std::string old_;
};

TEST_CASE("AvailableCores follows SLURM_CPUS_PER_TASK, else the affinity mask", "[cluster]") {
  {
    SlurmCpusEnv env("3");
    CHECK(AvailableCores() == 3);
  }
  {
    SlurmCpusEnv env("17");
    CHECK(AvailableCores() == 17);
  }
  for (const char* bad : {"", "0", "-2", "two", "4x"}) {
    INFO("SLURM_CPUS_PER_TASK='" << bad << "'");
    SlurmCpusEnv env(bad);
    CHECK(AvailableCores() == AffinityCount());
  }
  SlurmCpusEnv env(nullptr);
  CHECK(AvailableCores() == AffinityCount());
  CHECK(AvailableCores() >= 1);
}

TEST_CASE("ArrayList writes a Slurm array list with ranges", "[cluster]") {
  CHECK(ArrayList({0}) == "0");
  CHECK(ArrayList({0, 1, 2, 3, 7, 9, 10}) == "0-3,7,9-10");
  CHECK(ArrayList({2, 4, 6}) == "2,4,6");
}

/// The sweep of the tests: the PI loop of LtiText() with a check (overshoot <= 20 %), over
/// k = 2, 5, 20, -20 (the last two diverge: the 2 ms PI loop is unstable there) and T_i =
/// 0.05, 0.02: 8 points of every status (ok, failed_checks, diverged).
std::string SweepScenario(const std::string& dir) {
  return WriteText(
      dir + "/s.toml",
      LtiText() + ReportChecks({{{"metric", Str("plant.overshoot")}, {"max", "20.0"}}}));
}
const std::vector<std::string> kGrid = {"--vary", "controller.params.k=2,5,20,-20", "--vary",
                                        "controller.params.ti=0.05,0.02"};

std::vector<std::string> With(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

void CheckSameOutputs(const std::string& a, const std::string& b) {
  for (const char* f : {"sweep.csv", "sweep.md", "sweep.json"}) {
    INFO(f);
    REQUIRE(fs::exists(a + "/" + f));
    REQUIRE(fs::exists(b + "/" + f));
    CHECK(ReadText(a + "/" + f) == ReadText(b + "/" + f));
  }
}

TEST_CASE(
    "cli sweep --backend slurm --no-submit: shards run by hand, collected, are the local "
    "run's bytes",
    "[cluster][cli]") {
  const std::string dir = CaseDir("cluster_cli_shards");
  const std::string file = SweepScenario(dir);
  const CliResult local = Cli(With({"sweep", file, "--out", dir + "/local"}, kGrid));
  INFO(local.output);
  REQUIRE(local.code == 1);  // failed checks and a divergence among the points
  const CliResult plan = Cli(With({"sweep", file, "--out", dir + "/slurm", "--backend", "slurm",
                                   "--tasks-per-job", "3", "--no-submit"},
                                  kGrid));
  INFO(plan.output);
  REQUIRE(plan.code == 0);
  const std::string folder = fs::absolute(dir + "/slurm/cli_lti/sweep").lexically_normal();
  REQUIRE(fs::exists(folder + "/plan.json"));
  const std::string script = ReadText(folder + "/job.sbatch");
  CHECK(Contains(script, "#SBATCH --array=0-2\n"));
  CHECK(Contains(script, "#SBATCH --cpus-per-task=1\n"));
  CHECK(Contains(script, " shard '" + folder + "/plan.json' --index \"$SLURM_ARRAY_TASK_ID\""));
  CHECK_FALSE(Contains(script, "--partition"));
  const Plan p = ReadPlan(folder + "/plan.json");
  CHECK(p.kind == "sweep");
  CHECK(p.item_count == 8);
  CHECK(p.ShardCount() == 3);
  CHECK(p.input_file == fs::absolute(file).lexically_normal().string());
  CHECK(fs::path(p.binary).filename() == "loopbench");

  SECTION("every shard: collect gives the local run's bytes and exit code") {
    for (int i : {2, 0, 1}) {
      const CliResult s = Cli({"shard", folder + "/plan.json", "--index", std::to_string(i)});
      INFO(s.output);
      REQUIRE(s.code == 0);
      CHECK(fs::exists(folder + "/shards/" + std::to_string(i) + ".rows"));
    }
    // Every point's run folder, as the local run writes it.
    CHECK(fs::exists(folder + "/k=-20_ti=0.02/reference/signals.csv"));
    CHECK(ReadText(folder + "/k=5_ti=0.05/reference/signals.csv") ==
          ReadText(dir + "/local/cli_lti/sweep/k=5_ti=0.05/reference/signals.csv"));
    const CliResult c = Cli({"collect", folder});
    INFO(c.output);
    CHECK(c.code == local.code);
    CheckSameOutputs(dir + "/local/cli_lti/sweep", folder);
    CHECK(Contains(c.output, "verdicts: "));
  }
  SECTION("a shard missing: collect exits 1 naming it and --resume, writes nothing") {
    for (int i : {0, 2}) {
      REQUIRE(Cli({"shard", folder, "--index", std::to_string(i)}).code == 0);
    }
    const CliResult c = Cli({"collect", folder});
    INFO(c.output);
    CHECK(c.code == 1);
    CHECK(Contains(c.output, "1 of 3 shard(s) missing: 1 "));
    CHECK(Contains(c.output, "loopbench collect " + folder + " --resume"));
    CHECK_FALSE(fs::exists(folder + "/sweep.csv"));
    const Plan again = ReadPlan(folder + "/plan.json");
    CHECK(MissingShards(again) == std::vector<size_t>{1});
  }
  SECTION("--index out of range exits 2 naming the range") {
    // (-1 may be refused by the argument parser already: exit 2 all the same.)
    CHECK(Cli({"shard", folder + "/plan.json", "--index", "-1"}).code == 2);
    for (const char* bad : {"3", "100"}) {
      const CliResult s = Cli({"shard", folder + "/plan.json", "--index", bad});
      INFO(s.output);
      CheckExit2(s, {folder + "/plan.json", std::string("--index ") + bad, "out of range",
                     "3 shard(s), --index 0 to 2"});
    }
    CHECK(MissingShards(p).size() == 3);
  }
  SECTION("a plan of another loopbench, format, or an edited input: exit 2 naming what") {
    const std::string text = ReadText(folder + "/plan.json");
    const std::string plan_file = folder + "/plan.json";
    WriteText(plan_file,
              Replace(text, "\"loopbench_version\": \"", "\"loopbench_version\": \"0.0.1 "));
    CheckExit2(Cli({"shard", plan_file, "--index", "0"}),
               {plan_file, "loopbench_version", "another loopbench"});
    WriteText(plan_file, Replace(text, "\"plan_format\": 1", "\"plan_format\": 7"));
    CheckExit2(Cli({"collect", folder}), {plan_file, "plan_format = 7", "plan format 1"});
    WriteText(plan_file, Replace(text, "\"kind\": \"sweep\"", "\"kind\": \"sweep\", \"extra\": 1"));
    CheckExit2(Cli({"shard", plan_file, "--index", "0"}), {plan_file, "unknown key 'extra'"});
    WriteText(plan_file, Replace(text, "\"items\": 8", "\"items\": \"8\""));
    CheckExit2(Cli({"shard", plan_file, "--index", "0"}), {plan_file, "key 'items'"});
    WriteText(plan_file, text);
    WriteText(file, ReadText(file) + "# edited\n");
    CheckExit2(Cli({"shard", plan_file, "--index", "0"}),
               {plan_file, "input_hash", file, "edited after the plan was written"});
    CHECK(MissingShards(p).size() == 3);
  }
}

TEST_CASE("a sweep plan's shards run in this process give the local run's bytes", "[cluster]") {
  const std::string dir = CaseDir("cluster_in_process");
  SweepOptions o;
  o.scenario_path = SweepScenario(dir);
  o.axes = {ParseVary("controller.params.k=2,20,-20"), ParseVary("seed=1,2")};
  o.engines = {"reference"};
  o.out_dir = dir + "/local";
  o.jobs = 2;
  o.quiet = true;
  const Verdicts local = RunSweep(o);
  o.out_dir = dir + "/slurm";
  SlurmSettings slurm;
  slurm.tasks_per_job = 4;
  ClusterOptions cluster;
  cluster.submit = false;
  cluster.slurm = slurm;
  REQUIRE(SubmitPlanCommand(SweepClusterPlan(o, slurm), cluster) == 0);
  const std::string folder = dir + "/slurm/cli_lti/sweep";
  const Plan p = ReadPlan(folder + "/plan.json");
  REQUIRE(p.ShardCount() == 2);
  CHECK(p.ShardItems(1) == std::pair<size_t, size_t>{4, 6});
  REQUIRE(ShardCommand(folder, 1, 1, true) == 0);
  REQUIRE(ShardCommand(folder, 0, 2, true) == 0);
  CHECK(CollectCommand(folder, false) == local.exit_code());
  CheckSameOutputs(dir + "/local/cli_lti/sweep", folder);
  // The shard file holds its header and one line per item, nothing else.
  const std::string rows = ReadText(folder + "/shards/1.rows");
  CHECK(std::count(rows.begin(), rows.end(), '\n') == 3);
  CHECK(std::vector<std::string>(ReadShard(p, 1)).size() == 2);
  // A shard damaged afterwards (cut in the middle of a row) is named with its line, not dumped.
  WriteText(folder + "/shards/1.rows", rows.substr(0, rows.size() / 2));
  std::string e;
  try {
    ReadShard(p, 1);
  } catch (const ConfigError& x) {
    e = x.what();
  }
  CHECK_THAT(e, Catch::Contains("shards/1.rows: damaged") && Catch::Contains("line 2") &&
                    Catch::Contains("--resume"));
  CHECK(e.size() < 400);
}

TEST_CASE("a shard file exists whole or not at all", "[cluster]") {
  const std::string dir = CaseDir("cluster_atomic");
  SECTION("WriteFileDurably replaces the file whole and leaves no temporary file") {
    const std::string f = dir + "/a.rows";
    WriteFileDurably(f, "old\n");
    WriteFileDurably(f, std::string(1 << 20, 'x'));
    CHECK(ReadText(f) == std::string(1 << 20, 'x'));
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename());
    CHECK(names == std::vector<std::string>{"a.rows"});
    CHECK_THROWS_AS(WriteFileDurably(dir + "/no/such/folder/b.rows", "x"), ConfigError);
  }
  SECTION("a shard killed while it runs leaves no shard file") {
    // One slow item per shard (100 000 s simulated at a 1 ms step, recorded every 1 s: several
    // seconds).
    const std::string file = WriteText(dir + "/s.toml", LtiText());
    const CliResult plan = Cli({"sweep", file, "--vary", "controller.params.k=2,5", "--set",
                                "duration=100000", "--set", "record.period=1.0", "--backend",
                                "slurm", "--no-submit", "--out", dir + "/out"});
    INFO(plan.output);
    REQUIRE(plan.code == 0);
    const std::string folder = dir + "/out/cli_lti/sweep";
    const CliResult killed = CliKilledAfter(0.5, {"shard", folder, "--index", "0"});
    INFO(killed.output);
    CHECK(killed.code == 124);  // timeout's status: it was killed before it ended
    CHECK_FALSE(fs::exists(folder + "/shards/0.rows"));
    const Plan p = ReadPlan(folder + "/plan.json");
    CHECK(MissingShards(p) == std::vector<size_t>{0, 1});
    const CliResult c = Cli({"collect", folder});
    CHECK(c.code == 1);
    CHECK(Contains(c.output, "missing: 0, 1 "));
  }
}

/// `loopbench args...` with PATH=`path` (stdout and stderr, exit code).
CliResult CliWithPath(const std::string& path, const std::vector<std::string>& args) {
  std::string cmd = "PATH='" + path + "' '" + std::string(LB_BINARY_DIR) + "/loopbench'";
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  CliResult r;
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST_CASE("cli --backend slurm warns when the array passes Slurm's default MaxArraySize",
          "[cluster][cli]") {
  // 1002 points of one item each: 1002 array tasks, one more than indices 0-1000.
  const std::string dir = CaseDir("cluster_array_size");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  std::string seeds = "seed=1";
  for (int i = 2; i <= 1002; ++i) seeds += "," + std::to_string(i);
  const CliResult many = Cli({"sweep", file, "--vary", seeds, "--backend", "slurm", "--no-submit",
                              "--out", dir + "/many"});
  INFO(many.output);
  REQUIRE(many.code == 0);
  CHECK(Contains(many.output, "warning: 1002 array tasks"));
  CHECK(Contains(many.output, "--tasks-per-job 2 or more"));
  const CliResult fewer = Cli({"sweep", file, "--vary", seeds, "--backend", "slurm", "--no-submit",
                               "--tasks-per-job", "2", "--out", dir + "/fewer"});
  INFO(fewer.output);
  REQUIRE(fewer.code == 0);
  CHECK_FALSE(Contains(fewer.output, "MaxArraySize"));
}

TEST_CASE("cli sweep --backend slurm without sbatch on PATH exits 2 and writes nothing",
          "[cluster][cli]") {
  const std::string dir = CaseDir("cluster_no_sbatch");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  const CliResult r = CliWithPath(
      dir + "/empty-bin",
      {"sweep", file, "--vary", "seed=1,2", "--backend", "slurm", "--out", dir + "/out"});
  CheckExit2(r, {"--backend slurm", "sbatch is not on PATH", dir + "/empty-bin"});
  CHECK_FALSE(fs::exists(dir + "/out"));
}

TEST_CASE("cli --backend: unknown values and slurm options with the local backend exit 2",
          "[cluster][cli]") {
  const std::string dir = CaseDir("cluster_backend_usage");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  CheckExit2(Cli({"sweep", file, "--vary", "seed=1,2", "--backend", "pbs", "--out", dir + "/out"}),
             {"--backend 'pbs'", "local", "slurm"});
  CheckExit2(
      Cli({"sweep", file, "--vary", "seed=1,2", "--partition", "gpu", "--out", dir + "/out"}),
      {"--partition", "only with --backend slurm"});
  CheckExit2(Cli({"sweep", file, "--vary", "seed=1,2", "--backend", "slurm", "--no-submit",
                  "--tasks-per-job", "0", "--out", dir + "/out"}),
             {"--tasks-per-job 0", ">= 1"});
  CheckExit2(Cli({"study", dir + "/s.toml", "--cpus-per-task", "2", "--out", dir + "/out"}),
             {"--cpus-per-task", "only with --backend slurm"});
  CheckExit2(Cli({"sweep", file, "--vary", "seed=1,2", "--backend", "slurm", "--no-submit",
                  "--jobs", "2", "--out", dir + "/out"}),
             {"--jobs 2", "not with --backend slurm", "--cpus-per-task"});
  CheckExit2(Cli({"shard", dir + "/nothing/plan.json", "--index", "0"}),
             {dir + "/nothing/plan.json", "cannot read the plan"});
  CHECK_FALSE(fs::exists(dir + "/out"));
}

}  // namespace
}  // namespace lb::cli_test
