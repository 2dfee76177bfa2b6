// `loopbench study` layout = "metrics" and [[cases]] (bench/study): strict parsing of the new
// keys (file:line), the cases x axes grid order, the % reduction arithmetic, the tables from
// rows with a missing metric, and a reduced metrics study on the mass-spring cart end to end
// (values against each run's summary.json, the per-controller `set`, tune = "scenario", a
// metric no run produces).

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/run/sweep.h"
#include "bench/study/study.h"
#include "bench/study/study_steps.h"
#include "tests/study/study_test_util.h"

namespace lb {
namespace {

namespace fs = std::filesystem;
const std::string kSource = LB_SOURCE_DIR;
const std::string kPidStep = kSource + "/bench/scenarios/mass_spring_pid_step.toml";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A metrics study over the shipped mass-spring PID step with two controllers.
std::string MetricsHeader() {
  return "name = \"m\"\nlayout = \"metrics\"\nscenario = \"" + kPidStep +
         "\"\nmetrics = [\"cart.iae\", \"cart.u_peak\"]\n";
}
const char* kTwoControllers = R"(
[[controllers]]
label = "own"
tune = "scenario"
[[controllers]]
label = "weak"
tune = "scenario"
set = ["controller.params.k=100"]
)";

TEST_CASE("study metrics layout: strict parsing with file:line", "[study][metrics]") {
  TempDir dir("parse");
  const std::string file = (dir.path / "s.toml").string();

  SECTION("a valid file reads") {
    const Study s = ParseStudy(MetricsHeader() + "baseline = \"own\"\n" + kTwoControllers, file);
    CHECK(s.layout == "metrics");
    CHECK(s.baseline == "own");
    CHECK(s.controllers[1].set == std::vector<std::string>{"controller.params.k=100"});
    CHECK(s.controllers[0].tune == "scenario");
    CHECK(s.MetricLabel(1) == "cart.u_peak");
    CHECK(s.MetricScale(0) == 1);
  }
  SECTION("a baseline that is not a controller names `baseline` and the labels") {
    const std::string e = ErrorOf(
        [&] { ParseStudy(MetricsHeader() + "baseline = \"passive\"\n" + kTwoControllers, file); });
    CHECK_THAT(e, Catch::Contains(file + ":5:") && Catch::Contains("baseline = 'passive'") &&
                      Catch::Contains("own, weak"));
  }
  SECTION("a step-layout key in a metrics study is unknown, at its line") {
    const std::string e = ErrorOf([&] {
      ParseStudy(MetricsHeader() + "reference = \"r/cart/position\"\n" + kTwoControllers, file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":5:1") && Catch::Contains("unknown key 'reference'"));
  }
  SECTION("a metrics-layout key in a step study is unknown") {
    const std::string e = ErrorOf([&] {
      ParseStudy("scenario = \"" + kPidStep +
                     "\"\nreference = \"r/cart/position\"\nbaseline = \"own\"\n" + kTwoControllers,
                 file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":3:1") && Catch::Contains("unknown key 'baseline'"));
  }
  SECTION("metrics are required and named <element>.<metric>") {
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(
                     "layout = \"metrics\"\nscenario = \"" + kPidStep + "\"\n" + kTwoControllers,
                     file);
               }),
               Catch::Contains("missing required key 'metrics'"));
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy("layout = \"metrics\"\nscenario = \"" + kPidStep +
                                "\"\nmetrics = [\"iae\"]\n" + kTwoControllers,
                            file);
               }),
               Catch::Contains(file + ":3:") && Catch::Contains("'iae'"));
  }
  SECTION("metric_better: smaller, larger, none or \"\" (from the name), one per metric") {
    const Study s = ParseStudy(
        MetricsHeader() + "metric_better = [\"larger\", \"\"]\n" + kTwoControllers, file);
    CHECK(s.MetricBetter(0) == "larger");
    CHECK(s.MetricBetter(1) == "smaller");  // u_peak: effort, smaller is better
    CHECK(ParseStudy(MetricsHeader() + kTwoControllers, file).MetricBetter(0) == "smaller");
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(
                     MetricsHeader() + "metric_better = [\"higher\", \"none\"]\n" + kTwoControllers,
                     file);
               }),
               Catch::Contains(file + ":5:") && Catch::Contains("metric_better[0] = 'higher'") &&
                   Catch::Contains("\"smaller\", \"larger\", \"none\""));
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(MetricsHeader() + "metric_better = [\"none\"]\n" + kTwoControllers,
                            file);
               }),
               Catch::Contains(file + ":5:") && Catch::Contains("metric_better has 1 entries"));
    // The default by name: margins, bandwidths and reductions are larger-is-better.
    CHECK(DefaultMetricBetter("loop.phase_margin") == "larger");
    CHECK(DefaultMetricBetter("loop.gain_margin") == "larger");
    CHECK(DefaultMetricBetter("loop.bandwidth_hz") == "larger");
    CHECK(DefaultMetricBetter("body.noise_reduction") == "larger");
    CHECK(DefaultMetricBetter("cart.iae") == "smaller");
    CHECK(DefaultMetricBetter("cart.marginal_cost") == "smaller");
  }
  SECTION("labels, scales and units: one per metric; a scale needs its unit") {
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(MetricsHeader() + "metric_labels = [\"IAE\"]\n" + kTwoControllers,
                            file);
               }),
               Catch::Contains(file + ":5:") && Catch::Contains("metric_labels has 1 entries"));
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(MetricsHeader() + "metric_scales = [1000, 1]\n" + kTwoControllers,
                            file);
               }),
               Catch::Contains("metric_units"));
    const Study s = ParseStudy(MetricsHeader() +
                                   "metric_scales = [1000, 1]\nmetric_units = [\"mm*s\", \"\"]\n" +
                                   kTwoControllers,
                               file);
    CHECK(s.MetricScale(0) == 1000);
    CHECK(s.MetricUnitGiven(0) == "mm*s");
  }
  SECTION("[[cases]]: unknown keys at their line, scenario files checked, labels unique") {
    const std::string body =
        std::string("name = \"m\"\nlayout = \"metrics\"\nmetrics = [\"cart.iae\"]\n") +
        kTwoControllers;
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(
                     body + "[[cases]]\nlabel = \"a\"\nscenario = \"" + kPidStep + "\"\nroad = 1\n",
                     file);
               }),
               Catch::Contains(file + ":15:") && Catch::Contains("unknown key 'cases[0].road'"));
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(body + "[[cases]]\nlabel = \"a\"\nscenario = \"nope.toml\"\n", file);
               }),
               Catch::Contains("cases[0].scenario") && Catch::Contains("nope.toml"));
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(body + "[[cases]]\nlabel = \"a\"\nscenario = \"" + kPidStep +
                                "\"\n[[cases]]\nlabel = \"a\"\nscenario = \"" + kPidStep + "\"\n",
                            file);
               }),
               Catch::Contains("label 'a' is not unique"));
    // Unique as folder names: "a b" and "a_b" are both a_b; "L<T" and "L>T" are L_lt_T, L_gt_T.
    const auto two = [&](const std::string& a, const std::string& b) {
      return body + "[[cases]]\nlabel = \"" + a + "\"\nscenario = \"" + kPidStep +
             "\"\n[[cases]]\nlabel = \"" + b + "\"\nscenario = \"" + kPidStep + "\"\n";
    };
    CHECK_THAT(ErrorOf([&] { ParseStudy(two("a b", "a_b"), file); }),
               Catch::Contains("label 'a_b' is not unique (as a folder name: a_b)"));
    CHECK(ParseStudy(two("L<T", "L>T"), file).cases.size() == 2);
    CHECK(PathComponent("L<T") == "L_lt_T");
    CHECK(PathComponent("L>T") == "L_gt_T");
    CHECK(PathComponent("L=T") == "L=T");
    CHECK_THAT(ErrorOf([&] { ParseStudy(body, file); }),
               Catch::Contains("scenario") && Catch::Contains("[[cases]]"));
  }
  SECTION("tune_set belongs to tuned controllers only") {
    const Study ok =
        ParseStudy(MetricsHeader() +
                       "[[controllers]]\nlabel = \"a\"\nrule = \"zn\"\n"
                       "tune_set = ['disturbances.\"w/road/height\"={ type = \"constant\" }']\n",
                   file);
    CHECK(ok.controllers[0].tune_set.size() == 1);
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(MetricsHeader() +
                                "[[controllers]]\nlabel = \"a\"\ntune = \"scenario\"\n"
                                "tune_set = [\"duration=1\"]\n",
                            file);
               }),
               Catch::Contains("unknown key 'controllers[0].tune_set'"));
  }
  SECTION("tune = \"scenario\" takes no tuner keys; a bad set entry names set") {
    CHECK_THAT(
        ErrorOf([&] {
          ParseStudy(MetricsHeader() +
                         "[[controllers]]\nlabel = \"a\"\ntune = \"scenario\"\nrule = \"zn\"\n",
                     file);
        }),
        Catch::Contains(file + ":8:") && Catch::Contains("unknown key 'controllers[0].rule'"));
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(
                     MetricsHeader() +
                         "[[controllers]]\nlabel = \"a\"\ntune = \"scenario\"\nset = [\"k\"]\n",
                     file);
               }),
               Catch::Contains(file + ":8:") && Catch::Contains("set[0]") &&
                   Catch::Contains("key.path=value"));
  }
}

TEST_CASE("study: the grid is cases (slowest) x axes (first slowest)", "[study][metrics]") {
  TempDir dir("grid");
  const Study s = ParseStudy(
      std::string("layout = \"metrics\"\nmetrics = [\"cart.iae\"]\n") + kTwoControllers +
          "[[cases]]\nlabel = \"bump\"\nscenario = \"" + kPidStep +
          "\"\n[[cases]]\nlabel = \"pot hole\"\nscenario = \"" + kPidStep +
          "\"\n[[axes]]\nkey = 'references.\"r/cart/position\".final'\nvalues = [0.01, 0.02]\n"
          "title = \"Step\"\n[[axes]]\nkey = \"model.params.mass\"\nvalues = [1, 2, 3]\n",
      (dir.path / "s.toml").string());
  const std::vector<Condition> grid = GridOf(s);
  REQUIRE(grid.size() == 12);
  std::vector<std::string> ids;
  for (const Condition& c : grid) ids.push_back(c.id);
  CHECK(ids[0] == "bump__0.01__1");
  CHECK(ids[1] == "bump__0.01__2");
  CHECK(ids[3] == "bump__0.02__1");
  CHECK(ids[6] == "pot_hole__0.01__1");
  CHECK(ids[11] == "pot_hole__0.02__3");
  CHECK(grid[7].case_label == "pot hole");
  CHECK(grid[7].case_index == 1);
  CHECK(grid[7].overrides ==
        std::vector<std::string>{"references.r/cart/position.final=0.01", "model.params.mass=2"});
  CHECK(ShownLabels(grid[7]) == std::vector<std::string>{"pot hole", "0.01", "2"});
  CHECK(ShownTitles(s) == std::vector<std::string>{"Case", "Step", "mass"});
  CHECK(NominalScenario(s) == kPidStep);  // the first case's scenario
}

TEST_CASE("study: % reduction = 100 (baseline - value) / baseline", "[study][metrics]") {
  CHECK(ReductionPercent(10, 7) == Approx(30));
  CHECK(ReductionPercent(10, 12) == Approx(-20));
  CHECK(ReductionPercent(-4, -2) == Approx(50));  // relative to the baseline's own value
  // Of the magnitudes: a signed error that changes sign and shrinks is reduced, not > 100 %.
  CHECK(ReductionPercent(-0.09, 0.0009) == Approx(99));
  CHECK(ReductionPercent(-2, 3) == Approx(-50));
  CHECK(ReductionPercent(2.5, 0) == Approx(100));
  CHECK(std::isnan(ReductionPercent(0, 1)));
  CHECK(std::isnan(ReductionPercent(kNaN, 1)));
  CHECK(std::isnan(ReductionPercent(1, kNaN)));
  // A baseline near 0 against a real value: no percentage (0.002 % against 17.6 % of overshoot
  // would read -879900 %), down to |baseline| = kReductionMinBaselineRatio |value|.
  CHECK(std::isnan(ReductionPercent(0.002, 17.6)));
  CHECK(ReductionPercent(1, 99) == Approx(-9800));
  CHECK(std::isnan(ReductionPercent(1, 101)));
  CHECK(ReductionPercent(17.6, 0.002) == Approx(99.98864));  // the other way round is fine
}

TEST_CASE("study: the % reduction cell of table.md, and the difference where it is undefined",
          "[study][metrics]") {
  CHECK(ReductionCell(10, 7, 1) == "30.0");
  CHECK(ReductionCell(10, 12, 1000) == "-20.0");  // the scale cancels in a ratio
  CHECK(ReductionCell(0.002, 17.6, 1) == "Δ +17.6");
  CHECK(ReductionCell(0, -0.5, 1000) == "Δ -500");  // value - baseline, display unit
  CHECK(ReductionCell(0, 0, 1) == "n/a");
  CHECK(ReductionCell(kNaN, 1, 1) == "n/a");
  CHECK(ReductionCell(1, kNaN, 1) == "n/a");
}

TEST_CASE("study metrics tables: columns, % reduction, a missing metric is n/a with a note",
          "[study][metrics]") {
  TempDir dir("tables");
  const Study s = ParseStudy(MetricsHeader() +
                                 "baseline = \"weak\"\nmetric_labels = [\"IAE\", "
                                 "\"peak force\"]\nmetric_scales = [1000, 1]\n"
                                 "metric_units = [\"mm*s\", \"\"]\n" +
                                 kTwoControllers,
                             (dir.path / "s.toml").string());
  const std::vector<Condition> grid = GridOf(s);
  std::vector<StudyRow> rows(2);
  for (size_t k = 0; k < 2; ++k) {
    rows[k].condition_id = "base";
    rows[k].controller = s.controllers[k].label;
    rows[k].ran = true;
    rows[k].folder = "runs/base/" + rows[k].controller;
    rows[k].metric_units = {"m*s", "N"};
  }
  rows[0].metric_values = {0.004, kNaN};  // own: no peak force in its summary.json
  rows[0].missing = {"cart.u_peak"};
  rows[0].metric_units[1] = "";
  rows[1].metric_values = {0.016, 5};  // weak, the baseline
  std::vector<StudyTuned> tuned(2);
  tuned[0].ok = tuned[1].ok = true;
  const std::string md = StudyMetricsTableMd(s, grid, rows, tuned);
  // The baseline's column comes first, then each other controller with its reduction.
  CHECK_THAT(md, Catch::Contains("| Parameter | weak | own | % reduction (own) |"));
  CHECK_THAT(md, Catch::Contains("| IAE (mm*s) | 16 | 4 | 75.0 |"));
  CHECK_THAT(md, Catch::Contains("| peak force (N) | 5 | n/a | n/a |"));
  CHECK_THAT(md, Catch::Contains("own: n/a = not in its summary.json: cart.u_peak"));
  const std::string csv = StudyMetricsTableCsv(s, rows);
  CHECK_THAT(csv, Catch::Contains("base,,own,ok,cart.iae,IAE,0.004,m*s,75,runs/base/own\n"));
  CHECK_THAT(csv, Catch::Contains("base,,own,ok,cart.u_peak,peak force,,,,runs/base/own\n"));
  CHECK_THAT(csv, Catch::Contains("base,,weak,ok,cart.u_peak,peak force,5,N,,runs/base/weak\n"));
}

/// The run folder's summary.json metric `name`.
double SummaryMetric(const fs::path& run, const std::string& name) {
  const nlohmann::json j = nlohmann::json::parse(Slurp((run / "summary.json").string()));
  return j["metrics"][name].get<double>();
}

TEST_CASE("study metrics layout: a reduced mass-spring grid end to end", "[study][metrics]") {
  TempDir dir("e2e");
  dir.Write("stiff.toml",
            "[controller]\ntype = \"pid\"\nperiod = 1e-3\n[controller.params]\nk = 800.0\nti = "
            "0.5\ntd = 0.05\n");
  // Two cases: the shipped 2 s step and a 1 s copy of it.
  std::string short_text = Slurp(kPidStep);
  short_text.replace(short_text.find("duration = 2.0"), 14, "duration = 1.0");
  dir.Write("short.toml", short_text);
  const std::string study = dir.Write("ms.toml", R"(name = "ms"
layout = "metrics"
metrics = ["cart.iae", "cart.u_peak"]
baseline = "own"
plot_channels = ["x/cart/position"]
[[cases]]
label = "long"
scenario = ")" + kPidStep + R"("
title = "Two seconds"
[[cases]]
label = "short"
scenario = "short.toml"
[[controllers]]
label = "own"
tune = "scenario"
[[controllers]]
label = "stiff"
tune = "given"
controller = "stiff.toml"
[[controllers]]
label = "weak"
tune = "scenario"
set = ["controller.params.k=100"]
[[axes]]
key = 'references."r/cart/position".final'
values = [0.02, 0.04]
title = "Step"
)");
  StudyOptions opt;
  opt.study_path = study;
  opt.out_dir = (dir.path / "out").string();
  opt.jobs = 2;
  opt.quiet = true;
  const StudyResult r = RunStudy(opt);
  REQUIRE(r.exit_code == 0);
  const fs::path out = dir.path / "out" / "ms";
  REQUIRE(r.rows.size() == 12);
  // Condition-major, cases slowest, controllers in file order.
  CHECK(r.rows[0].condition_id == "long__0.02");
  CHECK(r.rows[3].condition_id == "long__0.04");
  CHECK(r.rows[6].condition_id == "short__0.02");
  CHECK(r.rows[7].controller == "stiff");
  for (const StudyRow& row : r.rows) {
    INFO(row.condition_id << " " << row.controller);
    REQUIRE(row.ran);
    REQUIRE(row.missing.empty());
    // The tabulated values are the run folder's summary.json.
    CHECK(row.metric_values[0] == SummaryMetric(out / row.folder, "cart.iae"));
    CHECK(row.metric_values[1] == SummaryMetric(out / row.folder, "cart.u_peak"));
    // Physics: the peak force is the proportional kick K * step at the step (b = 1, the
    // derivative on the measurement), unless the 50 N drive limit clips it.
    const double step = row.values[0];
    const double k = row.controller == "own" ? 400 : row.controller == "stiff" ? 800 : 100;
    CHECK(row.metric_values[1] == Approx(std::min(k * step, 50.0)).epsilon(0.01));
  }
  // The per-controller set reached the run's scenario; tune = scenario kept its own PID.
  const std::string weak_scenario = Slurp((out / "runs/short__0.04/weak/scenario.toml").string());
  CHECK_THAT(weak_scenario, Catch::Contains("k = [ 100.0 ]"));
  CHECK_THAT(Slurp((out / "runs/short__0.04/own/scenario.toml").string()),
             Catch::Contains("k = [ 400.0 ]"));
  CHECK_THAT(Slurp((out / "runs/short__0.04/own/scenario.toml").string()),
             Catch::Contains("duration = 1.0"));
  // % reduction in table.csv from the values themselves.
  const nlohmann::json j = nlohmann::json::parse(Slurp((out / "study.json").string()));
  CHECK(j["layout"] == "metrics");
  CHECK(j["baseline"] == "own");
  for (const auto& run : j["runs"]) {
    if (run["controller"] == "own") {
      CHECK(run["reduction_percent"].empty());
      continue;
    }
    for (const char* m : {"cart.iae", "cart.u_peak"}) {
      double base = 0;
      for (const auto& b : j["runs"]) {
        if (b["condition"] == run["condition"] && b["controller"] == "own") base = b["metrics"][m];
      }
      const double v = run["metrics"][m];
      CHECK(run["reduction_percent"][m].get<double>() == Approx(100 * (base - v) / base));
    }
  }
  const std::string md = Slurp((out / "table.md").string());
  CHECK_THAT(md, Catch::Contains("## Two seconds, Step = 0.02"));
  CHECK_THAT(md, Catch::Contains("## Table 3: short, Step = 0.02"));
  CHECK_THAT(md,
             Catch::Contains(
                 "| Parameter | own | stiff | % reduction (stiff) | weak | % reduction (weak) |"));
  CHECK(fs::exists(out / "plots" / "long__0.02__x_cart_position.png"));
  CHECK(fs::exists(out / "plots" / "short__0.04__x_cart_position.svg"));
  CHECK(fs::exists(out / "tune/stiff/controller.toml"));
  CHECK_FALSE(fs::exists(out / "tune/own/controller.toml"));
  const std::string csv = Slurp((out / "table.csv").string());
  CHECK(
      csv.rfind("condition,case,references.r/cart/position.final,references.r/cart/position.final "
                "label,controller,status,metric,label,value,unit,reduction_percent,run\n",
                0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 1 + 12 * 2);
}

TEST_CASE("study metrics layout: a metric no run produces fails the study, naming it",
          "[study][metrics]") {
  TempDir dir("missing");
  const std::string study = dir.Write(
      "ms.toml", "name = \"ms\"\nlayout = \"metrics\"\nscenario = \"" + kPidStep +
                     "\"\nmetrics = [\"cart.iae\", \"cart.no_such_metric\"]\n[[controllers]]\n"
                     "label = \"own\"\ntune = \"scenario\"\n");
  StudyOptions opt;
  opt.study_path = study;
  opt.out_dir = (dir.path / "out").string();
  opt.quiet = true;
  const StudyResult r = RunStudy(opt);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.verdicts, Catch::Contains("cart.no_such_metric") && Catch::Contains("cart.u_peak"));
  CHECK_THAT(r.table_md, Catch::Contains("n/a = not in its summary.json: cart.no_such_metric"));
  REQUIRE(r.rows.size() == 1);
  CHECK(std::isfinite(r.rows[0].metric_values[0]));
  // A plot channel no run records is a configuration error naming plot_channels.
  const std::string bad = dir.Write(
      "bad.toml", "name = \"bad\"\nlayout = \"metrics\"\nscenario = \"" + kPidStep +
                      "\"\nmetrics = [\"cart.iae\"]\nplot_channels = [\"x/body/acceleration\"]\n"
                      "[[controllers]]\nlabel = \"own\"\ntune = \"scenario\"\n");
  opt.study_path = bad;
  CHECK_THAT(ErrorOf([&] { RunStudy(opt); }),
             Catch::Contains("plot_channels[0] = 'x/body/acceleration'") &&
                 Catch::Contains("x/cart/position"));
}

}  // namespace
}  // namespace lb
