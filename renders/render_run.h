#pragma once
/// Rendering a run: the frame-timing rule, stored frames, the frame composer (scene tiles +
/// trace panel + caption), and the high-level calls the runner and `loopbench render` use:
/// RunRenderer (video.mp4, poster.png, frames/, plots/) and RenderParity (parity.mp4).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "models/model_spec.h"
#include "renders/image.h"
#include "renders/overlay.h"
#include "renders/render_options.h"
#include "renders/scene.h"
#include "renders/signal_groups.h"
#include "renders/video.h"

namespace lb {

class GlContext;

/// The physics ticks the video frames show. Frame i is shown at video time i / fps and
/// shows simulated time i * speed / fps, rounded to the nearest tick k_i (t = k_i * step, so
/// |k_i * step - i * speed / fps| <= step / 2); ticks past the last tick of `duration` are
/// clamped to it. There are floor(duration * fps / speed) frames (at least one), so the
/// video lasts duration / speed seconds. Throws ConfigError for step, fps or speed <= 0 or
/// a negative duration.
std::vector<int64_t> FrameTicks(double duration, double step, double fps, double speed);

/// Body poses at frame times, stored flat (frames x bodies).
class FrameSequence {
 public:
  FrameSequence() = default;
  explicit FrameSequence(int bodies) : bodies_(bodies) {}
  /// Preallocates `frames` frames: Add() then does not allocate (safe in the step loop).
  void Reserve(size_t frames);
  /// Appends the poses (one per body) at simulated time `t` (s).
  void Add(double t, const std::vector<Pose>& poses);
  size_t size() const { return times_.size(); }
  bool empty() const { return times_.empty(); }
  int bodies() const { return bodies_; }
  double time(size_t i) const { return times_[i]; }
  /// Frame i's poses into `out` (resized to bodies()).
  void Get(size_t i, std::vector<Pose>* out) const;

 private:
  int bodies_ = 0;
  std::vector<double> times_;
  std::vector<Pose> poses_;
};

/// The joint coordinate channel of every joint, for re-rendering from a recording:
/// x/<joint>/angle (truth) if recorded, else y/<joint>/angle ("position" instead of "angle"
/// for a prismatic joint). Throws ConfigError naming the joints without either and listing the
/// recorded channels.
std::vector<std::string> JointChannels(const ModelSpec& spec, const Recording& rec);

/// Body poses at every recording row: lb::ForwardKinematics of the recorded joint
/// coordinates (`joint_channels[j]` for joint j).
std::vector<std::vector<Pose>> ReconstructPoses(const ModelSpec& spec, const Recording& rec,
                                                const std::vector<std::string>& joint_channels);

/// Frames at FrameTicks(duration, step, fps, speed) times from a recording, the joint
/// coordinates interpolated linearly between rows (held outside them), through the spec's
/// kinematics: what `loopbench render <run folder>` draws without re-simulating.
FrameSequence ReconstructFrames(const ModelSpec& spec, const Recording& rec,
                                const std::vector<std::string>& joint_channels, double duration,
                                double step, double fps, double speed);

/// What every road ribbon of `spec` shows: its disturbance channel from `rec`
/// (RecordedRoadProfile). A road whose channel `rec` lacks is drawn flat and a note naming the
/// channel is appended to `notes` (the render summary prints it).
std::vector<RoadProfile> RoadProfiles(const ModelSpec& spec, const Recording& rec,
                                      std::vector<std::string>* notes);

/// The spec point index of every render.trace name. Throws ConfigError naming
/// render.trace[i] and the unknown name, and listing the model's points, when a name is not a
/// PointSpec of `spec`.
std::vector<int> TracePoints(const ModelSpec& spec, const RenderOptions& options);

/// The world path of spec point `point` up to simulated time `t` (s): the recorded truth
/// x/<name>/x, x/<name>/y, x/<name>/z at every row with time <= t when `rec` has all three
/// (every recorded tick between the frames), followed by `current` (the frame's own position);
/// an empty result when `rec` lacks them (the caller accumulates frame positions instead).
/// Rows closer than `min_step` (m) to the last kept point are skipped.
std::vector<Eigen::Vector3d> RecordedPointPath(const ModelSpec& spec, int point,
                                               const Recording* rec, double t,
                                               const Eigen::Vector3d& current, double min_step);

/// The run a video shows.
struct RunInfo {
  std::string scenario;  ///< Scenario name (caption, plot titles).
  std::string model;     ///< Model type, e.g. "scara".
  std::string engine;    ///< Engine name, e.g. "bullet".
  double duration = 0;   ///< s of simulated time: the end of the trace panel's time axis
                         ///< (0: the recording's last time).
};

/// Composes frames: one scene per tile side by side (one tile normally, one per engine for
/// parity), the trace panel on the right and the caption, into an RGBA image.
/// Needs a current GL context for its life.
class FrameComposer {
 public:
  /// `options` must be valid (RenderOptions::Validate). Tiles share one camera, framed for
  /// the tile's aspect unless options set eye/target. `roads[i]`: what spec.roads[i] shows
  /// (RoadProfiles; missing = flat), the same in every tile.
  FrameComposer(const ModelSpec& spec, const RenderOptions& options, int tiles = 1,
                std::vector<RoadProfile> roads = {});
  ~FrameComposer();

  /// The trace panel (null: none; the scene then takes the full width).
  void SetPanel(std::unique_ptr<TracePanel> panel);
  void SetCaption(const CaptionInfo& caption) { caption_ = caption; }
  /// Labels drawn under each tile (engine names in parity videos).
  void SetTileLabels(std::vector<std::string> labels) { tile_labels_ = std::move(labels); }
  /// The recording of each tile, for render.trace: a point's path then follows every
  /// recorded row of x/<point>/x|y|z up to the frame's time; without them (or without a
  /// recording) the path joins the positions of the frames composed so far.
  void SetTraceRecordings(std::vector<const Recording*> recordings) {
    trace_recordings_ = std::move(recordings);
  }

  /// Renders the frame at simulated time `t` with `tile_poses[i]` for tile i into `out`.
  /// With options.overlay false and one tile this is the scene alone.
  void Compose(double t, const std::vector<const std::vector<Pose>*>& tile_poses, Image* out);

  SceneRenderer& scene() { return *scene_; }
  /// Where tile i sits in the frame.
  Viewport tile_viewport(int i) const;
  int width() const { return width_; }
  int height() const { return height_; }
  /// Notes for the report (e.g. "no font: text omitted").
  const std::vector<std::string>& notes() const { return notes_; }

 private:
  void Layout();
  // Fills the scene's polylines with tile i's traces up to time t.
  void UpdateTraces(int tile, double t, const std::vector<Pose>& poses);

  RenderOptions options_;
  int width_, height_, tiles_;
  std::unique_ptr<SceneRenderer> scene_;
  std::unique_ptr<RenderTarget> target_;
  std::unique_ptr<FontAtlas> font_;
  std::unique_ptr<Canvas> canvas_;
  std::unique_ptr<TracePanel> panel_;
  // The panel's unchanging layer, and that layer with the traces drawn so far (up to
  // drawn_t_): each frame only adds the new piece of every trace.
  std::unique_ptr<RenderTarget> panel_static_, panel_traces_;
  double drawn_t_ = -1;
  CaptionInfo caption_;
  std::vector<std::string> tile_labels_;
  std::vector<std::string> notes_;
  std::vector<Pose> no_poses_;  // for tiles given no poses
  ModelSpec spec_;
  std::vector<int> trace_points_;                          // spec point per render.trace name
  std::vector<const Recording*> trace_recordings_;         // per tile (may be shorter)
  std::vector<std::vector<std::vector<Eigen::Vector3d>>> frame_paths_;  // [tile][trace]
  std::vector<double> frame_path_t_;                       // per tile: last time added
  FontSizes fonts_;
  PixelRect panel_rect_;
  int scene_width_ = 0;
  bool user_camera_ = false;
};

/// What rendering a run produced.
struct RenderResult {
  VideoStatus video;               ///< video.mp4 (or parity.mp4): ok, skipped or failed.
  std::string poster;              ///< poster.png path, "" if none.
  int frames = 0;                  ///< Frames rendered.
  std::string frames_dir;          ///< frames/ when written (asked for, or no ffmpeg).
  std::vector<std::string> plots;  ///< plots/*.png and *.svg.
  std::vector<std::string> notes;  ///< Warnings and explanations for the report.
  double wall_s = 0;               ///< Wall time of rendering + encoding.
  std::string gl;                  ///< GL context description.
  /// One line per item, for the CLI and the run report.
  std::string Summary() const;
};

/// Renders one run into its folder: video.mp4 (through video.mp4.partial), poster.png,
/// frames/ (when `options.frames`, or when ffmpeg is missing so the frames are not lost) and
/// plots/ (when `options.plots`).
///
///   RunRenderer renderer(spec, scenario.render, info, run_dir);   // before the loop
///   renderer.CheckChannels(recorded_channels);                    // bad render.signals
///   renderer.Reserve(ticks.size());
///   ... in the loop at tick ticks[i]: model.GetBodyPoses(&poses); renderer.AddFrame(t, poses);
///   RenderResult r = renderer.Finish(recording, units);           // after the loop
///
/// Frames are only stored during the run (no GL in the step loop) and rendered by Finish(),
/// when the whole recording is known: the trace panel's axes are then fixed from the start.
class RunRenderer {
 public:
  /// Validates `options` (ConfigError), creates `dir` and the GL context (GlUnavailableError
  /// when there is none: fail before simulating). The context is left detached, so Finish()
  /// may run on any thread (one at a time).
  RunRenderer(const ModelSpec& spec, const RenderOptions& options, RunInfo info, std::string dir);
  ~RunRenderer();

  /// Throws ConfigError if render.signals names a channel not in `recorded`, or if a road
  /// ribbon of the spec shows a disturbance channel not in `recorded` (before the run: a
  /// recording without it could only show a flat road).
  void CheckChannels(const std::vector<Channel>& recorded) const;
  void Reserve(size_t frames) { frames_.Reserve(frames); }
  /// Stores the poses (one per spec body) at simulated time `t`; allocation-free after
  /// Reserve(). No rendering happens here.
  void AddFrame(double t, const std::vector<Pose>& poses) { frames_.Add(t, poses); }
  /// Replaces the stored frames (re-rendering from a recording).
  void SetFrames(FrameSequence frames) { frames_ = std::move(frames); }
  const FrameSequence& frames() const { return frames_; }

  /// Renders and encodes every stored frame, writes the poster, frames and plots. A missing
  /// or failing ffmpeg, and plots that cannot be written, are reported in the result, never
  /// thrown. Throws ConfigError for render.signals not in `rec` (CheckChannels() catches that
  /// before the run) and RenderError if a GL resource or the poster cannot be made. A road
  /// whose disturbance `rec` lacks (a re-render of a recording without it) is drawn flat, with
  /// a note in the result.
  RenderResult Finish(const Recording& rec, const UnitMap& units = {});

 private:
  ModelSpec spec_;
  RenderOptions options_;
  RunInfo info_;
  std::string dir_;
  std::unique_ptr<GlContext> context_;
  FrameSequence frames_;
};

/// One engine's run in a parity video.
struct ParityInput {
  std::string engine;
  const FrameSequence* frames = nullptr;  ///< Its stored frames (RunRenderer::frames()).
  const Recording* recording = nullptr;
};

/// `--engine all`: the engines side by side in one frame (each scene at its share of the
/// width, labelled), one trace panel with each engine's outputs in its colour over the
/// shared reference, encoded to `path` (parity.mp4). Frames are matched by index (the
/// engines share FrameTicks); an engine that stopped early holds its last pose.
RenderResult RenderParity(const ModelSpec& spec, const RenderOptions& options, const RunInfo& info,
                          const std::vector<ParityInput>& engines, const std::string& path,
                          const UnitMap& units = {});

}  // namespace lb
