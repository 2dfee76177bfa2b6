// Monte Carlo studies (bench/study/montecarlo.h): the draws (intervals, sample moments within
// 5 sigma, determinism by seed, condition label and sample index), keys and file names, bad
// input located at file:line with the key (also exit 2 through the CLI), and a small FOPTD
// study end to end: rows and draws, common random numbers, an unstable and a not settled
// controller counted and kept, stats.csv recomputed here from samples.csv, one item run alone
// equal to its row, the same bytes with --jobs 1 and 2 and for the same seed, other numbers for
// another seed.

#include "bench/study/montecarlo.h"

#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/run/sweep.h"
#include "bench/study/study.h"
#include "tests/cli/cli_test_util.h"
#include "tests/study/study_test_util.h"

namespace lb {
namespace {

namespace fs = std::filesystem;

// ---- Pure functions --------------------------------------------------------------------------

MonteCarloParameter Uniform(double lo, double hi) {
  MonteCarloParameter p;
  p.key = "model.params.delay";
  p.distribution = "uniform";
  p.lo = lo;
  p.hi = hi;
  return p;
}

struct Moments {
  double mean = 0, variance = 0, min = INFINITY, max = -INFINITY;
};
Moments MomentsOf(const std::vector<double>& v) {
  Moments m;
  for (double x : v) {
    m.mean += x;
    m.min = std::min(m.min, x);
    m.max = std::max(m.max, x);
  }
  m.mean /= static_cast<double>(v.size());
  for (double x : v) m.variance += (x - m.mean) * (x - m.mean);
  m.variance /= static_cast<double>(v.size() - 1);
  return m;
}

std::vector<double> Draws(const MonteCarloParameter& p, double scenario_value, size_t n,
                          uint64_t seed) {
  NoiseStream stream(seed);
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) out.push_back(DrawMonteCarloValue(p, scenario_value, &stream));
  return out;
}

TEST_CASE("montecarlo: uniform draws lie between lo and hi with the moments of the interval",
          "[montecarlo]") {
  const double lo = 18, hi = 22, n = 200000;
  const Moments m = MomentsOf(Draws(Uniform(lo, hi), 0, n, 11));
  CHECK(m.min >= lo);
  CHECK(m.max < hi);
  CHECK(m.min < lo + 0.001);  // the whole interval is reached
  CHECK(m.max > hi - 0.001);
  // Mean (lo+hi)/2 with standard error sqrt(var/n); variance (hi-lo)^2/12 with standard error
  // sqrt((mu4 - sigma^4)/n), mu4 = (hi-lo)^4/80 for a uniform distribution.
  const double w = hi - lo, var = w * w / 12;
  CHECK(std::abs(m.mean - (lo + hi) / 2) < 5 * std::sqrt(var / n));
  CHECK(std::abs(m.variance - var) < 5 * std::sqrt((std::pow(w, 4) / 80 - var * var) / n));
  // lo = hi is the constant.
  CHECK(Draws(Uniform(1, 1), 0, 10, 3) == std::vector<double>(10, 1.0));
}

TEST_CASE("montecarlo: normal draws have the given mean and std (not truncated)", "[montecarlo]") {
  MonteCarloParameter p;
  p.key = "model.params.gain";
  p.distribution = "normal";
  p.std_dev = 0.5;
  const double n = 200000;
  SECTION("mean given") {
    p.mean = 3;
    const Moments m = MomentsOf(Draws(p, 100, n, 5));
    CHECK(std::abs(m.mean - 3) < 5 * 0.5 / std::sqrt(n));
    // Var of the sample variance of a normal: 2 sigma^4 / (n - 1).
    CHECK(std::abs(m.variance - 0.25) < 5 * std::sqrt(2 * std::pow(0.5, 4) / (n - 1)));
    CHECK(m.min < 3 - 4 * 0.5);  // tails beyond 4 sigma occur in 2e5 draws: no truncation
    CHECK(m.max > 3 + 4 * 0.5);
    CHECK(MonteCarloNominal(p, 100) == 3);
  }
  SECTION("mean = the scenario's value") {
    const Moments m = MomentsOf(Draws(p, 7, n, 6));
    CHECK(std::abs(m.mean - 7) < 5 * 0.5 / std::sqrt(n));
    CHECK(MonteCarloNominal(p, 7) == 7);
  }
}

TEST_CASE("montecarlo: percent draws are uniform on nominal (1 -+ percent/100)", "[montecarlo]") {
  MonteCarloParameter p;
  p.key = "model.params.gain";
  p.distribution = "percent";
  p.percent = 10;
  const double n = 100000;
  const Moments m = MomentsOf(Draws(p, 2.0, n, 9));
  CHECK(m.min >= 1.8);
  CHECK(m.max < 2.2);
  CHECK(m.min < 1.8 + 1e-3);
  CHECK(m.max > 2.2 - 1e-3);
  CHECK(std::abs(m.mean - 2.0) < 5 * std::sqrt(0.4 * 0.4 / 12 / n));
  CHECK(MonteCarloNominal(p, 2.0) == 2.0);
  CHECK(MonteCarloNominal(Uniform(18, 22), 0) == 20);
}

TEST_CASE("montecarlo: list draws take every value with probability 1/n", "[montecarlo]") {
  MonteCarloParameter p;
  p.key = "model.params.gain";
  p.distribution = "list";
  p.values = {0.5, 1, 4};
  const size_t n = 60000;
  std::map<double, size_t> count;
  for (double v : Draws(p, 1, n, 4)) ++count[v];
  REQUIRE(count.size() == 3);
  for (const auto& [v, c] : count) {
    INFO("value " << v);
    const double expected = n / 3.0, sigma = std::sqrt(n * (1.0 / 3) * (2.0 / 3));
    CHECK(std::abs(static_cast<double>(c) - expected) < 5 * sigma);
  }
  CHECK(MonteCarloNominal(p, 1) == 1);  // the scenario's value
}

TEST_CASE("montecarlo: a sample's draws depend only on seed, condition label and index",
          "[montecarlo]") {
  MonteCarloParameter normal;
  normal.key = "model.params.gain";
  normal.distribution = "normal";
  normal.std_dev = 1;
  const std::vector<MonteCarloParameter> ps = {Uniform(18, 22), normal, Uniform(180, 220)};
  const std::vector<double> scenario = {20, 1, 200};
  const std::vector<double> a = DrawMonteCarloSample(ps, scenario, 1, "L<T", 7);
  CHECK(a == DrawMonteCarloSample(ps, scenario, 1, "L<T", 7));
  CHECK(a != DrawMonteCarloSample(ps, scenario, 1, "L<T", 8));
  CHECK(a != DrawMonteCarloSample(ps, scenario, 1, "L>T", 7));
  CHECK(a != DrawMonteCarloSample(ps, scenario, 2, "L<T", 7));
  // The stream of the sample, drawn in file order.
  NoiseStream s(DeriveSeed(1, "montecarlo/L<T/7"));
  CHECK(a[0] == 18 + 4 * s.Uniform());
  CHECK(MonteCarloStreamName("L<T", 7) == "montecarlo/L<T/7");
}

TEST_CASE("montecarlo: keys, array elements and file names", "[montecarlo]") {
  const MonteCarloKey k = ParseMonteCarloKey("model.params.den[0]");
  CHECK(k.path == "model.params.den");
  CHECK(k.index == 0);
  CHECK(k.Column() == "model.params.den[0]");
  const MonteCarloKey q = ParseMonteCarloKey("references.\"r/plant/output\".final");
  CHECK(q.path == "references.r/plant/output.final");
  CHECK(q.index == -1);
  CHECK(ErrorOf([] { ParseMonteCarloKey("controller.params.k"); }).find("controller") !=
        std::string::npos);
  CHECK(ErrorOf([] { ParseMonteCarloKey("model.params.den[-1]"); }).find("index") !=
        std::string::npos);
  CHECK(PathComponent("L<T") == "L_lt_T");
  CHECK(PathComponent("L>T") == "L_gt_T");
  CHECK(PathComponent("L=T") == "L=T");
  MonteCarloCondition c;
  c.keys = {ParseMonteCarloKey("model.params.delay"), ParseMonteCarloKey("model.params.den[0]")};
  c.arrays = {{"model.params.den", {2.0, 1.0}}};
  CHECK(MonteCarloSampleOverrides(c, {0.25, 1.5}) ==
        std::vector<std::string>{"model.params.delay=0.25", "model.params.den=[1.5, 1]"});
}

TEST_CASE("montecarlo: loop margins of closed-form loops", "[montecarlo][margins]") {
  // P control on a pure delay: L = 0.5 e^(-jw), phase -w through -pi at w = pi, |L| = 0.5.
  LoopPid p;
  p.kp = 0.5;
  const LoopMargins a = ComputeLoopMargins({{1.0}, {1.0}, 1.0}, p);
  CHECK(a.phase_crossover == Approx(std::acos(-1.0)).epsilon(1e-9));
  CHECK(a.gain_margin == Approx(2).epsilon(1e-9));
  CHECK(std::isnan(a.phase_margin));  // |L| < 1 everywhere
  // Integral control on a pure delay: L = 0.5/(jw) e^(-jw): phase -pi/2 - w, w_pc = pi/2,
  // GM = pi; |L| = 1 at w = 0.5, PM = 90 deg - 0.5 rad.
  LoopPid i;
  i.ki = 0.5;
  const LoopMargins b = ComputeLoopMargins({{1.0}, {1.0}, 1.0}, i);
  const double pi = std::acos(-1.0);
  CHECK(b.phase_crossover == Approx(pi / 2).epsilon(1e-9));
  CHECK(b.gain_margin == Approx(pi).epsilon(1e-9));
  CHECK(b.gain_crossover == Approx(0.5).epsilon(1e-9));
  CHECK(b.phase_margin == Approx(90 - 0.5 * 180 / pi).epsilon(1e-9));
  // PI 2 + 1/s on e^(-0.5 s)/(2 s + 1): its zero cancels the pole, L = e^(-0.5 s)/s:
  // w_gc = 1, PM = 90 deg - 0.5 rad; w_pc = pi, GM = pi.
  LoopPid pi_ctrl;
  pi_ctrl.kp = 2;
  pi_ctrl.ki = 1;  // T_i = 2
  const LoopMargins c = ComputeLoopMargins({{1.0}, {2.0, 1.0}, 0.5}, pi_ctrl);
  CHECK(c.gain_crossover == Approx(1).epsilon(1e-9));
  CHECK(c.phase_margin == Approx(90 - 0.5 * 180 / pi).epsilon(1e-9));
  CHECK(c.phase_crossover == Approx(pi).epsilon(1e-9));
  CHECK(c.gain_margin == Approx(pi).epsilon(1e-9));
  // A filtered PD on a pure delay: |C| rises from 0.2 to kp (1 + N) = 4.2 at high frequency, so
  // the lowest phase crossover (|L| about 0.7) is not the one that matters: where the delay has
  // turned the phase again |L| is near 4 and the loop is unstable (gain margin < 1).
  LoopPid pd;
  pd.kp = 0.2;
  pd.kd = 0.2;  // T_d = 1 s
  pd.n = 20;
  const LoopMargins d = ComputeLoopMargins({{1.0}, {1.0}, 1.0}, pd);
  CHECK(d.gain_margin < 1);
  const auto loop = [&](double w) {
    const std::complex<double> s(0, w);
    return (0.2 + 0.2 * s / (1.0 + s / 20.0)) * std::exp(-s);
  };
  const std::complex<double> at = loop(d.phase_crossover);
  CHECK(std::abs(std::remainder(std::arg(at) + pi, 2 * pi)) < 1e-9);  // arg L = -180 deg
  CHECK(d.gain_margin == Approx(1 / std::abs(at)).epsilon(1e-12));
  // An independent dense scan: arg L jumps between -pi and pi at every -180 deg crossing; the
  // first has 1/|L| > 1, none has a smaller 1/|L| than the gain margin reported.
  double first = NAN;
  for (double w = 0.01; w < 300; w += 1e-3) {
    const double a = std::arg(loop(w)), b = std::arg(loop(w + 1e-3));
    if (a * b < 0 && std::abs(a) > 3 && std::abs(b) > 3) {
      const double gm = 1 / std::abs(loop(w));
      if (std::isnan(first)) first = gm;
      CHECK(gm >= d.gain_margin * (1 - 1e-2));
    }
  }
  CHECK(first > 1);
}

// ---- Study files -----------------------------------------------------------------------------

/// k e^{-Ls}/(Ts+1), T = 2 s, L = 0.5 s, unit step at 0, 20 s at 0.01 s.
const char* kFoptd = R"(# FOPTD test plant
name = "foptd_test"
description = "FOPTD test plant"
duration = 20.0
seed = 3
[physics]
engine = "reference"
step = 0.01
[model]
type = "lti"
[model.params]
num = [1.0]
den = [2.0, 1.0]
gain = 1.0
delay = 0.5
[controller]
type = "pid"
period = 0.01
[controller.params]
k = 4.8
ti = 1.0
td = 0.25
c = 0.0
n = inf
[references."r/plant/output"]
type = "step"
initial = 0.0
final = 1.0
start = 0.0
)";

std::string PidFile(double k, double ti) {
  return fmt::format(
      "[controller]\ntype = \"pid\"\nperiod = 0.01\n[controller.params]\nk = {}\n"
      "ti = {}\ntd = 0.0\n",
      k, ti);
}

/// A study folder: the plant, three given controllers (soft PI, slow PI, a far too high
/// proportional gain) and a Z-N tuned PID, two conditions.
struct McFiles {
  TempDir dir;
  std::string scenario, study;
  explicit McFiles(const std::string& name, const std::string& montecarlo_head = "samples = 6\n")
      : dir(name) {
    scenario = dir.Write("foptd.toml", kFoptd);
    dir.Write("soft.toml", PidFile(2, 2));
    dir.Write("slow.toml", PidFile(0.1, 50));
    dir.Write("hot.toml", PidFile(30, 0));
    study = dir.Write("mc.toml", Text(montecarlo_head));
  }
  static std::string Text(const std::string& montecarlo_head) {
    return R"(name = "mc"
reference = "r/plant/output"
output = "x/plant/output"
measurement = "y/plant/output"
settling_threshold = 0.05
final_value = "reference"

[montecarlo]
)" + montecarlo_head +
           R"(
[[montecarlo.parameters]]
key = 'references."r/plant/output".final'
distribution = "list"
values = [0.5, 1.0]

[[controllers]]
label = "soft"
tune = "given"
controller = "soft.toml"
[[controllers]]
label = "slow"
tune = "given"
controller = "slow.toml"
[[controllers]]
label = "hot"
tune = "given"
controller = "hot.toml"
[[controllers]]
label = "Z-N"
tune = "pid"
rule = "zn"

[[cases]]
label = "L<T"
scenario = "foptd.toml"
[[cases.montecarlo_parameters]]
key = "model.params.delay"
distribution = "uniform"
lo = 0.4
hi = 0.6
[[cases.montecarlo_parameters]]
key = "model.params.den[0]"
distribution = "uniform"
lo = 1.8
hi = 2.2

[[cases]]
label = "L>T"
scenario = "foptd.toml"
set = ["model.params.den=[0.4, 1.0]", "model.params.delay=1.0"]
[[cases.montecarlo_parameters]]
key = "model.params.delay"
distribution = "normal"
std = 0.02
[[cases.montecarlo_parameters]]
key = "model.params.den[0]"
distribution = "uniform"
lo = 0.36
hi = 0.44
[[cases.montecarlo_parameters]]
key = "model.params.gain"
distribution = "percent"
percent = 10
)";
  }
};

/// CSV lines split into cells (double-quoted cells with doubled quotes, as CsvCell writes).
std::vector<std::vector<std::string>> ReadCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(cell);
      cell.clear();
    } else if (c == '\n') {
      row.push_back(cell);
      rows.push_back(row);
      row.clear();
      cell.clear();
    } else {
      cell += c;
    }
  }
  return rows;
}

size_t Col(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  REQUIRE(it != header.end());
  return it - header.begin();
}

/// The file's bytes; in an SVG the surface ids, which cairo numbers per process, made equal.
std::string Svg(const fs::path& p) {
  return std::regex_replace(Slurp(p), std::regex("surface[0-9]+"), "surface");
}

StudyOptions Options(const McFiles& f, const std::string& out, int jobs) {
  StudyOptions o;
  o.study_path = f.study;
  o.out_dir = (f.dir.path / out).string();
  o.jobs = jobs;
  o.quiet = true;
  return o;
}

TEST_CASE("montecarlo: a small FOPTD study end to end", "[montecarlo][study]") {
  McFiles f("mc_end_to_end");
  const StudyResult r1 = RunStudy(Options(f, "j1", 1));
  INFO(r1.verdicts);
  CHECK(r1.exit_code == 0);  // unstable and not settled samples are results, not failures
  const StudyResult r2 = RunStudy(Options(f, "j2", 2));
  const fs::path d1 = f.dir.path / "j1/mc", d2 = f.dir.path / "j2/mc";
  for (const char* file :
       {"samples.csv", "stats.csv", "summary.md", "plots/L_lt_T.svg", "plots/L_gt_T.svg",
        "plots/L_gt_T__margins.svg", "tune/L_lt_T/Z-N/controller.toml"}) {
    INFO(file);
    REQUIRE(fs::exists(d1 / file));
    CHECK(Svg(d1 / file) == Svg(d2 / file));  // --jobs 1 and 2: the same bytes
  }
  CHECK(fs::exists(d1 / "plots/L_lt_T.png"));
  CHECK(fs::exists(d1 / "plots/L_lt_T__margins.png"));
  // The effective study reads back as the same Monte Carlo study.
  {
    const Study back = LoadStudy((d1 / "study.toml").string());
    CHECK(back.montecarlo.samples == 6);
    CHECK(back.montecarlo.seed == -1);
    REQUIRE(back.cases.size() == 2);
    REQUIRE(back.cases[1].montecarlo_parameters.size() == 3);
    CHECK(back.cases[1].montecarlo_parameters[0].distribution == "normal");
    CHECK(std::isnan(back.cases[1].montecarlo_parameters[0].mean));
    CHECK(back.cases[1].montecarlo_parameters[2].percent == 10);
  }
  // Tuned once per condition on its own nominal plant: the two Z-N controllers differ.
  CHECK(Slurp(d1 / "tune/L_lt_T/Z-N/controller.toml") !=
        Slurp(d1 / "tune/L_gt_T/Z-N/controller.toml"));

  const auto samples = ReadCsv(Slurp(d1 / "samples.csv"));
  REQUIRE(samples.size() == 1 + 2 * 6 * 4);
  const std::vector<std::string>& h = samples[0];
  CHECK(h == std::vector<std::string>{
                 "condition", "sample", "references.r/plant/output.final", "model.params.delay",
                 "model.params.den[0]", "model.params.gain", "controller", "status", "overshoot",
                 "settling_time", "e_ss", "iae", "gain_margin", "phase_margin", "error"});
  const size_t final_col = Col(h, "references.r/plant/output.final"),
               delay_col = Col(h, "model.params.delay"), t_col = Col(h, "model.params.den[0]"),
               gain_col = Col(h, "model.params.gain"), status_col = Col(h, "status");
  std::map<std::string, std::vector<std::string>> draws_of;  // condition/sample -> drawn cells
  for (size_t i = 1; i < samples.size(); ++i) {
    const std::vector<std::string>& row = samples[i];
    REQUIRE(row.size() == h.size());
    INFO("row " << i << ": " << row[0] << " " << row[1] << " " << row[6] << " " << row[7]);
    // Order: condition-major, sample, controller in file order.
    const size_t item = i - 1;
    CHECK(row[0] == (item < 24 ? "L<T" : "L>T"));
    CHECK(row[1] == std::to_string((item % 24) / 4));
    CHECK(row[6] == std::vector<std::string>{"soft", "slow", "hot", "Z-N"}[item % 4]);
    const double fin = std::stod(row[final_col]), delay = std::stod(row[delay_col]),
                 t = std::stod(row[t_col]);
    CHECK((fin == 0.5 || fin == 1.0));
    if (row[0] == "L<T") {
      CHECK((delay >= 0.4 && delay < 0.6));
      CHECK((t >= 1.8 && t < 2.2));
      CHECK(row[gain_col].empty());  // not drawn in this condition
    } else {
      CHECK(std::abs(delay - 1.0) < 5 * 0.02);
      CHECK((t >= 0.36 && t < 0.44));
      const double g = std::stod(row[gain_col]);
      CHECK((g >= 0.9 && g < 1.1));
    }
    // Common random numbers: every controller of a sample runs the same plant.
    const std::string id = row[0] + "/" + row[1];
    const std::vector<std::string> drawn = {row[final_col], row[delay_col], row[t_col],
                                            row[gain_col]};
    if (draws_of.count(id)) {
      CHECK(draws_of[id] == drawn);
    } else {
      draws_of[id] = drawn;
    }
    // The draws are those of the sample's own stream (seed = the scenario's, 3).
    // The too-high gain is unstable on every sample, and kept.
    // The too-high gain: a gain margin below 1 (the loop's own margins, computed from the
    // transfer functions) and a run that is unstable on every sample, kept.
    const std::string& gm_cell = row[Col(h, "gain_margin")];
    const double gm = gm_cell.empty() ? NAN : std::stod(gm_cell);
    if (row[6] == "hot") {
      CHECK(gm < 1);
      CHECK((row[status_col] == "unstable" || row[status_col] == "diverged"));
    }
    if (row[6] == "soft" && row[0] == "L<T") {
      CHECK(gm > 1);
      CHECK(std::stod(row[Col(h, "phase_margin")]) > 0);
    }
    if (row[6] == "soft" && row[0] == "L<T") CHECK(row[status_col] == "ok");
    if (row[6] == "slow") CHECK(row[status_col] == "not settled");
    if (row[status_col] == "not settled") CHECK(row[Col(h, "settling_time")].empty());
  }
  CHECK(draws_of.size() == 12);
  // The values are DrawMonteCarloSample of the condition's parameters in file order.
  {
    std::vector<MonteCarloParameter> ps(3);
    ps[0].distribution = "list";
    ps[0].values = {0.5, 1.0};
    ps[1] = Uniform(0.4, 0.6);
    ps[2] = Uniform(1.8, 2.2);
    const std::vector<double> v = DrawMonteCarloSample(ps, {1.0, 0.5, 2.0}, 3, "L<T", 4);
    CHECK(draws_of["L<T/4"][0] == StudyNumber(v[0]));
    CHECK(draws_of["L<T/4"][1] == StudyNumber(v[1]));
    CHECK(draws_of["L<T/4"][2] == StudyNumber(v[2]));
  }

  // stats.csv, recomputed here from samples.csv: over the ok and not settled samples with a
  // value; variance with n - 1.
  const auto stats = ReadCsv(Slurp(d1 / "stats.csv"));
  REQUIRE(stats.size() == 1 + 2 * 4 * 6);
  CHECK(stats[0] == std::vector<std::string>{"condition", "controller", "metric", "min", "max",
                                             "mean", "variance", "n", "samples", "unstable",
                                             "not_settled"});
  for (size_t i = 1; i < stats.size(); ++i) {
    const std::vector<std::string>& s = stats[i];
    INFO(s[0] << " " << s[1] << " " << s[2]);
    std::vector<double> v;
    size_t count = 0, unstable = 0, not_settled = 0;
    for (size_t j = 1; j < samples.size(); ++j) {
      const std::vector<std::string>& row = samples[j];
      if (row[0] != s[0] || row[6] != s[1]) continue;
      ++count;
      const std::string& st = row[status_col];
      unstable += st == "unstable" || st == "diverged";
      not_settled += st == "not settled";
      if ((st == "ok" || st == "not settled") && !row[Col(h, s[2])].empty()) {
        v.push_back(std::stod(row[Col(h, s[2])]));
      }
    }
    CHECK(s[7] == std::to_string(v.size()));
    CHECK(s[8] == "6");
    CHECK(s[8] == std::to_string(count));
    CHECK(s[9] == std::to_string(unstable));
    CHECK(s[10] == std::to_string(not_settled));
    if (s[1] == "hot") CHECK(s[9] == "6");  // counted, not dropped
    if (v.empty()) {
      CHECK(s[3].empty());
      CHECK(s[5].empty());
      continue;
    }
    double mean = 0;
    for (double x : v) mean += x;
    mean /= v.size();
    double var = 0;
    for (double x : v) var += (x - mean) * (x - mean);
    var = v.size() > 1 ? var / (v.size() - 1) : 0;
    CHECK(std::stod(s[3]) == *std::min_element(v.begin(), v.end()));
    CHECK(std::stod(s[4]) == *std::max_element(v.begin(), v.end()));
    CHECK(std::stod(s[5]) == Approx(mean).epsilon(1e-12));
    CHECK(std::stod(s[6]) == Approx(var).epsilon(1e-9).margin(1e-300));
  }
  // summary.md counts the unstable samples of the too-high gain (no statistics: none stable).
  const std::string summary = Slurp(d1 / "summary.md");
  INFO(summary);
  CHECK(summary.find("| hot | – | – | 6 | 0 | 0 |") != std::string::npos);
  CHECK(summary.find("| slow | ") != std::string::npos);

  SECTION("one item run alone gives its row of the full set") {
    std::vector<std::vector<StudyTuned>> tuned;
    StudyOptions o = Options(f, "plan", 1);
    const MonteCarloPlan plan = BuildMonteCarloPlan(
        LoadStudy(f.study), o, [](const std::string&) {}, &tuned);
    REQUIRE(plan.items.size() == 48);
    for (size_t index : {size_t{0}, size_t{13}, size_t{31}, size_t{47}}) {
      INFO("item " << index);
      CHECK(RunMonteCarloItem(plan, index) == samples[index + 1]);
    }
    // The plan as JSON (for shards elsewhere) reads back to the same items and rows.
    const std::string text = MonteCarloPlanJson(plan).dump();
    const MonteCarloPlan back = MonteCarloPlanFromJson(nlohmann::json::parse(text), "plan.json");
    CHECK(MonteCarloPlanJson(back).dump() == text);
    CHECK(RunMonteCarloItem(back, 47) == samples[48]);
    CHECK(RunMonteCarloItem(back, 31) == samples[32]);
    nlohmann::json old = nlohmann::json::parse(text);
    old["plan_version"] = 0;
    const std::string e = ErrorOf([&] { MonteCarloPlanFromJson(old, "old.json"); });
    CHECK(e.find("old.json") != std::string::npos);
    CHECK(e.find("plan_version 0") != std::string::npos);
    // Rows merged in any order of computation give the same outputs.
    std::vector<std::vector<std::string>> rows(samples.begin() + 1, samples.end());
    const fs::path merged = f.dir.path / "merged";
    fs::create_directories(merged);
    WriteMonteCarloOutputs(plan, rows, merged.string(), [](const std::string&) {});
    CHECK(Slurp(merged / "samples.csv") == Slurp(d1 / "samples.csv"));
    CHECK(Slurp(merged / "stats.csv") == Slurp(d1 / "stats.csv"));
    CHECK(Svg(merged / "plots/L_gt_T.svg") == Svg(d1 / "plots/L_gt_T.svg"));
  }
  SECTION("the same seed gives the same bytes, another seed other draws") {
    const StudyResult again = RunStudy(Options(f, "again", 2));
    CHECK(Slurp(f.dir.path / "again/mc/samples.csv") == Slurp(d1 / "samples.csv"));
    CHECK(Slurp(f.dir.path / "again/mc/stats.csv") == Slurp(d1 / "stats.csv"));
    StudyOptions o = Options(f, "seed7", 2);
    o.overrides = {"seed=7"};  // the draws' seed defaults to the base scenario's
    RunStudy(o);
    const auto other = ReadCsv(Slurp(f.dir.path / "seed7/mc/samples.csv"));
    REQUIRE(other.size() == samples.size());
    CHECK(other[1][delay_col] != samples[1][delay_col]);
    CHECK(Slurp(f.dir.path / "seed7/mc/stats.csv") != Slurp(d1 / "stats.csv"));
  }
}

TEST_CASE("montecarlo: the seed key overrides the scenario's", "[montecarlo][study]") {
  McFiles a("mc_seed_a", "samples = 1\nseed = 3\n");
  McFiles b("mc_seed_b", "samples = 1\nseed = 4\n");
  std::vector<std::vector<StudyTuned>> tuned;
  StudyOptions o;
  const MonteCarloPlan pa = BuildMonteCarloPlan(
      LoadStudy(a.study), o, [](const std::string&) {}, &tuned);
  const MonteCarloPlan pb = BuildMonteCarloPlan(
      LoadStudy(b.study), o, [](const std::string&) {}, &tuned);
  CHECK(pa.seed == 3);
  CHECK(pb.seed == 4);
  REQUIRE(pa.items.size() == 8);
  CHECK(pa.items[0].values != pb.items[0].values);
  CHECK(pa.items[0].seed == DeriveSeed(3, "montecarlo/L<T/0"));
  // Nominal: the centre of every distribution; the list's and the normal's is the scenario's.
  REQUIRE(pa.conditions[0].nominal.size() == 3);
  CHECK(pa.conditions[0].nominal[0] == 1.0);
  CHECK(pa.conditions[0].nominal[1] == Approx(0.5).epsilon(1e-15));
  CHECK(pa.conditions[0].nominal[2] == Approx(2.0).epsilon(1e-15));
  REQUIRE(pa.conditions[1].nominal.size() == 4);
  CHECK(pa.conditions[1].nominal[0] == 1.0);
  CHECK(pa.conditions[1].nominal[1] == 1.0);
  CHECK(pa.conditions[1].nominal[2] == Approx(0.4).epsilon(1e-15));
  CHECK(pa.conditions[1].nominal[3] == 1.0);
}

// ---- Bad input -------------------------------------------------------------------------------

/// `text` with the first occurrence of `from` replaced.
std::string With(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

int LineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  REQUIRE(at != std::string::npos);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

TEST_CASE("montecarlo: bad input names file:line and the key", "[montecarlo][config]") {
  McFiles f("mc_bad");
  const std::string good = McFiles::Text("samples = 6\n");
  struct Case {
    std::string from, to, at;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"distribution = \"uniform\"\nlo = 0.4",
       "distribution = \"triangle\"\nlo = 0.4",
       "distribution = \"triangle\"",
       {"distribution", "triangle", "uniform, percent, normal, list"}},
      {"distribution = \"uniform\"\nlo = 0.4",
       "lo = 0.4",
       "[[cases.montecarlo_parameters]]",
       {"missing required key", "montecarlo_parameters[0].distribution"}},
      {"lo = 0.4\nhi = 0.6", "lo = 0.7\nhi = 0.6", "lo = 0.7", {"lo", "hi", "model.params.delay"}},
      {"percent = 10", "percent = 0", "percent = 0", {"percent"}},
      {"percent = 10", "percent = -5", "percent = -5", {"percent"}},
      {"std = 0.02", "std = 0", "std = 0", {"std"}},
      {"samples = 6", "samples = 0", "samples = 0", {"montecarlo.samples", "allowed: >= 1"}},
      {"samples = 6",
       "samples = 3000000000",
       "samples = 3000000000",
       {"montecarlo.samples", "does not fit an integer of 32 bits"}},
      {"values = [0.5, 1.0]", "values = []", "values = []", {"values"}},
      {"lo = 1.8\nhi = 2.2",
       "lo = 1.8\nhi = 2.2\nstd = 0.1",
       "std = 0.1",
       {"unknown key", "std", "known keys here"}},
  };
  for (const Case& c : cases) {
    INFO(c.to);
    const std::string text = With(good, c.from, c.to);
    const std::string path = f.dir.Write("bad.toml", text);
    const std::string e = ErrorOf([&] { LoadStudy(path); });
    INFO(e);
    CHECK(e.find(fmt::format("{}:{}:", path, LineOf(text, c.at))) != std::string::npos);
    for (const std::string& p : c.parts) CHECK(e.find(p) != std::string::npos);
  }
  SECTION("a key the condition scenario does not have, before anything runs") {
    const std::string text =
        With(good, "key = \"model.params.gain\"", "key = \"model.params.gian\"");
    const std::string path = f.dir.Write("bad_key.toml", text);
    StudyOptions o;
    o.study_path = path;
    o.out_dir = (f.dir.path / "out").string();
    o.quiet = true;
    const std::string e = ErrorOf([&] { RunStudy(o); });
    INFO(e);
    CHECK(e.find(fmt::format("{}:{}:", path, LineOf(text, "model.params.gian"))) !=
          std::string::npos);
    CHECK(e.find("model.params.gian") != std::string::npos);
    CHECK(e.find("L>T") != std::string::npos);
    CHECK_FALSE(fs::exists(f.dir.path / "out/mc"));
  }
  SECTION("an index beyond the array") {
    const std::string text = With(good, "model.params.den[0]", "model.params.den[2]");
    const std::string path = f.dir.Write("bad_index.toml", text);
    StudyOptions o;
    o.study_path = path;
    o.quiet = true;
    const std::string e = ErrorOf([&] { RunStudy(o); });
    CHECK(e.find(fmt::format("{}:{}:", path, LineOf(text, "den[2]"))) != std::string::npos);
  }
  SECTION("case distributions without [montecarlo], axes with it") {
    std::string text = With(good, "[montecarlo]\nsamples = 6\n", "");
    text = With(text,
                "[[montecarlo.parameters]]\nkey = 'references.\"r/plant/output\".final'\n"
                "distribution = \"list\"\nvalues = [0.5, 1.0]\n",
                "");
    const std::string path = f.dir.Write("no_mc.toml", text);
    CHECK(ErrorOf([&] { LoadStudy(path); }).find("montecarlo_parameters needs a [montecarlo]") !=
          std::string::npos);
    const std::string axes = good + "\n[[axes]]\nkey = \"model.params.gain\"\nvalues = [1, 2]\n";
    const std::string path2 = f.dir.Write("axes.toml", axes);
    CHECK(ErrorOf([&] { LoadStudy(path2); }).find("[[axes]] with [montecarlo]") !=
          std::string::npos);
  }
}

TEST_CASE("montecarlo: bad input exits 2 through the command line", "[montecarlo][cli]") {
  McFiles f("mc_cli");
  const std::string good = McFiles::Text("samples = 6\n");
  const std::string text =
      With(good, "distribution = \"percent\"", "distribution = \"percentage\"");
  const std::string path = f.dir.Write("bad.toml", text);
  const std::string out = (f.dir.path / "out").string();
  cli_test::CheckExit2(cli_test::Cli({"study", path, "--out", out}),
                       {fmt::format("{}:{}:", path, LineOf(text, "percentage")), "distribution",
                        "percentage", "uniform, percent, normal, list"});
  const std::string missing =
      f.dir.Write("missing.toml", With(good, "model.params.gain", "model.params.nope"));
  cli_test::CheckExit2(cli_test::Cli({"study", missing, "--out", out}),
                       {"model.params.nope", "L>T"});
  CHECK_FALSE(fs::exists(out + "/mc"));
}

}  // namespace
}  // namespace lb
