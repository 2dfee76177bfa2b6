// `loopbench run`: the run folder DIR/<scenario>/<engine>/{scenario.toml, signals.csv,
// summary.json} for each engine --engine selects, with no temporary (.partial) files left
// behind; declared checks (exit 1 when one fails); divergence, which keeps the rows recorded so
// far and says so in summary.json. `loopbench demo`: the scenarios tagged demo.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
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

// ---- Run folder, summary.json, engines -------------------------------------------------------

TEST_CASE("cli run writes DIR/scenario/engine with scenario.toml signals.csv summary.json",
          "[cli][run]") {
  SECTION("named scenario") {
    const CaseRun c = RunText("run_folder", LtiText());
    INFO(c.result.output);
    REQUIRE(c.result.code == 0);
    const std::string run = c.out + "/cli_lti/reference";
    CHECK(fs::exists(run + "/scenario.toml"));
    CHECK(fs::exists(run + "/signals.csv"));
    CHECK(fs::exists(run + "/summary.json"));
    CHECK(PartialFiles(c.out).empty());
    CHECK(Contains(c.result.output, "ok"));

    const json j = ReadJson(run + "/summary.json");
    CHECK(j.at("status") == "ok");
    CHECK(j.at("engine").is_string());
    CHECK_FALSE(j.contains("diverged_at"));
    CHECK_FALSE(j.contains("diverged_channel"));
    CHECK(j.at("wall_time_s").is_number());
    CHECK(j.at("wall_time_s").get<double>() >= 0);
    CHECK(j.at("real_time_factor").is_number());
    REQUIRE(j.at("metrics").is_object());
    CHECK_FALSE(j.at("metrics").empty());
    for (const auto& [name, value] : j.at("metrics").items()) {
      INFO("metric " << name);
      CHECK((value.is_number() || value.is_null()));
    }
    CHECK(j.at("checks").is_array());
    CHECK(j.at("checks").empty());
    // Versions, and a unit for every metric: the plant output is dimensionless ("-") here,
    // so the IAE is in s, the overshoot in %, the settling time in s.
    CHECK(j.at("loopbench_version").is_string());
    CHECK_FALSE(j.at("loopbench_version").get<std::string>().empty());
    CHECK(j.at("schema_version") == 1);
    REQUIRE(j.at("metric_units").is_object());
    for (const auto& [name, value] : j.at("metrics").items()) {
      INFO("metric " << name);
      CHECK(j.at("metric_units").contains(name));
    }
    const std::string out_unit = j.at("units").at("y/plant/output").get<std::string>();
    CHECK(j.at("metric_units").at("plant.overshoot") == "%");
    CHECK(j.at("metric_units").at("plant.settling_time") == "s");
    CHECK(j.at("metric_units").at("plant.iae") ==
          (out_unit == "-" || out_unit.empty() ? "s" : out_unit + "*s"));

    // The recorded grid: t = 0, 0.002, ..., 0.05 (record.period 0.002, duration 0.05).
    const Csv csv = ReadSignals(run + "/signals.csv");
    CHECK(csv.header.front() == "time");
    CHECK(csv.time.size() == 26);
    CHECK(csv.time.front() == 0.0);
    CHECK(csv.time.back() == Approx(0.05).margin(1e-12));

    // The effective scenario loads back and names the engine.
    const Scenario eff = LoadScenario(run + "/scenario.toml");
    CHECK(eff.name == "cli_lti");
    CHECK(eff.physics.engine == "reference");
    CHECK(eff.duration == 0.05);
  }
  SECTION("unnamed scenario takes the file name") {
    const std::string text = Replace(LtiText(), "name = \"cli_lti\"\n", "");
    const std::string dir = CaseDir("run_folder_unnamed");
    const std::string file = WriteText(dir + "/my_experiment.toml", text);
    const CliResult r = Cli({"run", file, "--out", dir + "/out"});
    INFO(r.output);
    REQUIRE(r.code == 0);
    CHECK(fs::exists(dir + "/out/my_experiment/reference/signals.csv"));
  }
}

TEST_CASE("cli --engine with one engine runs only that engine", "[cli][run]") {
  const CaseRun c = RunText("one_engine", ScaraText(), {"--engine", "ode"});
  INFO(c.result.output);
  REQUIRE(c.result.code == 0);
  for (const std::string& e : ModelEngines(FindModel("scara"))) {
    INFO("engine " << e);
    CHECK(fs::exists(c.out + "/cli_scara/" + e + "/signals.csv") == (e == "ode"));
  }
  CHECK(ReadJson(c.out + "/cli_scara/ode/summary.json").at("engine_name") == "ode");
  CHECK(LoadScenario(c.out + "/cli_scara/ode/scenario.toml").physics.engine == "ode");
  CHECK_FALSE(fs::exists(c.out + "/cli_scara/parity.json"));
}

TEST_CASE("cli no .partial files are left in run folders", "[cli][run]") {
  const std::string dir = CaseDir("no_partial");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  const std::string unstable = WriteText(dir + "/u.toml", UnstableWithCheckText());
  CHECK(Cli({"run", file, "--out", dir + "/out"}).code == 0);
  CHECK(Cli({"run", unstable, "--out", dir + "/out"}).code == 1);
  // A second run over the same folder replaces the files, again without leftovers.
  CHECK(Cli({"run", file, "--out", dir + "/out", "--set", "duration=0.04"}).code == 0);
  const std::vector<std::string> partial = PartialFiles(dir);
  for (const std::string& p : partial) INFO("left over: " << p);
  CHECK(partial.empty());
  const Csv csv = ReadSignals(dir + "/out/cli_lti/reference/signals.csv");
  CHECK(csv.time.size() == 21);  // the second run's 0.04 s at 0.002 s
}

// ---- Checks ----------------------------------------------------------------------------------

TEST_CASE("cli failed check exits 1 with status failed_checks", "[cli][run][checks]") {
  const std::string text =
      LtiText() + ReportChecks({{{"metric", Str("plant.overshoot")}, {"max", "-1.0"}},
                                {{"metric", Str("plant.u_peak")}, {"max", "1000.0"}}});
  const CaseRun c = RunText("failed_check", text);
  INFO(c.result.output);
  CHECK(c.result.code == 1);
  CHECK(Contains(c.result.output, "failed_checks"));
  const json j = ReadJson(c.out + "/cli_lti/reference/summary.json");
  CHECK(j.at("status") == "failed_checks");
  REQUIRE(j.at("checks").size() == 2);
  bool saw_overshoot = false;
  for (const json& ch : j.at("checks")) {
    INFO(ch.dump());
    CHECK(ch.contains("name"));
    CHECK(ch.contains("value"));
    CHECK(ch.contains("limit"));
    CHECK(ch.at("passed").is_boolean());
    if (Contains(ch.at("name").get<std::string>(), "plant.overshoot")) {
      saw_overshoot = true;
      CHECK(ch.at("passed") == false);
      CHECK(ch.at("value").is_number());  // overshoot is defined: the step is recorded
      CHECK(ch.at("limit").dump().find("-1") != std::string::npos);
    } else {
      CHECK(ch.at("passed") == true);
    }
  }
  CHECK(saw_overshoot);
  CHECK(j.at("metrics").contains("plant.overshoot"));
  // The verdict line names the run and the failed check, not the one that passed.
  const std::string last = c.result.output.substr(c.result.output.rfind("verdicts:"));
  CHECK(Contains(last, "1 of 1 FAILED: cli_lti/reference: failed checks: plant.overshoot"));
  CHECK_FALSE(Contains(last, "plant.u_peak"));
}

TEST_CASE("cli passing checks exit 0 with status ok", "[cli][run][checks]") {
  const std::string text =
      LtiText() +
      ReportChecks({{{"metric", Str("plant.u_peak")}, {"min", "0.0"}, {"max", "1000.0"}}});
  const CaseRun c = RunText("passing_check", text);
  INFO(c.result.output);
  CHECK(c.result.code == 0);
  const json j = ReadJson(c.out + "/cli_lti/reference/summary.json");
  CHECK(j.at("status") == "ok");
  REQUIRE(j.at("checks").size() == 1);
  CHECK(j.at("checks")[0].at("passed") == true);
}

// ---- Divergence ------------------------------------------------------------------------------

/// Checks that `c` exited with `code`, said "diverged", and left a run folder of a run that
/// diverged before 1 s: status, time and channel in summary.json, the rows up to the
/// divergence (fewer than a full run's 101) in signals.csv. Returns the summary.
json CheckDiverged(const CaseRun& c, int code) {
  INFO(c.result.output);
  CHECK(c.result.code == code);
  CHECK(Contains(c.result.output, "diverged"));
  const std::string run = c.out + "/cli_unstable/reference";
  const json j = ReadJson(run + "/summary.json");
  INFO(j.dump(2));
  CHECK(j.at("status") == "diverged");
  REQUIRE(j.contains("diverged_at"));
  REQUIRE(j.contains("diverged_channel"));
  const double at = j.at("diverged_at").get<double>();
  CHECK(at > 0);
  CHECK(at < 1.0);
  const std::string channel = j.at("diverged_channel").get<std::string>();
  REQUIRE(fs::exists(run + "/signals.csv"));
  const Csv csv = ReadSignals(run + "/signals.csv");
  // The diverged channel is one of the recorded ones.
  CHECK(std::find(csv.header.begin(), csv.header.end(), channel) != csv.header.end());
  // Time strictly increasing, the last row at the divergence time.
  CHECK(csv.time.size() > 2);
  CHECK(csv.time.size() < 101);
  for (size_t k = 1; k < csv.time.size(); ++k) {
    INFO("row " << k);
    CHECK(csv.time[k] > csv.time[k - 1]);
  }
  CHECK(csv.time.front() == 0.0);
  CHECK(csv.time.back() == Approx(at).margin(1e-12));
  CHECK(PartialFiles(run).empty());
  return j;
}

TEST_CASE("cli diverged run with a check exits 1 with status diverged and the rows kept",
          "[cli][run][divergence]") {
  const CaseRun c = RunText("diverged_check", UnstableWithCheckText());
  const json j = CheckDiverged(c, 1);
  CHECK(j.at("diverged_at").get<double>() == Approx(std::log(1e8 * 50) / 50).margin(0.01));
  CHECK(j.at("diverged_channel").get<std::string>().find("plant") != std::string::npos);
  REQUIRE(j.at("checks").size() == 1);
  CHECK(j.at("checks")[0].at("passed") == false);  // a diverged run fails every check
  CHECK(Contains(c.result.output, j.at("diverged_channel").get<std::string>()));
}

TEST_CASE("cli diverged run without checks exits 1 and says where it diverged",
          "[cli][run][divergence][exit]") {
  const CaseRun c = RunText("diverged_no_check", UnstableText());
  const json j = CheckDiverged(c, 1);
  REQUIRE(j.at("checks").empty());  // nothing declared: the divergence alone fails the run
  const std::string last = c.result.output.substr(c.result.output.rfind("verdicts:"));
  CHECK(Contains(last, "verdicts: 1 of 1 FAILED: cli_unstable/reference: diverged at t = "));
  CHECK(Contains(last, j.at("diverged_channel").get<std::string>()));
}

TEST_CASE("cli the shipped b-hat sweep scenario with b-hat = 10 diverges and exits 1",
          "[cli][run][divergence][exit]") {
  const std::string dir = CaseDir("bhat10");
  const CliResult r = Cli({"run", ShippedScenario("lti_tdc_bhat_sweep"), "--set",
                           "controller.params.bhat=10", "--out", dir + "/out"});
  INFO(r.output);
  CHECK(r.code == 1);
  const json j = ReadJson(dir + "/out/lti_tdc_bhat_sweep/reference/summary.json");
  CHECK(j.at("status") == "diverged");
  CHECK(Contains(r.output, "FAILED: lti_tdc_bhat_sweep/reference: diverged at t = "));
  // Without the override the same scenario passes.
  const CliResult ok = Cli({"run", ShippedScenario("lti_tdc_bhat_sweep"), "--out", dir + "/ok"});
  INFO(ok.output);
  CHECK(ok.code == 0);
  CHECK(Contains(ok.output, "verdicts: 1 passed"));
}

TEST_CASE("cli a non-finite state ends the run as diverged", "[cli][run][divergence]") {
  // Pole +5000 1/s and no finite limit (1.7e308): y overflows to inf after ~140 steps.
  std::string text = Replace(UnstableWithCheckText(), "den = [1.0, -50.0]", "den = [1.0, -5000.0]");
  text = Replace(text, "step = 0.001\n", "step = 0.001\ndivergence_limit = 1.7e308\n");
  text = Replace(text, "[record]\nperiod = 0.01", "[record]\nperiod = 0.001");
  const CaseRun c = RunText("diverged_nonfinite", text);
  INFO(c.result.output);
  CHECK(c.result.code == 1);
  const std::string run = c.out + "/cli_unstable/reference";
  const json j = ReadJson(run + "/summary.json");
  CHECK(j.at("status") == "diverged");
  CHECK(j.at("diverged_at").get<double>() < 0.2);
  const Csv csv = ReadSignals(run + "/signals.csv");
  CHECK(csv.time.size() < 1001);
  for (size_t k = 1; k < csv.time.size(); ++k) CHECK(csv.time[k] > csv.time[k - 1]);
  // The metrics stay numbers or null (summary.json is valid JSON without inf/nan).
  for (const auto& [name, value] : j.at("metrics").items()) {
    INFO("metric " << name);
    CHECK((value.is_number() || value.is_null()));
  }
}

TEST_CASE("cli pid with an absurd gain on an unstable loop diverges", "[cli][run][divergence]") {
  // Positive feedback through a negative gain: y' = 50 y + u with u = k (r - y), k = -100,
  // puts the closed-loop pole at 50 + 100 1/s.
  std::string text = Replace(UnstableWithCheckText(), "type = \"open_loop\"\n",
                             "type = \"pid\"\n[controller.params]\nk = -100.0\n");
  text = Replace(text, "r/plant/input", "r/plant/output");
  CheckDiverged(RunText("diverged_pid", text), 1);
}

// ---- demo ------------------------------------------------------------------------------------

TEST_CASE("cli demo runs the scenarios tagged demo on every engine, rendered by default",
          "[cli][run][demo]") {
  const std::string dir = CaseDir("demo");
  fs::create_directories(dir + "/scenarios");
  WriteText(dir + "/scenarios/tagged.toml",
            Replace(LtiText(), "seed = 1\n", "seed = 1\ntags = [\"demo\"]\n"));
  WriteText(dir + "/scenarios/untagged.toml", ScaraText());
  SECTION("rendered (a model without bodies: plots only)") {
    const CliResult r = CliWithScenarioDir(dir + "/scenarios", {"demo", "--out", dir + "/out"});
    INFO(r.output);
    REQUIRE(r.code == 0);
    for (const std::string& e : ModelEngines(FindModel("lti"))) {
      INFO("engine " << e);
      CHECK(fs::exists(dir + "/out/cli_lti/" + e + "/signals.csv"));
      CHECK(fs::is_directory(dir + "/out/cli_lti/" + e + "/plots"));
    }
    CHECK_FALSE(fs::exists(dir + "/out/cli_scara"));
  }
  SECTION("--no-render") {
    const CliResult r =
        CliWithScenarioDir(dir + "/scenarios", {"demo", "--out", dir + "/out", "--no-render"});
    INFO(r.output);
    REQUIRE(r.code == 0);
    CHECK(fs::exists(dir + "/out/cli_lti/reference/signals.csv"));
    CHECK_FALSE(fs::exists(dir + "/out/cli_lti/reference/plots"));
    CHECK_FALSE(fs::exists(dir + "/out/cli_scara"));
  }
}

}  // namespace
}  // namespace lb::cli_test
