// `loopbench render <run folder>`: re-renders a finished run. Poses come from the recorded
// joint states through the spec's kinematics; nothing is simulated again. The folder is rebuilt
// beside itself and swapped in, so no video, poster, frame or plot of an earlier rendering
// survives and an interrupted rendering leaves the folder as it was.

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench/app/commands.h"
#include "bench/core/error.h"
#include "bench/record/recorder.h"
#include "bench/run/evaluate.h"
#include "bench/run/exit_codes.h"
#include "bench/run/staged_output.h"
#include "models/registry.h"
#include "renders/render_error.h"
#include "renders/render_run.h"

namespace lb {
namespace {

/// What a run folder holds for rendering.
struct RunFolder {
  std::string dir;
  Scenario scenario;    ///< Its scenario.toml with the overrides, render.enabled = true.
  Recording recording;  ///< Its signals.csv.
  ModelSpec spec;       ///< Of the scenario's model (built from its parameters alone).
  UnitMap units;        ///< From its summary.json; none if that is missing or unreadable.
};

/// Throws ConfigError if `dir` is not a run folder or its model has no bodies.
RunFolder ReadRunFolder(const std::string& dir, const std::vector<std::string>& overrides) {
  const std::string toml_path = dir + "/scenario.toml";
  const std::string csv_path = dir + "/signals.csv";
  if (!std::filesystem::exists(toml_path) || !std::filesystem::exists(csv_path)) {
    throw ConfigError(dir +
                      ": not a run folder (needs scenario.toml and signals.csv, as "
                      "`loopbench run` writes them)");
  }
  RunFolder f;
  f.dir = dir;
  f.scenario = LoadScenario(toml_path, overrides);
  f.scenario.render.enabled = true;
  f.recording = ReadCsv(csv_path);
  const Scenario& s = f.scenario;
  const std::optional<ModelSpec> spec = ModelSpecOf(FindModel(s.model.type), s.model.params);
  if (!spec) throw ConfigError("model '" + s.model.type + "' has no bodies to render");
  f.spec = *spec;
  if (std::ifstream in(dir + "/summary.json"); in) {
    try {
      const nlohmann::json j = nlohmann::json::parse(in);
      for (const auto& [k, v] : j.at("units").items()) f.units[k] = v.get<std::string>();
    } catch (const std::exception&) {
      f.units.clear();
    }
  }
  return f;
}

/// Writes video.mp4, poster.png and plots/ into the folder.
RenderResult RenderRunFolder(const RunFolder& f) {
  const Scenario& s = f.scenario;
  RunRenderer renderer(f.spec,
                       WithControllerPlanes(s.render, s.controller.type, s.controller.params),
                       RunInfo{s.name, s.model.type, s.physics.engine, s.duration}, f.dir);
  renderer.SetFrames(ReconstructFrames(f.spec, f.recording, JointChannels(f.spec, f.recording),
                                       s.duration, s.physics.step, s.render.fps, s.render.speed));
  return renderer.Finish(f.recording, f.units);
}

/// What a rendering writes into a run folder: left out when the folder is rebuilt.
bool IsRenderOutput(const std::string& name) {
  return name == "video.mp4" || name == "poster.png" || name == "plots" || name == "frames";
}

/// Every entry of the run folder `from` but its rendering, into the empty folder `to`: hard
/// links where the file system allows (nothing is copied), else copies.
void LinkRunFiles(const std::filesystem::path& from, const std::filesystem::path& to) {
  namespace fs = std::filesystem;
  for (const fs::directory_entry& e : fs::directory_iterator(from)) {
    const std::string name = e.path().filename().string();
    if (IsRenderOutput(name)) continue;
    std::error_code ec;
    if (e.is_regular_file()) fs::create_hard_link(e.path(), to / name, ec);
    if (!e.is_regular_file() || ec) {
      fs::copy(e.path(), to / name, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    }
  }
}

/// summary.json of the folder `dir` with "render" set to `render`; left alone when it is
/// missing or not a JSON object.
void UpdateSummaryRender(const std::string& dir, const nlohmann::ordered_json& render) {
  std::ifstream in(dir + "/summary.json");
  if (!in) return;
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(in);
  } catch (const std::exception&) {
    return;
  }
  if (!j.is_object()) return;
  j["render"] = render;
  WriteFileAtomically(dir + "/summary.json", j.dump(2) + "\n");
}

}  // namespace

int RenderCommand(const std::string& folder, const std::vector<std::string>& overrides) {
  namespace fs = std::filesystem;
  RunFolder f = ReadRunFolder(folder, overrides);
  fs::path target = fs::path(folder).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();  // "out/s/bullet/"
  StagedOutput stage(target);
  LinkRunFiles(target, stage.dir());
  f.dir = stage.dir().string();
  RenderResult r;
  nlohmann::ordered_json render;
  try {
    r = RenderRunFolder(f);
    render = RenderSummaryJson(r, f.dir);
  } catch (const RenderError& e) {
    if (dynamic_cast<const GlUnavailableError*>(&e)) throw;  // no GL: a configuration error
    render = FailedRenderJson(e.what());
    r.video.state = VideoState::kFailed;
    r.video.message = render["video_message"].get<std::string>();
  }
  UpdateSummaryRender(f.dir, render);
  stage.Commit();
  fmt::print("{}: {}\n", folder, stage.Final(r.Summary()));
  Verdicts verdicts;
  verdicts.Judge(r.video.state != VideoState::kFailed, folder,
                 "video failed: " + stage.Final(r.video.message));
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace lb
