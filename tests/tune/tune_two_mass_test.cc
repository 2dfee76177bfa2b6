// The tuners on the two-mass stage (Yakub et al. 2012): `tune pid` against a discrete-time linear
// analysis of the frictionless stage, the saturated limit cycle of the nominal stage, and
// `tune nctf` end to end (experiment -> design -> the controller shipped in
// bench/scenarios/two_mass_nctf_step.toml), with its bad-input messages.

#include <catch2/catch.hpp>
#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "bench/core/error.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "bench/tune/tune_nctf.h"
#include "bench/tune/tune_options.h"
#include "bench/tune/tune_pid.h"

namespace lb {
namespace {

using Catch::Matchers::Contains;
namespace fs = std::filesystem;

const std::string kScenarios = std::string(LB_SOURCE_DIR) + "/bench/scenarios";
constexpr double kCount = 2 * std::numbers::pi / 10000;  // one load-encoder count (rad)

/// Table 1 of the chapter as in models/two_mass (defaults), without friction elements.
struct Stage {
  double jm = 17.16e-6, jl = 24.17e-6, ks = 0.039, bs = 2.5e-5, bm = 8.35e-6, bl = 8.35e-6;
  double r = 5.5, l = 0.85e-3, kt = 0.041, kb = 0.041;
};

/// The frictionless stage, voltage -> load angle, x = (θm, θl, ωm, ωl, i), sampled with a
/// zero-order hold at T; P-only loop u_k = K (r - θl_k) applied at the sample (no latency).
/// Returns the spectral radius of the closed-loop transition matrix at gain K and the angle
/// of its dominant eigenvalue.
std::pair<double, double> ClosedLoop(const Stage& p, double T, double k) {
  Eigen::Matrix<double, 5, 5> a = Eigen::Matrix<double, 5, 5>::Zero();
  a(0, 2) = 1;
  a(1, 3) = 1;
  a(2, 0) = -p.ks / p.jm;
  a(2, 1) = p.ks / p.jm;
  a(2, 2) = -(p.bm + p.bs) / p.jm;
  a(2, 3) = p.bs / p.jm;
  a(2, 4) = p.kt / p.jm;
  a(3, 0) = p.ks / p.jl;
  a(3, 1) = -p.ks / p.jl;
  a(3, 2) = p.bs / p.jl;
  a(3, 3) = -(p.bl + p.bs) / p.jl;
  a(4, 2) = -p.kb / p.l;
  a(4, 4) = -p.r / p.l;
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Zero();
  m.topLeftCorner<5, 5>() = a * T;
  m(4, 5) = T / p.l;  // B: the voltage drives the current
  const Eigen::Matrix<double, 6, 6> e = m.exp();
  const Eigen::Matrix<double, 5, 5> ad = e.topLeftCorner<5, 5>();
  const Eigen::Matrix<double, 5, 1> bd = e.topRightCorner<5, 1>();
  Eigen::Matrix<double, 1, 5> c = Eigen::Matrix<double, 1, 5>::Zero();
  c(1) = 1;
  const Eigen::Matrix<double, 5, 5> cl = ad - k * bd * c;
  const Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(cl);
  double radius = 0, angle = 0;
  for (int i = 0; i < 5; ++i) {
    const std::complex<double> lambda = es.eigenvalues()[i];
    if (std::abs(lambda) > radius) {
      radius = std::abs(lambda);
      angle = std::abs(std::arg(lambda));
    }
  }
  return {radius, angle};
}

TEST_CASE("tune pid: the frictionless two-mass stage has the K_u, T_u of its sampled linear loop",
          "[tune][two_mass]") {
  // The discrete-time analysis: K where the spectral radius crosses 1, T_u = 2 pi T / angle.
  const Stage p;
  const double T = 1e-3;
  double lo = 0.1, hi = 100;
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (ClosedLoop(p, T, mid).first < 1 ? lo : hi) = mid;
  }
  const double ku = std::sqrt(lo * hi);
  const double tu = 2 * std::numbers::pi * T / ClosedLoop(p, T, ku).second;
  INFO("analysis: K_u = " << ku << " V/rad, T_u = " << tu << " s");
  REQUIRE(ku > 4.5);
  REQUIRE(ku < 5.5);

  // The simulated stage without LuGre friction and with an exact angle: a linear plant.
  const Scenario s = LoadScenario(kScenarios + "/two_mass_nctf_step.toml",
                                  {"model.params.friction=none",
                                   "model.params.load_encoder_counts=0"});
  UltimateGainOptions o;
  const UltimateGainResult r = FindUltimateGain(s, o);
  CHECK(r.measurement == "y/load/angle");
  CHECK(r.command == "u/motor/voltage");
  CHECK(r.ku == Approx(ku).epsilon(0.01));
  CHECK(r.tu == Approx(tu).epsilon(0.01));
}

TEST_CASE("tune pid: on the nominal stage the oscillation above K_u is held by the drive limit",
          "[tune][two_mass]") {
  // With LuGre friction a 1 degree step does not oscillate at small gains; above K_u the loop
  // grows into a limit cycle at the +-12 V limit whose decay ratio is 1 at every gain. Those
  // experiments must count as growing (classification "saturated"), so K_u is the smallest
  // gain that saturates, not wherever the ratio happens to cross 1.
  const Scenario s = LoadScenario(kScenarios + "/two_mass_nctf_step.toml");
  const UltimateGainResult r = FindUltimateGain(s, UltimateGainOptions{});
  int saturated = 0;
  double smallest_saturated = 1e9, largest_quiet = 0;
  for (const UltimateGainExperiment& x : r.log) {
    if (x.classification == "saturated") {
      ++saturated;
      smallest_saturated = std::min(smallest_saturated, x.k);
      CHECK(x.decay_ratio == Approx(1).margin(0.01));
    } else {
      largest_quiet = std::max(largest_quiet, x.k);
    }
  }
  CHECK(saturated >= 3);
  CHECK(largest_quiet < smallest_saturated);
  CHECK(r.ku >= largest_quiet);
  CHECK(r.ku <= smallest_saturated);
  // Friction raises the small-signal K_u well above the linear 5.1 V/rad (Yakub et al. 2012,
  // Sec. 3.3: "Coulomb friction is known to increase the stability"); the period stays near 6 Hz.
  CHECK(r.ku > 10);
  CHECK(r.tu == Approx(0.165).epsilon(0.05));
}

TEST_CASE("tune nctf: the design from the stepwise-input experiment is the shipped controller",
          "[tune][nctf][two_mass]") {
  const fs::path out = fs::path(LB_BINARY_DIR) / "tests_tmp" / "tune_nctf";
  fs::remove_all(out);
  const int code = RunTuneNctf(kScenarios + "/two_mass_step_input.toml", {}, NctfTuneOptions{},
                               out.string());
  CHECK(code == 0);
  const fs::path dir = out / "two_mass_step_input" / "tune_nctf";
  for (const char* f : {"controller.toml", "nct.csv", "tune.json", "experiment/signals.csv",
                        "verify/step_1/signals.csv", "verify/step_2/signals.csv",
                        "verify/step_3/signals.csv"}) {
    INFO(f);
    CHECK(fs::exists(dir / f));
  }
  std::ifstream in(dir / "tune.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  // The identified resonance near the formula 9.92 Hz (the FFT peak of the load rate sits low:
  // controllers/nctf/README.md), the window one period at 1 ms.
  const double f_formula =
      std::sqrt(0.039 * (1 / 17.16e-6 + 1 / 24.17e-6)) / (2 * std::numbers::pi);
  CHECK(j["resonance_hz"].get<double>() == Approx(f_formula).epsilon(0.05));
  CHECK(j["average_window"].get<int>() == Approx(1000 / f_formula).margin(6));
  // h: the steady speed under u_r = 3 V, about (u_r - R Fc/K_t)/K_b minus viscous losses.
  CHECK(j["u_r"].get<double>() == Approx(3.0));
  const double h = j["nct"]["h"].get<double>();
  CHECK(h > 50);
  CHECK(h < 3.0 / 0.041);
  CHECK(j["nct"]["k"].get<double>() == Approx(h / 3.0));
  CHECK(j["nct"]["alpha2"].get<double>() > 0);
  CHECK(j["nct"]["m"].get<double>() == Approx(-j["nct"]["alpha2"].get<double>()));
  // Eq. (26) holds for the notch written.
  const double pole_hz = j["notch"]["pole_hz"].get<double>();
  CHECK(2 * 0.9 * 2 * std::numbers::pi * pole_hz >= j["nct"]["alpha2"].get<double>());
  CHECK(j["notch"]["zero_hz"].get<double>() == Approx(j["resonance_hz"].get<double>()));
  // Eqs. (20)-(21) at the chosen (zeta, omega_n), zeta = 0.4 zeta_prac.
  const double wn = j["design"]["wn"].get<double>(), zeta = j["design"]["zeta"].get<double>();
  const double a2k = j["nct"]["alpha2"].get<double>() * j["nct"]["k"].get<double>();
  CHECK(zeta == Approx(0.4 * j["design"]["zeta_prac"].get<double>()));
  CHECK(j["design"]["kp"].get<double>() == Approx(2 * zeta * wn / a2k));
  CHECK(j["design"]["ki"].get<double>() == Approx(wn * wn / a2k));
  // Every verification step is stable and ends within 1.5 counts of the target.
  REQUIRE(j["verify"].size() == 3);
  for (const auto& v : j["verify"]) {
    CHECK(v["stable"].get<bool>());
    CHECK(v["final_error"].get<double>() <= 1.5 * kCount);
  }
  // The shipped closed-loop scenario holds exactly this controller: its effective [controller]
  // (type, period, latency, every parameter) equals controller.toml's, number for number.
  const toml::table file = toml::parse_file((dir / "controller.toml").string());
  std::map<std::string, std::string> locations;
  const ControllerSection written = ReadControllerSection(file["controller"].as_table(), {},
                                                          "controller.toml", &locations);
  const Scenario shipped = LoadScenario(kScenarios + "/two_mass_nctf_step.toml");
  CHECK(written.type == "nctf");
  CHECK(shipped.controller.type == written.type);
  CHECK(shipped.controller.period == written.period);
  CHECK(shipped.controller.delay_steps == written.delay_steps);
  CHECK(shipped.controller.params == written.params);
  // ... and the design's gains to kTunedDigits.
  CHECK(written.params["kp"].as_array()->get(0)->value<double>().value() ==
        RoundTuned(j["design"]["kp"].get<double>()));
  // The verification runs ran that controller.
  const Scenario verified = LoadScenario((dir / "verify" / "step_2" / "scenario.toml").string());
  CHECK(verified.controller.params == written.params);
}

TEST_CASE("tune nctf: bad design inputs end with a message naming the quantity and its value",
          "[tune][nctf][two_mass]") {
  const std::string exp = kScenarios + "/two_mass_step_input.toml";
  NctfTuneOptions fast;
  fast.wn = 28.0;
  fast.probe_steps = {0.0174533};
  SECTION("notch poles violating eq. (26)") {
    NctfTuneOptions o = fast;
    o.notch_pole_hz = 1.0;  // 2 * 0.9 * 2 pi * 1 = 11.3 < alpha2
    CHECK_THROWS_WITH(TuneNctf(LoadScenario(exp), o),
                      Contains("two_mass_step_input.toml") && Contains("notch_pole") &&
                          Contains("alpha2"));
  }
  SECTION("an experiment that never comes to rest") {
    CHECK_THROWS_WITH(TuneNctf(LoadScenario(exp, {"duration=0.5"}), fast),
                      Contains("NCT:") && Contains("t = 0.5"));
  }
  SECTION("no stepwise input") {
    CHECK_THROWS_WITH(
        TuneNctf(LoadScenario(exp, {"references.\"r/motor/voltage\".amplitude=0",
                                    "references.\"r/motor/voltage\".offset=0"}),
                 fast),
        Contains("u_r = 0") && Contains("u/motor/voltage"));
  }
  SECTION("no stable design at the given omega_n") {
    NctfTuneOptions o = fast;
    o.wn = 400;
    NctfTuneResult partial;
    CHECK_THROWS_WITH(TuneNctf(LoadScenario(exp), o, nullptr, &partial),
                      Contains("tune.wn = 400"));
    // What the search found is kept for the report.
    REQUIRE(partial.candidates.size() == 1);
    CHECK_FALSE(partial.candidates[0].ok);
    CHECK_THAT(partial.candidates[0].message, Contains("no stable zeta"));
    CHECK(partial.design.nct.h > 0);
  }
  SECTION("options") {
    const auto parse = [](const std::string& a) { return ParseTuneOptions<NctfTuneOptions>({a}); };
    CHECK_THROWS_WITH(parse("omega=3"), Contains("tune.omega") && Contains("wn_min"));
    CHECK_THROWS_WITH(parse("probe_steps=0.01,x"), Contains("tune.probe_steps"));
    CHECK_THROWS_WITH(parse("probe_steps=0.01,0"), Contains("tune.probe_steps = 0"));
    CHECK_THROWS_WITH(parse("probe=guess"), Contains("tune.probe") && Contains("linear"));
    NctfTuneOptions o = parse("probe_steps=[0.01,0.02]");
    CHECK(o.probe_steps == std::vector<double>{0.01, 0.02});
    o.margin = 1.5;
    CHECK_THROWS_WITH(ValidateNctfTuneOptions(o), Contains("tune.margin = 1.5"));
    o = NctfTuneOptions{};
    o.probe = "guess";
    CHECK_THROWS_WITH(ValidateNctfTuneOptions(o), Contains("tune.probe") && Contains("linear"));
  }
}

}  // namespace
}  // namespace lb
