/// Translucent planes (render.planes, the virtual wall), point traces (render.trace) and the
/// scene's up direction from gravity: strict TOML errors, the virtual_wall glue rule, blended
/// pixels behind a plane (both sides, depth writes off, with and without MSAA), a trace's
/// ribbon where the camera puts its points, paths from recorded ticks, and the default camera
/// of a y-up model.

#include <toml++/toml.h>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "bench/core/error.h"
#include "bench/core/params.h"
#include "models/kinematics.h"
#include "models/scara/scara.h"
#include "renders/camera.h"
#include "renders/image.h"
#include "renders/render_options.h"
#include "renders/render_run.h"
#include "renders/scene.h"
#include "renders/signal_groups.h"
#include "tests/renders/render_test_util.h"

namespace lb {
namespace {

RenderOptions ReadRender(const std::string& text) {
  const toml::table table = toml::parse(std::string_view(text), std::string_view("scenario.toml"));
  RenderOptions o;
  TomlReader::ReadStruct(table, "render", "scenario.toml", &o);
  return o;
}

std::string ConfigMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST_CASE("render.planes and render.trace are read strictly and documented",
          "[renders][options][planes]") {
  const RenderOptions o = ReadRender(
      "planes = [{point = [0.1, 0, 0.2], normal = [0, 0, 2], size = 0.3, rgba = [1, 0, 0, "
      "0.4]}]\ntrace = [\"tool\"]\ntrace_width = 3\n");
  REQUIRE(o.planes.size() == 1);
  CHECK(o.planes[0].point == std::vector<double>{0.1, 0, 0.2});
  CHECK(o.planes[0].normal == std::vector<double>{0, 0, 2});
  CHECK(o.planes[0].size == 0.3);
  CHECK(o.planes[0].rgba == std::vector<double>{1, 0, 0, 0.4});
  CHECK(o.trace == std::vector<std::string>{"tool"});
  CHECK(o.trace_width == 3);
  // Defaults.
  const RenderOptions d;
  CHECK(d.planes.empty());
  CHECK(d.trace.empty());
  CHECK(d.trace_width == 2.5);
  CHECK(d.trace_rgba == std::vector<double>{0.85, 0.20, 0.45, 1.0});
  CHECK(PlaneVisual{}.normal == std::vector<double>{0, 0, 1});
  CHECK(PlaneVisual{}.size == 0);

  // Unknown key inside a plane: file:line, the plane's path and the key.
  const std::string unknown =
      ConfigMessage([] { ReadRender("planes = [{point = [0, 0, 0], colour = [1, 0, 0, 1]}]\n"); });
  CHECK_THAT(unknown, Catch::Contains("scenario.toml:1"));
  CHECK_THAT(unknown, Catch::Contains("render.planes[0]"));
  CHECK_THAT(unknown, Catch::Contains("colour"));
  // Zero-length normal.
  const std::string zero = ConfigMessage([] { ReadRender("planes = [{normal = [0, 0, 0]}]\n"); });
  CHECK_THAT(zero, Catch::Contains("render.planes[0]"));
  CHECK_THAT(zero, Catch::Contains("normal"));
  CHECK_THAT(zero, Catch::Contains("zero length"));
  // Wrong colour length, alpha out of range, negative size.
  CHECK_THAT(ConfigMessage([] { ReadRender("planes = [{rgba = [1, 0, 0]}]\n"); }),
             Catch::Contains("rgba"));
  CHECK_THAT(ConfigMessage([] { ReadRender("planes = [{rgba = [1, 0, 0, 1.5]}]\n"); }),
             Catch::Contains("rgba"));
  CHECK_THAT(ConfigMessage([] { ReadRender("planes = [{size = -1}]\n"); }),
             Catch::Contains("size"));
  CHECK_THAT(ConfigMessage([] { ReadRender("planes = {point = [0, 0, 0]}\n"); }),
             Catch::Contains("array of tables"));
  // Validate() names the plane when options are built in code.
  RenderOptions bad;
  bad.planes.resize(2);
  bad.planes[1].normal = {0, 0, 0};
  CHECK_THAT(ConfigMessage([&] { bad.Validate(); }), Catch::Contains("render.planes[1].normal"));
  CHECK_THAT(ConfigMessage([] { ReadRender("trace_width = 0\n"); }),
             Catch::Contains("trace_width"));

  // Unknown trace point: names render.trace[i] and lists the model's points.
  RenderOptions traced;
  traced.trace = {"tool", "tip"};
  const ModelSpec scara = BuildScaraSpec(ScaraParams{});
  const std::string missing = ConfigMessage([&] { TracePoints(scara, traced); });
  CHECK_THAT(missing, Catch::Contains("render.trace[1]"));
  CHECK_THAT(missing, Catch::Contains("\"tip\""));
  CHECK_THAT(missing, Catch::Contains("tool"));
  traced.trace = {"tool"};
  CHECK(TracePoints(scara, traced) == std::vector<int>{0});

  // `loopbench describe` rows.
  bool point_row = false, trace_row = false;
  for (const ParamRow& row : Describer::Describe(RenderOptions{}, "render")) {
    point_row = point_row || row.key == "render.planes[].point";
    trace_row = trace_row || row.key == "render.trace";
  }
  CHECK(point_row);
  CHECK(trace_row);
}

TEST_CASE("A virtual_wall controller with three position channels gives the render one plane",
          "[renders][options][planes]") {
  const auto params = [](const std::string& text) {
    return toml::parse(std::string_view(text), std::string_view("scenario.toml"));
  };
  const RenderOptions none;
  const RenderOptions wall = WithControllerPlanes(
      none, "virtual_wall", params("point = [0, 0.05, 0]\nnormal = [0, 1, 0]\nstiffness = 500\n"));
  REQUIRE(wall.planes.size() == 1);
  CHECK(wall.planes[0].point == std::vector<double>{0, 0.05, 0});
  CHECK(wall.planes[0].normal == std::vector<double>{0, 1, 0});
  CHECK(wall.planes[0].size == 0);
  REQUIRE_NOTHROW(wall.Validate());
  // Defaults of the controller when the keys are absent.
  const RenderOptions defaults = WithControllerPlanes(none, "virtual_wall", params(""));
  REQUIRE(defaults.planes.size() == 1);
  CHECK(defaults.planes[0].point == std::vector<double>{0, 0, 0});
  CHECK(defaults.planes[0].normal == std::vector<double>{0, 0, 1});
  // Three position channels named explicitly: a plane; one channel (the 1-DOF wall): none.
  CHECK(WithControllerPlanes(none, "virtual_wall",
                             params("position = [\"y/tip/x\", \"y/tip/y\", \"y/tip/z\"]\n"))
            .planes.size() == 1);
  CHECK(WithControllerPlanes(none, "virtual_wall",
                             params("position = [\"y/handle/position\"]\nnormal = [1]\n"))
            .planes.empty());
  // Another controller, or planes the scenario set itself: unchanged.
  CHECK(WithControllerPlanes(none, "pid", params("point = [0, 0, 0]\n")).planes.empty());
  RenderOptions own;
  own.planes.resize(1);
  own.planes[0].point = {1, 2, 3};
  const RenderOptions kept = WithControllerPlanes(own, "virtual_wall", params(""));
  REQUIRE(kept.planes.size() == 1);
  CHECK(kept.planes[0].point == std::vector<double>{1, 2, 3});
  // A malformed normal is left to the controller's reader.
  CHECK(WithControllerPlanes(none, "virtual_wall", params("normal = [0, 0, 0]\n")).planes.empty());
}

constexpr int kW = 320, kH = 240;

SceneStyle FlatStyle() {
  SceneStyle style;
  style.ground = style.axes = style.shadows = false;
  style.lighting = false;
  return style;
}

// A plane between the camera and the SCARA's centre, facing the camera.
ScenePlane FrontPlane(const Camera& cam, double size, const Eigen::Vector4d& rgba) {
  ScenePlane p;
  const Eigen::Vector3d to_eye = cam.eye - cam.target;
  p.point = cam.target + 0.35 * to_eye;
  p.normal = to_eye.normalized();
  p.size = size;
  p.rgba = rgba;
  return p;
}

// True if pixel (x, y) (centre) lies inside the projected convex quad `q` by `margin` px.
bool Inside(const std::vector<Eigen::Vector2d>& q, double x, double y, double margin) {
  // The quad's orientation (signed area) decides which side of each edge is inside.
  double area = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector2d a = q[i], b = q[(i + 1) % q.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  const double sign = area > 0 ? 1 : -1;
  for (size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector2d a = q[i], b = q[(i + 1) % q.size()];
    const Eigen::Vector2d e = b - a;
    const double dist = (e.x() * (y - a.y()) - e.y() * (x - a.x())) / e.norm();
    if (dist * sign < margin) return false;
  }
  return true;
}

std::vector<Eigen::Vector2d> ProjectedSquare(const SceneRenderer& scene, const ScenePlane& p,
                                             double half) {
  const Eigen::Vector3d n = p.normal.normalized();
  Eigen::Index axis;
  n.cwiseAbs().minCoeff(&axis);
  const Eigen::Vector3d u = n.cross(Eigen::Vector3d::Unit(axis)).normalized(), v = n.cross(u);
  std::vector<Eigen::Vector2d> out;
  const std::vector<Eigen::Vector3d> corners = {
      p.point - half * u - half * v, p.point + half * u - half * v, p.point + half * u + half * v,
      p.point - half * u + half * v};
  for (const Eigen::Vector3d& c : corners) {
    out.push_back(scene.ProjectPoint(c));
  }
  return out;
}

TEST_CASE("A translucent plane blends with what lies behind it, from both sides",
          "[renders][scene][gl][planes]") {
  auto gl = test::GlOrSkip();
  if (!gl) return;
  const ModelSpec spec = BuildScaraSpec(ScaraParams{});
  Eigen::VectorXd q(spec.num_joints());
  q << 0.4, -0.9;
  const std::vector<Pose> poses = ForwardKinematics(spec, q);
  const Eigen::Vector4d rgba(0.1, 0.8, 0.3, 0.4);
  for (int samples : {0, 4}) {
    CAPTURE(samples);
    SceneRenderer plain(spec, kW, kH, samples, FlatStyle());
    Image behind;
    plain.Render(poses, &behind);
    const ScenePlane plane = FrontPlane(plain.camera(), 0.25, rgba);
    SceneStyle style = FlatStyle();
    style.planes = {plane};
    SceneRenderer walled(spec, kW, kH, samples, style);
    REQUIRE((walled.camera().eye - plain.camera().eye).norm() < 1e-12);
    Image front;
    walled.Render(poses, &front);
    // The flipped normal: the same square seen from its other side.
    ScenePlane flipped = plane;
    flipped.normal = -plane.normal;
    style.planes = {flipped};
    SceneRenderer back_side(spec, kW, kH, samples, style);
    Image back;
    back_side.Render(poses, &back);

    const double fill_half = 0.5 * plane.size - PlaneOutlineWidth(plane.size);
    const std::vector<Eigen::Vector2d> fill = ProjectedSquare(walled, plane, fill_half);
    const std::vector<Eigen::Vector2d> outer = ProjectedSquare(walled, plane, 0.5 * plane.size);
    int inside = 0, over_body = 0, outside = 0, outside_changed = 0, max_change = 0;
    std::string where;
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const uint8_t* b = behind.Pixel(x, y);
        const uint8_t* f = front.Pixel(x, y);
        const uint8_t* k = back.Pixel(x, y);
        if (Inside(fill, x + 0.5, y + 0.5, 1.5)) {
          ++inside;
          const bool background = std::abs(b[0] - behind.Pixel(0, 0)[0]) <= 1 &&
                                  std::abs(b[1] - behind.Pixel(0, 0)[1]) <= 1;
          if (!background) ++over_body;
          for (int c = 0; c < 3; ++c) {
            // a * colour + (1 - a) * behind
            const double blend = rgba[3] * rgba[c] * 255 + (1 - rgba[3]) * b[c];
            REQUIRE(std::abs(f[c] - blend) <= 2.0);
            REQUIRE(std::abs(k[c] - blend) <= 2.0);
          }
        } else if (!Inside(outer, x + 0.5, y + 0.5, -2.0)) {
          ++outside;
          for (int c = 0; c < 3; ++c) {
            if (f[c] != b[c]) {
              ++outside_changed;
              if (outside_changed < 12) {
                where += std::to_string(x) + "," + std::to_string(y) + " " + std::to_string(f[0]) +
                         "/" + std::to_string(f[1]) + "/" + std::to_string(f[2]) + " was " +
                         std::to_string(b[0]) + "/" + std::to_string(b[1]) + "/" +
                         std::to_string(b[2]) + "; ";
              }
              max_change = std::max(max_change, std::abs(f[c] - b[c]));
            }
          }
        }
      }
    }
    CHECK(inside > 2000);
    CHECK(over_body > 200);  // the arm shows through the wall, blended
    CHECK(outside > 20000);
    INFO(where);
    CHECK(outside_changed == 0);
    CHECK(max_change == 0);
  }
}

TEST_CASE("Translucent planes write no depth: a plane behind another still shows through it",
          "[renders][scene][gl][planes]") {
  auto gl = test::GlOrSkip();
  if (!gl) return;
  const ModelSpec spec = BuildScaraSpec(ScaraParams{});
  const std::vector<Pose> poses = ForwardKinematics(spec, Eigen::VectorXd::Zero(2));
  SceneRenderer probe(spec, kW, kH, 0, FlatStyle());
  const ScenePlane near = FrontPlane(probe.camera(), 0.2, Eigen::Vector4d(1, 0, 0, 0.5));
  ScenePlane far = near;
  far.point = near.point - 0.1 * near.normal;  // behind the first, drawn after it
  far.rgba = Eigen::Vector4d(0, 0, 1, 0.5);
  SceneStyle style = FlatStyle();
  style.planes = {near, far};
  SceneRenderer both(spec, kW, kH, 0, style);
  Image img, bg;
  both.Render(poses, &img);
  probe.Render(poses, &bg);
  const Eigen::Vector2d c = both.ProjectPoint(near.point);
  const uint8_t* p = img.Pixel(static_cast<int>(c.x()), static_cast<int>(c.y()));
  const uint8_t* b = bg.Pixel(static_cast<int>(c.x()), static_cast<int>(c.y()));
  // Drawn in list order: near (red) over the background, then far (blue) over that, which a
  // depth write of the near plane would have hidden (blue would stay 0.5 b).
  const double red = 0.5 * (0.5 * 255 + 0.5 * b[0]);
  const double blue = 0.5 * 255 + 0.5 * (0.5 * b[2]);
  CHECK(std::abs(p[0] - red) <= 2.0);
  CHECK(std::abs(p[2] - blue) <= 2.0);
}

TEST_CASE("A point trace is a ribbon of its width through the projected points",
          "[renders][scene][gl][trace]") {
  auto gl = test::GlOrSkip();
  if (!gl) return;
  const ModelSpec spec = BuildScaraSpec(ScaraParams{});
  const std::vector<Pose> poses = ForwardKinematics(spec, Eigen::VectorXd::Zero(2));
  SceneRenderer scene(spec, kW, kH, 4, FlatStyle());
  Image plain;
  scene.Render(poses, &plain);
  // A circle above every body: nothing can stand between it and the camera.
  const SceneBounds& b = scene.bounds();
  ScenePolyline line;
  line.width_px = 4;
  line.rgba = Eigen::Vector4d(0.9, 0.1, 0.6, 1);
  const Eigen::Vector3d centre(b.center().x(), b.center().y(), b.max.z() + 0.05);
  const double radius = 0.3 * b.radius();
  for (int i = 0; i <= 120; ++i) {
    const double a = 2 * std::numbers::pi * i / 120;
    line.points.push_back(centre + radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0));
  }
  scene.polylines() = {line};
  Image traced;
  scene.Render(poses, &traced);
  int hits = 0, widths_ok = 0;
  for (int i = 0; i < 120; i += 6) {
    const Eigen::Vector3d mid = 0.5 * (line.points[i] + line.points[i + 1]);
    const Eigen::Vector2d p = scene.ProjectPoint(mid);
    const uint8_t* px = traced.Pixel(static_cast<int>(p.x()), static_cast<int>(p.y()));
    const bool on = std::abs(px[0] - 0.9 * 255) <= 2 && std::abs(px[1] - 0.1 * 255) <= 2 &&
                    std::abs(px[2] - 0.6 * 255) <= 2;
    hits += on;
    // Width across the line (screen normal of the projected segment): about 4 px.
    const Eigen::Vector2d d =
        (scene.ProjectPoint(line.points[i + 1]) - scene.ProjectPoint(line.points[i])).normalized();
    const Eigen::Vector2d n(-d.y(), d.x());
    int count = 0;
    for (double s = -8; s <= 8; s += 0.25) {
      const Eigen::Vector2d q = p + s * n;
      const uint8_t* c = traced.Pixel(static_cast<int>(q.x()), static_cast<int>(q.y()));
      count += std::abs(c[0] - 0.9 * 255) <= 40 && std::abs(c[1] - 0.1 * 255) <= 40;
    }
    const double width = 0.25 * count;
    widths_ok += width >= 2.5 && width <= 6.5;
  }
  CHECK(hits == 20);
  CHECK(widths_ok >= 18);
  // Without the polyline, the same pixels are not the trace colour.
  int before = 0;
  for (int i = 0; i < 120; i += 6) {
    const Eigen::Vector2d p = scene.ProjectPoint(line.points[i]);
    const uint8_t* px = plain.Pixel(static_cast<int>(p.x()), static_cast<int>(p.y()));
    before += std::abs(px[0] - 0.9 * 255) <= 2 && std::abs(px[1] - 0.1 * 255) <= 2;
  }
  CHECK(before == 0);
}

TEST_CASE("A point's path follows the recorded ticks up to the frame, then the frame's point",
          "[renders][trace]") {
  const ModelSpec spec = BuildScaraSpec(ScaraParams{});
  Recording rec;
  for (const char* n : {"x/tool/x", "x/tool/y", "x/tool/z"}) rec.channels.push_back(test::Ch(n, "m"));
  rec.columns.resize(3);
  for (int k = 0; k <= 10; ++k) {
    rec.time.push_back(0.01 * k);
    rec.columns[0].push_back(0.1 * k);
    rec.columns[1].push_back(-0.1 * k);
    rec.columns[2].push_back(0.2);
  }
  const Eigen::Vector3d current(9, 9, 9);
  const std::vector<Eigen::Vector3d> path = RecordedPointPath(spec, 0, &rec, 0.045, current, 0);
  REQUIRE(path.size() == 6);  // rows at 0 .. 0.04 s, then the frame's point
  CHECK(path[4].x() == Approx(0.4));
  CHECK(path[4].y() == Approx(-0.4));
  CHECK(path.back() == current);
  // Without the truth channels: empty (the composer joins the frames instead).
  Recording none;
  CHECK(RecordedPointPath(spec, 0, &none, 1, current, 0).empty());
  CHECK(RecordedPointPath(spec, 0, nullptr, 1, current, 0).empty());
}

TEST_CASE("The composer draws render.trace from the frames: the tool's past positions",
          "[renders][scene][gl][trace]") {
  auto gl = test::GlOrSkip();
  if (!gl) return;
  const ModelSpec spec = BuildScaraSpec(ScaraParams{});
  RenderOptions options;
  options.size = {kW, kH};
  options.overlay = false;
  options.ground = options.axes = options.shadows = false;
  options.antialias = 0;
  options.trace = {"tool"};
  options.trace_width = 5;
  options.trace_rgba = {0.9, 0.1, 0.6, 1};
  FrameComposer composer(spec, options);
  Image img;
  std::vector<Eigen::Vector3d> tool;
  for (int k = 0; k <= 30; ++k) {
    Eigen::VectorXd q(2);
    q << -1.2 + 0.08 * k, 0.6;
    const std::vector<Pose> poses = ForwardKinematics(spec, q);
    tool.push_back(poses[spec.points[0].body].Apply(spec.points[0].point));
    composer.Compose(0.01 * k, {&poses}, &img);
  }
  // The tool's positions before the last few frames: the arm has moved on, the trace stays.
  int on = 0, total = 0;
  for (int k = 0; k < 24; ++k) {
    const Eigen::Vector2d p = composer.scene().ProjectPoint(tool[k], composer.tile_viewport(0));
    const uint8_t* px = img.Pixel(static_cast<int>(p.x()), static_cast<int>(p.y()));
    ++total;
    on += std::abs(px[0] - 0.9 * 255) <= 30 && std::abs(px[1] - 0.1 * 255) <= 30 &&
          std::abs(px[2] - 0.6 * 255) <= 30;
  }
  CHECK(on >= total - 2);
}

TEST_CASE("A y-up model is seen with +y up, from its +z side, over a ground normal to y",
          "[renders][camera]") {
  ModelSpec spec = BuildScaraSpec(ScaraParams{});
  CHECK(SceneUp(spec).isApprox(Eigen::Vector3d::UnitZ()));
  // The SCARA turned onto its side: gravity along -y.
  spec.gravity = Eigen::Vector3d(0, -9.81, 0);
  CHECK(SceneUp(spec).isApprox(Eigen::Vector3d::UnitY()));
  const Camera cam = DefaultCamera(spec, 16.0 / 9.0);
  CHECK(cam.up.isApprox(Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d to_eye = (cam.eye - cam.target).normalized();
  CHECK(to_eye.y() == Approx(std::sin(35 * std::numbers::pi / 180)).margin(1e-9));  // 35 deg up
  CHECK(to_eye.z() > 0);                                                            // user side
  CHECK(to_eye.x() > 0);                                                            // right
  const SceneBounds b = ComputeSceneBounds(spec);
  CHECK(b.up.isApprox(Eigen::Vector3d::UnitY()));
  double lowest = 0;
  for (const Eigen::Vector3d& p : b.points) lowest = std::min(lowest, p.y());
  CHECK(b.ground_z == Approx(lowest));
  // A point higher along y is higher on screen.
  const Viewport vp{0, 0, 320, 180};
  const Eigen::Vector4d a = ProjectToViewport(cam, vp, cam.target);
  const Eigen::Vector4d c = ProjectToViewport(cam, vp, cam.target + 0.05 * Eigen::Vector3d::UnitY());
  CHECK(c.y() < a.y() - 1);
  // Zero gravity: +z.
  spec.gravity.setZero();
  CHECK(SceneUp(spec).isApprox(Eigen::Vector3d::UnitZ()));
  // render.up decides when given.
  const SceneBounds x_up = ComputeSceneBounds(spec, Eigen::Vector3d(2, 0, 0));
  CHECK(x_up.up.isApprox(Eigen::Vector3d::UnitX()));
}

TEST_CASE("A y-up scene draws its ground and shadows without GL errors",
          "[renders][scene][gl][camera]") {
  auto gl = test::GlOrSkip();
  if (!gl) return;
  ModelSpec spec = BuildScaraSpec(ScaraParams{});
  spec.gravity = Eigen::Vector3d(0, -9.81, 0);
  SceneStyle style;
  style.planes = {ScenePlane{Eigen::Vector3d(0, 0.05, 0), Eigen::Vector3d(0, 1, 0), 0,
                             Eigen::Vector4d(0.3, 0.5, 0.9, 0.3)}};
  SceneRenderer scene(spec, kW, kH, 4, style);
  Image img;
  REQUIRE_NOTHROW(scene.Render(ForwardKinematics(spec, Eigen::VectorXd::Zero(2)), &img));
  // The ground, normal to y under the model, fills the bottom of the frame: not background.
  const uint8_t* bottom = img.Pixel(kW / 2, kH - 3);
  const Eigen::Vector3d bg = style.background * 255;
  CHECK(std::abs(bottom[0] - bg.x()) + std::abs(bottom[1] - bg.y()) + std::abs(bottom[2] - bg.z()) >
        3);
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

TEST_CASE("render.signals shows haptic joint angles and hand or user forces with units",
          "[renders][signals]") {
  Recording rec;
  const std::pair<const char*, const char*> channels[] = {
      {"y/joint1/angle", "rad"}, {"x/joint1/angle", "rad"}, {"x/joint2/angle", "rad"},
      {"x/joint3/angle", "rad"}, {"x/hand/force_z", "N"},   {"x/user/force_z", "N"},
      {"u/joint1/torque", "N*m"}};
  for (const auto& [name, unit] : channels) rec.channels.push_back(test::Ch(name, unit));
  rec.columns.assign(rec.channels.size(), std::vector<double>{0.0, 0.1});
  rec.time = {0, 0.001};
  const std::vector<SignalGroup> groups = OverlayGroups(
      rec, {}, {"x/joint1/angle", "y/joint1/angle", "x/joint2/angle", "x/hand/force_z",
                "x/user/force_z"});
  REQUIRE(groups.size() == 4);
  CHECK(groups[0].title == "joint1 angle");
  CHECK(groups[0].unit == "rad");
  CHECK(groups[0].traces.size() == 2);  // true and measured
  CHECK(groups[1].title == "joint2 angle");
  CHECK(groups[2].title == "hand force_z");
  CHECK(groups[2].unit == "N");
  CHECK(groups[2].AxisLabel().find("N") != std::string::npos);
  CHECK(groups[3].title == "user force_z");
  CHECK(groups[3].unit == "N");
}

}  // namespace
}  // namespace lb
