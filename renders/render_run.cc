#include "renders/render_run.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>

#include "bench/core/error.h"
#include "models/kinematics.h"
#include "renders/gl_context.h"
#include "renders/plots.h"
#include "renders/render_error.h"

namespace lb {

std::vector<int64_t> FrameTicks(double duration, double step, double fps, double speed) {
  if (!(step > 0) || !(fps > 0) || !(speed > 0) || !(duration >= 0)) {
    throw ConfigError(
        fmt::format("frame ticks: need step > 0, fps > 0, speed > 0 and "
                    "duration >= 0 (got step {:g} s, fps {:g}, speed {:g}, "
                    "duration {:g} s)",
                    step, fps, speed, duration));
  }
  const int64_t frames =
      std::max<int64_t>(1, static_cast<int64_t>(std::floor(duration * fps / speed + 1e-9)));
  const int64_t last_tick = static_cast<int64_t>(std::floor(duration / step + 1e-9));
  std::vector<int64_t> ticks(frames);
  for (int64_t i = 0; i < frames; ++i) {
    // t_i = i * speed / fps, by multiplication (never accumulated).
    const double t = static_cast<double>(i) * speed / fps;
    ticks[i] = std::min(last_tick, static_cast<int64_t>(std::llround(t / step)));
  }
  return ticks;
}

void FrameSequence::Reserve(size_t frames) {
  times_.reserve(frames);
  poses_.reserve(frames * bodies_);
}

void FrameSequence::Add(double t, const std::vector<Pose>& poses) {
  times_.push_back(t);
  for (int b = 0; b < bodies_; ++b) {
    poses_.push_back(b < static_cast<int>(poses.size()) ? poses[b] : Pose{});
  }
}

void FrameSequence::Get(size_t i, std::vector<Pose>* out) const {
  out->resize(bodies_);
  for (int b = 0; b < bodies_; ++b) (*out)[b] = poses_[i * bodies_ + b];
}

std::vector<std::string> JointChannels(const ModelSpec& spec, const Recording& rec) {
  std::vector<std::string> out;
  std::string missing;
  for (const JointSpec& j : spec.joints) {
    const std::string quantity = PositionQuantity(j.type);
    const std::string x = "x/" + j.name + "/" + quantity, y = "y/" + j.name + "/" + quantity;
    if (FindChannel(rec, x) >= 0) {
      out.push_back(x);
    } else if (FindChannel(rec, y) >= 0) {
      out.push_back(y);
    } else {
      missing += (missing.empty() ? "" : ", ") + j.name;
    }
  }
  if (!missing.empty()) {
    std::string known;
    for (const Channel& c : rec.channels) known += (known.empty() ? "" : ", ") + c.name;
    throw ConfigError(fmt::format(
        "cannot re-render: no x/<joint>/<angle|position> or y/<joint>/<angle|position> recorded "
        "for {} (record them: "
        "[record] channels = [\"x/*\"] or []); recorded: {}",
        missing, known.empty() ? "(none)" : known));
  }
  return out;
}

namespace {

std::vector<int> JointColumns(const ModelSpec& spec, const Recording& rec,
                              const std::vector<std::string>& joint_channels) {
  if (joint_channels.size() != spec.joints.size()) {
    throw ConfigError(fmt::format("re-render: {} joint channels given for {} joints",
                                  joint_channels.size(), spec.joints.size()));
  }
  std::vector<int> cols;
  for (const std::string& name : joint_channels) {
    const int c = FindChannel(rec, name);
    if (c < 0) throw ConfigError(fmt::format("re-render: channel '{}' is not recorded", name));
    cols.push_back(c);
  }
  return cols;
}

}  // namespace

std::vector<std::vector<Pose>> ReconstructPoses(const ModelSpec& spec, const Recording& rec,
                                                const std::vector<std::string>& joint_channels) {
  const std::vector<int> cols = JointColumns(spec, rec, joint_channels);
  std::vector<std::vector<Pose>> out(rec.rows());
  Eigen::VectorXd q(spec.num_joints());
  for (size_t r = 0; r < rec.rows(); ++r) {
    for (int j = 0; j < spec.num_joints(); ++j) q[j] = rec.columns[cols[j]][r];
    out[r] = ForwardKinematics(spec, q);
  }
  return out;
}

FrameSequence ReconstructFrames(const ModelSpec& spec, const Recording& rec,
                                const std::vector<std::string>& joint_channels, double duration,
                                double step, double fps, double speed) {
  const std::vector<int> cols = JointColumns(spec, rec, joint_channels);
  FrameSequence frames(static_cast<int>(spec.bodies.size()));
  if (rec.rows() == 0) return frames;
  const std::vector<int64_t> ticks = FrameTicks(duration, step, fps, speed);
  frames.Reserve(ticks.size());
  Eigen::VectorXd q(spec.num_joints());
  std::vector<Pose> poses(spec.bodies.size());
  for (int64_t k : ticks) {
    const double t = static_cast<double>(k) * step;
    // Linear interpolation between the rows around t, held beyond the ends.
    const auto it = std::upper_bound(rec.time.begin(), rec.time.end(), t);
    const size_t hi = std::min<size_t>(it - rec.time.begin(), rec.rows() - 1);
    const size_t lo = hi > 0 ? hi - 1 : 0;
    const double t0 = rec.time[lo], t1 = rec.time[hi];
    const double a = t1 > t0 ? std::clamp((t - t0) / (t1 - t0), 0.0, 1.0) : 0.0;
    for (int j = 0; j < spec.num_joints(); ++j) {
      const double v0 = rec.columns[cols[j]][lo], v1 = rec.columns[cols[j]][hi];
      q[j] = v0 + a * (v1 - v0);
    }
    ForwardKinematicsInto(spec, q, &poses);
    frames.Add(t, poses);
  }
  return frames;
}

std::vector<int> TracePoints(const ModelSpec& spec, const RenderOptions& options) {
  std::vector<int> out;
  for (size_t i = 0; i < options.trace.size(); ++i) {
    const std::string& name = options.trace[i];
    int found = -1;
    for (size_t p = 0; p < spec.points.size(); ++p) {
      if (spec.points[p].name == name) found = static_cast<int>(p);
    }
    if (found < 0) {
      std::string known;
      for (const PointSpec& p : spec.points) known += (known.empty() ? "" : ", ") + p.name;
      throw ConfigError(fmt::format(
          "render.trace[{}] = \"{}\": model '{}' has no point of that name; its points "
          "(PointSpec, traced from their body poses): {}",
          i, name, spec.name, known.empty() ? "(none: this model cannot draw traces)" : known));
    }
    out.push_back(found);
  }
  return out;
}

std::vector<Eigen::Vector3d> RecordedPointPath(const ModelSpec& spec, int point,
                                               const Recording* rec, double t,
                                               const Eigen::Vector3d& current, double min_step) {
  std::vector<Eigen::Vector3d> path;
  if (!rec || point < 0 || point >= static_cast<int>(spec.points.size())) return path;
  const std::string& name = spec.points[point].name;
  const int cx = FindChannel(*rec, "x/" + name + "/x");
  const int cy = FindChannel(*rec, "x/" + name + "/y");
  const int cz = FindChannel(*rec, "x/" + name + "/z");
  if (cx < 0 || cy < 0 || cz < 0) return path;
  for (size_t r = 0; r < rec->rows() && rec->time[r] <= t + 1e-12; ++r) {
    const Eigen::Vector3d p(rec->columns[cx][r], rec->columns[cy][r], rec->columns[cz][r]);
    if (!p.allFinite()) continue;
    if (!path.empty() && (p - path.back()).norm() < min_step) continue;
    path.push_back(p);
  }
  path.push_back(current);
  return path;
}

// ---- FrameComposer ----

FrameComposer::FrameComposer(const ModelSpec& spec, const RenderOptions& options, int tiles,
                             std::vector<RoadProfile> roads)
    : options_(options),
      width_(options.width()),
      height_(options.height()),
      tiles_(std::max(1, tiles)) {
  SceneStyle style;
  style.background =
      Eigen::Vector3d(options.background[0], options.background[1], options.background[2]);
  style.ground = options.ground;
  style.grid = options.ground;
  style.axes = options.axes;
  style.shadows = options.shadows;
  if (!options.up.empty()) style.up = Eigen::Vector3d(options.up[0], options.up[1], options.up[2]);
  for (const PlaneVisual& plane : options.planes) {
    ScenePlane p;
    p.point = Eigen::Vector3d(plane.point[0], plane.point[1], plane.point[2]);
    p.normal = Eigen::Vector3d(plane.normal[0], plane.normal[1], plane.normal[2]);
    p.size = plane.size;
    p.rgba = Eigen::Vector4d(plane.rgba[0], plane.rgba[1], plane.rgba[2], plane.rgba[3]);
    style.planes.push_back(p);
  }
  spec_ = spec;
  trace_points_ = TracePoints(spec, options);
  frame_paths_.assign(tiles_, std::vector<std::vector<Eigen::Vector3d>>(trace_points_.size()));
  frame_path_t_.assign(tiles_, -std::numeric_limits<double>::infinity());
  scene_ = std::make_unique<SceneRenderer>(spec, width_, height_, options.antialias, style,
                                           std::move(roads));
  if (options.antialias > 1 && scene_->samples() < options.antialias) {
    notes_.push_back(fmt::format("render.antialias = {} reduced to {} (this GL's maximum)",
                                 options.antialias, scene_->samples()));
  }
  target_ = std::make_unique<RenderTarget>(width_, height_, 0);
  fonts_ = FontSizesFor(height_);
  if (options_.overlay || tiles_ > 1) {
    std::vector<int> sizes = {fonts_.small, fonts_.normal, fonts_.large};
    std::sort(sizes.begin(), sizes.end());
    sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
    std::string why;
    font_ = FontAtlas::Build(sizes, &why);
    if (!font_) notes_.push_back("overlay text omitted: " + why);
  }
  canvas_ = std::make_unique<Canvas>(font_.get());
  user_camera_ = !options_.eye.empty() || !options_.target.empty() || !options_.up.empty() ||
                 options_.fov_deg > 0;
  Layout();
}

FrameComposer::~FrameComposer() = default;

void FrameComposer::SetPanel(std::unique_ptr<TracePanel> panel) {
  panel_ = std::move(panel);
  if (panel_ && panel_->empty()) panel_.reset();
  Layout();
}

void FrameComposer::Layout() {
  const bool panel = options_.overlay && panel_;
  int panel_w = panel ? static_cast<int>(std::lround(0.36 * width_)) : 0;
  panel_w -= panel_w % 2;
  scene_width_ = width_ - panel_w;
  panel_rect_ = PixelRect{scene_width_, 0, panel_w, height_};
  panel_static_.reset();
  panel_traces_.reset();
  const Viewport tile = tile_viewport(0);
  const SceneBounds& b = scene_->bounds();
  Camera cam = FrameBounds(b, tile.aspect());
  if (user_camera_) {
    if (options_.fov_deg > 0) cam = FrameBounds(b, tile.aspect(), options_.fov_deg);
    if (!options_.target.empty()) {
      const Eigen::Vector3d target(options_.target[0], options_.target[1], options_.target[2]);
      cam.eye += target - cam.target;
      cam.target = target;
    }
    if (!options_.eye.empty())
      cam.eye = Eigen::Vector3d(options_.eye[0], options_.eye[1], options_.eye[2]);
    if (!options_.up.empty())
      cam.up = Eigen::Vector3d(options_.up[0], options_.up[1], options_.up[2]);
    FitClipPlanes(b, &cam);
  }
  scene_->SetCamera(cam);
}

Viewport FrameComposer::tile_viewport(int i) const {
  const int w = scene_width_ / tiles_;
  const int x = i * w;
  // The last tile takes the rounding remainder.
  return Viewport{x, 0, i == tiles_ - 1 ? scene_width_ - x : w, height_};
}

void FrameComposer::UpdateTraces(int tile, double t, const std::vector<Pose>& poses) {
  std::vector<ScenePolyline>& lines = scene_->polylines();
  lines.resize(trace_points_.size());
  if (t < frame_path_t_[tile]) {
    for (auto& path : frame_paths_[tile]) path.clear();  // time went back: a new pass
  }
  frame_path_t_[tile] = t;
  const Recording* rec =
      tile < static_cast<int>(trace_recordings_.size()) ? trace_recordings_[tile] : nullptr;
  const double min_step = 1e-4 * std::max(scene_->bounds().radius(), 1e-3);
  for (size_t k = 0; k < trace_points_.size(); ++k) {
    const PointSpec& point = spec_.points[trace_points_[k]];
    const Pose body = point.body >= 0 && point.body < static_cast<int>(poses.size())
                          ? poses[point.body]
                          : Pose{};
    const Eigen::Vector3d current = body.Apply(point.point);
    ScenePolyline& line = lines[k];
    line.rgba = Eigen::Vector4d(options_.trace_rgba[0], options_.trace_rgba[1],
                                options_.trace_rgba[2], options_.trace_rgba[3]);
    line.width_px = options_.trace_width;
    line.points = RecordedPointPath(spec_, trace_points_[k], rec, t, current, min_step);
    if (line.points.empty()) {
      std::vector<Eigen::Vector3d>& path = frame_paths_[tile][k];
      path.push_back(current);
      line.points = path;
    }
  }
}

void FrameComposer::Compose(double t, const std::vector<const std::vector<Pose>*>& tile_poses,
                            Image* out) {
  for (int i = 0; i < tiles_; ++i) {
    const std::vector<Pose>& poses =
        i < static_cast<int>(tile_poses.size()) && tile_poses[i] ? *tile_poses[i] : no_poses_;
    if (!trace_points_.empty()) UpdateTraces(i, t, poses);
    scene_->Draw(poses, target_.get(), tile_viewport(i), t);
  }
  const FontSizes& f = fonts_;
  const bool cached_panel = options_.overlay && panel_ && !panel_->scrolling();
  if (cached_panel) {
    if (!panel_static_) {
      panel_static_ = std::make_unique<RenderTarget>(width_, height_, 0);
      panel_traces_ = std::make_unique<RenderTarget>(width_, height_, 0);
      canvas_->Begin(width_, height_);
      panel_->DrawStatic(canvas_.get(), panel_rect_, f);
      canvas_->Flush(panel_static_.get());
      drawn_t_ = -1;
      CopyRect(*panel_static_, panel_rect_, *panel_traces_, panel_rect_.x, panel_rect_.y, false);
    }
    if (t < drawn_t_) {
      // Time went back (a new pass): start the traces over.
      CopyRect(*panel_static_, panel_rect_, *panel_traces_, panel_rect_.x, panel_rect_.y, false);
      drawn_t_ = -1;
    }
    canvas_->Begin(width_, height_);
    panel_->DrawTraces(canvas_.get(), panel_rect_, drawn_t_, t, f);
    canvas_->Flush(panel_traces_.get());
    drawn_t_ = t;
    CopyRect(*panel_traces_, panel_rect_, *target_, panel_rect_.x, panel_rect_.y, false);
  }
  canvas_->Begin(width_, height_);
  if (options_.overlay) {
    // Axis names at the tips of the world axes.
    const double len = scene_->axis_length();
    if (len > 0) {
      const Eigen::Vector3d tips[3] = {scene_->AxisTip(0), scene_->AxisTip(1),
                                       scene_->AxisTip(2)};
      const Rgba colours[3] = {
          {0.75f, 0.16f, 0.14f, 1}, {0.13f, 0.52f, 0.20f, 1}, {0.17f, 0.29f, 0.75f, 1}};
      const char* names[3] = {"x", "y", "z"};
      for (int i = 0; i < tiles_; ++i) {
        const Viewport vp = tile_viewport(i);
        for (int a = 0; a < 3; ++a) {
          const Eigen::Vector4d p = ProjectToViewport(scene_->camera(), vp, tips[a]);
          if (p.w() <= 0 || p.x() < vp.x || p.x() > vp.x + vp.width) continue;
          if (scene_->HiddenByFixedVisuals(tips[a])) continue;
          canvas_->Text(static_cast<float>(p.x()), static_cast<float>(p.y() + 0.35 * f.small),
                        names[a], FontFace::kBold, f.small, colours[a], Align::kCenter);
        }
      }
    }
    DrawCaption(canvas_.get(), PixelRect{0, 0, scene_width_, height_}, caption_, t, f);
    if (cached_panel) {
      panel_->DrawDynamic(canvas_.get(), panel_rect_, t, f);
    } else if (panel_) {
      panel_->Draw(canvas_.get(), panel_rect_, t, f);
    }
  }
  if (tiles_ > 1) {
    for (int i = 0; i < tiles_; ++i) {
      const Viewport vp = tile_viewport(i);
      if (i > 0) canvas_->FillRect(vp.x, 0, 1, height_, Rgba{0.70f, 0.72f, 0.76f, 1});
      if (i < static_cast<int>(tile_labels_.size())) {
        const float tw = canvas_->TextWidth(tile_labels_[i], FontFace::kBold, f.large);
        const float cx = vp.x + 0.5f * vp.width, by = height_ - 0.8f * f.large;
        canvas_->FillRect(cx - 0.5f * tw - 0.5f * f.normal, by - 1.25f * f.large, tw + f.normal,
                          1.7f * f.large, Rgba{1, 1, 1, 0.78f});
        canvas_->Text(cx, by, tile_labels_[i], FontFace::kBold, f.large, PaletteColor(i),
                      Align::kCenter);
      }
    }
  }
  canvas_->Flush(target_.get());
  target_->ReadRgba(out);
}

std::vector<RoadProfile> RoadProfiles(const ModelSpec& spec, const Recording& rec,
                                      std::vector<std::string>* notes) {
  std::vector<RoadProfile> out;
  for (const RoadVisualSpec& road : spec.roads) {
    std::string note;
    out.push_back(RecordedRoadProfile(road, rec, &note));
    if (!note.empty() && notes) notes->push_back(note);
  }
  return out;
}

// ---- RenderResult ----

std::string RenderResult::Summary() const {
  std::string s = video.message + "\n";
  if (!poster.empty()) s += "poster: " + poster + "\n";
  if (!frames_dir.empty()) s += fmt::format("frames: {} ({} PNG)\n", frames_dir, frames);
  if (!plots.empty()) s += fmt::format("plots: {} files\n", plots.size());
  if (wall_s > 0 && frames > 0) {
    s += fmt::format("rendered {} frames in {:.2f} s ({:.0f} frames/s)\n", frames, wall_s,
                     frames / wall_s);
  }
  for (const std::string& n : notes) s += "note: " + n + "\n";
  return s;
}

// ---- RunRenderer ----

namespace {

// Renders `count` frames (`frame(i, &tiles)` gives frame i's time and poses) into the video,
// frames/ (when asked, or without an encoder) and the poster.
RenderResult Produce(
    FrameComposer* composer, const RenderOptions& options, const std::string& video_path,
    const std::string& frames_dir, const std::string& poster_path, size_t count,
    size_t poster_index,
    const std::function<double(size_t, std::vector<const std::vector<Pose>*>*)>& frame) {
  RenderResult result;
  if (count == 0) {
    result.video.state = VideoState::kSkipped;
    result.video.message = "video skipped: no frames were stored";
    return result;
  }
  const auto start = std::chrono::steady_clock::now();
  VideoSink video(VideoSettings{video_path, options.width(), options.height(), options.fps,
                                options.preset, options.crf, options.ffmpeg});
  std::unique_ptr<PngSink> pngs;
  if (!video.active() && !options.frames) {
    // No encoder: keep the frames instead of losing the pictures.
    result.notes.push_back("video not encoded: every frame is written to " + frames_dir);
  }
  if (options.frames || !video.active()) pngs = std::make_unique<PngSink>(frames_dir);
  Image image;
  std::vector<const std::vector<Pose>*> tiles;
  for (size_t i = 0; i < count; ++i) {
    const double t = frame(i, &tiles);
    composer->Compose(t, tiles, &image);
    video.Write(image);
    if (pngs) pngs->Write(image);
    if (i == poster_index && !poster_path.empty()) {
      WritePng(image, poster_path, 6);
      result.poster = poster_path;
    }
  }
  result.video = video.Finish();
  result.frames = static_cast<int>(count);
  if (pngs) result.frames_dir = frames_dir;
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.notes.insert(result.notes.end(), composer->notes().begin(), composer->notes().end());
  return result;
}

size_t PosterIndex(const FrameSequence& frames, double poster_time) {
  if (frames.empty()) return 0;
  if (poster_time < 0) return frames.size() - 1;
  size_t best = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (std::abs(frames.time(i) - poster_time) < std::abs(frames.time(best) - poster_time)) {
      best = i;
    }
  }
  return best;
}

double EndTime(const RunInfo& info, const Recording& rec) {
  if (info.duration > 0) return info.duration;
  return rec.rows() > 0 ? rec.time.back() : 1;
}

}  // namespace

RunRenderer::RunRenderer(const ModelSpec& spec, const RenderOptions& options, RunInfo info,
                         std::string dir)
    : spec_(spec),
      options_(options),
      info_(std::move(info)),
      dir_(std::move(dir)),
      frames_(static_cast<int>(spec.bodies.size())) {
  options_.Validate();
  TracePoints(spec_, options_);  // unknown render.trace points fail before the run
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw RenderError(fmt::format("{}: cannot create: {}", dir_, ec.message()));
  context_ = MakeGlContext();
  context_->ReleaseCurrent();
  if (std::max(options_.width(), options_.height()) > context_->max_size()) {
    throw ConfigError(fmt::format(
        "render.size = [{}, {}]: this GL ({}) allows at most {} pixels "
        "per side",
        options_.width(), options_.height(), context_->Describe(), context_->max_size()));
  }
}

namespace {

// Keeps a context current for a scope; declared before the GL objects of the scope, so it
// is released after they are destroyed.
class CurrentContext {
 public:
  explicit CurrentContext(GlContext* context) : context_(context) {
    if (!context_->MakeCurrent()) {
      throw GlUnavailableError(context_->Describe() + ": cannot be made current");
    }
  }
  ~CurrentContext() { context_->ReleaseCurrent(); }
  CurrentContext(const CurrentContext&) = delete;
  CurrentContext& operator=(const CurrentContext&) = delete;

 private:
  GlContext* context_;
};

}  // namespace

RunRenderer::~RunRenderer() = default;

void RunRenderer::CheckChannels(const std::vector<Channel>& recorded) const {
  Recording probe;
  probe.channels = recorded;
  probe.columns.resize(recorded.size());
  OverlayGroups(probe, {}, options_.signals);
  for (const RoadVisualSpec& road : spec_.roads) {
    if (FindChannel(probe, road.disturbance) >= 0) continue;
    std::string known;
    for (const Channel& c : recorded) known += (known.empty() ? "" : ", ") + c.name;
    throw ConfigError(fmt::format(
        "render: model '{}' draws a road ribbon from the disturbance '{}', which this run does "
        "not record; add \"{}\" (or \"w/*\") to record.channels, leave record.channels empty "
        "(all), or set render.enabled = false; recorded: {}",
        spec_.name, road.disturbance, road.disturbance, known.empty() ? "(none)" : known));
  }
}

RenderResult RunRenderer::Finish(const Recording& rec, const UnitMap& units) {
  const CurrentContext current(context_.get());
  std::vector<std::string> road_notes;
  FrameComposer composer(spec_, options_, 1, RoadProfiles(spec_, rec, &road_notes));
  if (options_.overlay) {
    composer.SetPanel(std::make_unique<TracePanel>(std::vector<PanelSource>{{&rec, info_.engine}},
                                                   OverlayGroups(rec, units, options_.signals),
                                                   EndTime(info_, rec), options_.trace_window));
  }
  composer.SetCaption(CaptionInfo{info_.scenario, info_.model, info_.engine, options_.speed});
  composer.SetTraceRecordings({&rec});
  std::vector<Pose> poses;
  RenderResult result =
      Produce(&composer, options_, dir_ + "/video.mp4", dir_ + "/frames", dir_ + "/poster.png",
              frames_.size(), PosterIndex(frames_, options_.poster_time),
              [&](size_t i, std::vector<const std::vector<Pose>*>* tiles) {
                frames_.Get(i, &poses);
                *tiles = {&poses};
                return frames_.time(i);
              });
  result.gl = context_->Describe();
  result.notes.insert(result.notes.end(), road_notes.begin(), road_notes.end());
  if (frames_.empty()) result.notes.push_back("no frames were stored (AddFrame never called)");
  if (options_.plots) {
    try {
      result.plots = WritePlots(rec, units, dir_ + "/plots", info_.scenario);
    } catch (const RenderError& e) {
      result.notes.push_back(std::string("plots not written: ") + e.what());
    }
  }
  return result;
}

RenderResult RenderParity(const ModelSpec& spec, const RenderOptions& options, const RunInfo& info,
                          const std::vector<ParityInput>& engines, const std::string& path,
                          const UnitMap& units) {
  options.Validate();
  if (engines.empty()) throw ConfigError("parity video: no engines given");
  std::unique_ptr<GlContext> context = MakeGlContext();
  const CurrentContext current(context.get());
  const int n = static_cast<int>(engines.size());
  if (!engines[0].recording) throw ConfigError("parity video: engine without a recording");
  // The road is the scenario's, the same for every engine: the first engine's recording.
  std::vector<std::string> road_notes;
  FrameComposer composer(spec, options, n,
                         RoadProfiles(spec, *engines[0].recording, &road_notes));
  std::vector<PanelSource> sources;
  std::vector<std::string> labels;
  size_t count = 0;
  const FrameSequence* longest = engines[0].frames;
  for (const ParityInput& e : engines) {
    if (!e.frames || !e.recording) throw ConfigError("parity video: engine without frames");
    sources.push_back({e.recording, e.engine});
    labels.push_back(e.engine);
    if (e.frames->size() > count) {
      count = e.frames->size();
      longest = e.frames;
    }
  }
  if (options.overlay) {
    // Only the output groups, each with the reference and the true output (the measured one
    // where there is no truth): commands, and measured next to true traces, of several
    // engines would crowd it.
    std::vector<SignalGroup> groups = OverlayGroups(*engines[0].recording, units, options.signals);
    if (options.signals.empty()) {
      std::erase_if(groups, [](const SignalGroup& g) {
        return !g.traces.empty() && g.traces[0].role == TraceRole::kCommand;
      });
      for (SignalGroup& g : groups) {
        const bool truth = std::any_of(g.traces.begin(), g.traces.end(), [](const GroupTrace& t) {
          return t.role == TraceRole::kTrue;
        });
        if (truth) {
          std::erase_if(g.traces,
                        [](const GroupTrace& t) { return t.role == TraceRole::kMeasured; });
        }
      }
    }
    composer.SetPanel(std::make_unique<TracePanel>(
        sources, groups, EndTime(info, *engines[0].recording), options.trace_window));
  }
  composer.SetCaption(CaptionInfo{info.scenario, info.model, "", options.speed});
  composer.SetTileLabels(labels);
  std::vector<const Recording*> trace_recordings;
  for (const ParityInput& e : engines) trace_recordings.push_back(e.recording);
  composer.SetTraceRecordings(trace_recordings);
  std::vector<std::vector<Pose>> poses(n);
  const std::string stem =
      path.size() > 4 && path.ends_with(".mp4") ? path.substr(0, path.size() - 4) : path;
  RenderResult result = Produce(&composer, options, path, stem + "_frames", "", count, count,
                                [&](size_t i, std::vector<const std::vector<Pose>*>* tiles) {
                                  tiles->clear();
                                  for (int e = 0; e < n; ++e) {
                                    const FrameSequence& f = *engines[e].frames;
                                    if (!f.empty()) f.Get(std::min(i, f.size() - 1), &poses[e]);
                                    tiles->push_back(&poses[e]);
                                  }
                                  return longest->time(i);
                                });
  result.gl = context->Describe();
  result.notes.insert(result.notes.end(), road_notes.begin(), road_notes.end());
  return result;
}

}  // namespace lb
