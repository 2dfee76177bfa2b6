// `loopbench run --engine all`: parity.md and parity.json against the reference; the same
// scenario and build give byte-identical signals.csv, and a run folder's scenario.toml
// reproduces its run.

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/scenario/scenario.h"
#include "models/registry.h"
#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// `loopbench run <s's file> --engine all --out <out>` for about `seconds` of `s`, with
/// `extra` arguments.
CliResult RunOnAllEngines(const Scenario& s, const std::string& out, double seconds,
                          const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"run", s.source_file, "--engine", "all", "--out", out};
  args.push_back("--set");
  args.push_back("duration=" + ShortDuration(s, seconds));
  args.insert(args.end(), extra.begin(), extra.end());
  return Cli(args);
}

TEST_CASE("cli --engine all on scara_open_loop writes parity.md and parity.json", "[cli][parity]") {
  const Scenario s = LoadScenario(ShippedScenario("scara_open_loop"));
  const std::string dir = CaseDir("parity");
  const CliResult r = RunOnAllEngines(s, dir + "/out", 0.05);
  INFO(r.output);
  REQUIRE(r.code == 0);
  const std::string base = dir + "/out/" + s.name;
  const std::vector<std::string> engines = ModelEngines(FindModel(s.model.type));
  for (const std::string& e : engines) {
    INFO("engine " << e);
    CHECK(fs::exists(base + "/" + e + "/signals.csv"));
    CHECK(fs::exists(base + "/" + e + "/summary.json"));
    CHECK(fs::exists(base + "/" + e + "/scenario.toml"));
  }
  REQUIRE(fs::exists(base + "/parity.md"));
  REQUIRE(fs::exists(base + "/parity.json"));
  CHECK(PartialFiles(dir).empty());

  const Csv ref = ReadSignals(base + "/reference/signals.csv");
  const json parity = ReadJson(base + "/parity.json");
  const std::string md = ReadText(base + "/parity.md");
  CHECK(parity.at("schema_version") == 1);
  CHECK(parity.at("loopbench_version").is_string());
  CHECK(parity.at("scenario") == s.name);
  CHECK(parity.at("passed") == true);
  CHECK(Contains(r.output, "verdicts: "));
  CHECK_FALSE(Contains(r.output, "FAILED"));
  for (const std::string& e : engines) {
    if (e == "reference") continue;
    INFO("engine " << e);
    REQUIRE(parity.at("engines").contains(e));
    CHECK(Contains(md, e));
    CHECK(Contains(r.output, "parity " + e));
    CHECK(parity.at("engines").at(e).at("passed") == true);
    const json& pe = parity.at("engines").at(e).at("channels");
    for (size_t c = 1; c < ref.header.size(); ++c) {
      const std::string& ch = ref.header[c];
      INFO("channel " << ch);
      REQUIRE(pe.contains(ch));
      const json& p = pe.at(ch);
      CHECK(p.at("unit").is_string());
      CHECK(p.at("tolerance").get<double>() == Approx(s.report.parity_tolerance));
      CHECK(p.at("max_excursion").is_number());
      CHECK(p.at("max_excursion").get<double>() >= 0);
      CHECK((p.at("at_time").is_number() || p.at("at_time").is_null()));
      CHECK(p.at("passed").is_boolean());
      CHECK(Contains(md, "`" + ch + "`"));
    }
  }
}

TEST_CASE("cli a parity failure under --engine all exits 1 naming the engine and channels",
          "[cli][parity][exit]") {
  const Scenario s = LoadScenario(ShippedScenario("scara_open_loop"));
  const std::string dir = CaseDir("parity_fail");
  // A tube a billionth of the range wide: the first-order engines leave it on every angle.
  const CliResult r =
      RunOnAllEngines(s, dir + "/out", 0.05, {"--set", "report.parity_tolerance=1e-9"});
  INFO(r.output);
  CHECK(r.code == 1);
  const json parity = ReadJson(dir + "/out/" + s.name + "/parity.json");
  CHECK(parity.at("passed") == false);
  for (const std::string& e : ModelEngines(FindModel(s.model.type))) {
    if (e == "reference") continue;
    INFO("engine " << e);
    CHECK(parity.at("engines").at(e).at("passed") == false);
    CHECK(Contains(r.output, s.name + "/parity " + e + " vs reference: "));
  }
  // Every run itself passed: the verdict line names parity, not the runs.
  const std::string last = r.output.substr(r.output.rfind("verdicts:"));
  CHECK(Contains(last, "FAILED"));
  CHECK(Contains(last, "outside the 1e-09 tube: "));
  CHECK(Contains(last, "x/joint1/angle"));
  CHECK_FALSE(Contains(last, s.name + "/bullet:"));
  for (const std::string& e : ModelEngines(FindModel(s.model.type))) {
    CHECK(ReadJson(dir + "/out/" + s.name + "/" + e + "/summary.json").at("status") == "ok");
  }
}

TEST_CASE("cli the same shipped scenario twice gives byte-identical signals.csv per engine",
          "[cli][determinism]") {
  const std::vector<fs::path> scenarios = ShippedScenarios();
  REQUIRE_FALSE(scenarios.empty());
  const std::string dir = CaseDir("determinism");
  for (const fs::path& path : scenarios) {
    INFO("scenario " << path.string());
    Scenario s;
    try {
      s = LoadScenario(path.string());
    } catch (const std::exception& e) {
      FAIL_CHECK("does not load: " << e.what());
      continue;
    }
    for (const std::string& out : {dir + "/a", dir + "/b"}) {
      const CliResult r = RunOnAllEngines(s, out, 0.2);
      INFO(r.output);
      CHECK((r.code == 0 || r.code == 1));  // a short run may fail a declared check
    }
    CheckSameSignals(s, dir + "/a", dir + "/b");
  }
  CHECK(PartialFiles(dir).empty());
}

TEST_CASE("cli determinism holds with seeded sensor noise", "[cli][determinism]") {
  const Scenario s = LoadScenario(ShippedScenario("scara_tdc_step"));
  const std::string dir = CaseDir("determinism_noise");
  for (const std::string& out : {dir + "/a", dir + "/b"}) {
    const CliResult r = RunOnAllEngines(
        s, out, 0.15,
        {"--set", "model.params.angle_noise=1e-4", "--set", "model.params.rate_noise=1e-3"});
    INFO(r.output);
    CHECK((r.code == 0 || r.code == 1));
  }
  CheckSameSignals(s, dir + "/a", dir + "/b");
}

TEST_CASE("cli the run folder scenario.toml reproduces its signals.csv", "[cli][determinism]") {
  const Scenario s = LoadScenario(ShippedScenario("scara_tdc_step"));
  const std::string dir = CaseDir("rerun_effective");
  const CliResult first = RunOnAllEngines(s, dir + "/a", 0.15);
  INFO(first.output);
  REQUIRE((first.code == 0 || first.code == 1));
  for (const std::string& e : ModelEngines(FindModel(s.model.type))) {
    INFO("engine " << e);
    const std::string run = dir + "/a/" + s.name + "/" + e;
    const CliResult again = Cli({"run", run + "/scenario.toml", "--out", dir + "/b"});
    INFO(again.output);
    // The same run verdict (the first run's exit code also carries its parity verdicts).
    CHECK((again.code == 0 || again.code == 1));
    CHECK(ReadJson(dir + "/b/" + s.name + "/" + e + "/summary.json").at("status") ==
          ReadJson(run + "/summary.json").at("status"));
    CHECK(ReadText(run + "/signals.csv") ==
          ReadText(dir + "/b/" + s.name + "/" + e + "/signals.csv"));
  }
}

}  // namespace
}  // namespace lb::cli_test
