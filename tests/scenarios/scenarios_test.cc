// Every shipped scenario (LB_SOURCE_DIR/bench/scenarios/*.toml, found at run time, so a new
// scenario is covered without touching this file):
//  - starts with a comment header saying what it reproduces, and has a description;
//  - loads, and its effective scenario (ScenarioToToml -> text -> ParseScenario) loads back to
//    the same effective table;
//  - runs short (about 0.1 s, a whole multiple of its physics step) on every engine of its
//    model without diverging, records the expected rows, and Evaluate gives a status.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <string>
#include <vector>

#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/registry.h"

namespace lb {
namespace {

namespace fs = std::filesystem;

const std::string kScenarioDir = std::string(LB_SOURCE_DIR) + "/bench/scenarios";

std::vector<fs::path> ShippedScenarios() {
  std::vector<fs::path> out;
  if (!fs::is_directory(kScenarioDir)) return out;
  for (const auto& e : fs::directory_iterator(kScenarioDir)) {
    if (e.is_regular_file() && e.path().extension() == ".toml") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The short duration: about `target` s, at least two record periods and one controller
/// period, never longer than the scenario itself, as a whole multiple of the physics step.
std::string ShortDuration(const Scenario& s, double target) {
  const double h = s.physics.step;
  double d = std::max({target, 2 * s.record.period, s.controller.period});
  // A wavelet filter bank (mrpid, wavenet_pid) must be shorter than the run: 1 s covers db2 at
  // level 3 up to a controller period of 0.04 s.
  if (s.controller.type == "mrpid" || s.controller.type == "wavenet_pid") d = std::max(d, 1.0);
  d = std::min(d, s.duration);
  const double n = std::max(1.0, std::round(d / h));
  return fmt::format("{:.17g}", n * h);
}

TEST_CASE("scenarios: there are shipped scenarios", "[scenarios]") {
  INFO("scenario folder " << kScenarioDir);
  CHECK_FALSE(ShippedScenarios().empty());
}

TEST_CASE("scenarios: every shipped scenario starts with a header comment and has a description",
          "[scenarios]") {
  const std::vector<fs::path> files = ShippedScenarios();
  REQUIRE_FALSE(files.empty());
  for (const fs::path& f : files) {
    INFO("scenario " << f.string());
    std::ifstream in(f);
    REQUIRE(in.good());
    std::string first;
    std::getline(in, first);
    CHECK(first.rfind("#", 0) == 0);
    // Some words about what it reproduces, not a bare '#'.
    std::string words = first.substr(std::min<size_t>(1, first.size()));
    words.erase(0, words.find_first_not_of(" \t#"));
    CHECK(words.size() >= 10);
    try {
      const Scenario s = LoadScenario(f.string());
      CHECK_FALSE(s.description.empty());
    } catch (const std::exception& e) {
      FAIL_CHECK("does not load: " << e.what());
    }
  }
}

TEST_CASE("scenarios: every shipped scenario round-trips through its effective table",
          "[scenarios]") {
  const std::vector<fs::path> files = ShippedScenarios();
  REQUIRE_FALSE(files.empty());
  for (const fs::path& f : files) {
    INFO("scenario " << f.string());
    try {
      const Scenario s = LoadScenario(f.string());
      const toml::table effective = ScenarioToToml(s);
      const std::string text = TomlToString(effective);
      INFO("effective scenario:\n" << text);
      const Scenario back = ParseScenario(text, f.string());
      const toml::table again = ScenarioToToml(back);
      CHECK(TomlToString(again) == text);
      CHECK(again == effective);
      CHECK(back.name == s.name);
      CHECK(back.TotalSteps() == s.TotalSteps());
      CHECK(back.StepsPerControl() == s.StepsPerControl());
      CHECK(back.StepsPerRecord() == s.StepsPerRecord());
    } catch (const std::exception& e) {
      FAIL_CHECK("error: " << e.what());
    }
  }
}

TEST_CASE("scenarios: every shipped scenario runs short on every engine of its model",
          "[scenarios]") {
  const std::vector<fs::path> files = ShippedScenarios();
  REQUIRE_FALSE(files.empty());
  for (const fs::path& f : files) {
    INFO("scenario " << f.string());
    Scenario full, s;
    try {
      full = LoadScenario(f.string());
      s = LoadScenario(f.string(), {"duration=" + ShortDuration(full, 0.1)});
    } catch (const std::exception& e) {
      FAIL_CHECK("does not load: " << e.what());
      continue;
    }
    INFO("duration " << s.duration << " s, step " << s.physics.step << " s");
    CHECK(s.duration <= full.duration);
    std::vector<std::string> engines;
    try {
      engines = ModelEngines(FindModel(s.model.type));
    } catch (const std::exception& e) {
      FAIL_CHECK(e.what());
      continue;
    }
    CHECK_FALSE(engines.empty());
    // The scenario's own engine is one of them.
    CHECK(std::find(engines.begin(), engines.end(), s.physics.engine) != engines.end());
    for (const std::string& engine : engines) {
      INFO("engine " << engine);
      RunResult run;
      try {
        run = RunScenario(s, engine);
      } catch (const std::exception& e) {
        FAIL_CHECK("RunScenario throws: " << e.what());
        continue;
      }
      INFO("diverged at " << run.diverged_at << " s on " << run.diverged_channel);
      CHECK_FALSE(run.diverged);
      CHECK(run.engine == engine);
      CHECK(run.steps == s.TotalSteps());
      const Recording& rec = run.recording;
      CHECK_FALSE(rec.channels.empty());
      CHECK(rec.rows() == static_cast<size_t>(s.TotalSteps() / s.StepsPerRecord() + 1));
      REQUIRE(rec.rows() >= 2);
      CHECK(rec.time.front() == 0.0);
      for (size_t k = 1; k < rec.rows(); ++k) CHECK(rec.time[k] > rec.time[k - 1]);
      for (const auto& column : rec.columns) {
        CHECK(column.size() == rec.rows());
        CHECK(std::all_of(column.begin(), column.end(),
                          [](double v) { return std::isfinite(v); }));
      }
      const Summary sum = Evaluate(s, run);
      CHECK((sum.status == "ok" || sum.status == "failed_checks"));
      CHECK(sum.checks.size() == s.report.checks.size());
      CHECK_FALSE(SummaryJson(sum).empty());
    }
  }
}

}  // namespace
}  // namespace lb
