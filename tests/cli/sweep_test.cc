// `loopbench sweep`: the grid comes from --vary or, without it, from the scenario's [sweep]
// vary list; OUT/<scenario>/sweep/ holds one run folder per point and engine, sweep.csv,
// sweep.md and sweep.json; nothing to sweep is a usage error.

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "models/registry.h"
#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;

TEST_CASE("cli sweep without --vary or a [sweep] vary list exits 2", "[cli][sweep]") {
  const std::string dir = CaseDir("sweep_nothing");
  const std::string file = WriteText(dir + "/s.toml", LtiText());
  const CliResult r = Cli({"sweep", file, "--out", dir + "/out"});
  INFO(r.output);
  CHECK(r.code == 2);
  CHECK(Contains(r.output, file + ": nothing to sweep"));
  CHECK(Contains(r.output, "--vary"));
  CHECK_FALSE(fs::exists(dir + "/out"));
}

TEST_CASE("cli sweep runs one folder per point of --vary or of the [sweep] list", "[cli][sweep]") {
  const std::string dir = CaseDir("sweep_grid");
  const std::string file =
      WriteText(dir + "/s.toml", LtiText() + Table("sweep", {{"vary", "[\"seed=1,2\"]"}}));
  SECTION("--vary on every engine") {
    const CliResult r = Cli({"sweep", file, "--vary", "controller.params.k=2,5", "--engine", "all",
                             "--jobs", "2", "--out", dir + "/out"});
    INFO(r.output);
    REQUIRE(r.code == 0);
    for (const char* point : {"k=2", "k=5"}) {
      for (const std::string& e : ModelEngines(FindModel("lti"))) {
        INFO(point << " " << e);
        CHECK(fs::exists(dir + "/out/cli_lti/sweep/" + point + "/" + e + "/signals.csv"));
      }
    }
    CHECK_FALSE(fs::exists(dir + "/out/cli_lti/sweep/seed=1"));
    CHECK(fs::exists(dir + "/out/cli_lti/sweep/sweep.csv"));
    CHECK(fs::exists(dir + "/out/cli_lti/sweep/sweep.md"));
  }
  SECTION("the scenario's [sweep] vary list") {
    const CliResult r = Cli({"sweep", file, "--out", dir + "/out"});
    INFO(r.output);
    REQUIRE(r.code == 0);
    CHECK(fs::exists(dir + "/out/cli_lti/sweep/seed=1/reference/signals.csv"));
    CHECK(fs::exists(dir + "/out/cli_lti/sweep/seed=2/reference/signals.csv"));
    const std::string csv = ReadText(dir + "/out/cli_lti/sweep/sweep.csv");
    INFO(csv);
    CHECK(Contains(csv, "seed"));
  }
}

}  // namespace
}  // namespace lb::cli_test
