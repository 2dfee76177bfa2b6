// The DC motor of Cruz Tolentino et al. (2012), Sec. 3.1
// (bench/scenarios/dc_motor_pid.toml, dc_motor_mrpid.toml; the study
// bench/studies/ch1_dc_motor.toml):
//  - the twins differ only where their headers say (the study pairs them run by
//  run);
//  - type 1: both loops reach a step with zero steady-state error without
//  integral action (the
//    plant integrates), and a constant input load leaves e = -w/K_P (PID) =
//    -w/K_H (MRPID): neither has integral action, and K_H is the MRPID's DC
//    gain;
//  - the recorded commands are the laws the scenarios claim: the PID's
//  unfiltered
//    backward-difference derivative on the error, and the MRPID's sum of band
//    terms with the bank built here from the README's product filter P = (-1,
//    0, 9, 16, 9, 0, -1)/32 (not from the controller's db2 table), every band
//    centred on the delay of 21 samples;
//  - the measurement noise y - x is white, uniform on +-0.16 rad, std
//  0.16/sqrt(3);
//  - under that noise the PID's command is far rougher than the MRPID's.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

const std::string kDir = std::string(LB_SOURCE_DIR) + "/bench/scenarios/";

/// The recorded column `name` of a run.
std::vector<double> Column(const RunResult &run, const std::string &name) {
  const int c = run.recording.Find(name);
  REQUIRE(c >= 0);
  return run.recording.columns[c];
}

RunResult Run(const std::string &file, const std::vector<std::string> &overrides = {}) {
  const RunResult run = RunScenario(LoadScenario(kDir + file, overrides), "");
  REQUIRE_FALSE(run.diverged);
  return run;
}

/// r - y: the error the controller saw at each control sample (record period =
/// control period).
std::vector<double> MeasuredError(const RunResult &run) {
  const std::vector<double> r = Column(run, "r/plant/output");
  const std::vector<double> y = Column(run, "y/plant/output");
  std::vector<double> e(r.size());
  for (size_t k = 0; k < r.size(); ++k) e[k] = r[k] - y[k];
  return e;
}

double Rms(const std::vector<double> &v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

double TotalVariation(const std::vector<double> &v) {
  double s = 0;
  for (size_t k = 1; k < v.size(); ++k) s += std::abs(v[k] - v[k - 1]);
  return s;
}

/// The effective scenario as a table without the keys named.
toml::table EffectiveWithout(const std::string &file, const std::vector<std::string> &overrides,
                             const std::vector<std::string> &drop) {
  toml::table t = ScenarioToToml(LoadScenario(kDir + file, overrides));
  for (const std::string &k : drop) t.erase(k);
  return t;
}

TEST_CASE(
    "DC motor: the MRPID twin differs from the PID scenario only by its "
    "controller",
    "[studies][dc_motor]") {
  const std::vector<std::string> labels = {"name", "description", "tags"};
  std::vector<std::string> and_controller = labels;
  and_controller.push_back("controller");
  CHECK(TomlToString(EffectiveWithout("dc_motor_mrpid.toml", {}, and_controller)) ==
        TomlToString(EffectiveWithout("dc_motor_pid.toml", {}, and_controller)));
}

TEST_CASE("DC motor: the study's PID, MRPID and wavenet PID are the scenarios' controllers",
          "[studies][dc_motor]") {
  // bench/studies/ch1_dc_motor.toml runs its controllers on the PID scenario
  // through `set` overrides; read them raw (the study parser is not needed for
  // this) and apply them.
  const toml::table study =
      toml::parse_file(std::string(LB_SOURCE_DIR) + "/bench/studies/ch1_dc_motor.toml");
  const toml::array *controllers = study["controllers"].as_array();
  REQUIRE(controllers != nullptr);
  std::map<std::string, std::vector<std::string>> sets;
  for (const toml::node &c : *controllers) {
    const toml::table &t = *c.as_table();
    std::vector<std::string> &set = sets[t["label"].value_or(std::string())];
    if (const toml::array *a = t["set"].as_array()) {
      for (const toml::node &v : *a) set.push_back(v.value_or(std::string()));
    }
  }
  REQUIRE(sets.count("PID") == 1);
  REQUIRE(sets.count("MRPID") == 1);
  auto controller_of = [](const std::string &file, const std::vector<std::string> &set) {
    const Scenario s = LoadScenario(kDir + file, set);
    return TomlToString(*ScenarioToToml(s)["controller"].as_table());
  };
  CHECK(controller_of("dc_motor_pid.toml", sets["PID"]) == controller_of("dc_motor_pid.toml", {}));
  CHECK(controller_of("dc_motor_pid.toml", sets["MRPID"]) ==
        controller_of("dc_motor_mrpid.toml", {}));
  // The wavenet PID of the study (its defaults) is dc_motor_wavenet.toml's block, which lists
  // the chapter's Tables 12-13 explicitly.
  REQUIRE(sets.count("wavenet PID") == 1);
  CHECK(controller_of("dc_motor_pid.toml", sets["wavenet PID"]) ==
        controller_of("dc_motor_wavenet.toml", {}));
  // Every controller runs equally long.
  double duration = -1;
  for (const auto &[label, set] : sets) {
    INFO(label);
    std::vector<std::string> durations;
    for (const std::string &o : set) {
      if (o.rfind("duration=", 0) == 0) durations.push_back(o);
    }
    REQUIRE(durations.size() == 1);
    const double d = std::stod(durations[0].substr(9));
    if (duration < 0) duration = d;
    CHECK(d == duration);
  }
}

TEST_CASE(
    "DC motor: type 1 without integral action, and a load offset of "
    "-w/K_P = -w/K_H",
    "[studies][dc_motor]") {
  const std::string step =
      "references.\"r/plant/output\"={ type = \"step\", "
      "initial = 0.0, final = 1.0, start = 1.0 }";
  for (const char *file : {"dc_motor_pid.toml", "dc_motor_mrpid.toml"}) {
    INFO(file);
    const RunResult run = Run(file, {"model.params.noise_bound=0", step, "duration=60.0"});
    const std::vector<double> x = Column(run, "x/plant/output");
    const std::vector<double> t = run.recording.time;
    // It moves (the error at 2 s is still large) and then settles on the step:
    // the slowest pole is the PID's -0.18 1/s, e^(-0.18 * 59) = 2.5e-5.
    const size_t at2 = std::lower_bound(t.begin(), t.end(), 2.0 - 1e-9) - t.begin();
    CHECK(std::abs(1.0 - x[at2]) > 0.05);
    CHECK(std::abs(1.0 - x.back()) < 1e-3);

    // A constant load w on the plant input: in steady state u = -w, so e = -w/K
    // with K the DC gain of the controller, K_P = K_H = 0.3 V/rad: e =
    // -0.03/0.3 = -0.1 rad.
    const RunResult loaded = Run(file, {"model.params.noise_bound=0", step, "duration=60.0",
                                        "disturbances.\"w/plant/input\"={ type = \"constant\", "
                                        "value = 0.03 }"});
    const double e_final = 1.0 - Column(loaded, "x/plant/output").back();
    CHECK(e_final == Approx(-0.1).margin(1e-3));
  }
}

TEST_CASE(
    "DC motor: the PID command is K_P e + K_D (e(k) - e(k-1))/T, no "
    "derivative filter",
    "[studies][dc_motor]") {
  const RunResult run = Run("dc_motor_pid.toml");
  const std::vector<double> e = MeasuredError(run);
  const std::vector<double> u = Column(run, "u/plant/input");
  const double kp = 0.3, kd = 1.5, period = 0.01;
  double worst = 0, peak = 0;
  for (size_t k = 1; k < u.size(); ++k) {
    worst = std::max(worst, std::abs(u[k] - (kp * e[k] + kd * (e[k] - e[k - 1]) / period)));
    peak = std::max(peak, std::abs(u[k]));
  }
  // n = inf: no filter, the plain backward difference (round-off only, on
  // commands of up to ~180 V). A filter of any practical N (10-100) would be
  // off by volts.
  CHECK(peak > 100);
  CHECK(worst < 1e-6);
}

/// The MRPID's causal impulse response for dc_motor_mrpid.toml's gains, u(k) =
/// sum_i h_i e(k - i): the a trous bank of controllers/mrpid/README.md built
/// from its product filter P (zero phase, 7 taps), A_0 = 1, A_j = A_(j-1) *
/// P(z^(2^(j-1))), D_j = A_(j-1) - A_j, all centred on lag 21, then u = K_H A3
/// + K_M1 D3 + K_M2 D2 + K_L D1 with [0.3, 4, 10, 0].
constexpr int kDelay = 21, kTaps = 2 * kDelay + 1;
constexpr double kH = 0.3, kM1 = 4, kM2 = 10, kL = 0;
std::vector<double> MrpidTaps() {
  const std::vector<double> p = {-1 / 32.0, 0, 9 / 32.0, 16 / 32.0, 9 / 32.0, 0, -1 / 32.0};
  std::vector<std::vector<double>> a = {std::vector<double>(kTaps, 0.0)};
  a[0][kDelay] = 1;
  for (int j = 1; j <= 3; ++j) {
    const int hole = 1 << (j - 1);
    std::vector<double> next(kTaps, 0.0);
    for (int i = 0; i < kTaps; ++i) {
      if (a.back()[i] == 0) continue;
      for (int m = -3; m <= 3; ++m) next.at(i + m * hole) += a.back()[i] * p[m + 3];
    }
    a.push_back(next);
  }
  std::vector<double> taps(kTaps);
  for (int i = 0; i < kTaps; ++i) {
    taps[i] = kH * a[3][i] + kM1 * (a[2][i] - a[3][i]) + kM2 * (a[1][i] - a[2][i]) +
              kL * (a[0][i] - a[1][i]);
  }
  return taps;
}

TEST_CASE(
    "DC motor: the MRPID command is the sum of its db2 band terms, "
    "delayed 21 samples",
    "[studies][dc_motor]") {
  const std::vector<double> taps = MrpidTaps();
  double dc = 0;
  for (double h : taps) dc += h;
  CHECK(dc == Approx(kH).epsilon(1e-12));  // the details have zero DC gain

  const RunResult run = Run("dc_motor_mrpid.toml");
  const std::vector<double> e = MeasuredError(run);
  const std::vector<double> u = Column(run, "u/plant/input");
  double worst = 0, peak = 0;
  for (size_t k = 0; k < u.size(); ++k) {
    double sum = 0;  // tap i weighs e(k - i); e = 0 before the first sample (from rest)
    for (int i = 0; i < kTaps && i <= static_cast<int>(k); ++i) sum += taps[i] * e[k - i];
    worst = std::max(worst, std::abs(u[k] - sum));
    peak = std::max(peak, std::abs(u[k]));
  }
  // Round-off of 43-tap sums of errors up to about 1 rad and gains up to 10
  // V/rad.
  CHECK(peak > 1);
  CHECK(worst < 1e-10);
}

TEST_CASE("DC motor: the measurement noise is white and uniform on +-0.16 rad",
          "[studies][dc_motor]") {
  const RunResult run = Run("dc_motor_pid.toml");
  const std::vector<double> y = Column(run, "y/plant/output");
  const std::vector<double> x = Column(run, "x/plant/output");
  const size_t n = y.size();  // 4001 samples
  std::vector<double> noise(n);
  double mean = 0, lo = 0, hi = 0;
  for (size_t k = 0; k < n; ++k) {
    noise[k] = y[k] - x[k];
    mean += noise[k] / n;
    lo = std::min(lo, noise[k]);
    hi = std::max(hi, noise[k]);
  }
  double var = 0, lag1 = 0;
  for (size_t k = 0; k < n; ++k) var += (noise[k] - mean) * (noise[k] - mean) / n;
  for (size_t k = 1; k < n; ++k) lag1 += (noise[k] - mean) * (noise[k - 1] - mean) / n;
  const double sigma = 0.16 / std::sqrt(3.0);
  // Bounded by the bound and reaching close to it (a Gaussian of this std would
  // exceed it).
  CHECK(lo >= -0.16);
  CHECK(hi <= 0.16);
  CHECK(lo < -0.155);
  CHECK(hi > 0.155);
  // Sampling errors over 4001 samples: of the mean sigma/sqrt(n) = 0.0015, of
  // the std (uniform, kurtosis 1.8) sqrt(0.8/(4 n)) = 0.7 %, of the lag-1
  // correlation 1/sqrt(n) = 0.016; the limits are four of them.
  CHECK(std::abs(mean) < 4 * sigma / std::sqrt(double(n)));
  CHECK(std::sqrt(var) == Approx(sigma).epsilon(0.03));
  CHECK(std::abs(lag1 / var) < 4 / std::sqrt(double(n)));
}

TEST_CASE("DC motor: under noise the PID command is far rougher than the MRPID's",
          "[studies][dc_motor]") {
  // Each scenario with and without its noise: same seed, reference and
  // controller.
  const RunResult pid = Run("dc_motor_pid.toml");
  const RunResult pid_clean = Run("dc_motor_pid.toml", {"model.params.noise_bound=0"});
  const RunResult mrpid = Run("dc_motor_mrpid.toml");
  const RunResult mrpid_clean = Run("dc_motor_mrpid.toml", {"model.params.noise_bound=0"});
  auto noise_only = [](const RunResult &on, const RunResult &off) {
    const std::vector<double> a = Column(on, "u/plant/input");
    const std::vector<double> b = Column(off, "u/plant/input");
    REQUIRE(a.size() == b.size());
    std::vector<double> d(a.size());
    for (size_t k = 0; k < a.size(); ++k) d[k] = a[k] - b[k];
    return Rms(d);
  };
  // Measured (40 s, the scenarios' seed): the command due to the noise
  // alone 21.5 V RMS (PID) vs 0.377 V (MRPID), ratio 57; total variation of the
  // noisy command 1.22e5 V vs 1343 V, ratio 91. The PID's is the unfiltered
  // derivative, K_D/T (n(k) - n(k-1)) with K_D/T = 150 V/rad; the MRPID drops
  // D1 (K_L = 0) and low-passes the rest. Asserted: both ratios above 10.
  const double pid_noise = noise_only(pid, pid_clean);
  const double mrpid_noise = noise_only(mrpid, mrpid_clean);
  INFO("noise-only u RMS: PID " << pid_noise << " V, MRPID " << mrpid_noise << " V");
  CHECK(pid_noise > 10 * mrpid_noise);
  const double pid_tv = TotalVariation(Column(pid, "u/plant/input"));
  const double mrpid_tv = TotalVariation(Column(mrpid, "u/plant/input"));
  INFO("total variation: PID " << pid_tv << " V, MRPID " << mrpid_tv << " V");
  CHECK(pid_tv > 10 * mrpid_tv);
  // The PID's noise-only command is about its direct term -(K_P + K_D/T) n(k) +
  // K_D/T n(k-1), RMS sigma sqrt((K_P + K_D/T)^2 + (K_D/T)^2) = 0.0924 * 212.3
  // = 19.6 V; the motor's response to that command, measured and fed back, adds
  // the rest (21.5 V measured).
  CHECK(pid_noise > 0.95 * 0.16 / std::sqrt(3.0) * std::hypot(0.3 + 150, 150));
  // The MRPID's is its direct term too, sigma * |h| = 0.0924 V/rad * 4.12 =
  // 0.381 V (K_M2 = 10 on D2 is 77 % of |h|^2), and the motor hardly moves on
  // it: within the sampling error of a 4001-sample RMS (about 1 %) times four.
  double norm = 0;
  for (double h : MrpidTaps()) norm += h * h;
  CHECK(mrpid_noise == Approx(0.16 / std::sqrt(3.0) * std::sqrt(norm)).epsilon(0.04));
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

TEST_CASE(
    "DC motor, wavenet PID: the chapter's Table 13 start learns Table "
    "14's gains",
    "[studies][dc_motor][wavenet_pid]") {
  // bench/scenarios/dc_motor_wavenet.toml: Tables 12-13, eq. (75) as printed
  // (identification error), 195 s. Table 14 of Cruz Tolentino et al. (2012): K
  // = [0.615, 0.45, 0.448, 0.2], C = [0.775, 0.8]. Measured: K_A3 0.604, K_D3
  // 0.476, K_D2 0.443 and C 0.751, 0.751, i.e. within 6.5 % of the table; K_D1
  // (0.03 vs 0.2), W and D do not match, and the plant is not really identified (the README).
  const RunResult run = Run("dc_motor_wavenet.toml");
  auto last = [&](const std::string &name) { return Column(run, name).back(); };
  const std::map<std::string, double> table14 = {{"c/plant/gain_a3", 0.615},
                                                 {"c/plant/gain_d3", 0.45},
                                                 {"c/plant/gain_d2", 0.448},
                                                 {"c/plant/c0", 0.775},
                                                 {"c/plant/c1", 0.8}};
  for (const auto &[channel, published] : table14) {
    INFO(channel << " = " << last(channel) << ", Table 14: " << published);
    CHECK(std::abs(last(channel) - published) < 0.065 * published);
  }
  // The gains moved: the table is not the start (Table 13: 0.1, 0.5, 0.5, 0.1;
  // C = 0.1).
  CHECK(last("c/plant/gain_a3") > 5 * 0.1);
  CHECK(last("c/plant/c0") > 5 * 0.1);
  // The wavelets of time have faded by the end (translations 0..120 s,
  // dilations ~10 s): the learning has stopped, the gains are constant over the
  // last 20 s.
  const std::vector<double> k = Column(run, "c/plant/gain_a3");
  const std::vector<double> t = run.recording.time;
  double k_180 = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] <= 180.0) k_180 = k[i];
  }
  CHECK(std::abs(k.back() - k_180) < 1e-6 * std::abs(k.back()));
}

TEST_CASE(
    "DC motor, wavenet PID: with the tracking error the chapter's start "
    "diverges, and the "
    "run says so on the learner's channel",
    "[studies][dc_motor][wavenet_pid]") {
  const RunResult run = RunScenario(
      LoadScenario(kDir + "dc_motor_wavenet.toml", {"controller.params.gain_error=\"tracking\""}),
      "");
  REQUIRE(run.diverged);
  CHECK(run.diverged_channel.rfind("c/plant/", 0) == 0);
  CHECK(run.diverged_at > 10.0);
  CHECK(run.diverged_at < 60.0);
  // The command stayed finite up to the stop: a diverging learner never outputs
  // a NaN.
  for (double u : Column(run, "u/plant/input")) CHECK(std::isfinite(u));
}

}  // namespace
}  // namespace lb
