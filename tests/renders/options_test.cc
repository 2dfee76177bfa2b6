/// RenderOptions ([render]): defaults, strict TOML reading, validation messages that name the
/// key and the allowed values; the frame-timing rule (FrameTicks) and the signal groups.

#include <toml++/toml.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "bench/core/error.h"
#include "bench/core/params.h"
#include "renders/render_options.h"
#include "renders/render_run.h"
#include "renders/signal_groups.h"
#include "tests/renders/render_test_util.h"

namespace lb {
namespace {

RenderOptions Read(const std::string& text) {
  const toml::table table = toml::parse(std::string_view(text), std::string_view("scenario.toml"));
  RenderOptions o;
  TomlReader::ReadStruct(table, "render", "scenario.toml", &o);
  return o;
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST_CASE("RenderOptions defaults are valid and round-trip through TOML", "[renders][options]") {
  RenderOptions o;
  REQUIRE_NOTHROW(o.Validate());
  CHECK(o.fps == 30);
  CHECK(o.width() == 1280);
  CHECK(o.height() == 720);
  CHECK(o.speed == 1);
  CHECK_FALSE(o.enabled);
  o.enabled = true;
  o.fps = 24;
  o.size = {640, 480};
  o.signals = {"r/joint1/angle", "x/joint1/angle"};
  o.eye = {1, -2, 1.5};
  const toml::table t = TomlWriter::ToTable(o);
  RenderOptions back;
  TomlReader::ReadStruct(t, "render", "written", &back);
  CHECK(back.enabled);
  CHECK(back.fps == 24);
  CHECK(back.width() == 640);
  CHECK(back.height() == 480);
  CHECK(back.signals == o.signals);
  CHECK(back.eye == o.eye);
  CHECK(Describer::Describe(RenderOptions{}, "render").size() >= 20);
}

TEST_CASE("Bad render sizes and fps are rejected naming the key and what is allowed",
          "[renders][options]") {
  const std::string odd = Message([] { Read("size = [1279, 720]"); });
  CHECK_THAT(odd, Catch::Contains("render.size"));
  CHECK_THAT(odd, Catch::Contains("even"));
  CHECK_THAT(odd, Catch::Contains("scenario.toml"));
  CHECK_THAT(Message([] { Read("size = [1280, 719]"); }), Catch::Contains("height 719"));
  CHECK_THAT(Message([] { Read("size = [0, 720]"); }), Catch::Contains("16 to 7680"));
  CHECK_THAT(Message([] { Read("size = [-640, 480]"); }), Catch::Contains("render.size"));
  CHECK_THAT(Message([] { Read("size = [640]"); }), Catch::Contains("2 values"));
  // fps <= 0: the strict reader stops it at the key with file:line and the allowed range.
  const std::string fps = Message([] { Read("fps = 0"); });
  CHECK_THAT(fps, Catch::Contains("fps"));
  CHECK_THAT(fps, Catch::Contains("scenario.toml:1"));
  CHECK_THAT(Message([] { Read("fps = -30"); }), Catch::Contains("fps"));
  // And Validate() for options built in code.
  RenderOptions o;
  o.fps = 0;
  CHECK_THAT(Message([&] { o.Validate(); }), Catch::Contains("render.fps = 0"));
  CHECK_THAT(Message([&] { o.Validate(); }), Catch::Contains("> 0"));
  o = RenderOptions{};
  o.speed = -1;
  CHECK_THAT(Message([&] { o.Validate(); }), Catch::Contains("render.speed"));
  o = RenderOptions{};
  o.eye = {1, 2};
  CHECK_THAT(Message([&] { o.Validate(); }), Catch::Contains("render.eye"));
  o = RenderOptions{};
  o.antialias = 3;
  CHECK_THAT(Message([&] { o.Validate(); }), Catch::Contains("0 (off), 2, 4 or 8"));
  CHECK_THAT(Message([] { Read("sizes = [640, 480]"); }), Catch::Contains("sizes"));
  CHECK_THAT(Message([] { Read("preset = \"turbo\""); }), Catch::Contains("veryfast"));
}

TEST_CASE("FrameTicks: frame k shows the tick nearest to k speed / fps", "[renders][timing]") {
  struct Case {
    double duration, step, fps, speed;
  };
  const Case cases[] = {{2.0, 2.5e-4, 30, 1},  {2.0, 1e-3, 30, 0.25}, {1.0, 7e-3, 24, 1},
                        {3.0, 1e-3, 29.97, 2}, {0.5, 0.01, 60, 1},    {1.0, 0.05, 30, 1}};
  for (const Case& c : cases) {
    INFO("duration " << c.duration << " step " << c.step << " fps " << c.fps << " speed "
                     << c.speed);
    const std::vector<int64_t> ticks = FrameTicks(c.duration, c.step, c.fps, c.speed);
    CHECK(ticks.size() == static_cast<size_t>(std::floor(c.duration * c.fps / c.speed + 1e-9)));
    const int64_t last = static_cast<int64_t>(std::floor(c.duration / c.step + 1e-9));
    for (size_t k = 0; k < ticks.size(); ++k) {
      const double want = k * c.speed / c.fps;
      REQUIRE(ticks[k] <= last);
      if (want <= last * c.step) {
        REQUIRE(std::abs(ticks[k] * c.step - want) <= 0.5 * c.step + 1e-12);
      }
      if (k > 0) REQUIRE(ticks[k] >= ticks[k - 1]);
    }
    CHECK(ticks.front() == 0);
  }
  CHECK(FrameTicks(0.001, 1e-3, 30, 1).size() == 1);
  CHECK_THROWS_AS(FrameTicks(1, 0, 30, 1), ConfigError);
  CHECK_THROWS_AS(FrameTicks(1, 1e-3, 0, 1), ConfigError);
  CHECK_THROWS_AS(FrameTicks(1, 1e-3, 30, -1), ConfigError);
}

TEST_CASE("Signal groups: outputs with references, commands, errors, states",
          "[renders][signals]") {
  const Recording rec = test::StepRecording(1.0);
  const std::vector<SignalGroup> plots = PlotGroups(rec);
  std::vector<std::string> ids;
  for (const SignalGroup& g : plots) ids.push_back(g.id);
  CHECK(ids ==
        std::vector<std::string>{"joint1_angle", "joint2_angle", "commands", "errors", "tool_x"});
  CHECK(plots[0].traces.size() == 3);  // r, y, x
  CHECK(plots[0].traces[0].role == TraceRole::kReference);
  CHECK(plots[0].AxisLabel() == "joint1 angle (rad)");
  CHECK(plots[2].AxisLabel() == "commands (N*m)");
  CHECK(plots[4].AxisLabel() == "x/tool/x (m)");  // a true state nothing measures
  CHECK(plots[3].traces.size() == 2);
  // The error is r - x.
  const GroupTrace& e = plots[3].traces[0];
  CHECK(rec.channels[e.column].name == "r/joint1/angle");
  CHECK(rec.channels[e.minus].name == "x/joint1/angle");
  CHECK(TraceValue(rec, e, rec.rows() - 1) ==
        Approx(rec.columns[0].back() - rec.columns[6].back()));
  // Units from a map (a CSV read back has none) win over the channel's own.
  CHECK(PlotGroups(rec, {{"r/joint1/angle", "deg"}})[0].AxisLabel() == "joint1 angle (deg)");

  const std::vector<SignalGroup> overlay = OverlayGroups(rec, {}, {});
  REQUIRE(overlay.size() == 3);
  CHECK(overlay[0].traces.size() == 3);  // reference, measured, true
  CHECK(overlay[0].traces[1].role == TraceRole::kMeasured);
  CHECK(overlay[0].traces[2].role == TraceRole::kTrue);
  CHECK(overlay[2].title == "torque commands");
  CHECK(overlay[2].traces[0].label == "joint1");

  const std::vector<SignalGroup> named =
      OverlayGroups(rec, {}, {"r/joint2/angle", "y/joint2/angle", "u/joint2/torque"});
  REQUIRE(named.size() == 2);
  CHECK(named[0].traces.size() == 2);
  const std::string msg = [&] {
    try {
      OverlayGroups(rec, {}, {"y/joint3/angle"});
    } catch (const ConfigError& err) {
      return std::string(err.what());
    }
    return std::string();
  }();
  CHECK_THAT(msg, Catch::Contains("render.signals"));
  CHECK_THAT(msg, Catch::Contains("y/joint3/angle"));
  CHECK_THAT(msg, Catch::Contains("x/joint1/angle"));
}

}  // namespace
}  // namespace lb
