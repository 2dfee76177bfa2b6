/// XY plots (WriteXyPlot): arbitrary series on one pair of axes, drawn by the same PLplot
/// code as the trace plots. Files are real pictures (PNG decodes, SVG has content), written
/// through `.partial` names; dashed, marker and log-x series; long series are decimated;
/// bad input throws std::invalid_argument. Tests needing PLplot's cairo drivers WARN and
/// return when the machine lacks them.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <stdexcept>

#include "renders/image.h"
#include "renders/overlay.h"
#include "renders/plots.h"
#include "renders/render_error.h"
#include "tests/renders/render_test_util.h"

namespace lb {
namespace {

constexpr double kPi = 3.14159265358979323846;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Writes the plot, or returns false after a WARN when PLplot lacks the cairo drivers.
bool WriteOrSkip(const XyPlot& plot, const std::string& dir, const std::string& id,
                 std::vector<std::string>* files, const PlotOptions& options = {}) {
  try {
    *files = WriteXyPlot(plot, dir, id, options);
    return true;
  } catch (const RenderError& e) {
    if (std::string(e.what()).find("driver") == std::string::npos) throw;
    WARN("skipped: " << e.what());
    return false;
  }
}

/// Checks `<dir>/<id>.png` and `.svg` are the files returned, real pictures, with no
/// `.partial` left in `dir`; returns the PNG.
Image CheckFiles(const std::vector<std::string>& files, const std::string& dir,
                 const std::string& id, const PlotOptions& o = {}) {
  const std::string png = dir + "/" + id + ".png", svg = dir + "/" + id + ".svg";
  CHECK(files == std::vector<std::string>{png, svg});
  REQUIRE(std::filesystem::exists(png));
  REQUIRE(std::filesystem::exists(svg));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    INFO(entry.path());
    CHECK(entry.path().extension() != ".partial");
  }
  CHECK(std::filesystem::file_size(svg) > 5000);
  CHECK(std::filesystem::file_size(png) > 10000);
  const Image img = ReadPng(png);
  CHECK(img.width == o.width);
  CHECK(img.height == o.height);
  return img;
}

/// Distinct colours and the number of non-white ("ink") pixels of `img`.
std::pair<size_t, size_t> ColoursAndInk(const Image& img) {
  std::set<uint32_t> colours;
  size_t ink = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.Pixel(x, y);
      colours.insert(p[0] << 16 | p[1] << 8 | p[2]);
      if (p[0] < 235 || p[1] < 235 || p[2] < 235) ++ink;
    }
  }
  return {colours.size(), ink};
}

/// Pixels within `tol` of colour `c` (0..1 components).
size_t CountColour(const Image& img, Rgba c, int tol = 12) {
  size_t n = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.Pixel(x, y);
      if (std::abs(p[0] - c.r * 255) <= tol && std::abs(p[1] - c.g * 255) <= tol &&
          std::abs(p[2] - c.b * 255) <= tol) {
        ++n;
      }
    }
  }
  return n;
}

/// Rows from the first to the last holding a pixel of colour `c` (0 if none).
int RowSpan(const Image& img, Rgba c, int tol = 12) {
  int first = -1, last = -1;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.Pixel(x, y);
      if (std::abs(p[0] - c.r * 255) <= tol && std::abs(p[1] - c.g * 255) <= tol &&
          std::abs(p[2] - c.b * 255) <= tol) {
        if (first < 0) first = y;
        last = y;
        break;
      }
    }
  }
  return first < 0 ? 0 : last - first + 1;
}

/// A damped oscillator's phase portrait (e, de/dt) and its decaying envelope.
XyPlot PhasePlane(size_t n) {
  XyPlot plot;
  plot.title = "phase plane";
  plot.x_label = "error e (rad)";
  plot.y_label = "error rate (rad/s)";
  XySeries traj{"trajectory", {}, {}};
  XySeries env{"envelope", {}, {}, /*dashed=*/true};
  for (size_t k = 0; k < n; ++k) {
    const double t = 5.0 * k / (n - 1);
    const double a = std::exp(-0.6 * t);
    traj.x.push_back(a * std::cos(2 * kPi * t));
    traj.y.push_back(-a * (0.6 * std::cos(2 * kPi * t) + 2 * kPi * std::sin(2 * kPi * t)));
    env.x.push_back(a);
    env.y.push_back(-2 * kPi * a);
  }
  plot.series = {traj, env};
  return plot;
}

/// A Bode-like magnitude on a log frequency axis: a model line, a dashed limit with a gap
/// (NaN) and measured points as markers, two of them at x <= 0.
XyPlot BodePlot() {
  XyPlot plot;
  plot.title = "bode magnitude #1";  // '#' is PLplot's escape character.
  plot.x_label = "frequency (Hz)";
  plot.y_label = "magnitude (dB)";
  plot.log_x = true;
  XySeries model{"model", {}, {}};
  XySeries limit{"limit", {}, {}, /*dashed=*/true};
  XySeries measured{"measured", {}, {}, false, /*markers=*/true};
  for (int k = 0; k <= 400; ++k) {
    const double f = std::pow(10.0, -1 + 3.0 * k / 400);  // 0.1 .. 100 Hz
    const double w = f / 5;
    model.x.push_back(f);
    model.y.push_back(-10 * std::log10((1 - w * w) * (1 - w * w) + 0.09 * w * w));
    limit.x.push_back(f);
    limit.y.push_back(k > 190 && k < 210 ? kNaN : 3.0);  // A gap in the limit line.
  }
  for (int k = 0; k < 25; ++k) {
    const double f = std::pow(10.0, -1 + 3.0 * k / 24);
    const double w = f / 5;
    measured.x.push_back(f);
    measured.y.push_back(-10 * std::log10((1 - w * w) * (1 - w * w) + 0.09 * w * w) + 0.5);
  }
  // Non-positive x has no place on a log axis and is left out, like a non-finite value.
  measured.x.push_back(0);
  measured.y.push_back(0);
  measured.x.push_back(-1);
  measured.y.push_back(1e9);
  plot.series = {model, limit, measured};
  return plot;
}

TEST_CASE("XY plot: a PNG and an SVG, real pictures in the palette", "[renders][plots][xy]") {
  test::TempDir dir("xy_basic");
  const std::string out = dir / "sub/plots";  // Created on demand.
  std::vector<std::string> files;
  if (!WriteOrSkip(PhasePlane(2000), out, "phase", &files)) return;
  const Image img = CheckFiles(files, out, "phase");
  const auto [colours, ink] = ColoursAndInk(img);
  CHECK(colours > 50);
  CHECK(ink > static_cast<size_t>(img.width) * img.height / 200);
  // The series take the trace palette's first two colours, in order.
  CHECK(CountColour(img, PaletteColor(0)) > 500);
  CHECK(CountColour(img, PaletteColor(1)) > 100);
  // Both axes are fitted to the data: the spiral fills most of the plot's height.
  CHECK(RowSpan(img, PaletteColor(0)) > img.height / 2);
}

TEST_CASE("XY plot: dashed, markers, log x and broken lines", "[renders][plots][xy]") {
  test::TempDir dir("xy_styles");
  XyPlot plot = BodePlot();
  std::vector<std::string> files;
  if (!WriteOrSkip(plot, dir.path(), "bode", &files)) return;
  const Image img = CheckFiles(files, dir.path(), "bode");
  CHECK(ColoursAndInk(img).first > 50);
  CHECK(CountColour(img, PaletteColor(0)) > 500);
  CHECK(CountColour(img, PaletteColor(1)) > 100);
  CHECK(CountColour(img, PaletteColor(2)) > 100);  // The markers.
  // The y range comes from the finite points with x > 0 only: the (-1, 1e9) point would
  // flatten the model into a line near the bottom.
  CHECK(RowSpan(img, PaletteColor(0)) > img.height / 3);

  // Linear axes with markers and dashes too (without the points meant for the log axis),
  // and a small PNG size.
  plot.log_x = false;
  plot.series[2].x.resize(25);
  plot.series[2].y.resize(25);
  PlotOptions small;
  small.width = 640;
  small.height = 400;
  if (!WriteOrSkip(plot, dir.path(), "linear", &files, small)) return;
  CheckFiles(files, dir.path(), "linear", small);
}

TEST_CASE("XY plot: an explicit colour index draws a line with markers in one colour",
          "[renders][plots][xy]") {
  test::TempDir dir("xy_colour");
  XyPlot plot;
  plot.title = "line with markers";
  plot.x_label = "x";
  plot.y_label = "y";
  XySeries line{"curve", {1, 2, 3, 4}, {1, 4, 2, 3}};
  XySeries dots{"", line.x, line.y, false, /*markers=*/true};
  line.colour = dots.colour = 0;
  XySeries other{"other", {1, 4}, {0, 5}};
  other.colour = 3;
  plot.series = {line, dots, other};
  std::vector<std::string> files;
  if (!WriteOrSkip(plot, dir.path(), "colour", &files)) return;
  const Image img = CheckFiles(files, dir.path(), "colour");
  CHECK(CountColour(img, PaletteColor(0)) > 500);
  CHECK(CountColour(img, PaletteColor(3)) > 100);
  // Neither the markers (position 1) nor the third series (position 2) take their position's
  // colour.
  CHECK(CountColour(img, PaletteColor(1)) == 0);
  CHECK(CountColour(img, PaletteColor(2)) == 0);
}

TEST_CASE("XY plot: long series are decimated to their envelope", "[renders][plots][xy]") {
  test::TempDir dir("xy_decimate");
  XyPlot plot;
  plot.title = "dense";
  plot.x_label = "time (s)";
  plot.y_label = "value";
  XySeries s{"noise", {}, {}};
  for (int k = 0; k < 200000; ++k) {
    s.x.push_back(k * 1e-4);
    s.y.push_back(k % 2 ? 1.0 : -1.0);  // A full-height band once decimated.
  }
  plot.series = {s};
  PlotOptions o;
  o.max_points = 400;
  std::vector<std::string> files;
  if (!WriteOrSkip(plot, dir.path(), "dense", &files, o)) return;
  CheckFiles(files, dir.path(), "dense", o);
  // ~max_points points, not 200000: the SVG stays small.
  CHECK(std::filesystem::file_size(dir / "dense.svg") < 200000);
  // The envelope still spans -1 .. 1: a solid band of the series' colour.
  const Image img = ReadPng(dir / "dense.png");
  CHECK(CountColour(img, PaletteColor(0)) > static_cast<size_t>(img.width) * img.height / 10);
}

TEST_CASE("XY plot: invalid input throws std::invalid_argument, writes nothing",
          "[renders][plots][xy]") {
  test::TempDir dir("xy_invalid");
  const std::string out = dir / "never";
  XyPlot plot;
  plot.title = "bad";
  plot.series = {XySeries{"ok", {0, 1}, {0, 1}}, XySeries{"short", {0, 1, 2}, {0, 1}}};
  try {
    WriteXyPlot(plot, out, "bad");
    FAIL("no error");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(e.what(), Catch::Contains("short"));
    CHECK_THAT(e.what(), Catch::Contains("3 x values"));
  }
  // No finite point at all: nothing to draw.
  plot.series = {XySeries{"nan", {kNaN, 1}, {0, kNaN}}};
  CHECK_THROWS_AS(WriteXyPlot(plot, out, "bad"), std::invalid_argument);
  plot.series = {};
  CHECK_THROWS_AS(WriteXyPlot(plot, out, "bad"), std::invalid_argument);
  // On a log axis only x > 0 counts.
  plot.series = {XySeries{"neg", {-1, 0}, {1, 2}}};
  plot.log_x = true;
  CHECK_THROWS_AS(WriteXyPlot(plot, out, "bad"), std::invalid_argument);
  plot.log_x = false;
  plot.series = {XySeries{"one", {2}, {3}}};
  CHECK_THROWS_AS(WriteXyPlot(plot, out, ""), std::invalid_argument);
  CHECK_FALSE(std::filesystem::exists(out));

  // A single point is enough (the ranges widen around it).
  std::vector<std::string> files;
  if (!WriteOrSkip(plot, out, "one", &files)) return;
  CheckFiles(files, out, "one");
}

TEST_CASE("XY plot: a directory that cannot be created is a RenderError",
          "[renders][plots][xy]") {
  test::TempDir dir("xy_nodir");
  {
    std::ofstream file(dir / "file");
    file << "not a directory";
  }
  XyPlot plot;
  plot.series = {XySeries{"line", {0, 1}, {0, 1}}};
  CHECK_THROWS_AS(WriteXyPlot(plot, dir / "file/sub", "x"), RenderError);
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

TEST_CASE("XY plot: log y axis and a fixed y range", "[renders][plots][xy]") {
  test::TempDir dir("xy_log_y");
  // A decade-spanning curve: on a log y axis it fills the height; non-positive y is left out.
  XyPlot plot;
  plot.title = "log y";
  plot.x_label = "x";
  plot.y_label = "y";
  plot.log_y = true;
  XySeries curve{"10^x", {}, {}};
  for (int k = 0; k <= 100; ++k) {
    curve.x.push_back(k / 25.0);
    curve.y.push_back(std::pow(10.0, k / 25.0));
  }
  curve.x.push_back(5);
  curve.y.push_back(-1);  // no place on a log axis
  plot.series = {curve};
  std::vector<std::string> files;
  if (!WriteOrSkip(plot, dir.path(), "log_y", &files)) return;
  const Image img = CheckFiles(files, dir.path(), "log_y");
  CHECK(RowSpan(img, PaletteColor(0)) > img.height / 2);
  // The same on a linear axis: the exponential hugs the bottom for most of x, but its span
  // still reaches the top; a fixed range [0, 10] clips it to the lower part of the curve.
  plot.log_y = false;
  plot.series[0].x.pop_back();
  plot.series[0].y.pop_back();
  plot.y_min = 0;
  plot.y_max = 10;
  if (!WriteOrSkip(plot, dir.path(), "fixed", &files)) return;
  const Image fixed = CheckFiles(files, dir.path(), "fixed");
  CHECK(RowSpan(fixed, PaletteColor(0)) > fixed.height / 2);
  // Everything non-positive on a log axis: nothing to draw.
  XyPlot empty = plot;
  empty.log_y = true;
  empty.y_min = empty.y_max = std::numeric_limits<double>::quiet_NaN();
  for (double& v : empty.series[0].y) v = -v;
  CHECK_THROWS_AS(WriteXyPlot(empty, dir.path(), "none"), std::invalid_argument);
}

}  // namespace
}  // namespace lb
