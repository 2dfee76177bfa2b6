// Output folders hold one run only: every command builds its folder beside the target
// (`<target>.partial-<pid>`) and replaces the target when complete, so nothing of an earlier
// run survives beside a later one (an old video.mp4, plots/, parity.md), an interrupted command
// leaves the previous complete result, and no staged folder survives.

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "models/registry.h"
#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST_CASE("output folders: a run without --render after one with it leaves no plots or video",
          "[cli][outputs]") {
  const std::string dir = CaseDir("outputs_render_then_not");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  const std::string run = dir + "/out/cli_lti/reference";
  const CliResult on = Cli({"run", file, "--out", dir + "/out", "--render"});
  INFO(on.output);
  REQUIRE(on.code == 0);
  REQUIRE(fs::is_directory(run + "/plots"));
  const json render = ReadJson(run + "/summary.json").at("render");
  CHECK(render.at("plots").is_number());  // a number, not a string
  CHECK(render.at("plots").get<int>() > 0);

  const CliResult off = Cli({"run", file, "--out", dir + "/out"});
  INFO(off.output);
  REQUIRE(off.code == 0);
  CHECK(fs::exists(run + "/signals.csv"));
  CHECK_FALSE(fs::exists(run + "/plots"));
  CHECK_FALSE(ReadJson(run + "/summary.json").contains("render"));
  CHECK(PartialFiles(dir).empty());
}

TEST_CASE("output folders: a rendered body model's video and poster go with the next plain run",
          "[cli][outputs][render]") {
  const std::string dir = CaseDir("outputs_video_then_not");
  const std::string scenario = ShippedScenario("scara_tdc_step");
  const std::string run = dir + "/out/scara_tdc_step/bullet";
  const CliResult on = Cli({"run", scenario, "--out", dir + "/out", "--set", "duration=0.3",
                            "--render", "--set", "render.size=[160,120]"});
  if (on.code == 2 && Contains(on.output, "no GL context")) {
    WARN("rendering skipped: no GL context on this machine: " << on.output);
    return;
  }
  INFO(on.output);
  REQUIRE(on.code == 0);
  REQUIRE(fs::exists(run + "/poster.png"));
  const json render = ReadJson(run + "/summary.json").at("render");
  CHECK(render.at("frame_count").is_number());
  CHECK(render.at("poster") == "poster.png");  // relative to the run folder
  const CliResult off =
      Cli({"run", scenario, "--out", dir + "/out", "--set", "duration=0.3"});
  INFO(off.output);
  REQUIRE(off.code == 0);
  for (const char* stale : {"video.mp4", "poster.png", "plots", "frames"}) {
    INFO(stale);
    CHECK_FALSE(fs::exists(run + "/" + stale));
  }
  CHECK(PartialFiles(dir).empty());
}

TEST_CASE("output folders: a single-engine run removes the parity report of an earlier "
          "all-engine run and keeps the other engines' folders",
          "[cli][outputs][parity]") {
  const std::string dir = CaseDir("outputs_parity_then_one");
  const std::string file = WriteText(dir + "/s.toml", ScaraText());
  const std::string base = dir + "/out/cli_scara";
  const CliResult all = Cli({"run", file, "--engine", "all", "--out", dir + "/out"});
  INFO(all.output);
  REQUIRE(all.code == 0);
  REQUIRE(fs::exists(base + "/parity.md"));
  REQUIRE(fs::exists(base + "/parity.json"));
  const std::string ode_before = ReadText(base + "/ode/signals.csv");

  const CliResult one = Cli({"run", file, "--engine", "bullet", "--out", dir + "/out"});
  INFO(one.output);
  REQUIRE(one.code == 0);
  CHECK(fs::exists(base + "/bullet/signals.csv"));
  CHECK_FALSE(fs::exists(base + "/parity.md"));  // it described a bullet run that is gone
  CHECK_FALSE(fs::exists(base + "/parity.json"));
  // The other engines' folders stay, each a complete run of its own.
  CHECK(ReadText(base + "/ode/signals.csv") == ode_before);
  CHECK(fs::exists(base + "/reference/summary.json"));
  CHECK(PartialFiles(dir).empty());

  // A new all-engine run brings the parity report back.
  REQUIRE(Cli({"run", file, "--engine", "all", "--out", dir + "/out"}).code == 0);
  CHECK(fs::exists(base + "/parity.md"));
}

TEST_CASE("output folders: a sweep replaces its folder as a whole", "[cli][outputs][sweep]") {
  const std::string dir = CaseDir("outputs_sweep");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  const std::string base = dir + "/out/cli_lti/sweep";
  REQUIRE(Cli({"sweep", file, "--vary", "controller.params.k=2,5", "--out", dir + "/out"}).code ==
          0);
  REQUIRE(fs::exists(base + "/k=2/reference/signals.csv"));
  // A run of the same scenario writes beside the sweep, not into it.
  REQUIRE(Cli({"run", file, "--out", dir + "/out"}).code == 0);
  CHECK(fs::exists(dir + "/out/cli_lti/reference/signals.csv"));
  CHECK(fs::exists(base + "/k=2/reference/signals.csv"));

  REQUIRE(Cli({"sweep", file, "--vary", "controller.params.k=3", "--out", dir + "/out"}).code == 0);
  CHECK(fs::exists(base + "/k=3/reference/signals.csv"));
  CHECK_FALSE(fs::exists(base + "/k=2"));
  CHECK_FALSE(fs::exists(base + "/k=5"));
  CHECK(fs::exists(dir + "/out/cli_lti/reference/signals.csv"));  // the run is not the sweep's
  const std::string csv = ReadText(base + "/sweep.csv");
  CHECK_FALSE(Contains(csv, "\n2,"));
  CHECK(PartialFiles(dir).empty());
}

TEST_CASE("output folders: an interrupted run leaves the previous complete result, and the "
          "next run removes what the interrupted one left",
          "[cli][outputs]") {
  const std::string dir = CaseDir("outputs_interrupted");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  const std::string run = dir + "/out/cli_lti/reference";
  REQUIRE(Cli({"run", file, "--out", dir + "/out"}).code == 0);
  const std::string before = ReadText(run + "/signals.csv");
  // The same scenario run for 1e5 s of simulated time (1e8 physics steps) is killed long
  // before it ends.
  const CliResult killed =
      CliKilledAfter(0.5, {"run", file, "--out", dir + "/out", "--set", "duration=100000",
                           "--set", "record.period=10"});
  INFO(killed.output);
  REQUIRE(killed.code == 124);  // interrupted, not ended
  CHECK(ReadText(run + "/signals.csv") == before);
  CHECK(ReadJson(run + "/summary.json").at("status") == "ok");
  const Scenario eff = LoadScenario(run + "/scenario.toml");
  CHECK(eff.duration == 0.05);  // the folder is still the first run's, whole
  // What the killed run was building is left beside the target, named as staged ...
  CHECK_FALSE(PartialFiles(dir + "/out").empty());
  // ... and the next run on the same target removes it.
  REQUIRE(Cli({"run", file, "--out", dir + "/out"}).code == 0);
  CHECK(PartialFiles(dir + "/out").empty());
  CHECK(ReadText(run + "/signals.csv") == before);
}

TEST_CASE("output folders: loopbench render rebuilds the folder without an earlier rendering",
          "[cli][outputs][render]") {
  const std::string dir = CaseDir("outputs_rerender");
  const std::string file = WriteText(dir + "/s.toml", ScaraText());
  const std::string run = dir + "/out/cli_scara/bullet";
  REQUIRE(Cli({"run", file, "--out", dir + "/out", "--engine", "bullet"}).code == 0);
  // A stray file of an earlier rendering in the plots folder does not survive a new one.
  fs::create_directories(run + "/plots");
  WriteText(run + "/plots/stale.png", "old");
  const CliResult r = Cli({"render", run, "--set", "render.size=[160,120]"});
  if (r.code == 2 && Contains(r.output, "no GL context")) {
    WARN("rendering skipped: no GL context on this machine: " << r.output);
    return;
  }
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(Contains(r.output, "verdicts: 1 passed"));
  CHECK(fs::exists(run + "/signals.csv"));
  CHECK(fs::exists(run + "/scenario.toml"));
  CHECK_FALSE(fs::exists(run + "/plots/stale.png"));
  CHECK(ReadJson(run + "/summary.json").at("render").at("plots").is_number());
  CHECK(PartialFiles(dir).empty());
}

}  // namespace
}  // namespace lb::cli_test
