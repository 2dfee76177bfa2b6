// The effective scenario.toml a run folder holds re-runs from there: relative table files are
// written as absolute paths, so `loopbench run <folder>/scenario.toml` from any working
// directory reproduces signals.csv byte for byte.

#include <catch2/catch.hpp>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "bench/core/params.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

namespace fs = std::filesystem;

std::string CaseDir(const std::string& name) {
  const fs::path dir = fs::path(LB_BINARY_DIR) / "tests_tmp" / "scenario" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Runs `cd <cwd> && loopbench <args>`; returns the exit code, the output in `*out`.
int Loopbench(const std::string& cwd, const std::string& args, std::string* out) {
  const std::string cmd = "cd " + Quote(cwd) + " && " +
                          Quote(std::string(LB_BINARY_DIR) + "/loopbench") + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out->append(buf, n);
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// An integrator 1/s driven open loop by a table reference (linear between knots), and a
// disturbance-free record of every physics step.
const char* kTableScenario = R"(name = "table_rerun"
duration = 0.05
[physics]
engine = "reference"
step = 0.001
[model]
type = "lti"
[model.params]
num = [1.0]
den = [1.0, 0.0]
[controller]
type = "open_loop"
[references."r/plant/input"]
type = "table"
file = "data/input.csv"
column = "u"
[record]
period = 0.001
)";

const char* kTable = "t,u\n0,0\n0.01,1.5\n0.025,-0.25\n0.04,0.75\n";

TEST_CASE("effective scenario: a relative table file is written absolute", "[scenario][table]") {
  const std::string dir = CaseDir("table_absolute");
  WriteText(fs::path(dir) / "case" / "s.toml", kTableScenario);
  WriteText(fs::path(dir) / "case" / "data" / "input.csv", kTable);
  const Scenario s = LoadScenario(dir + "/case/s.toml");
  CHECK(s.references.at("r/plant/input").file == "data/input.csv");  // as written
  const toml::table effective = ScenarioToToml(s);
  const std::string expected =
      (fs::absolute(fs::path(dir) / "case" / "data" / "input.csv")).lexically_normal().string();
  CHECK(effective.at_path("references")["r/plant/input"]["file"].value_exact<std::string>() ==
        expected);
  // Read back from another folder, it loads the same knots.
  WriteText(fs::path(dir) / "elsewhere" / "scenario.toml", TomlToString(effective));
  const Scenario back = LoadScenario(dir + "/elsewhere/scenario.toml");
  const RunResult a = RunScenario(s, "");
  const RunResult b = RunScenario(back, "");
  REQUIRE(a.recording.rows() == 51);
  CHECK(a.recording.columns == b.recording.columns);
  CHECK(a.recording.time == b.recording.time);
  // An absolute file stays as it is; other sources are untouched.
  CHECK(ScenarioToToml(back).at_path("references")["r/plant/input"]["file"]
            .value_exact<std::string>() == expected);
}

TEST_CASE("cli a run folder's scenario.toml with a table source re-runs byte for byte from "
          "another working directory",
          "[scenario][table][cli]") {
  const std::string dir = CaseDir("table_rerun");
  WriteText(fs::path(dir) / "case" / "s.toml", kTableScenario);
  WriteText(fs::path(dir) / "case" / "data" / "input.csv", kTable);
  fs::create_directories(fs::path(dir) / "other");
  // First run by relative paths from the folder above the scenario.
  std::string out1;
  REQUIRE(Loopbench(dir, "run case/s.toml --out first", &out1) == 0);
  INFO(out1);
  const fs::path run1 = fs::path(dir) / "first" / "table_rerun" / "reference";
  REQUIRE(fs::exists(run1 / "signals.csv"));
  // Then from an unrelated working directory, from the run folder's effective scenario.
  std::string out2;
  const int code = Loopbench(dir + "/other",
                             "run " + Quote((run1 / "scenario.toml").string()) + " --out " +
                                 Quote(dir + "/second"),
                             &out2);
  INFO(out2);
  REQUIRE(code == 0);
  const fs::path run2 = fs::path(dir) / "second" / "table_rerun" / "reference";
  const std::string first = ReadText(run1 / "signals.csv");
  CHECK(first.size() > 100);
  CHECK(ReadText(run2 / "signals.csv") == first);
  // And once more from the first run folder itself: the effective scenario is a fixed point.
  CHECK(ReadText(run2 / "scenario.toml") == ReadText(run1 / "scenario.toml"));
}

}  // namespace
}  // namespace lb
