// The loopbench command line: list, describe, run, render, sweep, shard, collect, demo, study,
// report, tune pid|nctf, bless, check.
// This file parses the arguments and dispatches to the commands of bench/app/commands.h (study
// straight to bench/study's RunStudy).
// Exit codes: the one rule of bench/run/exit_codes.h (0 every verdict passed, 1 a verdict
// failed, 2 usage or configuration error, 3 internal error), printed as --help's footer.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "bench/app/commands.h"
#include "bench/cluster/cluster.h"
#include "bench/core/error.h"
#include "bench/core/version.h"
#include "bench/run/exit_codes.h"
#include "bench/study/study.h"

namespace lb {
namespace {

/// --backend and the Slurm options of `sweep` and `study` (bench/cluster/README.md).
void AddBackendOptions(CLI::App* cmd, BackendArgs* args) {
  cmd->add_option("--backend", args->backend,
                  "local (this machine, default) | slurm (a plan and an sbatch job array; "
                  "merge with `loopbench collect`)");
  const auto slurm_only = [args](const char* name) {
    return [args, name](const std::string&) { args->slurm_only_given.push_back(name); };
  };
  cmd->add_option("--partition", args->partition,
                  "with --backend slurm: sbatch --partition (default: the cluster's)")
      ->each(slurm_only("--partition"));
  cmd->add_option("--time-limit", args->time_limit,
                  "with --backend slurm: sbatch --time of each array task, e.g. 00:30:00")
      ->each(slurm_only("--time-limit"));
  cmd->add_option("--tasks-per-job", args->tasks_per_job,
                  "with --backend slurm: items (runs) per array task (default 1)")
      ->each(slurm_only("--tasks-per-job"));
  cmd->add_option("--cpus-per-task", args->cpus_per_task,
                  "with --backend slurm: CPUs per array task, its threads (default 1)")
      ->each(slurm_only("--cpus-per-task"));
  cmd->add_flag("--no-submit", args->no_submit,
                "with --backend slurm: write the plan and job.sbatch, do not submit")
      ->each(slurm_only("--no-submit"));
}

int Main(int argc, char** argv) {
  CLI::App app{"loopbench: closed-loop physics test bench for control engineers"};
  app.require_subcommand(1);
  app.footer(kExitCodeHelp);
  app.set_version_flag("--version", "loopbench " + LoopbenchVersion());

  auto* list = app.add_subcommand("list", "models, engines, controllers and shipped scenarios");

  auto* describe = app.add_subcommand("describe", "every parameter of a model or controller");
  std::string describe_name;
  describe->add_option("name", describe_name, "model or controller name")->required();
  std::string describe_library, describe_controller;
  describe->add_option("--library", describe_library,
                       "with `plugin`: the plugin shared library whose controller to describe");
  describe->add_option("--controller", describe_controller,
                       "with `plugin --library`: the controller of the library (default: its "
                       "only one)");

  auto* run = app.add_subcommand("run", "run a scenario");
  RunArgs run_args;
  run->add_option("scenario", run_args.scenario_path, "scenario TOML file")->required();
  run->add_option("--engine", run_args.engine,
                  "bullet | ode | reference | all (default: the scenario's)");
  run->add_option("--out", run_args.out_dir, "output directory (default out/)");
  run->add_option("--set", run_args.overrides,
                  "override a scenario key: --set controller.params.wn=8")
      ->take_all();
  run->add_flag("--render", run_args.render,
                "render video, poster and plots (render.enabled = true)");
  run->add_flag("--no-render", run_args.no_render, "do not render (render.enabled = false)");

  auto* render = app.add_subcommand(
      "render", "re-render video.mp4, poster.png and plots/ of a finished run folder");
  std::string render_folder;
  std::vector<std::string> render_overrides;
  render->add_option("folder", render_folder, "a run folder: DIR/<scenario>/<engine>")->required();
  render
      ->add_option("--set", render_overrides,
                   "override a key of the run's scenario.toml (render.*)")
      ->take_all();

  auto* sweep = app.add_subcommand("sweep", "run a grid of scenario variants in parallel");
  SweepArgs sweep_args;
  sweep->add_option("scenario", sweep_args.scenario_path, "scenario TOML file")->required();
  sweep->add_option("--vary", sweep_args.varies,
                    "key.path=v1,v2,... (repeat for a grid); default: the scenario's "
                    "[sweep] vary list");
  sweep->add_option("--engine", sweep_args.engine, "bullet | ode | reference | all");
  sweep->add_option("--jobs", sweep_args.jobs, "parallel runs (default: all cores)");
  sweep->add_option("--out", sweep_args.out_dir, "output directory (default out/)");
  sweep->add_option("--set", sweep_args.overrides, "override a scenario key")->take_all();
  AddBackendOptions(sweep, &sweep_args.backend);

  auto* shard = app.add_subcommand(
      "shard", "run one shard of a plan (what each array task of --backend slurm runs)");
  std::string shard_plan;
  long long shard_index = -1;
  int shard_jobs = 0;
  shard->add_option("plan", shard_plan, "the plan: <folder>/plan.json or its folder")->required();
  shard->add_option("--index", shard_index, "the shard (array task) index, from 0")->required();
  shard->add_option("--jobs", shard_jobs,
                    "parallel runs (default: SLURM_CPUS_PER_TASK, else the CPUs this process "
                    "may use)");

  auto* collect = app.add_subcommand(
      "collect", "merge the shards of a --backend slurm plan into the outputs of a local run");
  std::string collect_folder;
  bool collect_resume = false;
  collect->add_option("folder", collect_folder, "the plan's folder (or its plan.json)")->required();
  collect->add_flag("--resume", collect_resume,
                    "submit the missing shards again (sbatch --array=<their indices>)");

  auto* demo = app.add_subcommand("demo", "run the demo scenario set on every engine");
  std::string demo_out = "out";
  bool demo_no_render = false;
  demo->add_option("--out", demo_out, "output directory (default out/)");
  demo->add_flag("--no-render", demo_no_render, "skip videos, posters and plots");

  auto* study = app.add_subcommand(
      "study", "controller comparison study: tune each controller once, run the grid, tabulate");
  StudyOptions study_options;
  study->add_option("study", study_options.study_path, "study TOML file (bench/study/README.md)")
      ->required();
  study->add_option("--jobs", study_options.jobs, "parallel runs (default: all cores)");
  study->add_option("--out", study_options.out_dir, "output directory (default out/)");
  study->add_option("--set", study_options.overrides, "override a key of the base scenario")
      ->take_all();
  BackendArgs study_backend;
  AddBackendOptions(study, &study_backend);

  auto* tune = app.add_subcommand("tune", "automatic tuning experiments on the simulated plant");
  tune->require_subcommand(1);
  auto* tune_pid = tune->add_subcommand(
      "pid",
      "ultimate gain K_u, T_u (P-only gain search or relay) + a ZN/TL rule, or a FOPTD model "
      "(moments of an lti plant, a simulated step, or given) + a FOPTD rule -> [controller]");
  TuneArgs tune_pid_args;
  std::string tune_rule = "zn";
  tune_pid->add_option("scenario", tune_pid_args.scenario_path, "scenario TOML file")->required();
  tune_pid->add_option("--rule", tune_rule,
                       "ultimate gain: zn | zn_pi | zn_p | tl | tl_pi | zn_classic | "
                       "zn_classic_pi | zn_classic_p | tl_classic | tl_classic_pi (default zn); "
                       "FOPTD: zn_step | chr | cohen_coon | imc | ist2e | gpm");
  tune_pid
      ->add_option("--tune", tune_pid_args.options,
                   "experiment option key=value, e.g. k_max=200, method=relay; FOPTD: "
                   "foptd=auto|moments|step|given, foptd_k, foptd_t, foptd_l, foptd_step, "
                   "foptd_band; an integrating plant gets k e^(-Ls)/s and each rule's limit; a "
                   "free inertia: foptd_damping=D (an inner rate loop during the step, kept in "
                   "T_d) (bench/tune/README.md)")
      ->take_all();
  tune_pid->add_option("--set", tune_pid_args.overrides, "override a scenario key")->take_all();
  tune_pid->add_option("--out", tune_pid_args.out_dir, "output directory (default out/)");
  auto* tune_nctf = tune->add_subcommand(
      "nctf",
      "NCTF design from an open-loop stepwise-input experiment (ch. 8): NCT, notch, PI "
      "from the practical stability limit -> [controller]");
  TuneArgs tune_nctf_args;
  tune_nctf
      ->add_option("scenario", tune_nctf_args.scenario_path, "the experiment's scenario TOML file")
      ->required();
  tune_nctf
      ->add_option("--tune", tune_nctf_args.options,
                   "design option key=value, e.g. wn=20, margin=0.4, notch_pole_hz=60 "
                   "(bench/tune/README.md)")
      ->take_all();
  tune_nctf->add_option("--set", tune_nctf_args.overrides, "override a scenario key")->take_all();
  tune_nctf->add_option("--out", tune_nctf_args.out_dir, "output directory (default out/)");

  auto* bless = app.add_subcommand(
      "bless", "run a scenario and store its trajectories as the regression references");
  GoldenArgs bless_args;
  bless->add_option("scenario", bless_args.target, "scenario TOML file")->required();
  bless->add_option("--engine", bless_args.engine,
                    "bullet | ode | reference | all (default: the scenario's)");
  bless->add_option("--references", bless_args.references_dir,
                    "references folder (default: $LOOPBENCH_REFERENCES when that environment "
                    "variable is set and not empty, else bench/references)");
  bless->add_option("--set", bless_args.overrides, "override a scenario key")->take_all();

  auto* check = app.add_subcommand(
      "check", "compare a run with the stored reference trajectories (exit 1 on a regression)");
  GoldenArgs check_args;
  check->add_option("target", check_args.target, "scenario TOML file or run folder")->required();
  check->add_option("--engine", check_args.engine,
                    "bullet | ode | reference | all (default: every engine with a reference)");
  check->add_option("--references", check_args.references_dir,
                    "references folder (default: $LOOPBENCH_REFERENCES when that environment "
                    "variable is set and not empty, else bench/references)");
  check
      ->add_option("--set", check_args.overrides,
                   "override a scenario key (a scenario file only; refused with a run folder)")
      ->take_all();
  check->add_option("--out", check_args.out_dir, "output directory (default out/check/)");
  check
      ->add_option("--tolerance", check_args.tolerance,
                   "relative tube size (default: the scenario's [report] regression_tolerance)")
      ->each([&check_args](const std::string&) { check_args.tolerance_given = true; });
  check->add_option("--against", check_args.against,
                    "an external reference CSV (MATLAB/Simulink export, hardware log) instead "
                    "of the stored references");
  check
      ->add_option("--map", check_args.maps,
                   "with --against: CHANNEL=COLUMN or CHANNEL=COLUMN*SCALE (e.g. "
                   "y/joint1/angle=q1_deg*0.017453292519943295)")
      ->take_all();
  check->add_option("--time-column", check_args.time_column,
                    "with --against: the time column NAME or NAME*SCALE into seconds (default: "
                    "time, else Time, else t)");
  check
      ->add_option("--time-offset", check_args.time_offset,
                   "with --against: seconds added to the external time to give the run's time")
      ->each([&check_args](const std::string&) { check_args.time_offset_given = true; });
  check->add_flag("--allow-partial", check_args.allow_partial,
                  "with --against: compare over the overlap of the two time ranges only");

  auto* report = app.add_subcommand(
      "report",
      "report.html and report.md of a study, run, parity or regression folder (README Reports)");
  ReportArgs report_args;
  report
      ->add_option("folder", report_args.folder,
                   "study folder, run folder, parity folder or regression folder (loopbench check)")
      ->required();
  report->add_option("--out", report_args.out_dir, "output folder (default: the folder itself)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  if (list->parsed()) return ListCommand();
  if (describe->parsed()) {
    return DescribeCommand(describe_name, describe_library, describe_controller);
  }
  if (run->parsed()) return RunCommand(run_args);
  if (render->parsed()) return RenderCommand(render_folder, render_overrides);
  if (sweep->parsed()) return SweepCommand(sweep_args);
  if (shard->parsed()) return ShardCommand(shard_plan, shard_index, shard_jobs, false);
  if (collect->parsed()) return CollectCommand(collect_folder, collect_resume);
  if (demo->parsed()) return DemoCommand(demo_out, demo_no_render);
  if (study->parsed()) {
    CheckBackendArgs(study_backend, study_options.jobs);
    if (study_backend.backend == "slurm") {
      ClusterOptions cluster;
      cluster.slurm.partition = study_backend.partition;
      cluster.slurm.time_limit = study_backend.time_limit;
      cluster.slurm.tasks_per_job = study_backend.tasks_per_job;
      cluster.slurm.cpus_per_task = study_backend.cpus_per_task;
      cluster.submit = !study_backend.no_submit;
      return StudyClusterCommand(study_options, cluster);
    }
    return RunStudy(study_options).exit_code;
  }
  if (bless->parsed()) return BlessCommand(bless_args);
  if (check->parsed()) return CheckCommand(check_args);
  if (report->parsed()) return ReportCommand(report_args);
  if (tune_pid->parsed()) return TunePidCommand(tune_pid_args, tune_rule);
  if (tune_nctf->parsed()) return TuneNctfCommand(tune_nctf_args);
  return kExitUsage;  // unreachable: CLI11 requires one subcommand (and one of tune's)
}

}  // namespace
}  // namespace lb

int main(int argc, char** argv) {
  try {
    return lb::Main(argc, argv);
  } catch (...) {
    const lb::ErrorExit exit = lb::ErrorExitOf(std::current_exception());
    std::fflush(stdout);
    fmt::print(stderr, "{}\n", exit.message);
    return exit.code;
  }
}
