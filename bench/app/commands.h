#pragma once
/// The commands of `loopbench`, one function per subcommand: main.cc parses the arguments
/// (CLI11) into the structs below and calls one of these. Each returns the exit code of the
/// one rule (bench/run/exit_codes.h): 0 every verdict passed, 1 a verdict failed (said below
/// per command; the command's last line on stdout, "verdicts: ...", says which and where).
/// Usage and configuration errors are thrown as ConfigError; main() prints them and exits 2;
/// any other exception is an internal error (3). Every command writes its output folder
/// beside the target and swaps it in when complete (bench/run/staged_output.h).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/scenario/scenario.h"
#include "renders/render_run.h"

namespace lb {

/// `loopbench list`: models (with their engines), engines, controllers, shipped scenarios.
int ListCommand();

/// `loopbench describe <name>`: every parameter of the model or controller called `name`.
/// For `plugin`, `library` (a .so, relative to the working directory) and `controller` (empty:
/// the library's only controller) select a plugin controller whose parameters are listed.
int DescribeCommand(const std::string& name, const std::string& library = "",
                    const std::string& controller = "");

/// `loopbench run` arguments.
struct RunArgs {
  std::string scenario_path;
  std::string engine;  ///< bullet | ode | reference | all; "" = the scenario's.
  std::string out_dir = "out";
  std::vector<std::string> overrides;  ///< --set key.path=value, in the order given.
  bool render = false;                 ///< --render: render.enabled = true.
  bool no_render = false;              ///< --no-render: render.enabled = false.
};

/// `loopbench run`: OUT/<scenario>/<engine>/ per engine, parity for several engines. 1 if a
/// run diverged (whether the scenario declares checks or not) or failed a check, an engine
/// failed parity, or a video failed.
int RunCommand(const RunArgs& args);

/// `loopbench demo`: the shipped scenarios tagged `demo` on every engine, rendered unless
/// `no_render`; 1 as `run` for any of them.
int DemoCommand(const std::string& out_dir, bool no_render);

/// `loopbench render <folder>`: video, poster and plots of a finished run folder, from its
/// signals.csv and scenario.toml (with `overrides`); nothing is simulated. The folder is
/// rebuilt beside itself (its files linked, the old video, poster, frames and plots left out)
/// and swapped in; summary.json's "render" entry describes the new rendering. 1 if the video
/// failed.
int RenderCommand(const std::string& folder, const std::vector<std::string>& overrides);

/// The `--backend` options of `sweep` and `study` (bench/cluster/README.md).
struct BackendArgs {
  std::string backend = "local";  ///< local | slurm.
  std::string partition;          ///< --partition; "" = the cluster's default.
  std::string time_limit;         ///< --time-limit (sbatch --time per array task); "" = default.
  int tasks_per_job = 1;          ///< --tasks-per-job: items per array task.
  int cpus_per_task = 1;          ///< --cpus-per-task: CPUs (threads) of an array task.
  bool no_submit = false;         ///< --no-submit: write the plan and job script only.
  /// The slurm-only options given with --backend local (refused: they would do nothing).
  std::vector<std::string> slurm_only_given;
};

/// `loopbench sweep` arguments.
struct SweepArgs {
  std::string scenario_path;
  std::vector<std::string> varies;  ///< --vary key.path=v1,v2,...; none = [sweep] vary.
  std::string engine;               ///< As RunArgs::engine.
  int jobs = 0;                     ///< Parallel runs; 0 = all cores.
  std::string out_dir = "out";
  std::vector<std::string> overrides;  ///< --set, applied before the varied keys.
  BackendArgs backend;
};

/// `loopbench sweep`: the grid of scenario variants (bench/run/sweep.h); 1 if a point diverged,
/// failed a check or could not run. With --backend slurm: the plan and its job array instead
/// (bench/cluster/cluster.h), 0 once submitted; 2 without sbatch on PATH.
int SweepCommand(const SweepArgs& args);

/// Throws ConfigError for a --backend other than local or slurm, slurm-only options given
/// with --backend local, or --jobs (`jobs` != 0) with --backend slurm (each array task uses
/// its allocation's cores).
void CheckBackendArgs(const BackendArgs& args, int jobs);

/// `loopbench tune pid|nctf` arguments.
struct TuneArgs {
  std::string scenario_path;
  std::vector<std::string> options;    ///< --tune key=value (messages name them tune.<key>).
  std::vector<std::string> overrides;  ///< --set key.path=value.
  std::string out_dir = "out";
};

/// `loopbench tune pid`: K_u, T_u on the simulated plant and `rule`; 1 if the experiments find
/// no ultimate gain, or the verification run diverges or fails a check (bench/tune/tune_pid.h).
int TunePidCommand(const TuneArgs& args, const std::string& rule);

/// `loopbench tune nctf`: the NCTF design from the open-loop experiment; 1 if no ω_n gives a
/// stable design, or a verification run diverges or is not stable (bench/tune/tune_nctf.h).
int TuneNctfCommand(const TuneArgs& args);

/// `loopbench bless` and `loopbench check` arguments (README "Regression").
struct GoldenArgs {
  std::string target;          ///< bless: scenario TOML; check: scenario TOML or run folder.
  std::string engine;          ///< bless: "" = the scenario's; check: "" = every stored one.
  std::string references_dir;  ///< "" = DefaultReferenceDir(ScenarioDir()).
  std::vector<std::string> overrides;  ///< --set key.path=value.
  std::string out_dir = "out/check";   ///< check only: OUT/<scenario>/.
  double tolerance = 0;                ///< check only: --tolerance (-), > 0 (if tolerance_given).
  bool tolerance_given = false;        ///< Else [report] regression_tolerance is the tube size.
  // check --against (bench/run/external_reference.h): an external CSV instead of the stored
  // references.
  std::string against;            ///< The CSV file; "" = the stored references.
  std::vector<std::string> maps;  ///< --map CHANNEL=COLUMN[*SCALE].
  std::string time_column;        ///< --time-column NAME[*SCALE]; "" = time | Time | t.
  double time_offset = 0;         ///< --time-offset (s): run time = external time + this.
  bool time_offset_given = false;
  bool allow_partial = false;  ///< --allow-partial: compare over the overlap only.
};

/// `loopbench bless`: runs the scenario (rendering off) on the engines `engine` selects and
/// writes their references (bench/run/golden.h), printing per channel what changed against the
/// previous reference. 0, or 2 (ConfigError) for bad input or a run that diverged.
int BlessCommand(const GoldenArgs& args);

/// `loopbench check`: runs the scenario (or reads a run folder) and compares it with the stored
/// references: OUT/<scenario>/{regression.md, regression.json, plots/ of failing channels,
/// <engine>/ run folders}. 1 if a channel leaves its tube or a run diverged; 2 for a missing or
/// corrupt reference, a channel in one and not the other, different time ranges. With
/// `against`, the mapped channels are compared with that CSV instead (README "External
/// references"; 2 also for a bad file, map or time range).
int CheckCommand(const GoldenArgs& args);

/// `loopbench report` arguments.
struct ReportArgs {
  std::string folder;   ///< A study, run, parity or regression folder.
  std::string out_dir;  ///< Where report.html and report.md go; "" = `folder`.
};

/// `loopbench report <folder>`: report.html (self-contained: inline CSS and SVG, no script)
/// and report.md of a study folder (any layout), a run folder, the parity folder of
/// `run --engine all` or the regression folder of `check`, each written through a temporary name
/// and renamed; the regression.json files in and below a run, parity or study folder add their
/// verdicts. 0 once written; an unknown folder kind or a missing or corrupt study.json /
/// summary.json / parity.json / regression.json is a ConfigError naming it (exit 2). README
/// "Reports".
int ReportCommand(const ReportArgs& args);

// Shared by the commands.

/// The shipped scenario folder: $LOOPBENCH_SCENARIOS if set; else, for the binary in the build
/// folder it was built in only, the source tree's bench/scenarios; else the install's, found
/// from the executable's own location (<prefix>/bin/loopbench ->
/// <prefix>/share/loopbench/scenarios), so that an installed prefix can be moved.
std::string ScenarioDir();

/// The *.toml files of ScenarioDir(), sorted. Throws ConfigError naming the folder, how it was
/// chosen and LOOPBENCH_SCENARIOS if there is none (the folder is missing or holds none).
std::vector<std::filesystem::path> ShippedScenarios();

/// summary.json's "render" entry of a rendering into `run_dir`: video (ok | skipped |
/// failed), video_message, poster and frames (relative to the run folder), frame_count, plots.
nlohmann::ordered_json RenderSummaryJson(const RenderResult& result, const std::string& run_dir);
/// The "render" entry of a rendering that failed with `what` (a RenderError): a failed video.
nlohmann::ordered_json FailedRenderJson(const std::string& what);

/// The engines `--engine <engine>` selects for `scenario`: "" = the scenario's, "all" = every
/// engine of its model. Throws ConfigError for an engine the model does not have.
std::vector<std::string> EnginesFor(const Scenario& scenario, const std::string& engine);

}  // namespace lb
