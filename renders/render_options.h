#pragma once
/// RenderOptions: the scenario's [render] section.

#include <string>
#include <vector>

#include "bench/core/params.h"

namespace lb {

/// A translucent, finite square drawn in the scene (e.g. a virtual wall): centred at `point`,
/// perpendicular to `normal`, `size` m on a side, visible from both sides, with a thin
/// opaque outline. Drawn after the opaque geometry, blended, without depth writes.
/// One entry of render.planes.
struct PlaneVisual {
  std::vector<double> point{0, 0, 0};    ///< m, world: the square's centre.
  std::vector<double> normal{0, 0, 1};   ///< World direction perpendicular to the square
                                         ///< (any length > 0; normalised when drawn).
  double size = 0;                       ///< m: side length; 0 = the scene radius (the
                                         ///< model's reach, SceneBounds::radius()).
  std::vector<double> rgba{0.30, 0.55, 0.95, 0.28};  ///< Colour 0..1; alpha < 1: translucent.

  template <class A>
  void Serialize(A* a) {
    a->Visit("point", &point, "m", "centre of the square [x, y, z], world frame");
    a->Visit("normal", &normal, "-", "direction perpendicular to the square [x, y, z], non-zero");
    a->Visit("size", &size, "m", "side length of the square; 0 = the scene radius",
             NonNegative());
    a->Visit("rgba", &rgba, "-", "colour [r, g, b, a], 0..1; a < 1 is translucent", Range(0, 1));
  }
  /// Throws ConfigError naming the field (point, normal, size, rgba) and what is allowed.
  void Validate() const;
};

/// What a run renders and how: video.mp4 (H.264, yuv420p), poster.png, frames/ and plots/.
/// Read strictly from [render] (bench/core/params.h); `Validate()` checks cross-field rules.
struct RenderOptions {
  bool enabled = false;                 ///< Render this run.
  double fps = 30;                      ///< Frames per second of video time.
  std::vector<double> size{1280, 720};  ///< [width, height] in pixels, both even.
  double speed = 1;                     ///< Playback speed: 0.25 = 4x slow motion (simulated s per
                                        ///< video s).
  std::vector<double> eye;              ///< m, world: camera position; empty = the model's default.
  std::vector<double> target;           ///< m, world: point looked at; empty = the model's default.
  std::vector<double> up;               ///< World up direction on screen (and the normal of the
                                        ///< ground); empty = -gravity of the model (+z when
                                        ///< its gravity is zero).
  double fov_deg = 0;                   ///< Vertical field of view (deg); 0 = the default (35).
  std::vector<double> background{0.955, 0.960, 0.968};  ///< RGB 0..1.
  std::vector<std::string> signals;  ///< Overlay channels; empty = the measured quantities
                                     ///< (with their references), then the commands.
  std::vector<PlaneVisual> planes;   ///< Translucent squares in the scene (virtual walls);
                                     ///< empty = none, or the virtual_wall controller's
                                     ///< plane (WithControllerPlanes).
  std::vector<std::string> trace;    ///< Names of spec points (PointSpec) whose world path
                                     ///< is drawn as a polyline up to each frame.
  std::vector<double> trace_rgba{0.85, 0.20, 0.45, 1.0};  ///< Colour of the point traces.
  double trace_width = 2.5;          ///< px: line width of the point traces.
  bool overlay = true;               ///< Trace panel and caption in the video.
  double trace_window = 0;           ///< s; > 0: the panel shows the last trace_window seconds.
  bool frames = false;               ///< Also write every frame to frames/frame_NNNNNN.png.
  bool plots = true;                 ///< Write plots/<group>.png and .svg (PLplot).
  double poster_time = -1;           ///< s of simulated time for poster.png; < 0 = last frame.
  int antialias = 4;                 ///< MSAA samples on the moving bodies: 0 (off), 2, 4 or 8.
  bool ground = true;                ///< Ground plane with grid.
  bool axes = true;                  ///< World axes at the origin.
  bool shadows = true;               ///< Planar shadows on the ground.
  std::string preset = "veryfast";   ///< x264 preset.
  int crf = 20;                      ///< x264 constant rate factor (0 lossless .. 51 worst).
  std::string ffmpeg;                ///< ffmpeg program; empty = `ffmpeg` on PATH.

  int width() const { return size.size() == 2 ? static_cast<int>(size[0]) : 0; }
  int height() const { return size.size() == 2 ? static_cast<int>(size[1]) : 0; }

  template <class A>
  void Serialize(A* a) {
    a->Visit("enabled", &enabled, "-", "render this run (video.mp4, poster.png, plots/)");
    a->Visit("fps", &fps, "1/s", "video frames per second (video time)", Bounds{0, 240, true});
    a->Visit("size", &size, "px", "[width, height], both even (H.264 yuv420p), 16..7680");
    a->Visit("speed", &speed, "-",
             "playback speed, simulated seconds per video second (0.25 = 4x slow motion)",
             Bounds{0, 1000, true});
    a->Visit("eye", &eye, "m", "camera position [x, y, z] in world; [] = the model's default");
    a->Visit("target", &target, "m", "point the camera looks at [x, y, z]; [] = default");
    a->Visit("up", &up, "-",
             "world direction that is up on screen and normal to the ground [x, y, z]; [] = "
             "-gravity of the model (+z without gravity)");
    a->Visit("fov_deg", &fov_deg, "deg", "vertical field of view; 0 = default (35)", Range(0, 170));
    a->Visit("background", &background, "-", "background colour [r, g, b], 0..1", Range(0, 1));
    a->Visit("signals", &signals, "-",
             "channels in the trace panel; [] = measured quantities, then commands");
    a->Visit("planes", &planes, "-",
             "translucent squares (virtual walls); [] = none, or the virtual_wall controller's "
             "plane when it has three position channels");
    a->Visit("trace", &trace, "-",
             "spec point names (e.g. [\"tool\"]) whose world path is drawn up to each frame");
    a->Visit("trace_rgba", &trace_rgba, "-", "colour of the point traces [r, g, b, a], 0..1",
             Range(0, 1));
    a->Visit("trace_width", &trace_width, "px", "line width of the point traces",
             Bounds{0, 50, true});
    a->Visit("overlay", &overlay, "-", "draw the trace panel and caption into the video");
    a->Visit("trace_window", &trace_window, "s",
             "> 0: the trace panel scrolls over the last trace_window seconds; 0 = whole run",
             NonNegative());
    a->Visit("frames", &frames, "-", "also write frames/frame_NNNNNN.png");
    a->Visit("plots", &plots, "-", "write plots/<group>.png and .svg of the recorded signals");
    a->Visit("poster_time", &poster_time, "s",
             "simulated time of poster.png; < 0 = the last frame");
    a->Visit("antialias", &antialias, "-", "MSAA samples on moving bodies: 0, 2, 4 or 8",
             Range(0, 8));
    a->Visit("ground", &ground, "-", "draw the ground plane with its grid");
    a->Visit("axes", &axes, "-", "draw the world axes at the origin (x red, y green, z blue)");
    a->Visit("shadows", &shadows, "-", "draw shadows of the bodies on the ground");
    a->VisitEnum("preset", &preset,
                 {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow"},
                 "x264 speed preset of video.mp4");
    a->Visit("crf", &crf, "-", "x264 quality: constant rate factor, 0 (lossless) .. 51",
             Range(0, 51));
    a->Visit("ffmpeg", &ffmpeg, "-", "ffmpeg program for video.mp4; \"\" = ffmpeg on PATH");
  }

  /// Throws ConfigError naming the key (render.size, render.fps, ...) and what is allowed.
  void Validate() const;
};

/// The run/render glue's rule for the virtual wall: when `controller_type` is "virtual_wall",
/// its `position` parameter has three channels (or is absent: the default is three) and
/// `options->planes` is empty, adds one plane at the controller's `point` (default [0, 0, 0])
/// with its `normal` (default [0, 0, 1]), size 0 (the scene radius) and the default colour.
/// `controller_params` is the scenario's [controller.params] table. Anything else: `options`
/// unchanged. A malformed point or normal (not three finite numbers, zero normal) adds
/// nothing: the controller's own reader reports it.
RenderOptions WithControllerPlanes(RenderOptions options, const std::string& controller_type,
                                   const toml::table& controller_params);

}  // namespace lb
