// `loopbench tune pid --rule <FOPTD rule>` through the command line: the IMC rule on the FOPTD
// plant tests/tune/foptd_lti.toml (model by the method of moments) writes a controller whose
// closed loop is stable; bad FOPTD input exits 2 naming the key or the channel.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

std::string FoptdScenario() { return std::string(LB_SOURCE_DIR) + "/tests/tune/foptd_lti.toml"; }

TEST_CASE("cli tune pid --rule imc on a FOPTD plant: a stable tuned loop", "[cli][tune][foptd]") {
  const std::string out = CaseDir("tune_foptd_imc");
  const CliResult r = Cli({"tune", "pid", FoptdScenario(), "--rule", "imc", "--out", out});
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(Contains(r.output, "FOPTD k e^(-Ls)/(Ts+1): k = 1, T = 20 s, L = 20 s"));
  const std::string dir = out + "/foptd_lti/tune_pid";
  const nlohmann::json j = ReadJson(dir + "/tune.json");
  CHECK(j["passed"] == true);
  CHECK(j["method"] == "foptd_moments");
  CHECK(j["foptd"]["k"].get<double>() == Approx(1).epsilon(1e-12));
  CHECK(j["foptd"]["t"].get<double>() == Approx(20).epsilon(1e-12));
  CHECK(j["foptd"]["l"].get<double>() == Approx(20).epsilon(1e-12));
  CHECK(j["rule"]["name"] == "imc");
  CHECK(j["warning"] == "");
  // K = (0.5 L + T)/(k (L + T_f)), T_f of eq. (8) at L = 20: 13.4852 s.
  CHECK(j["gains"]["k"].get<double>() == Approx(30 / (20 + 13.4852)).epsilon(1e-12));
  CHECK(j["gains"]["ti"].get<double>() == Approx(30).epsilon(1e-12));
  CHECK(j["gains"]["td"].get<double>() == Approx(400.0 / 60).epsilon(1e-12));
  CHECK(j["gains"]["n"] == "inf");
  const std::string controller = ReadText(dir + "/controller.toml");
  CHECK(Contains(controller, "type = \"pid\""));
  CHECK(Contains(controller, "by moments"));
  CHECK(Contains(controller, "n = [ inf ]"));
  // The verification run: settled on the reference, no overshoot to speak of (Li et al.
  // 2012 Table 3, L = T: IMC 0-4.27 % over the whole box).
  const nlohmann::json sum = ReadJson(dir + "/verify/summary.json");
  CHECK(sum["status"] == "ok");
  const nlohmann::json& m = sum["metrics"];
  INFO(m.dump());
  REQUIRE(m["plant.settling_time"].is_number());
  CHECK(m["plant.settling_time"].get<double>() < 150);
  CHECK(std::abs(m["plant.final_error"].get<double>()) < 1e-4);
  CHECK(m["plant.overshoot"].get<double>() < 5);
}

TEST_CASE("cli tune pid: a tuned loop that grows in the verification run fails it",
          "[cli][tune][foptd]") {
  // IST2E at L/T = 10 (the chapter's L > T point) gives T_i < 0: the loop runs away, which the
  // scenario's own metrics (a settling time measured against the last sample) do not show.
  const std::string out = CaseDir("tune_foptd_growing");
  const CliResult r =
      Cli({"tune", "pid", std::string(LB_SOURCE_DIR) + "/bench/scenarios/foptd_step.toml", "--rule",
           "ist2e", "--set", "model.params.delay=200", "--set", "model.params.den=[20.0, 1.0]",
           "--out", out});
  INFO(r.output);
  CHECK(r.code == 1);
  CHECK(Contains(r.output, "r/plant/output -> y/plant/output is not stable"));
  const nlohmann::json j = ReadJson(out + "/foptd_step/tune_pid/tune.json");
  CHECK(j["passed"] == false);
  CHECK(j["verify"]["problems"].size() == 1);
  // The stable L < T point passes, nothing flagged.
  const CliResult ok =
      Cli({"tune", "pid", std::string(LB_SOURCE_DIR) + "/bench/scenarios/foptd_step.toml", "--rule",
           "ist2e", "--out", out + "_ok"});
  INFO(ok.output);
  CHECK(ok.code == 0);
  CHECK(ReadJson(out + "_ok/foptd_step/tune_pid/tune.json")["verify"]["problems"].empty());
}

TEST_CASE("cli tune pid: bad FOPTD input exits 2 naming the key", "[cli][tune][foptd][config]") {
  const std::string out = CaseDir("tune_foptd_bad");
  const std::string s = FoptdScenario();
  SECTION("an unknown rule lists every rule") {
    CheckExit2(Cli({"tune", "pid", s, "--rule", "pole_assignment", "--out", out}),
               {"pole_assignment", "zn", "zn_pi", "tl", "zn_classic", "tl_classic_pi", "zn_step",
                "chr", "cohen_coon", "imc", "ist2e", "gpm"});
  }
  SECTION("foptd=given without foptd_l") {
    CheckExit2(Cli({"tune", "pid", s, "--rule", "chr", "--tune", "foptd=given", "--tune",
                    "foptd_k=1", "--tune", "foptd_t=20", "--out", out}),
               {"tune.foptd = given", "tune.foptd_l"});
  }
  SECTION("foptd_t <= 0") {
    CheckExit2(Cli({"tune", "pid", s, "--rule", "chr", "--tune", "foptd=given", "--tune",
                    "foptd_k=1", "--tune", "foptd_t=-2", "--tune", "foptd_l=20", "--out", out}),
               {"tune.foptd_t", "-2"});
    CheckExit2(Cli({"tune", "pid", s, "--rule", "chr", "--tune", "foptd=given", "--tune",
                    "foptd_k=1", "--tune", "foptd_t=0", "--tune", "foptd_l=20", "--out", out}),
               {"tune.foptd_t"});
  }
  SECTION("step identification on a double integrator") {
    CheckExit2(Cli({"tune", "pid", s, "--rule", "imc", "--tune", "foptd=step", "--tune",
                    "max_duration=400", "--set", "model.params.den=[1.0, 0.0, 0.0]", "--out", out}),
               {"y/plant/output", "u/plant/input", "still moving", "double integrator",
                "tune.foptd_damping", "self-regulating", "foptd_lti.toml"});
  }
  SECTION("step identification on a pure integrator: no dead time") {
    CheckExit2(
        Cli({"tune", "pid", s, "--rule", "imc", "--tune", "foptd=step", "--set",
             "model.params.den=[1.0, 0.0]", "--set", "model.params.delay=0.0", "--out", out}),
        {"y/plant/output", "u/plant/input", "foptd_lti.toml", "L = ", "pure integrator"});
  }
  CHECK_FALSE(std::filesystem::exists(out + "/foptd_lti/tune_pid/controller.toml"));
}

}  // namespace
}  // namespace lb::cli_test
