// `loopbench study` (bench/study): strict parsing of study files, the metric and
// classification helpers, a reduced two-mass grid end to end (files, rows, consistency with
// the recorded CSV, independence of --jobs), and the full shipped Table 5 grid (label long).

#include "bench/study/study.h"
#include "tests/study/study_test_util.h"

#include <algorithm>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/record/recorder.h"
#include "bench/report/metrics.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

namespace fs = std::filesystem;
const std::string kSource = LB_SOURCE_DIR;
const std::string kBase = kSource + "/bench/scenarios/two_mass_nctf_step.toml";
const std::string kExperiment = kSource + "/bench/scenarios/two_mass_step_input.toml";
constexpr double kRadToDeg = 180 / std::numbers::pi;
constexpr double kCountDeg = 360.0 / 10000;  // one count of the 10,000-count load encoder

/// A fresh directory under the system temp dir, removed at the end.
std::vector<std::vector<std::string>> ReadTable(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}

/// The message of the ConfigError `f` throws ("" if none).
/// A minimal valid study text (the base scenario by absolute path).
std::string Header() {
  return "name = \"t\"\nscenario = \"" + kBase + "\"\nreference = \"r/load/angle\"\n";
}

// NCTF parameters picked by hand for the tests (until `tune nctf` designs them): the NCT of
// two_mass_step_input.toml (h = 59.4 rad/s, alpha2 = |m| = 26.5 1/s from the 50-point moving
// average of the 3 V experiment), the 9.9 Hz shaft mode as notch zeros, K_p = 0.2, K_i = 3.
const char* kNctfBlock = R"(# hand-picked NCTF for the study tests
[controller]
type = "nctf"
period = 1e-3
[controller.params]
h = 59.4
alpha2 = 26.5
kp = 0.2
ki = 3.0
notch_frequency = 9.9
loops = [{measurement = "y/load/angle", reference = "r/load/angle", command = "u/motor/voltage"}]
)";

TEST_CASE("study: strict parsing with file:line", "[study]") {
  TempDir dir("parse");
  const std::string file = (dir.path / "s.toml").string();

  SECTION("a valid file reads, with defaults and resolved paths") {
    dir.Write("ctrl.toml", kNctfBlock);
    const Study s = ParseStudy(Header() + R"(
[[controllers]]
label = "N"
tune = "given"
controller = "ctrl.toml"
[[controllers]]
label = "P"
rule = "tl"
options = ["k_max=500"]
[[axes]]
key = 'references."r/load/angle".final'
values = [0.01, 0.02]
)",
                               file);
    CHECK(s.output == "x/load/angle");
    CHECK(s.measurement == "y/load/angle");
    REQUIRE(s.controllers.size() == 2);
    CHECK(s.controllers[0].controller == (dir.path / "ctrl.toml").string());
    CHECK(s.controllers[1].tune == "pid");
    CHECK(s.controllers[1].settings.at("rule") == "tl");
    CHECK(s.axes[0].labels.empty());
    CHECK(s.oscillation_window == 0.25);
  }
  SECTION("unknown top-level key") {
    const std::string e = ErrorOf(
        [&] { ParseStudy(Header() + "colour = 3\n[[controllers]]\nlabel = \"P\"\n", file); });
    CHECK_THAT(e, Catch::Contains(file + ":4:1"));
    CHECK_THAT(e, Catch::Contains("unknown key 'colour'"));
    CHECK_THAT(e, Catch::Contains("known keys here"));
    CHECK_THAT(e, Catch::Contains("display_scale"));
  }
  SECTION("a key of another tune type is unknown") {
    const std::string e = ErrorOf([&] {
      ParseStudy(Header() + "[[controllers]]\nlabel = \"N\"\ntune = \"nctf\"\nexperiment = \"" +
                     kExperiment + "\"\nrule = \"zn\"\n",
                 file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":8:"));
    CHECK_THAT(e, Catch::Contains("unknown key 'controllers[0].rule'"));
  }
  SECTION("bad tune type names the allowed values") {
    const std::string e = ErrorOf(
        [&] { ParseStudy(Header() + "[[controllers]]\nlabel = \"L\"\ntune = \"lqr\"\n", file); });
    CHECK_THAT(e, Catch::Contains(file + ":6:"));
    CHECK_THAT(e, Catch::Contains("controllers[0].tune"));
    CHECK_THAT(e, Catch::Contains("'lqr'"));
    CHECK_THAT(e, Catch::Contains("pid, nctf, given"));
  }
  SECTION("bad rule lists the rules") {
    const std::string e = ErrorOf(
        [&] { ParseStudy(Header() + "[[controllers]]\nlabel = \"P\"\nrule = \"zz\"\n", file); });
    CHECK_THAT(e, Catch::Contains(file + ":4:"));
    CHECK_THAT(e, Catch::Contains("controllers[0]"));
    CHECK_THAT(e, Catch::Contains("tl_classic"));
  }
  SECTION("axis values and labels of different lengths") {
    const std::string e = ErrorOf([&] {
      ParseStudy(Header() +
                     "[[controllers]]\nlabel = \"P\"\n[[axes]]\nkey = "
                     "\"model.params.load_inertia_scale\"\nvalues = [1, 2, 5]\nlabels = [\"a\", "
                     "\"b\"]\n",
                 file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":6:"));
    CHECK_THAT(e, Catch::Contains("axes[0]"));
    CHECK_THAT(e, Catch::Contains("labels has 2 entries but values has 3"));
  }
  SECTION("nctf without an experiment") {
    const std::string e = ErrorOf(
        [&] { ParseStudy(Header() + "[[controllers]]\nlabel = \"N\"\ntune = \"nctf\"\n", file); });
    CHECK_THAT(e, Catch::Contains(file + ":4:"));
    CHECK_THAT(e, Catch::Contains("needs `experiment`"));
  }
  SECTION("given without a controller file, and one that does not exist") {
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(Header() + "[[controllers]]\nlabel = \"G\"\ntune = \"given\"\n", file);
               }),
               Catch::Contains("needs `controller`"));
    const std::string e = ErrorOf([&] {
      ParseStudy(
          Header() +
              "[[controllers]]\nlabel = \"G\"\ntune = \"given\"\ncontroller = \"nope.toml\"\n",
          file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":7:"));
    CHECK_THAT(e, Catch::Contains((dir.path / "nope.toml").string()));
  }
  SECTION("missing scenario file and missing required keys") {
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(
                     "scenario = \"none.toml\"\nreference = \"r/load/angle\"\n"
                     "[[controllers]]\nlabel = \"P\"\n",
                     file);
               }),
               Catch::Contains(file + ":1:12: scenario: cannot open the base scenario"));
    CHECK_THAT(ErrorOf([&] { ParseStudy(Header(), file); }),
               Catch::Contains("missing required key 'controllers'"));
  }
  SECTION("tuner options are checked at load time") {
    const std::string e = ErrorOf([&] {
      ParseStudy(Header() + "[[controllers]]\nlabel = \"P\"\noptions = [\"k_maxx=3\"]\n", file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":6:"));
    CHECK_THAT(e, Catch::Contains("controllers[0].options"));
    CHECK_THAT(e, Catch::Contains("k_maxx"));
  }
  SECTION("duplicate labels, controller axes, bad channels, TOML syntax") {
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(Header() +
                                "[[controllers]]\nlabel = \"P\"\n[[controllers]]\nlabel = "
                                "\"P\"\nrule = \"tl\"\n",
                            file);
               }),
               Catch::Contains("label 'P' is not unique"));
    // ... placed at the second label's line, not at the file's start.
    {
      const std::string text = Header() +
                               "[[controllers]]\nlabel = \"P\"\n[[controllers]]\nlabel = "
                               "\"P\"\nrule = \"tl\"\n";
      const int line = 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n')) - 2;
      CHECK_THAT(ErrorOf([&] { ParseStudy(text, file); }),
                 Catch::Contains(file + ":" + std::to_string(line) + ":"));
    }
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(Header() +
                                "[[controllers]]\nlabel = \"P\"\n[[axes]]\nkey = "
                                "\"controller.params.k\"\nvalues = [1]\n",
                            file);
               }),
               Catch::Contains("cannot be an axis"));
    CHECK_THAT(ErrorOf([&] {
                 ParseStudy(
                     "scenario = \"" + kBase +
                         "\"\nreference = \"y/load/angle\"\n[[controllers]]\nlabel = \"P\"\n",
                     file);
               }),
               Catch::Contains("role r") && Catch::Contains(file + ":2:"));
    CHECK_THAT(ErrorOf([&] { ParseStudy("name = [\n", file); }),
               Catch::Contains("TOML syntax error"));
  }
}

TEST_CASE("study: key paths, resolution estimate, metrics", "[study]") {
  CHECK(NormalizeKeyPath("model.params.load_inertia_scale") == "model.params.load_inertia_scale");
  CHECK(NormalizeKeyPath("references.\"r/load/angle\".final") == "references.r/load/angle.final");
  CHECK(NormalizeKeyPath("references.'r/load/angle'.final") == "references.r/load/angle.final");
  CHECK_THROWS_AS(NormalizeKeyPath("a..b"), ConfigError);
  CHECK_THROWS_AS(NormalizeKeyPath("a.\"b"), ConfigError);
  CHECK_THROWS_AS(NormalizeKeyPath("a.\"b.c\""), ConfigError);

  const double q = 2 * std::numbers::pi / 10000;
  std::vector<double> counts;
  for (int k : {0, 1, 2, 5, 3, 3, 40}) counts.push_back(k * q);
  CHECK(EstimateResolution(counts) == Approx(q).epsilon(1e-9));
  CHECK(EstimateResolution({0.0, 0.1, 0.25, 0.2571}) == 0);
  CHECK(EstimateResolution({1.0, 2.0}) == 0);

  // A synthetic first-order step, then a sustained oscillation, then a slow creep.
  Recording rec;
  for (const char* name : {"r/a/angle", "x/a/angle", "y/a/angle"}) {
    Channel ch;
    ch.name = name;
    ch.unit = "rad";
    rec.channels.push_back(ch);
  }
  rec.columns.resize(3);
  for (int i = 0; i <= 1000; ++i) {
    const double t = i * 1e-3;
    rec.time.push_back(t);
    const double r = t >= 0.1 ? 1.0 : 0.0;
    const double x = t >= 0.1 ? 1 - std::exp(-(t - 0.1) / 0.05) : 0.0;
    rec.columns[0].push_back(r);
    rec.columns[1].push_back(x);
    rec.columns[2].push_back(std::round(x / 0.001) * 0.001);
  }
  StudyMetricOptions o;
  o.reference = "r/a/angle";
  o.output = "x/a/angle";
  o.measurement = "y/a/angle";
  o.step_time = 0.1;
  o.step = 1;
  o.display_scale = 2;
  StudyMetrics m = ComputeStudyMetrics(rec, false, o);
  CHECK(m.classification == "ok");
  CHECK(m.resolution == Approx(0.001).epsilon(1e-6));
  CHECK(m.band == Approx(2 * 5 * 0.001).epsilon(1e-6));
  StepInfoOptions so;
  so.step_time = 0.1;
  const StepInfo si = ComputeStepInfo(rec.time, rec.columns[1], so);
  CHECK(m.settling_time == si.settling_time);
  CHECK(m.settling_time == Approx(0.05 * std::log(50)).epsilon(0.01));
  CHECK(m.overshoot == si.overshoot);
  CHECK(m.e_ss == Approx(2 * std::abs(1 - rec.columns[2].back())).margin(1e-12));
  CHECK(ComputeStudyMetrics(rec, true, o).classification == "unstable");

  Recording osc = rec;
  for (size_t i = 0; i < osc.rows(); ++i) {
    osc.columns[1][i] += 0.05 * std::sin(2 * std::numbers::pi * 10 * osc.time[i]);
  }
  m = ComputeStudyMetrics(osc, false, o);
  CHECK(m.classification == "unstable");
  CHECK(m.peak_to_peak == Approx(2 * 0.1).epsilon(0.01));
  o.oscillation_band = 0.2;  // SI: the 0.1 peak-to-peak oscillation is inside this band
  CHECK(ComputeStudyMetrics(osc, false, o).classification != "unstable");

  Recording creep = rec;
  for (size_t i = 0; i < creep.rows(); ++i) {
    if (creep.time[i] > 0.1) creep.columns[1][i] = 0.5 + 0.4 * (creep.time[i] - 0.1);
  }
  // Drifting by 0.1 over the window: not an oscillation, but not settled either.
  o.oscillation_band = 0.05;
  m = ComputeStudyMetrics(creep, false, o);
  CHECK(m.classification == "not settled");
  CHECK(m.peak_to_peak == Approx(2 * 0.4 * 0.25).epsilon(0.01));
  CHECK(m.swing == Approx(0).margin(1e-12));
  // Outside the band around the reference at the end: no settling time when y_final = r.
  o.final_from_reference = true;
  o.oscillation_band = 1;
  m = ComputeStudyMetrics(creep, false, o);
  CHECK(std::isnan(m.settling_time));
  CHECK(m.classification == "not settled");
  o.final_from_reference = false;
  o.output = "x/a/rate";
  CHECK_THROWS_WITH(ComputeStudyMetrics(rec, false, o), Catch::Contains("x/a/rate"));
}

/// The reduced grid: load inertia x1 and x5, a 1 degree step, a given NCTF and a tuned T-L PID.
std::string ReducedStudy(const TempDir& dir) {
  dir.Write("nctf.toml", kNctfBlock);
  return dir.Write("reduced.toml", R"(# reduced Table 5 grid for the default test suite
name = "reduced"
scenario = ")" + kBase + R"("
reference = "r/load/angle"
output = "x/load/angle"
measurement = "y/load/angle"
display_scale = 57.29577951308232
display_unit = "deg"
[[controllers]]
label = "NCTF"
tune = "given"
controller = "nctf.toml"
[[controllers]]
label = "T-L"
tune = "pid"
rule = "tl"
[[axes]]
key = "model.params.load_inertia_scale"
title = "Inertia"
values = [1, 5]
labels = ["J_l", "5 x J_l"]
[[axes]]
key = 'references."r/load/angle".final'
title = "Step"
values = [0.017453292519943295]
labels = ["1 deg"]
)");
}

TEST_CASE("study: reduced two-mass grid end to end", "[study]") {
  TempDir dir("reduced");
  const std::string file = ReducedStudy(dir);
  StudyOptions o;
  o.study_path = file;
  o.out_dir = (dir.path / "out1").string();
  o.jobs = 2;
  o.quiet = true;
  const StudyResult res = RunStudy(o);
  REQUIRE(res.exit_code == 0);
  const std::string out = o.out_dir + "/reduced";
  CHECK(res.dir == out);

  // Files.
  for (const char* f :
       {"table.md", "table.csv", "study.json", "study.toml", "tune/NCTF/controller.toml",
        "tune/NCTF/tune.json", "tune/T-L/controller.toml", "tune/T-L/tune.json",
        "plots/J_l__1_deg.png", "plots/J_l__1_deg.svg", "plots/5_x_J_l__1_deg.png",
        "plots/5_x_J_l__1_deg.svg"}) {
    INFO(f);
    CHECK(fs::is_regular_file(out + "/" + f));
  }
  for (const char* r :
       {"J_l__1_deg/NCTF", "J_l__1_deg/T-L", "5_x_J_l__1_deg/NCTF", "5_x_J_l__1_deg/T-L"}) {
    for (const char* f : {"scenario.toml", "signals.csv", "summary.json"}) {
      INFO(r << "/" << f);
      CHECK(fs::is_regular_file(out + "/runs/" + r + "/" + f));
    }
  }
  const nlohmann::json tune = nlohmann::json::parse(Slurp(out + "/tune/T-L/tune.json"));
  CHECK(tune["ku"].get<double>() > 0);
  CHECK(tune["tu"].get<double>() > 0);
  CHECK(tune["rule"]["name"] == "tl");
  CHECK(tune["tune"] == "pid");
  // tune/<label>/controller.toml is the controller every run of that label ran.
  for (const char* label : {"T-L", "NCTF"}) {
    INFO(label);
    const toml::table file = toml::parse_file(out + "/tune/" + label + "/controller.toml");
    std::map<std::string, std::string> locations;
    const ControllerSection written =
        ReadControllerSection(file["controller"].as_table(), {}, "controller.toml", &locations);
    for (const char* condition : {"J_l__1_deg", "5_x_J_l__1_deg"}) {
      const Scenario ran =
          LoadScenario(out + "/runs/" + condition + "/" + label + "/scenario.toml");
      CHECK(ran.controller.type == written.type);
      CHECK(ran.controller.params == written.params);
    }
  }

  // table.csv: one row per run, condition-major, controllers in file order.
  const auto csv = ReadTable(out + "/table.csv");
  REQUIRE(csv.size() == 5);
  const std::vector<std::string> header = {"condition",
                                           "model.params.load_inertia_scale",
                                           "model.params.load_inertia_scale label",
                                           "references.r/load/angle.final",
                                           "references.r/load/angle.final label",
                                           "controller",
                                           "status",
                                           "classification",
                                           "overshoot",
                                           "settling_time",
                                           "e_ss",
                                           "iae",
                                           "peak_to_peak",
                                           "swing",
                                           "band",
                                           "run"};
  CHECK(csv[0] == header);
  const std::vector<std::pair<std::string, std::string>> order = {
      {"J_l", "NCTF"}, {"J_l", "T-L"}, {"5 x J_l", "NCTF"}, {"5 x J_l", "T-L"}};
  REQUIRE(res.rows.size() == 4);
  for (size_t i = 0; i < 4; ++i) {
    INFO("row " << i);
    REQUIRE(csv[i + 1].size() == header.size());
    CHECK(csv[i + 1][2] == order[i].first);
    CHECK(csv[i + 1][4] == "1 deg");
    CHECK(csv[i + 1][5] == order[i].second);
    CHECK(res.rows[i].controller == order[i].second);
    CHECK(res.rows[i].labels[0] == order[i].first);
  }

  // The nominal NCTF run: stable, E_ss within two encoder counts.
  const StudyRow& nominal = res.rows[0];
  CHECK(nominal.metrics.status == "ok");
  CHECK(nominal.metrics.classification == "ok");
  CHECK(nominal.metrics.e_ss <= 2 * kCountDeg + 1e-9);
  CHECK(nominal.metrics.band == Approx(5 * kCountDeg).epsilon(1e-6));
  CHECK(std::isfinite(nominal.metrics.settling_time));

  // Every row's numbers agree with its recorded signals.csv and summary.json.
  for (size_t i = 0; i < 4; ++i) {
    const StudyRow& row = res.rows[i];
    INFO("row " << i << " " << row.folder);
    const Recording rec = ReadCsv(out + "/" + row.folder + "/signals.csv");
    const int r = rec.Find("r/load/angle"), x = rec.Find("x/load/angle"),
              y = rec.Find("y/load/angle");
    REQUIRE(r >= 0);
    REQUIRE(x >= 0);
    REQUIRE(y >= 0);
    const double e_ss = std::abs(rec.columns[r].back() - rec.columns[y].back()) * kRadToDeg;
    CHECK(row.metrics.e_ss == Approx(e_ss).epsilon(1e-12));
    CHECK(std::stod(csv[i + 1][10]) == Approx(e_ss).epsilon(1e-12));
    if (row.metrics.status == "ok") {
      StepInfoOptions so;
      so.step_time = 0.05;
      const StepInfo si = ComputeStepInfo(rec.time, rec.columns[x], so);
      CHECK(row.metrics.overshoot == Approx(si.overshoot).margin(1e-9));
      if (std::isfinite(si.settling_time)) {
        CHECK(row.metrics.settling_time == Approx(si.settling_time).margin(1e-9));
      }
      const nlohmann::json sum =
          nlohmann::json::parse(Slurp(out + "/" + row.folder + "/summary.json"));
      CHECK(row.metrics.overshoot ==
            Approx(sum["metrics"]["load.overshoot"].get<double>()).margin(1e-6));
    }
  }

  // table.md: the chapter's layout.
  const std::string md = Slurp(out + "/table.md");
  CHECK_THAT(md, Catch::Contains("| Inertia | Step | Controller | Overshoot (%) | Settling time "
                                 "(s) | E_ss (deg) |"));
  CHECK_THAT(md, Catch::Contains("| J_l | 1 deg | NCTF |"));
  CHECK_THAT(md, Catch::Contains("| 5 x J_l | 1 deg | NCTF |"));
  CHECK_THAT(md, Catch::Contains("|  |  | T-L |"));
  CHECK(md == res.table_md);

  // study.json lists every run.
  const nlohmann::json sj = nlohmann::json::parse(Slurp(out + "/study.json"));
  CHECK(sj["runs"].size() == 4);
  CHECK(sj["units"]["e_ss"] == "deg");
  CHECK(sj["plots_error"] == "");

  // The same study on one thread writes the same tables.
  o.out_dir = (dir.path / "out2").string();
  o.jobs = 1;
  const StudyResult res1 = RunStudy(o);
  CHECK(Slurp(o.out_dir + "/reduced/table.csv") == Slurp(out + "/table.csv"));
  CHECK(Slurp(o.out_dir + "/reduced/table.md") == Slurp(out + "/table.md"));
  CHECK(Slurp(o.out_dir + "/reduced/study.json") == Slurp(out + "/study.json"));
  CHECK(Slurp(o.out_dir + "/reduced/runs/5_x_J_l__1_deg/T-L/signals.csv") ==
        Slurp(out + "/runs/5_x_J_l__1_deg/T-L/signals.csv"));
}

TEST_CASE("study: configuration errors stop before anything runs, a failed tuning exits 1",
          "[study]") {
  TempDir dir("errors");
  dir.Write("nctf.toml", kNctfBlock);
  StudyOptions o;
  o.out_dir = (dir.path / "out").string();
  o.quiet = true;
  const std::string head = Header() +
                           "[[controllers]]\nlabel = \"N\"\ntune = \"given\"\ncontroller = "
                           "\"nctf.toml\"\n";
  // An axis key the scenario does not have.
  o.study_path = dir.Write("a.toml", head +
                                         "[[axes]]\nkey = \"model.params.inertia_scale\"\n"
                                         "values = [1, 2]\n");
  CHECK_THAT(ErrorOf([&] { RunStudy(o); }), Catch::Contains("inertia_scale"));
  CHECK_THAT(ErrorOf([&] { RunStudy(o); }), Catch::Contains(o.study_path + ":8:1: axes"));
  CHECK_FALSE(fs::exists(o.out_dir + "/t"));
  // A reference the scenario does not have.
  o.study_path =
      dir.Write("b.toml", "scenario = \"" + kBase +
                              "\"\nreference = \"r/motor/angle\"\n[[controllers]]\nlabel = \"N\"\n"
                              "tune = \"given\"\ncontroller = \"nctf.toml\"\n");
  CHECK_THAT(ErrorOf([&] { RunStudy(o); }), Catch::Contains("its references: r/load/angle"));
  // A given file that is not a controller block.
  dir.Write("bad.toml", "[controler]\ntype = \"pid\"\n");
  o.study_path =
      dir.Write("c.toml", Header() +
                              "[[controllers]]\nlabel = \"G\"\ntune = \"given\"\ncontroller = "
                              "\"bad.toml\"\n");
  CHECK_THAT(ErrorOf([&] { RunStudy(o); }), Catch::Contains("expected a [controller] table"));
  // A tuning that cannot succeed (no ultimate gain below k_max): exit 1, its rows not run.
  o.study_path =
      dir.Write("d.toml", head + "[[controllers]]\nlabel = \"P\"\noptions = [\"k_max=0.2\"]\n");
  const StudyResult r = RunStudy(o);
  CHECK(r.exit_code == 1);
  REQUIRE(r.tune_errors.count("P") == 1);
  CHECK_THAT(r.tune_errors.at("P"), Catch::Contains("k_max"));
  REQUIRE(r.rows.size() == 2);
  CHECK(r.rows[0].ran);
  CHECK_FALSE(r.rows[1].ran);
  CHECK(r.rows[1].metrics.classification == "not run");
  CHECK_THAT(r.table_md, Catch::Contains("| P | not run (tuning failed) |||"));
  CHECK(fs::is_regular_file(o.out_dir + "/t/tune/P/tune.json"));
  CHECK_FALSE(fs::exists(o.out_dir + "/t/tune/P/controller.toml"));
}

// The full shipped grid: 4 inertias x 3 steps x {Z-N, T-L, NCTF}, every controller tuned on the
// plant (label long: not in the default suite). Asserts the structure of Table 5 and the
// chapter's qualitative claims the simulation is expected to reproduce; the whole table is
// printed on failure.
TEST_CASE("study: the shipped two_mass_table5 grid (Yakub et al. 2012, Table 5)", "[.][long]") {
  TempDir dir("table5");
  StudyOptions o;
  o.study_path = kSource + "/bench/studies/two_mass_table5.toml";
  o.out_dir = dir.path.string();
  o.quiet = true;
  const StudyResult res = RunStudy(o);
  INFO(res.table_md);
  REQUIRE(res.exit_code == 0);
  REQUIRE(res.rows.size() == 36);
  CHECK(ReadTable(res.dir + "/table.csv").size() == 37);
  const nlohmann::json sj = nlohmann::json::parse(Slurp(res.dir + "/study.json"));
  CHECK(sj["runs"].size() == 36);
  CHECK(sj["plots_error"] == "");
  const auto row = [&](const std::string& condition, const std::string& controller) {
    for (const StudyRow& r : res.rows) {
      if (r.condition_id == condition && r.controller == controller) return r;
    }
    FAIL("no row " << condition << " " << controller);
    return StudyRow{};
  };
  for (const std::string inertia : {"J_l", "2_x_J_l", "5_x_J_l", "10_x_J_l"}) {
    for (const std::string step : {"0.5_deg", "1_deg", "5_deg"}) {
      const std::string c = inertia + "__" + step;
      INFO(c);
      CHECK(fs::is_regular_file(res.dir + "/plots/" + c + ".png"));
      for (const char* label : {"Z-N", "T-L", "NCTF"}) {
        CHECK(row(c, label).ran);
        CHECK(fs::is_regular_file(res.dir + "/runs/" + c + "/" + label + "/signals.csv"));
      }
      // Chapter: the improved NCTF is stable for every inertia and step.
      CHECK(row(c, "NCTF").metrics.classification != "unstable");
    }
  }
  // Chapter: both PIDs are unstable at the 5 degree step on the nominal object (at larger
  // inertias the simulated outcome depends on K_u; see the table).
  CHECK(row("J_l__5_deg", "Z-N").metrics.classification == "unstable");
  CHECK(row("J_l__5_deg", "T-L").metrics.classification == "unstable");
  CHECK(row("2_x_J_l__5_deg", "Z-N").metrics.classification == "unstable");
  CHECK(row("2_x_J_l__5_deg", "T-L").metrics.classification == "unstable");
  // Chapter's ranking of robustness: Z-N unstable at least as often as T-L, and the NCTF never.
  const auto unstable = [&](const std::string& label) {
    int n = 0;
    for (const StudyRow& r : res.rows) {
      n += r.controller == label && r.metrics.classification == "unstable";
    }
    return n;
  };
  CHECK(unstable("Z-N") >= unstable("T-L"));
  CHECK(unstable("T-L") >= 1);
  CHECK(unstable("NCTF") == 0);
  // Chapter: on the nominal object the NCTF positions to about the encoder resolution.
  CHECK(row("J_l__0.5_deg", "NCTF").metrics.e_ss <= 2 * kCountDeg + 1e-9);
  CHECK(row("J_l__1_deg", "NCTF").metrics.e_ss <= 2 * kCountDeg + 1e-9);
  CHECK(row("J_l__5_deg", "NCTF").metrics.e_ss <= 2 * kCountDeg + 1e-9);
}

}  // namespace
}  // namespace lb
