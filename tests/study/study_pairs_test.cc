// The paired-difference metrics of layout = "metrics" ([[pairs]], bench/study/README.md):
// strict parsing with file:line, ComputePairValue on synthetic records (closed forms, a
// diverged run's common finite part, record times that differ), the checks before the runs,
// and a reduced DC-motor study end to end (a noisy case, its noise-free twin by the case's `set`
// and an identical clean file x two
// step sizes x two controllers) whose pair values are checked against the difference of the
// two runs' signals.csv, and are exactly zero for two identical cases.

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
#include "bench/record/recorder.h"
#include "bench/study/study.h"
#include "tests/study/study_test_util.h"
#include "bench/study/study_steps.h"

namespace lb {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The DC motor G(s) = 22/(s(s + 4)) of Cruz Tolentino et al. (2012) under a PD position
/// loop, a unit step at 0.1 s; `extra` is added to [model.params] (e.g. the noise).
std::string MotorScenario(const std::string& extra, double duration = 1.0) {
  return "duration = " + std::to_string(duration) + R"(
seed = 3
[physics]
engine = "reference"
step = 1e-3
[model]
type = "lti"
[model.params]
num = [22.0]
den = [1.0, 4.0, 0.0]
)" + extra +
         R"(
[controller]
type = "pid"
period = 1e-3
[controller.params]
k = 2.0
ti = 0.0
td = 0.05
[references."r/plant/output"]
type = "step"
final = 1.0
start = 0.1
[record]
period = 1e-3
)";
}

const char* kCasesAndControllers = R"(
[[cases]]
label = "noisy"
scenario = "noisy.toml"
[[cases]]
label = "clean"
scenario = "clean.toml"
[[controllers]]
label = "pd"
tune = "scenario"
)";

std::string PairEntry(const std::string& body) { return "[[pairs]]\n" + body; }

const char* kGoodPair = R"(name = "plant.noise_u_rms"
channel = "u/plant/input"
on = "noisy"
off = "clean"
)";

TEST_CASE("study pairs: strict parsing with file:line", "[study][metrics][pairs]") {
  TempDir dir("parse");
  dir.Write("noisy.toml", MotorScenario("noise_bound = 0.01"));
  dir.Write("clean.toml", MotorScenario(""));
  const std::string file = (dir.path / "s.toml").string();
  const std::string header = "name = \"p\"\nlayout = \"metrics\"\nmetrics = [\"plant.u_rms\"]\n";
  const auto parse = [&](const std::string& extra) {
    return ParseStudy(header + kCasesAndControllers + extra, file);
  };
  // Line of the first [[pairs]] key: 3 header lines, 10 of cases and controllers after the
  // leading newline, the [[pairs]] header.
  const int pair_line = 3 + 10 + 2;

  SECTION("a valid pair reads with its defaults; its row comes after the metrics") {
    const Study s = parse(PairEntry(kGoodPair));
    REQUIRE(s.pairs.size() == 1);
    CHECK(s.pairs[0].statistic == "rms");
    CHECK(s.pairs[0].scale == 1);
    const Study rows = WithPairRows(s);
    CHECK(rows.metrics == std::vector<std::string>{"plant.u_rms", "plant.noise_u_rms"});
    CHECK(rows.MetricLabel(1) == "plant.noise_u_rms");
    CHECK(rows.MetricShownIn("plant.noise_u_rms", "noisy"));
    CHECK_FALSE(rows.MetricShownIn("plant.noise_u_rms", "clean"));
    CHECK(rows.MetricShownIn("plant.u_rms", "clean"));
  }
  SECTION("`metrics` may list a pair's name: its row is there, with the pair's label and scale") {
    const Study s = ParseStudy(
        "name = \"p\"\nlayout = \"metrics\"\nmetrics = [\"plant.noise_u_rms\", \"plant.u_rms\"]\n"
        "metric_labels = [\"\", \"RMS u\"]\n" +
            std::string(kCasesAndControllers) +
            PairEntry(std::string(kGoodPair) + "label = \"noise\"\nscale = 1000\nunit = \"m-\"\n"),
        file);
    const Study rows = WithPairRows(s);
    CHECK(rows.metrics == std::vector<std::string>{"plant.noise_u_rms", "plant.u_rms"});
    CHECK(rows.MetricLabel(0) == "noise");
    CHECK(rows.MetricScale(0) == 1000);
    CHECK(rows.MetricUnitGiven(0) == "m-");
    CHECK(rows.MetricLabel(1) == "RMS u");
    // A label given in metric_labels for a pair's row is refused: it belongs in [[pairs]].
    const std::string e = ErrorOf([&] {
      ParseStudy(
          "name = \"p\"\nlayout = \"metrics\"\nmetrics = [\"plant.noise_u_rms\"]\n"
          "metric_labels = [\"noise\"]\n" +
              std::string(kCasesAndControllers) + PairEntry(kGoodPair),
          file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":4:") && Catch::Contains("metrics[0]") &&
                      Catch::Contains("[[pairs]]"));
  }
  SECTION("the keys: required, names, statistic, channel, case labels") {
    CHECK_THAT(
        ErrorOf([&] { parse(PairEntry("name = \"plant.x\"\non = \"noisy\"\noff = \"clean\"\n")); }),
        Catch::Contains("missing required key 'pairs[0].channel'"));
    CHECK_THAT(
        ErrorOf([&] { parse(PairEntry(std::string(kGoodPair) + "statistic = \"mean\"\n")); }),
        Catch::Contains(file + ":" + std::to_string(pair_line + 4) + ":") &&
            Catch::Contains("rms") && Catch::Contains("peak_abs") && Catch::Contains("tv"));
    CHECK_THAT(ErrorOf([&] { parse(PairEntry(std::string(kGoodPair) + "colour = \"red\"\n")); }),
               Catch::Contains(file + ":" + std::to_string(pair_line + 4) + ":") &&
                   Catch::Contains("unknown key 'pairs[0].colour'"));
    CHECK_THAT(ErrorOf([&] {
                 parse(
                     PairEntry("name = \"noise\"\nchannel = \"u/plant/input\"\non = \"noisy\"\n"
                               "off = \"clean\"\n"));
               }),
               Catch::Contains(file + ":" + std::to_string(pair_line) + ":") &&
                   Catch::Contains("pairs[0].name = 'noise'") &&
                   Catch::Contains("<element>.<metric>"));
    // A run's own metric name would collide with its summary.json.
    CHECK_THAT(
        ErrorOf([&] {
          parse(
              PairEntry("name = \"plant.u_rms\"\nchannel = \"u/plant/input\"\non = "
                        "\"noisy\"\noff = \"clean\"\n"));
        }),
        Catch::Contains("pairs[0].name = 'plant.u_rms'") && Catch::Contains("plant.noise_u_rms"));
    CHECK_THAT(ErrorOf([&] { parse(PairEntry(kGoodPair) + PairEntry(kGoodPair)); }),
               Catch::Contains(file + ":" + std::to_string(pair_line + 5) + ":") &&
                   Catch::Contains("appears twice"));
    CHECK_THAT(ErrorOf([&] {
                 parse(
                     PairEntry("name = \"plant.d\"\nchannel = \"plant/input\"\non = "
                               "\"noisy\"\noff = \"clean\"\n"));
               }),
               Catch::Contains(file + ":" + std::to_string(pair_line + 1) + ":") &&
                   Catch::Contains("<role>/<element>/<quantity>"));
    CHECK_THAT(ErrorOf([&] {
                 parse(
                     PairEntry("name = \"plant.d\"\nchannel = \"u/plant/input\"\non = "
                               "\"noise\"\noff = \"clean\"\n"));
               }),
               Catch::Contains(file + ":" + std::to_string(pair_line + 2) + ":") &&
                   Catch::Contains("pairs[0].on = 'noise'") && Catch::Contains("noisy, clean"));
    CHECK_THAT(ErrorOf([&] {
                 parse(
                     PairEntry("name = \"plant.d\"\nchannel = \"u/plant/input\"\non = "
                               "\"clean\"\noff = \"clean\"\n"));
               }),
               Catch::Contains(file + ":" + std::to_string(pair_line + 3) + ":") &&
                   Catch::Contains("same case"));
  }
  SECTION("pairs are a metrics-layout key") {
    const std::string e = ErrorOf([&] {
      ParseStudy(
          "name = \"p\"\nscenario = \"clean.toml\"\nreference = \"r/plant/output\"\n"
          "[[controllers]]\nlabel = \"pd\"\ntune = \"scenario\"\n" +
              PairEntry(kGoodPair),
          file);
    });
    CHECK_THAT(e, Catch::Contains("unknown key 'pairs'"));
  }
}

Recording Synthetic(const std::vector<double>& t, const std::vector<double>& u) {
  Recording rec;
  Channel c;
  c.name = "u/plant/input";
  c.unit = "V";
  rec.channels = {c};
  rec.time = t;
  rec.columns = {u};
  return rec;
}

TEST_CASE("study pairs: ComputePairValue on closed forms", "[study][metrics][pairs]") {
  // d = on - off = sin(2 pi t) over two whole periods, 200 samples each: rms 1/sqrt(2),
  // peak 1, tv = 4 per period.
  std::vector<double> t, on, off;
  for (int k = 0; k <= 400; ++k) {
    t.push_back(k / 200.0);
    off.push_back(0.3 + 0.5 * t.back());
    on.push_back(off.back() + std::sin(2 * M_PI * t.back()));
  }
  const Recording a = Synthetic(t, on), b = Synthetic(t, off);
  const PairValue rms = ComputePairValue(a, false, b, false, "u/plant/input", "rms");
  CHECK(rms.value == Approx(1 / std::sqrt(2.0)).epsilon(1e-12));
  CHECK(rms.samples == 401);
  CHECK_FALSE(rms.partial);
  CHECK(ComputePairValue(a, false, b, false, "u/plant/input", "peak_abs").value ==
        Approx(1.0).epsilon(1e-12));
  CHECK(ComputePairValue(a, false, b, false, "u/plant/input", "tv").value ==
        Approx(8.0).epsilon(1e-9));
  CHECK(ComputePairValue(b, false, b, false, "u/plant/input", "rms").value == 0);

  SECTION("a diverged run: the common finite part, flagged partial") {
    // The on run diverges at row 201 (t = 1.005): rows 0..200 count, one whole period.
    std::vector<double> t2(t.begin(), t.begin() + 202), on2(on.begin(), on.begin() + 202);
    on2.back() = kNaN;
    const PairValue v =
        ComputePairValue(Synthetic(t2, on2), true, b, false, "u/plant/input", "rms");
    CHECK(v.samples == 201);
    CHECK(v.partial);
    CHECK(v.value == Approx(1 / std::sqrt(2.0)).epsilon(1e-12));
  }
  SECTION("record times that differ are an error; a missing channel too") {
    std::vector<double> t3 = t;
    for (double& x : t3) x *= 2;
    CHECK_THAT(ErrorOf([&] {
                 ComputePairValue(a, false, Synthetic(t3, off), false, "u/plant/input", "rms");
               }),
               Catch::Contains("record times differ at row 1"));
    CHECK_THAT(ErrorOf([&] { ComputePairValue(a, false, b, false, "u/plant/other", "rms"); }),
               Catch::Contains("'u/plant/other' is not recorded"));
  }
}

/// The signals.csv column `name` of a run folder.
std::vector<double> Column(const fs::path& run, const std::string& name, std::vector<double>* t) {
  const Recording rec = ReadCsv((run / "signals.csv").string());
  const int i = rec.Find(name);
  REQUIRE(i >= 0);
  if (t) *t = rec.time;
  return rec.columns[i];
}

TEST_CASE("study pairs: a reduced DC-motor study end to end", "[study][metrics][pairs]") {
  TempDir dir("e2e");
  dir.Write("noisy.toml", MotorScenario("noise_bound = 0.01"));
  dir.Write("copy.toml", MotorScenario(""));
  const std::string study = dir.Write("s.toml", R"(name = "pairs"
layout = "metrics"
metrics = ["plant.u_rms", "plant.noise_u_rms", "plant.rms_error"]
baseline = "pd"
plot_channels = ["u/plant/input"]
[[cases]]
label = "noisy"
scenario = "noisy.toml"
[[cases]]
label = "clean"
scenario = "noisy.toml"
set = ["model.params.noise_bound=0"]   # the case's own override: the noise-free twin
[[cases]]
label = "copy"
scenario = "copy.toml"
[[controllers]]
label = "pd"
tune = "scenario"
[[controllers]]
label = "weak"
tune = "scenario"
set = ["controller.params.k=1"]
[[axes]]
key = 'references."r/plant/output".final'
values = [0.5, 1.0]
[[pairs]]
name = "plant.noise_u_rms"
label = "u rms due to noise"
channel = "u/plant/input"
on = "noisy"
off = "clean"
[[pairs]]
name = "plant.noise_u_tv"
channel = "u/plant/input"
statistic = "tv"
on = "noisy"
off = "clean"
[[pairs]]
name = "plant.noise_y_peak"
channel = "y/plant/output"
statistic = "peak_abs"
on = "noisy"
off = "clean"
scale = 1000
unit = "m-"
[[pairs]]
name = "plant.copy_u_rms"
channel = "u/plant/input"
on = "copy"
off = "clean"
)");
  StudyOptions opt;
  opt.study_path = study;
  opt.out_dir = (dir.path / "out").string();
  opt.jobs = 2;
  opt.quiet = true;
  const StudyResult r = RunStudy(opt);
  INFO(r.verdicts);
  REQUIRE(r.exit_code == 0);
  const fs::path out = dir.path / "out" / "pairs";
  // Rows: the listed metrics, then the unlisted pairs in [[pairs]] order.
  const std::vector<std::string> names = {"plant.u_rms",        "plant.noise_u_rms",
                                          "plant.rms_error",    "plant.noise_u_tv",
                                          "plant.noise_y_peak", "plant.copy_u_rms"};
  REQUIRE(r.rows.size() == 3 * 2 * 2);
  size_t checked = 0;
  for (const StudyRow& row : r.rows) {
    INFO(row.condition_id << " " << row.controller);
    REQUIRE(row.metric_values.size() == names.size());
    CHECK(row.missing.empty());
    if (row.case_label == "clean") {
      for (size_t m = 1; m < names.size(); ++m) {
        if (m != 2) CHECK(std::isnan(row.metric_values[m]));  // No pair is on "clean".
      }
      continue;
    }
    const std::string off_folder =
        "runs/clean__" + row.labels[0] + "/" + (row.controller == "pd" ? "pd" : "weak");
    std::vector<double> t_on, t_off;
    const std::vector<double> u_on = Column(out / row.folder, "u/plant/input", &t_on);
    const std::vector<double> u_off = Column(out / off_folder, "u/plant/input", &t_off);
    REQUIRE(t_on == t_off);
    // The difference computed here from the two signals.csv, independently of the bench.
    double integral = 0, tv = 0;
    std::vector<double> d(u_on.size());
    for (size_t k = 0; k < d.size(); ++k) d[k] = u_on[k] - u_off[k];
    for (size_t k = 1; k < d.size(); ++k) {
      integral += 0.5 * (d[k] * d[k] + d[k - 1] * d[k - 1]) * (t_on[k] - t_on[k - 1]);
      tv += std::abs(d[k] - d[k - 1]);
    }
    const double rms = std::sqrt(integral / (t_on.back() - t_on.front()));
    if (row.case_label == "copy") {
      // Two identical cases: exactly zero; the noise pairs are not rows of this case.
      CHECK(row.metric_values[5] == 0);
      CHECK(rms == 0);
      CHECK(std::isnan(row.metric_values[1]));
      ++checked;
      continue;
    }
    REQUIRE(rms > 1e-3);  // The noise moves the command.
    CHECK(row.metric_values[1] == Approx(rms).epsilon(1e-9));
    CHECK(row.metric_values[3] == Approx(tv).epsilon(1e-9));
    const std::vector<double> y_on = Column(out / row.folder, "y/plant/output", nullptr);
    const std::vector<double> y_off = Column(out / off_folder, "y/plant/output", nullptr);
    double peak = 0;
    for (size_t k = 0; k < y_on.size(); ++k) peak = std::max(peak, std::abs(y_on[k] - y_off[k]));
    CHECK(row.metric_values[4] == Approx(peak).epsilon(1e-9));
    // y = x + n with |n| <= 0.01: |y_on - y_off| <= |x_on - x_off| + 0.01, and the uniform
    // noise comes within 10 % of its bound in 1000 samples.
    const std::vector<double> x_on = Column(out / row.folder, "x/plant/output", nullptr);
    const std::vector<double> x_off = Column(out / off_folder, "x/plant/output", nullptr);
    double x_peak = 0;
    for (size_t k = 0; k < x_on.size(); ++k) {
      x_peak = std::max(x_peak, std::abs(x_on[k] - x_off[k]));
    }
    CHECK(peak <= x_peak + 0.01 + 1e-12);
    CHECK(peak >= 0.009);
    CHECK(std::isnan(row.metric_values[5]));
    ++checked;
  }
  CHECK(checked == 8);
  // table.md: the pair rows in the noisy tables only, with their labels and display units.
  const std::string md = Slurp((out / "table.md").string());
  const size_t noisy = md.find("## Table 1: noisy");
  const size_t clean = md.find("## Table 3: clean");
  REQUIRE(noisy != std::string::npos);
  REQUIRE(clean != std::string::npos);
  CHECK(md.find("| u rms due to noise") > noisy);
  CHECK(md.find("| u rms due to noise") < clean);
  CHECK(md.find("| plant.noise_y_peak (m-) |") < clean);
  const std::string clean_table = md.substr(clean, md.find("## Table 5") - clean);
  CHECK_THAT(clean_table, !Catch::Contains("noise") && Catch::Contains("plant.u_rms"));
  // table.csv: 12 runs x the 2 metrics that are not pairs + 4 noisy runs x 3 noise pairs + 4
  // copy runs x 1 pair.
  const std::string csv = Slurp((out / "table.csv").string());
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 1 + 12 * 2 + 4 * 3 + 4 * 1);
  // study.json: runs[].metrics and the pairs section agree with the rows.
  const nlohmann::json j = nlohmann::json::parse(Slurp((out / "study.json").string()));
  REQUIRE(j["pairs"].size() == 4);
  CHECK(j["pairs"][0]["name"] == "plant.noise_u_rms");
  CHECK(j["pairs"][0]["unit"] == "-");
  CHECK(j["pairs"][2]["display_unit"] == "m-");
  REQUIRE(j["pairs"][0]["values"].size() == 4);
  for (const auto& v : j["pairs"][0]["values"]) {
    CHECK(v["off_condition"].get<std::string>().rfind("clean__", 0) == 0);
    for (const auto& run : j["runs"]) {
      if (run["folder"] == v["on_folder"]) {
        CHECK(run["metrics"]["plant.noise_u_rms"] == v["value"]);
      }
    }
  }
  for (const auto& run : j["runs"]) {
    if (run["case"] == "clean") CHECK_FALSE(run["metrics"].contains("plant.noise_u_rms"));
  }
  // study.toml keeps the file's metric list (the pairs are not folded into it).
  CHECK_THAT(Slurp((out / "study.toml").string()),
             Catch::Contains("metrics = [ \"plant.u_rms\", \"plant.noise_u_rms\", "
                             "\"plant.rms_error\" ]"));
  // ... and reads back as a study with the same pairs.
  const Study again = LoadStudy((out / "study.toml").string());
  REQUIRE(again.pairs.size() == 4);
  CHECK(again.pairs[2].statistic == "peak_abs");
  CHECK(again.pairs[2].scale == 1000);
  CHECK(fs::exists(out / "plots" / "noisy__1__u_plant_input.png"));
  CHECK(fs::exists(out / "plots" / "clean__0.5__u_plant_input.svg"));
}

TEST_CASE("study pairs: plot_off draws the off runs dashed in the controller's colour",
          "[study][metrics][pairs]") {
  TempDir dir("plot");
  dir.Write("noisy.toml", MotorScenario("noise_bound = 0.01"));
  dir.Write("clean.toml", MotorScenario(""));
  const std::string file = (dir.path / "s.toml").string();
  const std::string header = "name = \"p\"\nlayout = \"metrics\"\nmetrics = [\"plant.u_rms\"]\n";
  const std::string text = header + std::string(kCasesAndControllers) +
                           "[[controllers]]\nlabel = \"weak\"\ntune = \"scenario\"\n" +
                           PairEntry(kGoodPair);
  // Runs with synthetic records: condition 0 (noisy), 1 (clean); controller k's u = c + k.
  const auto runs_of = [] {
    std::vector<StudyRun> runs;
    for (size_t c = 0; c < 2; ++c) {
      for (size_t k = 0; k < 2; ++k) {
        StudyRun r;
        r.condition = c;
        r.controller = k;
        Channel ch;
        ch.name = "u/plant/input";
        r.result.recording.channels = {ch};
        r.result.recording.time = {0.0, 0.5, 1.0};
        r.result.recording.columns = {std::vector<double>(3, 10.0 * c + k)};
        r.units["u/plant/input"] = "-";
        runs.push_back(std::move(r));
      }
    }
    return runs;
  };
  const std::vector<std::vector<int>> job_of = {{0, 1}, {2, 3}};
  SECTION("without plot_off: the condition's own traces") {
    const Study s = ParseStudy(text, file);
    const std::vector<Condition> points = GridOf(s);
    const XyPlot p = StudyChannelPlot(s, points, runs_of(), job_of, 0, "u/plant/input");
    REQUIRE(p.series.size() == 2);
    CHECK(p.series[1].label == "weak");
    CHECK_FALSE(p.series[1].dashed);
  }
  SECTION("with plot_off: each controller's clean trace after its noisy one, dashed") {
    const Study s = ParseStudy("plot_off = true\n" + text, file);
    const std::vector<Condition> points = GridOf(s);
    const XyPlot p = StudyChannelPlot(s, points, runs_of(), job_of, 0, "u/plant/input");
    REQUIRE(p.series.size() == 4);
    CHECK(p.series[0].label == "pd");
    CHECK(p.series[1].label == "pd (clean)");
    CHECK(p.series[1].dashed);
    CHECK(p.series[1].colour == p.series[0].colour);
    CHECK(p.series[1].y == std::vector<double>(3, 10.0));  // The clean pd run.
    CHECK(p.series[3].label == "weak (clean)");
    CHECK(p.series[3].y == std::vector<double>(3, 11.0));
    CHECK(p.series[3].colour == 1);
    // The clean condition's plot is not an on case: its own traces only.
    CHECK(StudyChannelPlot(s, points, runs_of(), job_of, 1, "u/plant/input").series.size() == 2);
  }
  SECTION("plot_off without [[pairs]] is an error at its line") {
    const std::string e = ErrorOf([&] {
      ParseStudy(
          "name = \"p\"\nlayout = \"metrics\"\nmetrics = [\"plant.u_rms\"]\nplot_off = "
          "true\n" +
              std::string(kCasesAndControllers),
          file);
    });
    CHECK_THAT(e, Catch::Contains(file + ":4:") && Catch::Contains("plot_off"));
  }
}

TEST_CASE("study pairs: before the runs, the channel and the record grid are checked",
          "[study][metrics][pairs]") {
  TempDir dir("check");
  dir.Write("clean.toml", MotorScenario(""));
  StudyOptions opt;
  opt.out_dir = (dir.path / "out").string();
  opt.quiet = true;
  const std::string body = std::string(kCasesAndControllers) + PairEntry(kGoodPair);
  SECTION("a channel the runs do not record names pairs[0].channel and lists the recorded") {
    dir.Write("noisy.toml", MotorScenario("noise_bound = 0.01") +
                                "channels = [\"y/plant/output\", \"r/plant/output\"]\n");
    opt.study_path = dir.Write(
        "s.toml", "name = \"p\"\nlayout = \"metrics\"\nmetrics = [\"plant.rms_error\"]\n" + body);
    CHECK_THAT(ErrorOf([&] { RunStudy(opt); }),
               Catch::Contains("pairs[0].channel = 'u/plant/input'") &&
                   Catch::Contains("on run runs/noisy/pd") &&
                   Catch::Contains("recorded: r/plant/output, y/plant/output"));
  }
  SECTION("different durations: a clear error before anything runs") {
    dir.Write("noisy.toml", MotorScenario("noise_bound = 0.01", 2.0));
    opt.study_path = dir.Write(
        "s.toml", "name = \"p\"\nlayout = \"metrics\"\nmetrics = [\"plant.rms_error\"]\n" + body);
    CHECK_THAT(ErrorOf([&] { RunStudy(opt); }),
               Catch::Contains("pairs[0]") && Catch::Contains("different grids") &&
                   Catch::Contains("duration 2 s") && Catch::Contains("duration 1 s"));
    CHECK_FALSE(fs::exists(dir.path / "out" / "p"));
  }
}

}  // namespace
}  // namespace lb
