// `loopbench study` layout = "sweep" (bench/study/study_sweep.cc): strict parsing of the sweep
// keys (file:line), and a reduced mass-spring sweep end to end: PID gain K swept, two cases
// (quantised and exact encoder), the table's rows and columns, its values against every run's
// summary.json and the physics of the proportional kick, the plots, and outputs that do not
// depend on --jobs.

#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/study/study.h"
#include "tests/study/study_test_util.h"
#include "bench/study/study_steps.h"

namespace lb {
namespace {

namespace fs = std::filesystem;
const std::string kSource = LB_SOURCE_DIR;
const std::string kPidStep = kSource + "/bench/scenarios/mass_spring_pid_step.toml";

double SummaryMetric(const fs::path& run, const std::string& name) {
  const nlohmann::json j = nlohmann::json::parse(Slurp(run / "summary.json"));
  return j["metrics"][name].get<double>();
}

/// The CSV cells of one line.
std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line)) out.push_back(line);
  return out;
}

const char* kSweepBody = R"(
metrics = ["cart.u_peak", "cart.iae"]
metric_labels = ["peak force", "IAE"]
zero_line = true
[sweep]
key = "controller.params.k"
values = [100, 200, 400]
label = "proportional gain K"
unit = "N/m"
[[cases]]
label = "encoder"
[[cases]]
label = "exact"
set = ["model.params.encoder_counts=0"]
[[lines]]
label = "shipped gain"
case = "encoder"
value = 400
[[lines]]
label = "K = k_spring"
value = 100
)";

std::string SweepStudy(const std::string& name) {
  return "name = \"" + name + "\"\nlayout = \"sweep\"\nscenario = \"" + kPidStep + "\"\n" +
         kSweepBody;
}

TEST_CASE("study sweep layout: strict parsing with file:line", "[study][sweep]") {
  const std::string file = "/tmp/sweep_parse.toml";
  const Study s = ParseStudy(SweepStudy("p"), file);
  CHECK(s.layout == "sweep");
  CHECK(s.sweep.values == std::vector<double>{100, 200, 400});
  REQUIRE(s.sweep_cases.size() == 2);
  CHECK(s.sweep_cases[1].set == std::vector<std::string>{"model.params.encoder_counts=0"});
  REQUIRE(s.lines.size() == 2);
  CHECK(s.lines[0].case_label == "encoder");
  CHECK(s.lines[1].case_label.empty());
  CHECK(SweepCaseLabels(s) == std::vector<std::string>{"encoder", "exact"});
  const std::string head = "layout = \"sweep\"\nscenario = \"" + kPidStep + "\"\n";
  // An unknown key in [sweep], at its line.
  CHECK_THAT(
      ErrorOf([&] {
        ParseStudy(head +
                       "metrics = [\"cart.iae\"]\n[sweep]\nkey = \"a.b\"\nvalues = "
                       "[1]\nstep = 2\n",
                   file);
      }),
      Catch::Contains(file + ":7") && Catch::Contains("sweep.step") && Catch::Contains("values"));
  // The step and metrics layouts' keys are unknown here.
  CHECK_THAT(ErrorOf([&] {
               ParseStudy(head +
                              "metrics = [\"cart.iae\"]\nreference = \"r/cart/position\"\n"
                              "[sweep]\nkey = \"a.b\"\nvalues = [1]\n",
                          file);
             }),
             Catch::Contains(file + ":4") && Catch::Contains("reference"));
  CHECK_THAT(ErrorOf([&] {
               ParseStudy(head +
                              "metrics = [\"cart.iae\"]\n[sweep]\nkey = \"a.b\"\nvalues = "
                              "[1]\n[[controllers]]\nlabel = \"a\"\n",
                          file);
             }),
             Catch::Contains("controllers"));
  // Required keys.
  CHECK_THAT(ErrorOf([&] { ParseStudy(head + "metrics = [\"cart.iae\"]\n", file); }),
             Catch::Contains("sweep"));
  CHECK_THAT(ErrorOf([&] { ParseStudy(head + "[sweep]\nkey = \"a.b\"\nvalues = [1]\n", file); }),
             Catch::Contains("metrics"));
  // A line's case must be a case label; a value twice; log_x needs positive values.
  CHECK_THAT(
      ErrorOf([&] {
        ParseStudy(SweepStudy("p") +
                       "[[lines]]\nlabel = \"x\"\ncase = \"nope\"\nvalue = "
                       "1\n",
                   file);
      }),
      Catch::Contains("lines[2]") && Catch::Contains("nope") && Catch::Contains("encoder, exact"));
  CHECK_THAT(ErrorOf([&] {
               ParseStudy(head +
                              "metrics = [\"cart.iae\"]\n[sweep]\nkey = \"a.b\"\nvalues = "
                              "[1, 2, 1]\n",
                          file);
             }),
             Catch::Contains(file + ":6") && Catch::Contains("twice"));
  CHECK_THAT(ErrorOf([&] {
               ParseStudy(head +
                              "metrics = [\"cart.iae\"]\n[sweep]\nkey = \"a.b\"\nvalues = "
                              "[0, 2]\nlog_x = true\n",
                          file);
             }),
             Catch::Contains("log_x"));
  // Case labels unique, set entries well-formed.
  CHECK_THAT(
      ErrorOf([&] { ParseStudy(SweepStudy("p") + "[[cases]]\nlabel = \"exact\"\n", file); }),
      Catch::Contains(file + ":26") && Catch::Contains("cases: label 'exact' is not unique"));
  CHECK_THAT(ErrorOf([&] {
               ParseStudy(SweepStudy("p") + "[[cases]]\nlabel = \"c\"\nset = [\"k\"]\n", file);
             }),
             Catch::Contains(file + ":27") && Catch::Contains("case 'c': set[0]"));
}

TEST_CASE("study sweep layout: a swept PID gain on the mass-spring cart end to end",
          "[study][sweep]") {
  TempDir dir("e2e");
  const std::string study = dir.Write("sweep.toml", SweepStudy("ms_sweep"));
  StudyOptions opt;
  opt.study_path = study;
  opt.overrides = {"duration=0.6"};
  opt.quiet = true;
  opt.out_dir = (dir.path / "out3").string();
  opt.jobs = 3;
  const StudyResult r = RunStudy(opt);
  REQUIRE(r.exit_code == 0);
  const fs::path out = dir.path / "out3" / "ms_sweep";
  const std::vector<double> gains = {100, 200, 400};
  const std::vector<std::string> cases = {"encoder", "exact"};
  // Rows value-major, cases inner; each value a run folder with its summary.json.
  REQUIRE(r.rows.size() == 6);
  for (size_t v = 0; v < 3; ++v) {
    for (size_t k = 0; k < 2; ++k) {
      const StudyRow& row = r.rows[v * 2 + k];
      INFO(row.folder);
      CHECK(row.values[0] == gains[v]);
      CHECK(row.case_label == cases[k]);
      REQUIRE(row.ran);
      CHECK(row.folder == "runs/" + cases[k] + "/" + (v == 0 ? "100" : v == 1 ? "200" : "400"));
      REQUIRE(fs::exists(out / row.folder / "summary.json"));
      CHECK(row.metric_values[0] == SummaryMetric(out / row.folder, "cart.u_peak"));
      CHECK(row.metric_values[1] == SummaryMetric(out / row.folder, "cart.iae"));
      // Physics: the peak force is the proportional kick K * step (50 mm) at the step.
      CHECK(row.metric_values[0] == Approx(gains[v] * 0.05).epsilon(0.01));
    }
  }
  // The case's set and the swept value reached the run's scenario.
  const std::string exact = Slurp(out / "runs/exact/200/scenario.toml");
  CHECK_THAT(exact, Catch::Contains("encoder_counts = 0") && Catch::Contains("k = [ 200.0 ]") &&
                        Catch::Contains("duration = 0.59999999999999998"));
  CHECK_THAT(Slurp(out / "runs/encoder/200/scenario.toml"), !Catch::Contains("encoder_counts = 0"));
  // A stiffer loop tracks better: the IAE falls with K in both cases.
  for (size_t k = 0; k < 2; ++k) {
    CHECK(r.rows[2 + k].metric_values[1] < r.rows[k].metric_values[1]);
    CHECK(r.rows[4 + k].metric_values[1] < r.rows[2 + k].metric_values[1]);
  }

  // table.csv: rows = values, columns = the key then cases x metrics, SI values of summary.json.
  const std::vector<std::string> csv = Lines(Slurp(out / "table.csv"));
  REQUIRE(csv.size() == 4);
  CHECK(
      csv[0] ==
      "controller.params.k,encoder:cart.u_peak,encoder:cart.iae,exact:cart.u_peak,exact:cart.iae");
  for (size_t v = 0; v < 3; ++v) {
    const std::vector<std::string> cells = Cells(csv[v + 1]);
    REQUIRE(cells.size() == 5);
    CHECK(std::stod(cells[0]) == gains[v]);
    for (size_t k = 0; k < 2; ++k) {
      const fs::path run = out / r.rows[v * 2 + k].folder;
      CHECK(std::stod(cells[1 + 2 * k]) == SummaryMetric(run, "cart.u_peak"));
      CHECK(std::stod(cells[2 + 2 * k]) == SummaryMetric(run, "cart.iae"));
    }
  }
  // table.md: the header, one row per value (4 significant digits), the reference lines.
  const std::string md = Slurp(out / "table.md");
  CHECK_THAT(md,
             Catch::Contains("| proportional gain K (N/m) | encoder: peak force (N) | "
                             "encoder: IAE (m*s) | exact: peak force (N) | exact: IAE (m*s) |"));
  CHECK_THAT(md, Catch::Contains(fmt::format("| 200 | {:.4g} |", r.rows[2].metric_values[0])));
  CHECK_THAT(md, Catch::Contains("- shipped gain: proportional gain K = 400 (encoder)"));
  CHECK_THAT(md, Catch::Contains("- exact: `model.params.encoder_counts=0`"));
  // One plot per metric, PNG and SVG, non-empty.
  for (const char* id : {"cart.u_peak", "cart.iae"}) {
    const std::string png = Slurp(out / "plots" / (std::string(id) + ".png"));
    const std::string svg = Slurp(out / "plots" / (std::string(id) + ".svg"));
    INFO(id);
    REQUIRE(png.size() > 1000);
    CHECK(png.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
    CHECK_THAT(svg, Catch::Contains("<svg"));
  }
  // study.json: the sweep, the cases, the lines and every run's values.
  const nlohmann::json j = nlohmann::json::parse(Slurp(out / "study.json"));
  CHECK(j["layout"] == "sweep");
  CHECK(j["sweep"]["key"] == "controller.params.k");
  CHECK(j["lines"].size() == 2);
  CHECK(j["cases"][1]["set"][0] == "model.params.encoder_counts=0");
  REQUIRE(j["runs"].size() == 6);
  for (size_t i = 0; i < 6; ++i) {
    CHECK(j["runs"][i]["metrics"]["cart.iae"].get<double>() == r.rows[i].metric_values[1]);
  }
  CHECK(j["plots"].size() == 4);
  CHECK(j["exit_code"] == 0);
  CHECK(fs::exists(out / "study.toml"));

  // The same study on one thread: the same tables, plots' data and study.json.
  opt.out_dir = (dir.path / "out1").string();
  opt.jobs = 1;
  const StudyResult serial = RunStudy(opt);
  REQUIRE(serial.exit_code == 0);
  const fs::path out1 = dir.path / "out1" / "ms_sweep";
  CHECK(Slurp(out1 / "table.csv") == Slurp(out / "table.csv"));
  CHECK(Slurp(out1 / "table.md") == Slurp(out / "table.md"));
  CHECK(Slurp(out1 / "study.json") == Slurp(out / "study.json"));
  // Cairo numbers its surfaces per process; apart from that id the SVGs are the same.
  const auto svg = [](const fs::path& p) {
    return std::regex_replace(Slurp(p), std::regex("surface[0-9]+"), "surface");
  };
  CHECK(svg(out1 / "plots/cart.iae.svg") == svg(out / "plots/cart.iae.svg"));
}

TEST_CASE("study sweep layout: a bad key stops before any run, an unknown metric fails",
          "[study][sweep]") {
  TempDir dir("bad");
  std::string text = SweepStudy("bad");
  text.replace(text.find("controller.params.k\""), 20, "controller.params.kk\"");
  StudyOptions opt;
  opt.study_path = dir.Write("bad.toml", text);
  opt.out_dir = (dir.path / "out").string();
  opt.quiet = true;
  CHECK_THAT(ErrorOf([&] { RunStudy(opt); }),
             Catch::Contains("case 'encoder'") && Catch::Contains("controller.params.kk"));
  CHECK_FALSE(fs::exists(dir.path / "out" / "bad"));

  std::string unknown = SweepStudy("unknown");
  unknown.replace(unknown.find("\"cart.iae\""), 10, "\"cart.nope\"");
  opt.study_path = dir.Write("unknown.toml", unknown);
  opt.overrides = {"duration=0.3"};
  const StudyResult r = RunStudy(opt);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.verdicts, Catch::Contains("metrics[1]") && Catch::Contains("cart.nope"));
  const std::string md = Slurp(dir.path / "out" / "unknown" / "table.md");
  CHECK_THAT(md, Catch::Contains("n/a"));
}

}  // namespace
}  // namespace lb
