// `loopbench run` and `loopbench demo`: a scenario on one or more engines, its run folders
// (built beside OUT/<scenario>/ and swapped in when complete), the rendering of each run, parity
// against the reference, and the verdicts.

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench/app/commands.h"
#include "bench/core/error.h"
#include "bench/run/evaluate.h"
#include "bench/run/exit_codes.h"
#include "bench/run/parity.h"
#include "bench/run/runner.h"
#include "bench/run/staged_output.h"
#include "models/registry.h"
#include "renders/plots.h"
#include "renders/render_error.h"
#include "renders/render_run.h"

namespace lb {

std::vector<std::string> EnginesFor(const Scenario& s, const std::string& engine) {
  if (engine.empty()) return {s.physics.engine};
  const std::vector<std::string> engines = ModelEngines(FindModel(s.model.type));
  if (engine == "all") return engines;
  for (const std::string& e : engines) {
    if (e == engine) return {engine};
  }
  throw ConfigError(fmt::format("--engine {}: model '{}' has engines {} (or all)", engine,
                                s.model.type, fmt::join(engines, ", ")));
}

nlohmann::ordered_json RenderSummaryJson(const RenderResult& r, const std::string& run_dir) {
  const auto in_run_folder = [&](const std::string& path) {
    return std::filesystem::path(path).lexically_relative(run_dir).generic_string();
  };
  static const char* kStates[] = {"ok", "skipped", "failed"};
  nlohmann::ordered_json j;
  j["video"] = kStates[static_cast<int>(r.video.state)];
  j["video_message"] = r.video.message;
  if (!r.poster.empty()) j["poster"] = in_run_folder(r.poster);
  if (!r.frames_dir.empty()) j["frames"] = in_run_folder(r.frames_dir);
  j["frame_count"] = r.frames;
  j["plots"] = r.plots.size();
  return j;
}

nlohmann::ordered_json FailedRenderJson(const std::string& what) {
  return {{"video", "failed"}, {"video_message", "rendering failed: " + what}};
}

namespace {

/// Stores the body poses of one engine's run at the video's frame ticks; it only reads the
/// model, so it never changes the simulation.
struct FrameCapture {
  ModelSpec spec;                         ///< Of the run's model (for parity.mp4).
  std::unique_ptr<RunRenderer> renderer;  ///< Holds the stored frames.
  std::vector<Pose> poses;                ///< One per body: the hook's scratch.
  FrameHook hook;                         ///< Passed to RunScenario.
};

/// The capture for `engine`, built from the run's setup before the loop runs, so that bad
/// render options or a missing GL context fail here and not in the loop. Null when rendering
/// is off or the model has no bodies.
std::unique_ptr<FrameCapture> PrepareCapture(const Scenario& s, const RunSetup& setup,
                                             const std::string& engine,
                                             const std::string& run_dir) {
  if (!s.render.enabled) return nullptr;
  const ModelSpec* spec = setup.model->spec();
  if (!spec) return nullptr;
  auto capture = std::make_unique<FrameCapture>();
  capture->spec = *spec;
  capture->renderer = std::make_unique<RunRenderer>(
      *spec, WithControllerPlanes(s.render, s.controller.type, s.controller.params),
      RunInfo{s.name, s.model.type, engine, s.duration}, run_dir);
  capture->renderer->CheckChannels(setup.recorded);
  capture->hook.ticks = FrameTicks(s.duration, s.physics.step, s.render.fps, s.render.speed);
  capture->renderer->Reserve(capture->hook.ticks.size());
  capture->poses.resize(spec->bodies.size());
  FrameCapture* c = capture.get();
  capture->hook.on_frame = [c](double t, const Model& model) {
    model.GetBodyPoses(&c->poses);
    c->renderer->AddFrame(t, c->poses);
  };
  return capture;
}

/// One engine's run of a scenario. Held through a pointer: `summary.run` points at `result`.
struct EngineRun {
  std::unique_ptr<FrameCapture> capture;  ///< Null: not rendered, or no bodies to render.
  RunResult result;
  Summary summary;
};

std::unique_ptr<EngineRun> SimulateEngine(const Scenario& s, const std::string& engine,
                                          const std::string& run_dir, const ProgressFn& progress) {
  auto run = std::make_unique<EngineRun>();
  // One setup (model, controller, sources) serves the renderer's preparation and the run.
  RunSetup setup = BuildRun(s, engine);
  run->capture = PrepareCapture(s, setup, engine, run_dir);
  const FrameHook no_frames;
  const FrameHook& frames = run->capture ? run->capture->hook : no_frames;
  run->result = RunScenario(s, setup, progress, frames);
  run->summary = Evaluate(s, run->result);
  return run;
}

/// What rendering one run produced: summary.json's "render" entries and the console line.
struct RenderNote {
  nlohmann::ordered_json summary;  ///< Summary::render.
  std::string line;                ///< Printed after "    render: ".
};

/// Renders `run` into `run_dir`: video, poster and plots from its capture, or the plots
/// alone for a model without bodies (an LTI plant). Nothing when rendering is off. A
/// rendering resource that fails (RenderError) is a failed video, not an error of the run.
std::optional<RenderNote> RenderEngineRun(const Scenario& s, const EngineRun& run,
                                          const std::string& run_dir) {
  RenderNote note;
  if (run.capture) {
    try {
      const RenderResult r =
          run.capture->renderer->Finish(run.result.recording, run.summary.units);
      note.summary = RenderSummaryJson(r, run_dir);
      note.line = r.Summary();
    } catch (const RenderError& e) {
      note.summary = FailedRenderJson(e.what());
      note.line = note.summary["video_message"].get<std::string>();
    }
    return note;
  }
  if (!s.render.enabled) return std::nullopt;
  note.summary["video"] = "skipped";
  note.summary["video_message"] = "model '" + s.model.type + "' has no bodies to render";
  try {
    const std::vector<std::string> plots =
        s.render.plots
            ? WritePlots(run.result.recording, run.summary.units, run_dir + "/plots", s.name)
            : std::vector<std::string>{};
    note.summary["plots"] = plots.size();
    note.line = fmt::format("model '{}' has no bodies: no video; {} plot files", s.model.type,
                            plots.size());
  } catch (const RenderError& e) {
    note.summary["plots"] = 0;
    note.summary["plots_error"] = e.what();
    note.line = fmt::format("model '{}' has no bodies: no video; plots failed: {}", s.model.type,
                            e.what());
  }
  return note;
}

/// parity.mp4 (the engines side by side) when at least one of several engines was captured.
std::optional<RenderResult> RenderParityVideo(const Scenario& s,
                                              const std::vector<std::unique_ptr<EngineRun>>& runs,
                                              const std::string& dir) {
  if (runs.size() < 2) return std::nullopt;
  const FrameCapture* first = nullptr;
  std::vector<ParityInput> inputs;
  for (const auto& run : runs) {
    if (!run->capture) continue;
    if (!first) first = run->capture.get();
    inputs.push_back(
        {run->result.engine, &run->capture->renderer->frames(), &run->result.recording});
  }
  if (!first) return std::nullopt;
  return RenderParity(first->spec,
                      WithControllerPlanes(s.render, s.controller.type, s.controller.params),
                      RunInfo{s.name, s.model.type, "", s.duration}, inputs,
                      dir + "/parity.mp4", runs.front()->summary.units);
}

/// Every other engine against the reference run; none without a reference and another engine.
std::optional<std::vector<EngineParity>> ParityOf(
    const Scenario& s, const std::vector<std::unique_ptr<EngineRun>>& runs) {
  const RunResult* ref = nullptr;
  std::vector<const RunResult*> others;
  for (const auto& run : runs) {
    if (run->result.engine == "reference") {
      ref = &run->result;
    } else {
      others.push_back(&run->result);
    }
  }
  if (!ref || others.empty()) return std::nullopt;
  return CompareWithReference(*ref, others, s.report.parity_tolerance);
}

void PrintParity(const std::vector<EngineParity>& parity, double tolerance) {
  for (const EngineParity& p : parity) {
    int failed = 0;
    for (const ChannelParity& c : p.channels) failed += !c.passed;
    fmt::print("  parity {} vs reference: {} ({}/{} channels in the {:g} tube)\n", p.engine,
               p.passed ? "pass" : "FAIL", p.channels.size() - failed, p.channels.size(),
               tolerance);
  }
}

/// The progress line of `engine` on stderr, shown only on a terminal.
ProgressFn TerminalProgress(const std::string& engine) {
  if (!isatty(STDERR_FILENO)) return [](double) {};
  return [engine](double f) {
    fmt::print(stderr, "\r  {:<10} {:3.0f} %", engine, 100 * f);
    std::fflush(stderr);
  };
}

void ClearTerminalProgress() {
  if (isatty(STDERR_FILENO)) fmt::print(stderr, "\r{:30}\r", "");
}

/// The entries of OUT/<scenario>/ that describe the engine folders beside them: replaced by
/// a run of several engines, removed by a run of one (README "Output folders").
const std::vector<std::string> kParityFiles = {"parity.md", "parity.json", "parity.mp4"};

/// Runs `s` on the engines `engine` selects into OUT/<scenario>/: per engine the run folder
/// <engine>/ (rendered when [render] is enabled) and its line; with several engines parity.mp4
/// (when rendered), parity.md and parity.json. Everything is built beside OUT/<scenario>/ and
/// committed when complete: each engine folder replaces its namesake as a whole, and parity.*
/// is replaced, or removed when this run has none. Returns the verdicts: every run, every
/// parity comparison, every video.
Verdicts RunOnEngines(const Scenario& s, const std::string& engine, const std::string& out) {
  const std::vector<std::string> engines = EnginesFor(s, engine);
  StagedOutput stage(out + "/" + s.name);
  const std::string dir = stage.dir().string();
  Verdicts verdicts;
  std::vector<std::unique_ptr<EngineRun>> runs;
  fmt::print("{}: {}\n", s.name, s.source_file);
  for (const std::string& e : engines) {
    const std::string run_dir = dir + "/" + e;
    std::unique_ptr<EngineRun> run = SimulateEngine(s, e, run_dir, TerminalProgress(e));
    ClearTerminalProgress();
    WriteRunFolder(s, run->summary, run_dir);
    fmt::print("  {}\n", OneLineResult(run->summary));
    if (std::optional<RenderNote> note = RenderEngineRun(s, *run, run_dir)) {
      for (const char* k : {"video_message", "plots_error"}) {  // where the files will be
        if (note->summary.contains(k)) {
          note->summary[k] = stage.Final(note->summary[k].get<std::string>());
        }
      }
      run->summary.render = note->summary;
      WriteRunFolder(s, run->summary, run_dir);
      fmt::print("    render: {}\n", stage.Final(note->line));
    }
    JudgeRun(run->summary, s.name + "/" + e, &verdicts);
    runs.push_back(std::move(run));
  }
  try {
    if (const std::optional<RenderResult> video = RenderParityVideo(s, runs, dir)) {
      fmt::print("  parity video: {}\n", stage.Final(video->Summary()));
      if (video->video.state != VideoState::kSkipped) {
        verdicts.Judge(video->video.state == VideoState::kOk, s.name + "/parity.mp4",
                       "video failed: " + stage.Final(video->video.message));
      }
    }
  } catch (const RenderError& e) {
    verdicts.Fail(s.name + "/parity.mp4", std::string("rendering failed: ") + e.what());
  }
  if (const auto parity = ParityOf(s, runs)) {
    WriteParity(*parity, s.name, s.report.parity_tolerance, dir);
    PrintParity(*parity, s.report.parity_tolerance);
    JudgeParity(*parity, s.name, s.report.parity_tolerance, &verdicts);
  }
  stage.CommitEntries(kParityFiles);
  fmt::print("  -> {}/\n", stage.target().string());
  return verdicts;
}

}  // namespace

int RunCommand(const RunArgs& args) {
  if (args.render && args.no_render) {
    throw ConfigError("--render and --no-render: give one of them");
  }
  std::vector<std::string> overrides = args.overrides;
  if (args.render) overrides.push_back("render.enabled=true");
  if (args.no_render) overrides.push_back("render.enabled=false");
  const Verdicts verdicts =
      RunOnEngines(LoadScenario(args.scenario_path, overrides), args.engine, args.out_dir);
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

int DemoCommand(const std::string& out_dir, bool no_render) {
  Verdicts verdicts;
  for (const std::filesystem::path& p : ShippedScenarios()) {
    // The demo renders (video, poster, plots) unless --no-render is given.
    const Scenario s =
        LoadScenario(p.string(), {no_render ? "render.enabled=false" : "render.enabled=true"});
    if (std::find(s.tags.begin(), s.tags.end(), "demo") == s.tags.end()) continue;
    verdicts.Add(RunOnEngines(s, "all", out_dir));
  }
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace lb
