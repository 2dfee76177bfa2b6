// The one exit-code rule (bench/run/exit_codes.h): 0 every verdict passed, 1 a verdict failed
// (with a "verdicts:" line saying which and where), 2 usage or configuration error, 3 internal
// error. The mapping of an escaped exception to 2 or 3 and the verdict line are tested here
// in-process (no command has a real path to an internal error that a test could take without
// a hook: that is what makes it a bug); --help prints the rule; sweep, tune and study through
// the command line.

#include <catch2/catch.hpp>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "bench/core/error.h"
#include "bench/run/exit_codes.h"
#include "models/registry.h"
#include "renders/render_error.h"
#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- The rule, in-process ----------------------------------------------------------------

TEST_CASE("exit codes: an escaped exception maps to 2 (input) or 3 (a bug, asking a report)",
          "[cli][exit]") {
  SECTION("a configuration error is 2 and its message is kept") {
    const ErrorExit e = ErrorExitOf(std::make_exception_ptr(ConfigError("s.toml:3:1: bad key")));
    CHECK(e.code == kExitUsage);
    CHECK(e.code == 2);
    CHECK(e.message == "error: s.toml:3:1: bad key");
  }
  SECTION("an output path that cannot be written is 2") {
    const ErrorExit e = ErrorExitOf(std::make_exception_ptr(fs::filesystem_error(
        "cannot create", "out/x", std::make_error_code(std::errc::not_a_directory))));
    CHECK(e.code == 2);
    CHECK(Contains(e.message, "cannot write the output"));
  }
  SECTION("rendering without a GL context is 2") {
    const ErrorExit e = ErrorExitOf(std::make_exception_ptr(GlUnavailableError("no OSMesa")));
    CHECK(e.code == 2);
    CHECK(Contains(e.message, "no GL context"));
  }
  SECTION("any other exception is 3: an internal error that says it is a bug") {
    for (const std::exception_ptr& p :
         {std::make_exception_ptr(std::logic_error("index 7 out of range")),
          std::make_exception_ptr(std::bad_alloc())}) {
      const ErrorExit e = ErrorExitOf(p);
      INFO(e.message);
      CHECK(e.code == kExitInternal);
      CHECK(e.code == 3);
      CHECK(Contains(e.message, "internal error: "));
      CHECK(Contains(e.message, "bug in loopbench"));
      CHECK(Contains(e.message, "please report it"));
    }
    const ErrorExit e = ErrorExitOf(std::make_exception_ptr(42));
    CHECK(e.code == 3);
    CHECK(Contains(e.message, "not a std::exception"));
  }
}

TEST_CASE("exit codes: verdicts give 0, 1 or 3 and one line saying which failed where",
          "[cli][exit]") {
  Verdicts v;
  CHECK(v.exit_code() == kExitOk);
  v.Pass();
  v.Judge(true, "s/ode", "not shown");
  CHECK(v.exit_code() == 0);
  CHECK(v.SummaryLine() == "verdicts: 2 passed");
  v.Fail("s/bullet", "diverged at t = 0.4 s on u/joint1/torque");
  CHECK(v.exit_code() == kExitFailed);
  CHECK(v.SummaryLine() ==
        "verdicts: 1 of 3 FAILED: s/bullet: diverged at t = 0.4 s on u/joint1/torque");
  Verdicts more;
  more.Judge(false, "s/parity ode vs reference", "2 of 9 channels outside the 0.02 tube");
  v.Add(more);
  CHECK(v.failed() == 2);
  CHECK(v.judged() == 4);
  CHECK(Contains(v.SummaryLine(), "2 of 4 FAILED: s/bullet: diverged"));
  CHECK(Contains(v.SummaryLine(), "; s/parity ode vs reference: 2 of 9 channels"));
  // At most `max_listed` failures are listed, then how many more.
  CHECK(Contains(v.SummaryLine(1), "; and 1 more"));
  v.Internal("sweep point k=2 (reference)", "vector::at");
  CHECK(v.exit_code() == kExitInternal);
  CHECK(Contains(v.SummaryLine(), "verdicts: INTERNAL ERROR"));
  CHECK(Contains(v.SummaryLine(), "internal: sweep point k=2 (reference): vector::at"));
  CHECK(v.failed() == 2);  // an internal error is not a verdict
}

TEST_CASE("exit codes: --help states the rule", "[cli][exit][usage]") {
  const CliResult help = Cli({"--help"});
  INFO(help.output);
  CHECK(help.code == 0);
  CHECK(Contains(help.output, kExitCodeHelp));
  for (const char* part : {"  0  ran, and every verdict passed", "  1  ran, but a verdict failed",
                           "  2  usage or configuration error", "  3  internal error"}) {
    CHECK(Contains(help.output, part));
  }
}

// ---- sweep -------------------------------------------------------------------------------

TEST_CASE("exit codes: a sweep with one diverging point exits 1, keeping every row",
          "[cli][exit][sweep]") {
  const std::string dir = CaseDir("exit_sweep_diverged");
  const std::string file = ShippedScenario("lti_tdc_bhat_sweep");
  const CliResult r = Cli({"sweep", file, "--vary", "controller.params.bhat=10,100", "--jobs", "2",
                           "--out", dir + "/out"});
  INFO(r.output);
  CHECK(r.code == 1);
  const std::string last = r.output.substr(r.output.rfind("verdicts:"));
  CHECK(Contains(last, "verdicts: 1 of 2 FAILED: lti_tdc_bhat_sweep point "
                       "controller.params.bhat=10 (reference): diverged at t = "));
  CHECK_FALSE(Contains(last, "bhat=100"));
  const std::string base = dir + "/out/lti_tdc_bhat_sweep/sweep";
  const std::string csv = ReadText(base + "/sweep.csv");
  INFO(csv);
  CHECK(Contains(csv, "\n10,diverged,"));
  CHECK(Contains(csv, "\n100,ok,"));
  CHECK(Contains(ReadText(base + "/sweep.md"), "**1 of 2 runs did not pass**"));
  const json j = ReadJson(base + "/sweep.json");
  CHECK(j.at("schema_version") == 1);
  CHECK(j.at("loopbench_version").is_string());
  CHECK(j.at("passed") == false);
  REQUIRE(j.at("points").size() == 2);
  CHECK(j.at("points")[0].at("values").at("controller.params.bhat") == "10");
  CHECK(j.at("points")[0].at("status") == "diverged");
  CHECK(j.at("points")[0].at("diverged_at").is_number());
  CHECK(j.at("points")[1].at("status") == "ok");
  CHECK(j.at("metric_units").at("plant.iae").is_string());
  CHECK(ReadJson(base + "/bhat=10/reference/summary.json").at("status") == "diverged");
  CHECK(j.at("points")[0].at("folder") == "bhat=10/reference");
  CHECK(PartialFiles(dir).empty());
}

TEST_CASE("exit codes: a sweep point that cannot run is a row 'error: ...' and exits 1",
          "[cli][exit][sweep]") {
  const std::string dir = CaseDir("exit_sweep_error_row");
  WriteText(dir + "/good_table", "time,v\n0,0\n0.05,1\n");
  // The reference is a table whose file is read when the point's run is built: one point
  // names a file that does not exist (plain words: a value with a dot would need TOML quotes).
  const std::string text =
      Replace(LtiText(), "type = \"step\"\nfinal = 1.0\nstart = 0.01\n",
              "type = \"table\"\nfile = \"good_table\"\n");
  const std::string file = WriteText(dir + "/s.toml", text);
  const CliResult r = Cli({"sweep", file, "--vary",
                           "references.r/plant/output.file=good_table,missing_table", "--out",
                           dir + "/out"});
  INFO(r.output);
  CHECK(r.code == 1);
  const std::string last = r.output.substr(r.output.rfind("verdicts:"));
  CHECK(Contains(last, "1 of 2 FAILED: cli_lti point references.r/plant/output.file=missing_table "
                       "(reference): could not run: "));
  CHECK(Contains(last, "missing_table"));
  const std::string base = dir + "/out/cli_lti/sweep";
  const std::string csv = ReadText(base + "/sweep.csv");
  INFO(csv);
  CHECK(Contains(csv, "\ngood_table,ok,"));
  CHECK(Contains(csv, "\nmissing_table,error: "));
  CHECK(fs::exists(base + "/file=good_table/reference/signals.csv"));
  const json j = ReadJson(base + "/sweep.json");
  REQUIRE(j.at("points").size() == 2);
  CHECK(j.at("points")[1].at("status") == "error");
  CHECK(j.at("points")[1].at("internal_error") == false);
  CHECK(Contains(ReadText(base + "/sweep.md"), "error: "));
}

TEST_CASE("exit codes: a sweep point that does not load stops the sweep naming the point",
          "[cli][exit][sweep][config]") {
  const std::string dir = CaseDir("exit_sweep_bad_point");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  const CliResult r = Cli({"sweep", file, "--vary", "controller.period=0.002,0.0015", "--out",
                           dir + "/out"});
  CheckExit2(r, {"sweep point controller.period=0.0015: ", "controller.period"});
  CHECK_FALSE(fs::exists(dir + "/out"));
}

// ---- tune --------------------------------------------------------------------------------

TEST_CASE("exit codes: tune pid that finds no ultimate gain exits 1, not 2", "[cli][exit][tune]") {
  const std::string dir = CaseDir("exit_tune_pid_none");
  const std::string scenario = ShippedScenario("lti_tdc_bhat_sweep");
  // The first run tunes; the second finds no ultimate gain below k_max = 5 (K_u = 24.8) and
  // replaces the folder: no controller.toml of the first survives beside the failure.
  const CliResult ok = Cli({"tune", "pid", scenario, "--rule", "zn_classic", "--out", dir});
  INFO(ok.output);
  REQUIRE(ok.code == 0);
  const std::string folder = dir + "/lti_tdc_bhat_sweep/tune_pid";
  REQUIRE(fs::exists(folder + "/controller.toml"));
  CHECK(ReadJson(folder + "/tune.json").at("passed") == true);
  CHECK(ReadJson(folder + "/tune.json").at("schema_version") == 1);
  CHECK(Contains(ok.output, "verdicts: 2 passed"));

  const CliResult r = Cli({"tune", "pid", scenario, "--tune", "k_max=5", "--out", dir});
  INFO(r.output);
  CHECK(r.code == 1);
  CHECK(Contains(r.output, "tune.k_max = 5"));
  const std::string last = r.output.substr(r.output.rfind("verdicts:"));
  CHECK(Contains(last, "1 of 1 FAILED: lti_tdc_bhat_sweep/tune_pid: no design: "));
  const json j = ReadJson(folder + "/tune.json");
  CHECK(j.at("passed") == false);
  CHECK(Contains(j.at("error").get<std::string>(), "tune.k_max = 5"));
  CHECK_FALSE(fs::exists(folder + "/controller.toml"));
  CHECK_FALSE(fs::exists(folder + "/verify"));
  CHECK(PartialFiles(dir).empty());
}

TEST_CASE("exit codes: tune nctf without a stable design exits 1 with the search kept",
          "[cli][exit][tune]") {
  const std::string dir = CaseDir("exit_tune_nctf_none");
  // omega_n = 3000 rad/s is far beyond the 9.9 Hz shaft: no zeta is stable there.
  const CliResult r = Cli({"tune", "nctf", ShippedScenario("two_mass_step_input"), "--tune",
                           "wn=3000", "--out", dir});
  INFO(r.output);
  CHECK(r.code == 1);
  CHECK(Contains(r.output, "no stable design at tune.wn = 3000"));
  const std::string last = r.output.substr(r.output.rfind("verdicts:"));
  CHECK(Contains(last, "1 of 1 FAILED: two_mass_step_input/tune_nctf: no design: "));
  const std::string folder = dir + "/two_mass_step_input/tune_nctf";
  const json j = ReadJson(folder + "/tune.json");
  CHECK(j.at("passed") == false);
  CHECK(j.at("schema_version") == 1);
  CHECK(j.at("candidates").size() == 1);
  CHECK_FALSE(fs::exists(folder + "/controller.toml"));
  CHECK(PartialFiles(dir).empty());
}

// ---- study -------------------------------------------------------------------------------

/// A one-condition study of the two-mass NCTF base (0.6 s runs) with `controllers`.
std::string StudyText(const std::string& controllers) {
  return "name = \"cli_study\"\nscenario = \"" + ShippedScenario("two_mass_nctf_step") +
         "\"\nreference = \"r/load/angle\"\n" + controllers;
}

/// A given PID of the load-angle loop of the two-mass stage (Tyreus–Luyben-like gains from
/// K_u = 19.56 V/rad, T_u = 0.163 s) with proportional gain `k` (V/rad).
std::string GivenPid(const std::string& k) {
  return "[controller]\ntype = \"pid\"\nperiod = 1e-3\n[controller.params]\nk = " + k +
         "\nti = 0.36\ntd = 0.026\nloops = [{measurement = \"y/load/angle\", reference = "
         "\"r/load/angle\", command = \"u/motor/voltage\"}]\n";
}

TEST_CASE("exit codes: an unstable study cell is a result (0), a controller that cannot be "
          "tuned is a failure (1)",
          "[cli][exit][study]") {
  const std::string dir = CaseDir("exit_study");
  WriteText(dir + "/pid.toml", GivenPid("8.8"));
  // The same PID with ten times the ultimate gain: the loop oscillates or diverges.
  WriteText(dir + "/wild.toml", GivenPid("200.0"));
  const std::string given =
      "[[controllers]]\nlabel = \"N\"\ntune = \"given\"\ncontroller = \"pid.toml\"\n"
      "[[controllers]]\nlabel = \"W\"\ntune = \"given\"\ncontroller = \"wild.toml\"\n";
  SECTION("unstable cell: exit 0, said on the results line") {
    const std::string file = WriteText(dir + "/a.toml", StudyText(given));
    const CliResult r = Cli({"study", file, "--set", "duration=0.6", "--out", dir + "/out"});
    INFO(r.output);
    const json j = ReadJson(dir + "/out/cli_study/study.json");
    REQUIRE(j.at("runs").size() == 2);
    CHECK(j.at("runs")[1].at("controller") == "W");
    REQUIRE(j.at("runs")[1].at("classification") == "unstable");
    CHECK(r.code == 0);
    CHECK(Contains(r.output, "results: 1 of 2 runs unstable"));
    CHECK(Contains(r.output, "verdicts: 5 passed"));  // 2 controllers, 2 runs, the plots
    CHECK(j.at("passed") == true);
    CHECK(j.at("schema_version") == 1);
    CHECK(j.at("loopbench_version").is_string());
  }
  SECTION("a controller that cannot be tuned: exit 1 naming it; no stale table survives") {
    const std::string good = WriteText(dir + "/a.toml", StudyText(given));
    REQUIRE(Cli({"study", good, "--set", "duration=0.6", "--out", dir + "/out"}).code == 0);
    REQUIRE(fs::exists(dir + "/out/cli_study/runs"));
    const std::string file = WriteText(
        dir + "/b.toml",
        StudyText("[[controllers]]\nlabel = \"N\"\ntune = \"given\"\ncontroller = \"pid.toml\"\n"
                  "[[controllers]]\nlabel = \"P\"\noptions = [\"k_max=0.2\"]\n"));
    const CliResult r = Cli({"study", file, "--set", "duration=0.6", "--out", dir + "/out"});
    INFO(r.output);
    CHECK(r.code == 1);
    const std::string last = r.output.substr(r.output.rfind("verdicts:"));
    CHECK(Contains(last, "1 of 4 FAILED: cli_study/tune/P: could not be tuned"));
    CHECK(Contains(last, "k_max"));
    const json j = ReadJson(dir + "/out/cli_study/study.json");
    CHECK(j.at("passed") == false);
    CHECK(j.at("exit_code") == 1);
    // The earlier study's W runs are gone: the folder holds this study only.
    CHECK_FALSE(fs::exists(dir + "/out/cli_study/tune/W"));
    CHECK(PartialFiles(dir + "/out").empty());
  }
}

}  // namespace
}  // namespace lb::cli_test
