// Rendering through the command line: `run --render` writes video, poster and plots without
// changing signals.csv, a model without bodies gets the plots alone, `loopbench render`
// re-renders a finished run folder, and bad render options exit 2 naming the key.

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST_CASE("cli --render does not change signals.csv and writes video, poster and plots",
          "[cli][render]") {
  const std::string dir = CaseDir("render_on_off");
  const std::string scenario = ShippedScenario("scara_tdc_step");
  const CliResult off = Cli({"run", scenario, "--out", dir + "/off", "--set", "duration=0.3"});
  REQUIRE(off.code == 0);
  const CliResult on = Cli({"run", scenario, "--out", dir + "/on", "--set", "duration=0.3",
                            "--render", "--set", "render.size=[320,240]"});
  if (on.code == 2 && Contains(on.output, "no GL context")) {
    WARN("rendering skipped: no GL context on this machine: " << on.output);
    return;
  }
  INFO(on.output);
  REQUIRE(on.code == 0);
  const std::string a = dir + "/off/scara_tdc_step/bullet/", b = dir + "/on/scara_tdc_step/bullet/";
  CHECK(ReadText(a + "signals.csv") == ReadText(b + "signals.csv"));
  CHECK_FALSE(fs::exists(a + "video.mp4"));
  CHECK(fs::file_size(b + "poster.png") > 1000);
  CHECK(fs::exists(b + "plots/commands.png"));
  CHECK(fs::exists(b + "plots/commands.svg"));
  CHECK_FALSE(fs::exists(b + "video.mp4.partial"));
  const std::string summary = ReadText(b + "summary.json");
  CHECK(Contains(summary, "\"render\""));
  if (Contains(summary, "\"video\": \"ok\"")) {
    CHECK(fs::file_size(b + "video.mp4") > 1000);
    // `loopbench render` rebuilds the video from the run folder without simulating.
    fs::remove(b + "video.mp4");
    const CliResult re = Cli({"render", b});
    INFO(re.output);
    CHECK(re.code == 0);
    CHECK(fs::file_size(b + "video.mp4") > 1000);
    CHECK(ReadText(a + "signals.csv") == ReadText(b + "signals.csv"));
  } else {
    WARN("video skipped (no ffmpeg?): " << summary);
  }
}

TEST_CASE("cli --render on a model without bodies writes plots and no video", "[cli][render]") {
  const CaseRun c = RunText("render_no_bodies", LtiText(), {"--render"});
  INFO(c.result.output);
  REQUIRE(c.result.code == 0);
  CHECK(Contains(c.result.output, "model 'lti' has no bodies: no video"));
  const std::string run = c.out + "/cli_lti/reference";
  const json render = ReadJson(run + "/summary.json").at("render");
  CHECK(render.at("video") == "skipped");
  CHECK(Contains(render.at("video_message").get<std::string>(), "no bodies"));
  CHECK_FALSE(fs::exists(run + "/video.mp4"));
  REQUIRE(fs::is_directory(run + "/plots"));
  const auto plots = std::distance(fs::directory_iterator(run + "/plots"), {});
  CHECK(plots > 0);
  CHECK(render.at("plots") == plots);  // a number
  // Nothing to re-render either.
  const CliResult re = Cli({"render", run});
  INFO(re.output);
  CHECK(re.code == 2);
  CHECK(Contains(re.output, "model 'lti' has no bodies to render"));
}

TEST_CASE("cli bad render options exit 2 naming the key", "[cli][render][config]") {
  const std::string dir = CaseDir("render_bad_size");
  const std::string scenario = ShippedScenario("scara_tdc_step");
  const CliResult odd =
      Cli({"run", scenario, "--out", dir, "--set", "render.size=[321,240]", "--render"});
  CHECK(odd.code == 2);
  CHECK(Contains(odd.output, "render.size"));
  const CliResult fps = Cli({"run", scenario, "--out", dir, "--set", "render.fps=0"});
  CHECK(fps.code == 2);
  CHECK(Contains(fps.output, "render.fps"));
  const CliResult notrun = Cli({"render", dir + "/nothing_here"});
  CHECK(notrun.code == 2);
  CHECK(Contains(notrun.output, "not a run folder"));
}

}  // namespace
}  // namespace lb::cli_test
