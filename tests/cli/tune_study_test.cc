// `loopbench tune pid|nctf` and `loopbench study` through the command line: bad design
// inputs and files exit 2 naming the quantity (the tuners' and the study's results are tested
// in tests/tune and tests/study, their exit 1 in exit_codes_test.cc).

#include <catch2/catch.hpp>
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

}  // namespace
}  // namespace lb::cli_test
