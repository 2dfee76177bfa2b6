// `loopbench tune pid`: ultimate gain and period of LTI plants with closed-form K_u, T_u, the
// failure modes (no finite ultimate gain, unstable at k_min, bad options), the rule tables and
// the tuned controller (PidParams, controller.toml) they produce.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>

#include "bench/core/error.h"
#include "bench/report/oscillation.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "bench/tune/tune_options.h"
#include "bench/tune/tune_pid.h"
#include "controllers/registry.h"

namespace lb {
namespace {

using Catch::Matchers::Contains;

constexpr double kPi = std::numbers::pi;

/// An LTI scenario: the plant's [model.params] lines, physics step = controller period = 1 ms
/// (the ZOH adds a lag of h/2 = 0.5 ms: ~0.1 % on K_u at these frequencies), a unit step.
std::string LtiScenario(const std::string& model_params, double duration = 10) {
  std::ostringstream s;
  s << "name = \"tune_lti\"\n"
    << "duration = " << duration << "\n"
    << "[physics]\nengine = \"reference\"\nstep = 0.001\n"
    << "[model]\ntype = \"lti\"\n[model.params]\n"
    << model_params << "\n"
    << "[controller]\ntype = \"pid\"\nperiod = 0.001\n[controller.params]\nk = 1.0\n"
    << "[references.\"r/plant/output\"]\ntype = \"step\"\ninitial = 0.0\nfinal = 1.0\n"
    << "start = 0.0\n";
  return s.str();
}

Scenario Lti(const std::string& model_params, double duration = 10) {
  return ParseScenario(LtiScenario(model_params, duration), "tune_lti.toml");
}

/// Root of a phase condition f(w) = 0 (f increasing) on [lo, hi] by bisection.
template <class F>
double PhaseCrossover(F f, double lo, double hi) {
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

/// The sampled loop: the controller's zero-order hold at T_s = 1 ms adds the lag w T_s/2.
constexpr double kHalfSample = 0.5e-3;

TEST_CASE("gain search: 1/(s+1)^3 has K_u = 8, T_u = 2 pi/sqrt(3)", "[tune]") {
  const Scenario s = Lti("poles = [-1.0, -1.0, -1.0]\ngain = 1.0");
  const UltimateGainResult r = FindUltimateGain(s, UltimateGainOptions{});
  INFO("K_u = " << r.ku << ", T_u = " << r.tu << ", experiments " << r.experiments);
  CHECK(r.method == "gain_search");
  CHECK(r.ku == Approx(8.0).epsilon(0.01));
  CHECK(r.tu == Approx(2 * kPi / std::sqrt(3.0)).epsilon(0.01));
  // What is left is the sample-and-hold lag: 3 atan(w) + w T_s/2 = pi.
  const double w =
      PhaseCrossover([](double x) { return 3 * std::atan(x) + x * kHalfSample - kPi; }, 0.1, 10);
  CHECK(r.ku == Approx(std::pow(1 + w * w, 1.5)).epsilon(1e-4));
  CHECK(r.tu == Approx(2 * kPi / w).epsilon(1e-4));
  CHECK(r.k_lo <= r.k_hi);
  CHECK((r.k_hi - r.k_lo) <= 1e-3 * r.k_lo * (1 + 1e-12));
  CHECK(r.experiments == static_cast<int>(r.log.size()));
  CHECK(r.reference == "r/plant/output");
  CHECK(r.measurement == "y/plant/output");
  CHECK(r.command == "u/plant/input");
  CHECK_FALSE(r.multi_loop);
  // The log classifies the expansion gains below K_u as decaying and the first one above as
  // growing.
  CHECK(r.log.front().classification == "decaying");
  bool any_growing = false;
  for (const UltimateGainExperiment& x : r.log) {
    if (x.k < 7.9) CHECK(x.decay_ratio < 1);
    if (x.k > 8.1) CHECK(x.decay_ratio > 1);
    any_growing |= x.classification == "growing";
  }
  CHECK(any_growing);
}

TEST_CASE("gain search: first order plus dead time e^(-Ls)/(tau s + 1)", "[tune]") {
  const double tau = 1.0, L = 1.0;
  // Phase condition arctan(w tau) + w L = pi by Newton; K_u = sqrt(1 + (w tau)^2).
  double w = 2.0;
  for (int i = 0; i < 20; ++i) {
    const double f = std::atan(w * tau) + w * L - kPi;
    const double df = tau / (1 + w * w * tau * tau) + L;
    w -= f / df;
  }
  const double ku = std::sqrt(1 + w * tau * w * tau), tu = 2 * kPi / w;
  const Scenario s = Lti("num = [1.0]\nden = [1.0, 1.0]\ndelay = 1.0");
  const UltimateGainResult r = FindUltimateGain(s, UltimateGainOptions{});
  INFO("closed form K_u = " << ku << ", T_u = " << tu << "; measured " << r.ku << ", " << r.tu
                            << " in " << r.experiments << " experiments");
  CHECK(r.ku == Approx(ku).epsilon(0.01));
  CHECK(r.tu == Approx(tu).epsilon(0.01));
  const double ws = PhaseCrossover(
      [&](double x) { return std::atan(x * tau) + x * (L + kHalfSample) - kPi; }, 0.1, 10);
  CHECK(r.ku == Approx(std::sqrt(1 + ws * tau * ws * tau)).epsilon(1e-4));
  CHECK(r.tu == Approx(2 * kPi / ws).epsilon(1e-4));
}

TEST_CASE("gain search: 1/(s(s+1)(s+2)) has K_u = 6, T_u = 2 pi/sqrt(2)", "[tune]") {
  const Scenario s = Lti("poles = [0.0, -1.0, -2.0]\ngain = 1.0");
  const UltimateGainResult r = FindUltimateGain(s, UltimateGainOptions{});
  INFO("K_u = " << r.ku << ", T_u = " << r.tu << ", experiments " << r.experiments);
  CHECK(r.ku == Approx(6.0).epsilon(0.01));
  CHECK(r.tu == Approx(2 * kPi / std::sqrt(2.0)).epsilon(0.01));
  const double w = PhaseCrossover(
      [](double x) { return kPi / 2 + std::atan(x) + std::atan(x / 2) + x * kHalfSample - kPi; },
      0.1, 10);
  CHECK(r.ku == Approx(w * std::sqrt(1 + w * w) * std::sqrt(4 + w * w)).epsilon(1e-4));
  CHECK(r.tu == Approx(2 * kPi / w).epsilon(1e-4));
}

TEST_CASE("gain search: the Lee (2008) plant at T_s = 2 ms and its Table 2 ZN row", "[tune]") {
  // G(s) = 1/((1+s)(1+0.2s)(1+0.05s)(1+0.01s)): continuous K_u = 25.25 at w = 10 rad/s; the
  // 2 ms sample-and-hold (lag w T_s/2) lowers it to 24.755 (T_u = 0.6346 s).
  const std::string text =
      "name = \"seed000\"\nduration = 4.0\n[physics]\nengine = \"reference\"\nstep = 0.002\n"
      "[model]\ntype = \"lti\"\n[controller]\ntype = \"tdc\"\nperiod = 0.002\n"
      "[controller.params]\nwn = 5.0\nzeta = 1.0\nbhat = 100.0\n"
      "[references.\"r/plant/output\"]\ntype = \"step\"\ninitial = 0.0\nfinal = 1.0\n";
  const Scenario s = ParseScenario(text, "seed000.toml");
  const UltimateGainResult r = FindUltimateGain(s, UltimateGainOptions{});
  INFO("K_u = " << r.ku << ", T_u = " << r.tu << ", experiments " << r.experiments);
  const double taus[] = {1, 0.2, 0.05, 0.01};
  const auto phase = [&](double w, double lag) {
    double p = w * lag;
    for (double t : taus) p += std::atan(w * t);
    return p - kPi;
  };
  const auto magnitude = [&](double w) {
    double m = 1;
    for (double t : taus) m *= std::sqrt(1 + w * t * w * t);
    return m;
  };
  const double wc = PhaseCrossover([&](double w) { return phase(w, 0); }, 0.1, 100);
  const double ws = PhaseCrossover([&](double w) { return phase(w, 1e-3); }, 0.1, 100);
  CHECK(wc == Approx(10.0).epsilon(1e-9));
  CHECK(r.ku == Approx(magnitude(ws)).epsilon(1e-4));
  CHECK(r.tu == Approx(2 * kPi / ws).epsilon(1e-4));
  CHECK(r.ku == Approx(magnitude(wc)).epsilon(0.03));
  // Lee (2008) Table 2, "Ziegler-Nichols Freq": K = 15.0, T_I = 0.31, T_D = 0.08 (rounded, from the
  // continuous plant) — the classic ZN row.
  const PidGains g = PidGainsFromRule("zn_classic", r.ku, r.tu);
  CHECK(g.k == Approx(15.0).epsilon(0.015));
  CHECK(g.ti == Approx(0.31).epsilon(0.03));
  CHECK(g.td == Approx(0.08).epsilon(0.015));
}

TEST_CASE("gain search: 1/(s+1)^2 has no finite ultimate gain", "[tune]") {
  const Scenario s = Lti("poles = [-1.0, -1.0]\ngain = 1.0");
  UltimateGainOptions o;
  o.k_max = 500;
  CHECK_THROWS_WITH(FindUltimateGain(s, o), Contains("no finite ultimate gain up to tune.k_max = 500") &&
                                                Contains("tune.k_max"));
}

TEST_CASE("gain search: bad design inputs end with a message naming the quantity", "[tune]") {
  const Scenario s = Lti("poles = [-1.0, -1.0, -1.0]\ngain = 1.0");
  SECTION("unstable at k_min") {
    UltimateGainOptions o;
    o.k_min = 20;
    CHECK_THROWS_WITH(FindUltimateGain(s, o), Contains("tune.k_min = 20"));
  }
  SECTION("a double integrator oscillates at every gain") {
    // 1/s^2 with the sample-and-hold lag: every P gain grows, slowly.
    CHECK_THROWS_WITH(FindUltimateGain(Lti("poles = [0.0, 0.0]\ngain = 1.0", 50), {}),
                      Contains("tune.k_min = 0.1") && Contains("two integrators"));
  }
  SECTION("too few experiments") {
    UltimateGainOptions o;
    o.max_experiments = 8;
    CHECK_THROWS_WITH(FindUltimateGain(s, o), Contains("tune.max_experiments = 8"));
  }
  SECTION("no oscillation within max_duration") {
    UltimateGainOptions o;
    o.duration = 1;
    o.max_duration = 2;
    CHECK_THROWS_WITH(FindUltimateGain(s, o), Contains("tune.max_duration = 2"));
  }
  SECTION("invalid options") {
    UltimateGainOptions o;
    o.k_min = -1;
    CHECK_THROWS_WITH(FindUltimateGain(s, o), Contains("tune.k_min = -1"));
    o = {};
    o.k_max = 0.05;
    CHECK_THROWS_WITH(ValidateUltimateGainOptions(o), Contains("tune.k_max = 0.05"));
    o = {};
    o.method = "bisect";
    CHECK_THROWS_WITH(ValidateUltimateGainOptions(o), Contains("tune.method = 'bisect'"));
    o = {};
    o.measurement = "y/plant/nothing";
    CHECK_THROWS_AS(FindUltimateGain(s, o), ConfigError);
  }
  SECTION("a plant with a negative gain diverges without oscillating") {
    const Scenario neg = Lti("poles = [-1.0, -1.0, -1.0]\ngain = -1.0");
    CHECK_THROWS_WITH(FindUltimateGain(neg, UltimateGainOptions{}),
                      Contains("diverges without oscillating"));
  }
}

TEST_CASE("tune options from key=value assignments", "[tune]") {
  const UltimateGainOptions o = ParseTuneOptions<UltimateGainOptions>(
      {"k_max=250", "tune.rel_tol=1e-4", "periods=12", "method=relay",
       "reference=\"r/plant/output\""});
  CHECK(o.k_max == 250);
  CHECK(o.rel_tol == 1e-4);
  CHECK(o.periods == 12);
  CHECK(o.method == "relay");
  CHECK(o.reference == "r/plant/output");
  CHECK(o.k_min == UltimateGainOptions{}.k_min);  // not given: the default
  const auto parse = [](const std::string& a) {
    return ParseTuneOptions<UltimateGainOptions>({a});
  };
  CHECK_THROWS_WITH(parse("k_maxx=3"), Contains("tune.k_maxx") && Contains("k_max"));
  CHECK_THROWS_WITH(parse("k_max=abc"), Contains("expects a number"));
  CHECK_THROWS_WITH(parse("periods=2.5"), Contains("expects an integer"));
  CHECK_THROWS_AS(parse("k_max"), ConfigError);
  // The bounds and allowed values of the Serialize, at read time.
  CHECK_THROWS_WITH(parse("k_min=-1"), Contains("tune.k_min = -1") && Contains("> 0"));
  CHECK_THROWS_WITH(parse("rel_tol=0.7"), Contains("tune.rel_tol = 0.7") && Contains("(0, 0.5]"));
  CHECK_THROWS_WITH(parse("method=bisect"),
                    Contains("tune.method = 'bisect'") && Contains("gain_search or relay"));
  // Cross-field checks of Validate.
  CHECK_THROWS_WITH(parse("k_max=0.05"), Contains("tune.k_max = 0.05") && Contains("tune.k_min"));
}

TEST_CASE("relay experiment on 1/(s+1)^3 (describing function, approximate)", "[tune]") {
  const Scenario s = Lti("poles = [-1.0, -1.0, -1.0]\ngain = 1.0");
  UltimateGainOptions o;
  o.method = "relay";
  const UltimateGainResult ideal = FindUltimateGain(s, o);
  INFO("ideal relay: K_u = " << ideal.ku << ", T_u = " << ideal.tu);
  CHECK(ideal.method == "relay");
  CHECK(ideal.experiments == 1);
  CHECK(ideal.log[0].classification == "limit_cycle");
  // Describing-function error of the ideal relay on this plant: measured +1.4 % on K_u,
  // -0.3 % on T_u.
  CHECK(ideal.ku == Approx(8.0).epsilon(0.05));
  CHECK(ideal.tu == Approx(2 * kPi / std::sqrt(3.0)).epsilon(0.02));
  // With hysteresis the cycle sits where G(jw) = -(pi/4d)(sqrt(a^2 - eps^2) + j eps): phase
  // -180 + asin(eps/a) degrees, below the phase crossover, so T_u comes out long and eq. (3)
  // of ch. 6 (= -1/Re G there) underestimates K_u (measured -11 % at eps/a = 0.06).
  o.relay_hysteresis = 0.01;
  const UltimateGainResult hyst = FindUltimateGain(s, o);
  const double a = hyst.log[0].amplitude, wo = 2 * kPi / hyst.tu;
  INFO("hysteresis 0.01: K_u = " << hyst.ku << ", T_u = " << hyst.tu << ", a = " << a);
  CHECK(hyst.tu > 1.03 * ideal.tu);
  CHECK(hyst.ku < 0.95 * ideal.ku);
  CHECK_THAT(hyst.note, Contains("hysteresis"));
  const double phase = -3 * std::atan(wo), magnitude = std::pow(1 + wo * wo, -1.5);
  CHECK(phase == Approx(-kPi + std::asin(0.01 / a)).epsilon(0.01));
  CHECK(magnitude == Approx(kPi * a / 4).epsilon(0.03));
  // A plant without a finite ultimate gain chatters at the sampling rate.
  UltimateGainOptions first;
  first.method = "relay";
  CHECK_THROWS_WITH(FindUltimateGain(Lti("poles = [-1.0]\ngain = 1.0"), first),
                    Contains("sampling rate"));
  o.relay_hysteresis = 10;
  CHECK_THROWS_AS(FindUltimateGain(s, o), ConfigError);
}

TEST_CASE("rule tables give the published numbers", "[tune]") {
  const double ku = 8, tu = 2 * kPi / std::sqrt(3.0);
  struct Row {
    const char* rule;
    double k, ti, td;
  };
  const Row rows[] = {
      {"zn", ku / 1.7, tu / 2, tu / 8},          // Yakub et al. (2012) Table 2
      {"zn_pi", ku / 2.2, tu / 1.2, 0},          // Luyben & Luyben ZN table
      {"zn_p", ku / 2, 0, 0},                    //
      {"tl", ku / 2.2, 2.2 * tu, tu / 6.3},      // Yakub et al. (2012) Table 2
      {"tl_pi", ku / 3.2, 2.2 * tu, 0},          // Tyreus & Luyben 1992
      {"zn_classic", 0.6 * ku, tu / 2, tu / 8},  // Ziegler & Nichols 1942
      {"zn_classic_pi", 0.45 * ku, tu / 1.2, 0},
      {"zn_classic_p", 0.5 * ku, 0, 0},
      {"tl_classic", ku / 2.2, 2.2 * tu, tu / 6.3},
      {"tl_classic_pi", ku / 3.2, 2.2 * tu, 0},
  };
  CHECK(PidRules().size() == std::size(rows));
  for (const Row& row : rows) {
    INFO(row.rule);
    const PidGains g = PidGainsFromRule(row.rule, ku, tu);
    CHECK(g.k == Approx(row.k).epsilon(1e-12));
    CHECK(g.ti == Approx(row.ti).epsilon(1e-12));
    CHECK(g.td == Approx(row.td).epsilon(1e-12));
    CHECK(g.b == 1);
    CHECK(g.c == 0);
    CHECK_FALSE(FindPidRule(row.rule).source.empty());
  }
  // The numbers as printed: ch. 8 ZN K = K_u/1.7 = 4.70588 for K_u = 8.
  CHECK(PidGainsFromRule("zn", 8, 4).k == Approx(4.705882352941).epsilon(1e-12));
  CHECK(PidGainsFromRule("tl", 8, 4).td == Approx(0.634920634921).epsilon(1e-12));
  CHECK_THROWS_WITH(PidGainsFromRule("cohen_coon", 8, 4), Contains("zn_classic"));
  CHECK_THROWS_WITH(PidGainsFromRule("zn", 0, 4), Contains("K_u = 0"));
}

TEST_CASE("the tuned controller reads back and the tuned PID is stable on 1/(s+1)^3", "[tune]") {
  const Scenario s = Lti("poles = [-1.0, -1.0, -1.0]\ngain = 1.0", 60);
  const UltimateGainResult r = FindUltimateGain(s, UltimateGainOptions{});
  for (const char* rule : {"zn", "tl", "zn_classic", "tl_classic_pi"}) {
    INFO(rule);
    const PidRule& pr = FindPidRule(rule);
    const PidGains g = PidGainsFromRule(pr, r.ku, r.tu);
    // The params struct: the rule's gains to kTunedDigits, one loop (the model has one
    // command, so no explicit loop).
    const PidParams p = TunedPidParams(r, g);
    CHECK(p.k == std::vector<double>{RoundTuned(g.k)});
    CHECK(p.ti == std::vector<double>{RoundTuned(g.ti)});
    CHECK(p.k[0] == Approx(g.k).epsilon(1e-11));
    CHECK(p.loops.empty());
    const TunedController tuned = MakeTunedController("pid", p, s, {"K_u and rule " + pr.name});
    const std::string block = ControllerFileText(tuned);
    CHECK_THAT(block, Contains("# K_u and rule ") && Contains("[controller]") &&
                          Contains("type = \"pid\"") && Contains("[controller.params]"));
    // The file pasted as the [controller] of a scenario gives exactly these parameters.
    const std::string text =
        "name = \"tuned\"\nduration = 60.0\n[physics]\nengine = \"reference\"\nstep = 0.001\n"
        "[model]\ntype = \"lti\"\n[model.params]\npoles = [-1.0, -1.0, -1.0]\n"
        "[references.\"r/plant/output\"]\ntype = \"step\"\ninitial = 0.0\nfinal = 1.0\n" +
        block;
    const Scenario pasted = ParseScenario(text, "tuned.toml");
    CHECK(pasted.controller.type == "pid");
    CHECK(pasted.controller.period == 0.001);
    CHECK(pasted.controller.params == tuned.controller.params);
    // WithController installs the same controller without text.
    const Scenario installed = WithController(s, tuned.controller);
    CHECK(installed.controller.params == pasted.controller.params);
    CHECK(WithController(s, "pid", p).controller.params == pasted.controller.params);
    // Closed around the plant: stable, the error decays, the integral removes the offset.
    const RunResult run = RunScenario(pasted, "");
    REQUIRE_FALSE(run.diverged);
    const Recording& rec = run.recording;
    const int ir = rec.Find("r/plant/output"), iy = rec.Find("x/plant/output");
    REQUIRE(ir >= 0);
    REQUIRE(iy >= 0);
    std::vector<double> t, e;
    for (size_t i = 0; i < rec.rows(); ++i) {
      t.push_back(rec.time[i]);
      e.push_back(rec.columns[ir][i] - rec.columns[iy][i]);
    }
    CHECK(std::abs(e.back()) < 1e-3);
    const OscillationAnalysis a = AnalyseOscillation(t, e, 1e-9, 0);
    if (std::isfinite(a.decay_ratio)) CHECK(a.decay_ratio < 0.9);
  }
}

TEST_CASE("WithController: typed parameters, re-validated through the registry", "[tune]") {
  const Scenario s = Lti("poles = [-1.0, -1.0, -1.0]\ngain = 1.0");
  PidParams p;
  p.k = {2.5};
  p.ti = {0.5};
  const Scenario with = WithController(s, "pid", p, "my tuner");
  CHECK(with.controller.type == "pid");
  CHECK(with.controller.period == s.controller.period);
  CHECK(with.controller.params["k"].as_array()->get(0)->value<double>().value() == 2.5);
  // The full effective table: every default written out, as the registry expands it.
  CHECK(with.controller.params == FindController("pid").expand(&with.controller.params,
                                                                "controller.params", "t"));
  CHECK(with.controller.params.contains("anti_windup"));
  // Messages name the origin; a struct of another controller, an unknown type and an invalid
  // value are ConfigErrors.
  CHECK_THROWS_WITH(WithController(s, "tdc", p, "my tuner"),
                    Contains("my tuner") && Contains("controller.params"));
  CHECK_THROWS_WITH(WithController(s, "lqr", p, "my tuner"),
                    Contains("my tuner") && Contains("unknown controller type 'lqr'"));
  p.n = {-1.0};
  CHECK_THROWS_WITH(WithController(s, "pid", p, "my tuner"), Contains("controller.params.n"));
  // Period and latency: 0 is the physics step, a fraction of it is refused.
  ControllerSection c = with.controller;
  c.period = 0;
  CHECK(WithController(s, c).controller.period == s.physics.step);
  c.period = 1.5e-3;
  CHECK_THROWS_WITH(WithController(s, c, "x.toml"),
                    Contains("x.toml") && Contains("not a whole multiple"));
}

TEST_CASE("RunTunePid writes controller.toml, tune.json and a verification run", "[tune]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(LB_BINARY_DIR) / "tests_tmp" / "tune";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "third_order.toml";
  {
    std::ofstream f(file);
    f << LtiScenario("poles = [-1.0, -1.0, -1.0]", 30);
  }
  const UltimateGainOptions o = ParseTuneOptions<UltimateGainOptions>({"rel_tol=1e-3"});
  const int code =
      RunTunePid(file.string(), {"model.params.gain=2.0"}, "tl", o, (dir / "out").string());
  CHECK(code == 0);
  const fs::path out = dir / "out" / "tune_lti" / "tune_pid";
  REQUIRE(fs::exists(out / "controller.toml"));
  REQUIRE(fs::exists(out / "tune.json"));
  CHECK(fs::exists(out / "verify" / "summary.json"));
  std::ifstream jf(out / "tune.json");
  const nlohmann::json j = nlohmann::json::parse(jf);
  // Gain 2 halves K_u.
  CHECK(j["ku"].get<double>() == Approx(4.0).epsilon(0.01));
  CHECK(j["tu"].get<double>() == Approx(2 * kPi / std::sqrt(3.0)).epsilon(0.01));
  CHECK(j["rule"]["name"] == "tl");
  CHECK(j["gains"]["k"].get<double>() == Approx(j["ku"].get<double>() / 2.2).epsilon(1e-9));
  CHECK(j["experiments"].size() >= 5);
  CHECK(j["verify"]["diverged"] == false);
  // controller.toml holds the verified controller: the verification run's effective scenario
  // has exactly its [controller], and its gains are tune.json's to kTunedDigits.
  const toml::table written_file = toml::parse_file((out / "controller.toml").string());
  std::map<std::string, std::string> locations;
  const ControllerSection written = ReadControllerSection(written_file["controller"].as_table(), {},
                                                          "controller.toml", &locations);
  const Scenario verified = LoadScenario((out / "verify" / "scenario.toml").string());
  CHECK(verified.controller.type == "pid");
  CHECK(written.params == verified.controller.params);
  CHECK(written.period == verified.controller.period);
  CHECK(written.params["k"].as_array()->get(0)->value<double>().value() ==
        RoundTuned(j["gains"]["k"].get<double>()));
  // Configuration errors propagate as ConfigError (exit 2 in the CLI).
  CHECK_THROWS_AS(RunTunePid(file.string(), {}, "nope", o, (dir / "out").string()), ConfigError);
  UltimateGainOptions stable = o;
  stable.k_max = 100;
  // No ultimate gain below k_max is a result of the experiments, not a typo: exit 1, the
  // folder replaced by one whose tune.json says why, without a controller.toml.
  CHECK(RunTunePid(file.string(), {"model.params.poles=[-1.0, -1.0]"}, "zn", stable,
                   (dir / "out").string()) == 1);
  std::ifstream failed_in(out / "tune.json");
  const nlohmann::json failed = nlohmann::json::parse(failed_in);
  CHECK(failed["passed"] == false);
  CHECK_THAT(failed["error"].get<std::string>(), Contains("k_max = 100"));
  CHECK_FALSE(fs::exists(out / "controller.toml"));
  CHECK_FALSE(fs::exists(out / "verify"));
  fs::remove_all(dir);
}

TEST_CASE("RunTunePid with tune.loops tunes every loop named into one pid", "[tune]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(LB_BINARY_DIR) / "tests_tmp" / "tune_loops";
  fs::remove_all(dir);
  // The SCARA of Lee (2008) with viscous joint friction (bench/studies/scara_controllers.toml):
  // one gain search per joint, the other joint's command 0.
  const std::string scara = std::string(LB_SOURCE_DIR) + "/bench/scenarios/scara_tdc_step.toml";
  const std::vector<std::string> friction = {"model.params.viscous1=10.0",
                                             "model.params.viscous2=2.0"};
  const UltimateGainOptions o = ParseTuneOptions<UltimateGainOptions>(
      {"loops=joint2,joint1", "k_min=10", "k_max=1e5", "step=0.05", "peak_threshold=1e-4"});
  // The verification run fails the scenario's own overshoot checks (a Z-N PID on the coupled
  // arm): exit 1, but the design is written.
  CHECK(RunTunePid(scara, friction, "zn", o, (dir / "out").string()) == 1);
  const fs::path out = dir / "out" / "scara_tdc_step" / "tune_pid";
  REQUIRE(fs::exists(out / "controller.toml"));
  std::ifstream jf(out / "tune.json");
  const nlohmann::json j = nlohmann::json::parse(jf);
  CHECK_FALSE(j.contains("ku"));  // one object per loop instead
  REQUIRE(j["loops"].size() == 2);
  // In the order named.
  CHECK(j["loops"][0]["loop"]["reference"] == "r/joint2/angle");
  CHECK(j["loops"][1]["loop"]["reference"] == "r/joint1/angle");
  const toml::table file = toml::parse_file((out / "controller.toml").string());
  const toml::array* loops = file["controller"]["params"]["loops"].as_array();
  REQUIRE(loops != nullptr);
  REQUIRE(loops->size() == 2);
  for (size_t i = 0; i < 2; ++i) {
    const nlohmann::json& l = j["loops"][i];
    INFO(l["loop"]["reference"]);
    CHECK(l["ku"].get<double>() > 10);
    CHECK(l["experiments"].size() >= 5);
    CHECK((*loops)[i].as_table()->get("command")->value<std::string>() ==
          l["loop"]["command"].get<std::string>());
    CHECK(file["controller"]["params"]["k"][i].value<double>().value() ==
          RoundTuned(l["gains"]["k"].get<double>()));
  }
  // A loop the model does not have, a repeated one, or loops with a single-loop channel: a
  // configuration error before anything runs or is written.
  fs::remove_all(dir);
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"loops=joint1,joint3"},
                                              {"loops=joint1,joint1"},
                                              {"loops=joint1,"},
                                              {"loops=joint1", "reference=r/joint1/angle"}}) {
    INFO(bad.front());
    UltimateGainOptions b;
    try {
      b = ParseTuneOptions<UltimateGainOptions>(bad);
    } catch (const ConfigError& e) {
      CHECK_THAT(std::string(e.what()), Contains("tune.loops"));
      continue;
    }
    CHECK_THROWS_WITH(RunTunePid(scara, friction, "zn", b, (dir / "out").string()),
                      Contains("tune.loops"));
    CHECK_FALSE(fs::exists(dir / "out"));
  }
}

}  // namespace
}  // namespace lb
