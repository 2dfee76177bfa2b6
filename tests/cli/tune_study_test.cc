// `loopbench tune pid|nctf` and `loopbench study` through the command line: bad design
// inputs and files exit 2 naming the quantity (the tuners' and the study's results are tested
// in tests/tune and tests/study, their exit 1 in exit_codes_test.cc).

#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

TEST_CASE("cli tune nctf and tune pid: bad design inputs exit 2 naming the quantity",
          "[cli][tune][config]") {
  const std::string exp = ShippedScenario("two_mass_step_input");
  const std::string out = CaseDir("tune_bad");
  SECTION("notch poles violating eq. (26)") {
    CheckExit2(
        Cli({"tune", "nctf", exp, "--tune", "wn=28", "--tune", "notch_pole_hz=1", "--out", out}),
        {"notch_pole_frequency", "alpha2"});
  }
  SECTION("an experiment cut before the object is at rest") {
    CheckExit2(Cli({"tune", "nctf", exp, "--tune", "wn=28", "--set", "duration=0.5", "--out", out}),
               {"NCT:"});
  }
  SECTION("an unknown design option") {
    CheckExit2(Cli({"tune", "nctf", exp, "--tune", "omega=3", "--out", out}),
               {"tune.omega", "wn_min"});
  }
  // A gain search that finds no oscillation below its limit ran: exit 1 (exit_codes_test.cc).
}

TEST_CASE("cli study of a missing file exits 2 naming the file", "[cli][study][usage]") {
  const std::string dir = CaseDir("study_missing");
  const std::string path = dir + "/no_such_study.toml";
  CheckExit2(Cli({"study", path, "--out", dir + "/out"}), {path});
}


TEST_CASE("cli skyhook on a model without its channels exits 2 naming the channel",
          "[cli][skyhook][config]") {
  // The mass-spring cart has y/cart/* and u/cart/force, not y/body/velocity or u/actuator/force.
  const std::string out = CaseDir("skyhook_channels");
  const std::string s = ShippedScenario("mass_spring_pid_step");
  CheckExit2(Cli({"run", s, "--set", "controller={ type = \"skyhook\", period = 1e-3 }", "--out",
                  out}),
             {"skyhook", "body_velocity", "y/body/velocity", "y/cart/position"});
  CheckExit2(Cli({"run", s, "--set",
                  "controller={ type = \"skyhook\", period = 1e-3, params = { body_velocity = "
                  "\"y/cart/velocity\" } }",
                  "--out", out}),
             {"command", "u/actuator/force", "u/cart/force"});
}

TEST_CASE("cli study, metrics layout: a reduced grid exits 0, a bad baseline exits 2",
          "[cli][study]") {
  const std::string dir = CaseDir("study_metrics");
  const std::string base = ShippedScenario("mass_spring_pid_step");
  const std::string head = "layout = \"metrics\"\nmetrics = [\"cart.iae\", \"cart.u_peak\"]\n"
                           "plot_channels = [\"u/cart/force\"]\n[[cases]]\nlabel = \"step\"\n"
                           "scenario = \"" + base + "\"\n[[controllers]]\nlabel = \"own\"\n"
                           "tune = \"scenario\"\n[[controllers]]\nlabel = \"soft\"\n"
                           "tune = \"scenario\"\nset = [\"controller.params.k=200\"]\n";
  const std::string good = WriteText(dir + "/good.toml", "name = \"good\"\nbaseline = \"own\"\n" + head);
  const CliResult r = Cli({"study", good, "--out", dir + "/out", "--jobs", "2"});
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find("| Parameter | own | soft | % reduction (soft) |") != std::string::npos);
  const nlohmann::json j = ReadJson(dir + "/out/good/study.json");
  CHECK(j["passed"] == true);
  REQUIRE(j["runs"].size() == 2);
  // The soft loop's proportional kick is half the scenario's (K = 200 instead of 400 on the
  // 50 mm step): a 50 % reduction of the peak force.
  CHECK(j["runs"][1]["reduction_percent"]["cart.u_peak"].get<double>() == Approx(50).margin(0.5));
  CHECK(std::filesystem::exists(dir + "/out/good/plots/step__u_cart_force.png"));
  const std::string bad = WriteText(dir + "/bad.toml", "name = \"bad\"\nbaseline = \"passive\"\n" + head);
  CheckExit2(Cli({"study", bad, "--out", dir + "/out"}), {bad + ":2:", "baseline", "own, soft"});
}

}  // namespace
}  // namespace lb::cli_test
