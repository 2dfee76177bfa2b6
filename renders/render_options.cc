#include "renders/render_options.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <optional>

#include "bench/core/error.h"

namespace lb {
namespace {

void CheckVector3(const std::vector<double>& v, const char* key, bool nonzero) {
  if (v.empty()) return;
  if (v.size() != 3) {
    throw ConfigError(
        fmt::format("render.{}: needs 3 values [x, y, z] or [] for the default, "
                    "got {} values",
                    key, v.size()));
  }
  for (double x : v) {
    if (!std::isfinite(x)) {
      throw ConfigError(
          fmt::format("render.{} = [{}]: values must be finite", key, fmt::join(v, ", ")));
    }
  }
  if (nonzero && std::hypot(v[0], v[1], v[2]) < 1e-12) {
    throw ConfigError(fmt::format("render.{} = [0, 0, 0]: must be a non-zero direction", key));
  }
}

void CheckColour(const std::vector<double>& v, const std::string& key) {
  if (v.size() != 4) {
    throw ConfigError(fmt::format("{}: needs 4 values [r, g, b, a] in 0..1, got {} values", key,
                                  v.size()));
  }
  for (double c : v) {
    if (!(c >= 0 && c <= 1)) {
      throw ConfigError(fmt::format("{} = [{}]: each component must be in 0..1", key,
                                    fmt::join(v, ", ")));
    }
  }
}

// Three finite numbers: the array's values, else nullopt (the table lacks the key: `fallback`).
std::optional<std::vector<double>> TomlVector3(const toml::table& t, const char* key,
                                               std::vector<double> fallback) {
  const toml::node* node = t.get(key);
  if (!node) return fallback;
  const toml::array* arr = node->as_array();
  if (!arr || arr->size() != 3) return std::nullopt;
  std::vector<double> out;
  for (const toml::node& e : *arr) {
    const std::optional<double> v = e.value<double>();
    if (!v || !std::isfinite(*v)) return std::nullopt;
    out.push_back(*v);
  }
  return out;
}

}  // namespace

void PlaneVisual::Validate() const {
  if (point.size() != 3) {
    throw ConfigError(fmt::format("point: needs 3 values [x, y, z] (m), got {} values",
                                  point.size()));
  }
  if (normal.size() != 3) {
    throw ConfigError(fmt::format("normal: needs 3 values [x, y, z], got {} values",
                                  normal.size()));
  }
  for (double x : point) {
    if (!std::isfinite(x)) {
      throw ConfigError(fmt::format("point = [{}]: values must be finite", fmt::join(point, ", ")));
    }
  }
  for (double x : normal) {
    if (!std::isfinite(x)) {
      throw ConfigError(
          fmt::format("normal = [{}]: values must be finite", fmt::join(normal, ", ")));
    }
  }
  if (std::hypot(normal[0], normal[1], normal[2]) < 1e-12) {
    throw ConfigError(fmt::format(
        "normal = [{}]: zero length; the plane needs a non-zero normal direction, e.g. "
        "[0, 0, 1]",
        fmt::join(normal, ", ")));
  }
  if (!(size >= 0) || !std::isfinite(size)) {
    throw ConfigError(
        fmt::format("size = {:g}: must be >= 0 m (0 = the scene radius)", size));
  }
  CheckColour(rgba, "rgba");
}

RenderOptions WithControllerPlanes(RenderOptions options, const std::string& controller_type,
                                   const toml::table& controller_params) {
  if (controller_type != "virtual_wall" || !options.planes.empty()) return options;
  if (const toml::node* position = controller_params.get("position")) {
    const toml::array* arr = position->as_array();
    if (!arr || arr->size() != 3) return options;  // a 1-D or 2-D wall: no plane in space
  }
  const std::optional<std::vector<double>> point =
      TomlVector3(controller_params, "point", {0, 0, 0});
  const std::optional<std::vector<double>> normal =
      TomlVector3(controller_params, "normal", {0, 0, 1});
  if (!point || !normal || std::hypot((*normal)[0], (*normal)[1], (*normal)[2]) < 1e-12) {
    return options;
  }
  PlaneVisual plane;
  plane.point = *point;
  plane.normal = *normal;
  options.planes.push_back(plane);
  return options;
}

void RenderOptions::Validate() const {
  if (!(fps > 0) || !(fps <= 240)) {
    throw ConfigError(
        fmt::format("render.fps = {:g}: must be > 0 and <= 240 frames per second "
                    "(e.g. 30)",
                    fps));
  }
  if (size.size() != 2) {
    throw ConfigError(
        fmt::format("render.size: needs 2 values [width, height], got {}; "
                    "e.g. [1280, 720]",
                    size.size()));
  }
  for (int i = 0; i < 2; ++i) {
    const double v = size[i];
    const char* what = i == 0 ? "width" : "height";
    if (!(v >= 16 && v <= 7680) || v != std::floor(v) || static_cast<int64_t>(v) % 2 != 0) {
      throw ConfigError(fmt::format(
          "render.size = [{:g}, {:g}]: {} {:g} is not allowed; width and height must be even "
          "integers from 16 to 7680 (H.264 with yuv420p needs even sizes), e.g. [1280, 720] "
          "or [640, 480]",
          size[0], size[1], what, v));
    }
  }
  if (!(speed > 0) || !std::isfinite(speed)) {
    throw ConfigError(
        fmt::format("render.speed = {:g}: must be > 0 (1 = real time, 0.25 = 4x "
                    "slow motion)",
                    speed));
  }
  CheckVector3(eye, "eye", false);
  CheckVector3(target, "target", false);
  CheckVector3(up, "up", true);
  if (!eye.empty() && !target.empty() &&
      std::hypot(eye[0] - target[0], eye[1] - target[1], eye[2] - target[2]) < 1e-9) {
    throw ConfigError("render.eye and render.target: must be different points");
  }
  if (fov_deg < 0 || fov_deg >= 170) {
    throw ConfigError(fmt::format(
        "render.fov_deg = {:g}: must be in (0, 170) degrees, or 0 for the default", fov_deg));
  }
  if (background.size() != 3) {
    throw ConfigError(fmt::format("render.background: needs 3 values [r, g, b] in 0..1, got {}",
                                  background.size()));
  }
  for (double c : background) {
    if (!(c >= 0 && c <= 1)) {
      throw ConfigError(fmt::format("render.background = [{}]: each component must be in 0..1",
                                    fmt::join(background, ", ")));
    }
  }
  if (antialias != 0 && antialias != 1 && antialias != 2 && antialias != 4 && antialias != 8) {
    throw ConfigError(
        fmt::format("render.antialias = {}: allowed are 0 (off), 2, 4 or 8 samples", antialias));
  }
  if (crf < 0 || crf > 51) {
    throw ConfigError(fmt::format("render.crf = {}: allowed are 0..51 (x264)", crf));
  }
  for (size_t i = 0; i < planes.size(); ++i) {
    try {
      planes[i].Validate();
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("render.planes[{}].{}", i, e.what()));
    }
  }
  for (size_t i = 0; i < trace.size(); ++i) {
    if (trace[i].empty()) {
      throw ConfigError(fmt::format(
          "render.trace[{}] = \"\": needs the name of a point of the model (PointSpec), e.g. "
          "\"tool\"",
          i));
    }
  }
  CheckColour(trace_rgba, "render.trace_rgba");
  if (!(trace_width > 0) || !(trace_width <= 50)) {
    throw ConfigError(
        fmt::format("render.trace_width = {:g}: must be > 0 and <= 50 px", trace_width));
  }
  if (trace_window < 0) {
    throw ConfigError(fmt::format("render.trace_window = {:g}: must be >= 0 s", trace_window));
  }
}

}  // namespace lb
