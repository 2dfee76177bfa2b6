#include "models/lti/lti.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <algorithm>
#include <toml++/toml.h>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace lb {
namespace {

using Input = std::function<double(int)>;

/// Samples y_0..y_steps: Measure at t_k, then Step(u_k, w_k) (the runner's order).
std::vector<double> Simulate(LtiModel* m, const Input& u, int steps, const Input& w_in = nullptr,
                             const Input& w_out = nullptr) {
  Eigen::VectorXd uu(1), w = Eigen::VectorXd::Zero(2), y(1);
  std::vector<double> out;
  for (int k = 0; k <= steps; ++k) {
    m->Measure(y);
    out.push_back(y(0));
    uu(0) = u(k);
    w(0) = w_in ? w_in(k) : 0.0;
    w(1) = w_out ? w_out(k) : 0.0;
    m->Step(uu, w, Eigen::VectorXd::Zero(w.size()));
  }
  return out;
}

double UnitStep(int) { return 1.0; }

LtiParams Tf(std::vector<double> num, std::vector<double> den, double delay = 0) {
  LtiParams p;
  p.num = std::move(num);
  p.den = std::move(den);
  p.delay = delay;
  return p;
}

toml::table Parse(const std::string& text) {
  return toml::parse(std::string_view(text), std::string_view("test.toml"));
}

LtiParams FromToml(const std::string& text) {
  const toml::table t = Parse(text);
  const toml::table expanded = ExpandParams<LtiParams>(&t, "model.params", "test.toml");
  return ParamsFromTable<LtiParams>(expanded);
}

std::string ExpandError(const std::string& text) {
  const toml::table t = Parse(text);
  try {
    ExpandParams<LtiParams>(&t, "model.params", "test.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

/// Step response of prod 1/(1 + tau_i s), distinct tau: 1 - sum_i r_i e^{-t/tau_i},
/// r_i = tau_i^{n-1} / prod_{j != i} (tau_i - tau_j).
double LagChainStep(const std::vector<double>& tau, double t) {
  const size_t n = tau.size();
  double y = 1.0;
  for (size_t i = 0; i < n; ++i) {
    double r = std::pow(tau[i], static_cast<double>(n - 1));
    for (size_t j = 0; j < n; ++j) {
      if (j != i) r /= tau[i] - tau[j];
    }
    y -= r * std::exp(-t / tau[i]);
  }
  return y;
}

TEST_CASE("first-order lag: ZOH step response is exact at the samples", "[lti]") {
  for (double h : {0.01, 0.002}) {
    const double tau = 0.3;
    LtiModel m(Tf({1}, {tau, 1}), h, 0);
    REQUIRE(m.order() == 1);
    const std::vector<double> y = Simulate(&m, UnitStep, 1000);
    double worst = 0;
    for (size_t k = 0; k < y.size(); ++k) {
      const double t = static_cast<double>(k) * h;
      worst = std::max(worst, std::abs(y[k] - (1.0 - std::exp(-t / tau))));
    }
    CHECK(worst <= 1e-12);
  }
}

TEST_CASE("second-order underdamped: matches the closed-form step response", "[lti]") {
  const double wn = 4.0, zeta = 0.3, h = 0.005;
  LtiModel m(Tf({wn * wn}, {1, 2 * zeta * wn, wn * wn}), h, 0);
  const std::vector<double> y = Simulate(&m, UnitStep, 1000);
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  double worst = 0;
  for (size_t k = 0; k < y.size(); ++k) {
    const double t = static_cast<double>(k) * h;
    const double ref =
        1.0 - std::exp(-zeta * wn * t) *
                  (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
    worst = std::max(worst, std::abs(y[k] - ref));
  }
  CHECK(worst <= 1e-12);
}

TEST_CASE("default: the Lee (2008) Sec. 5 plant, DC gain 1, analytic step response", "[lti]") {
  const LtiParams p;
  const TransferFunction tf = EffectiveTransferFunction(p);
  CHECK(tf.num.back() / tf.den.back() == Approx(1.0).epsilon(1e-15));
  const double h = 0.002;
  LtiModel m(p, h, 0);
  REQUIRE(m.order() == 4);
  CHECK(m.delay_steps() == 0);
  CHECK(m.EngineDescription().find("h = 0.002 s, order 4, delay 0 steps") != std::string::npos);

  // DC gain of the realisation: -C A^-1 B + D.
  const StateSpace& ss = m.continuous();
  const double dc = -(ss.c * ss.a.partialPivLu().solve(ss.b))(0) + ss.d;
  CHECK(std::abs(dc - 1.0) <= 1e-12);

  const int steps = 15000;  // 30 s
  const std::vector<double> y = Simulate(&m, UnitStep, steps);
  const std::vector<double> tau{1.0, 0.2, 0.05, 0.01};
  double worst = 0;
  for (int k = 0; k <= steps; ++k) {
    worst = std::max(worst, std::abs(y[k] - LagChainStep(tau, k * h)));
  }
  CHECK(worst <= 1e-11);
  CHECK(std::abs(y.back() - 1.0) <= 1e-11);
}

TEST_CASE("whole-step delay shifts the response by exactly d samples", "[lti]") {
  const double h = 0.002;
  LtiModel plain(LtiParams{}, h, 0);
  LtiModel delayed(Tf(LtiParams{}.num, LtiParams{}.den, 3 * h), h, 0);
  REQUIRE(delayed.delay_steps() == 3);
  REQUIRE(delayed.delay_fraction() == 0);
  CHECK(delayed.EngineDescription().find("delay 3 steps") != std::string::npos);
  const Input u = [](int k) { return std::sin(0.01 * k) + (k > 100 ? 1.0 : 0.0); };
  const std::vector<double> a = Simulate(&plain, u, 2000);
  const std::vector<double> b = Simulate(&delayed, u, 2003);
  for (int k = 0; k < 3; ++k) CHECK(b[k] == 0.0);
  bool identical = true;
  for (int k = 0; k <= 2000; ++k) identical = identical && (b[k + 3] == a[k]);
  CHECK(identical);
}

TEST_CASE("fractional delay: first-order step equals the shifted analytic response", "[lti]") {
  const double h = 0.01, T = 0.3, delay = 2.37 * h;
  LtiModel m(Tf({1}, {T, 1}, delay), h, 0);
  CHECK(m.delay_steps() == 2);
  CHECK(m.delay_fraction() == Approx(0.37).margin(1e-12));
  CHECK(m.EngineDescription().find("split ZOH") != std::string::npos);
  const std::vector<double> y = Simulate(&m, UnitStep, 500);
  double worst = 0;
  for (size_t k = 0; k < y.size(); ++k) {
    const double t = static_cast<double>(k) * h;
    const double ref = t < delay ? 0.0 : 1.0 - std::exp(-(t - delay) / T);
    worst = std::max(worst, std::abs(y[k] - ref));
  }
  CHECK(worst <= 1e-12);
  const DiscreteLti& d = m.discrete();
  CHECK((d.gamma0 + d.gamma1 - d.gamma).norm() <= 1e-15);
}

TEST_CASE("fractional delay agrees with a 4x finer step whose delay is whole", "[lti]") {
  // Biproper plant with feedthrough: checks the split ZOH and the delayed D*u in Measure.
  const std::vector<double> num{2, 1, 3}, den{1, 2, 5};
  std::mt19937_64 gen(42);
  std::uniform_real_distribution<double> dist(-1, 1);
  std::vector<double> seq(400);
  for (double& v : seq) v = dist(gen);
  const double h = 0.01;
  for (double coarse_delay : {1.25 * h, 1.0 * h, 0.5 * h, 0.0}) {
    LtiModel coarse(Tf(num, den, coarse_delay), h, 0);
    LtiModel fine(Tf(num, den, coarse_delay), h / 4, 0);
    REQUIRE(fine.delay_fraction() == 0);
    const std::vector<double> yc = Simulate(
        &coarse, [&](int k) { return seq[k]; }, 399);
    const std::vector<double> yf = Simulate(
        &fine, [&](int k) { return seq[k / 4]; }, 4 * 399);
    double worst = 0;
    for (int k = 1; k <= 399; ++k) worst = std::max(worst, std::abs(yc[k] - yf[4 * k]));
    INFO("delay " << coarse_delay);
    CHECK(worst <= 1e-12);
  }
}

TEST_CASE("zeros/poles/gain form equals the num/den form", "[lti]") {
  const LtiParams zpk = FromToml("poles = [-1, -5, -20, -100]\ngain = 10000\n");
  CHECK(zpk.num.empty());
  CHECK(zpk.den.empty());
  const TransferFunction tf = EffectiveTransferFunction(zpk);
  REQUIRE(tf.den.size() == 5);
  CHECK(tf.den[1] == 126);
  CHECK(tf.den[2] == 2725);
  CHECK(tf.den[3] == 12600);
  CHECK(tf.den[4] == 10000);
  const double h = 0.002;
  LtiModel a(zpk, h, 0), b(LtiParams{}, h, 0);
  const std::vector<double> ya = Simulate(&a, UnitStep, 3000);
  const std::vector<double> yb = Simulate(&b, UnitStep, 3000);
  double worst = 0;
  for (size_t k = 0; k < ya.size(); ++k) worst = std::max(worst, std::abs(ya[k] - yb[k]));
  CHECK(worst <= 1e-12);

  // Complex pair -2 +- 3j with a zero at -1: 13 (s + 1) / (s^2 + 4 s + 13).
  const LtiParams c = FromToml("zeros = [-1]\ncomplex_poles = [-2, 3]\ngain = 13\n");
  LtiModel mc(c, 0.01, 0), md(Tf({13, 13}, {1, 4, 13}), 0.01, 0);
  const std::vector<double> yc = Simulate(&mc, UnitStep, 500);
  const std::vector<double> yd = Simulate(&md, UnitStep, 500);
  worst = 0;
  for (size_t k = 0; k < yc.size(); ++k) worst = std::max(worst, std::abs(yc[k] - yd[k]));
  CHECK(worst <= 1e-13);

  // The expanded roots-form table reads back (empty num/den do not conflict).
  const toml::table t = Parse("poles = [-2]\ngain = 2\n");
  const toml::table expanded = ExpandParams<LtiParams>(&t, "model.params", "test.toml");
  CHECK(expanded["num"].as_array()->empty());
  const toml::table again = ExpandParams<LtiParams>(&expanded, "model.params", "x");
  CHECK(ParamsFromTable<LtiParams>(again).poles == std::vector<double>{-2});
}

TEST_CASE("bad parameters throw ConfigError naming the key", "[lti]") {
  using Catch::Matchers::Contains;
  CHECK_THAT(ExpandError("num = [1, 0, 0]\nden = [1, 1]\n"),
             Contains("improper") && Contains("num") && Contains("den"));
  CHECK_THAT(ExpandError("den = [0, 1, 1]\n"), Contains("den[0]") && Contains("leading"));
  CHECK_THAT(ExpandError("poles = [-1]\nnum = [1]\n"), Contains("test.toml:2") &&
                                                           Contains("model.params.poles") &&
                                                           Contains("model.params.num"));
  CHECK_THAT(ExpandError("poles = [-1]\nden = [1, 1]\n"),
             Contains("model.params.poles") && Contains("model.params.den"));
  CHECK_THAT(ExpandError("delay = -0.1\n"), Contains("model.params.delay"));
  CHECK_THAT(ExpandError("zeros = [-1, -2]\npoles = [-3]\n"),
             Contains("improper") && Contains("zeros") && Contains("poles"));
  CHECK_THAT(ExpandError("complex_poles = [-1]\n"), Contains("complex_poles"));
  CHECK_THAT(ExpandError("complex_poles = [-1, 0]\n"), Contains("complex_poles[1]"));
  CHECK_THAT(ExpandError("den = [1, nan]\n"), Contains("den[1]"));
  CHECK_THAT(ExpandError("num = [0]\n"), Contains("num"));
  CHECK_THAT(ExpandError("gain = 0\n"), Contains("gain"));
  CHECK_THAT(ExpandError("delay = inf\n"), Contains("delay"));
  CHECK_THAT(ExpandError("initial_output = 1\nnum = [1, 0]\nden = [1, 1]\n"),
             Contains("initial_output"));
  CHECK_THAT(ExpandError("numerator = [1]\n"), Contains("unknown key"));
  CHECK(ExpandError("num = [0, 0, 1]\nden = [1, 1]\n") == "(no error)");

  CHECK_THROWS_AS(LtiModel(LtiParams{}, 0.0, 0), ConfigError);
  CHECK_THROWS_WITH(LtiModel(LtiParams{}, -1.0, 0), Contains("physics.step"));
  LtiParams both;
  both.poles = {-1};
  CHECK_THROWS_WITH(LtiModel(both, 0.01, 0), Contains("poles") && Contains("num"));
}

TEST_CASE("direct feedthrough: y(t_k) uses the input held over the last step", "[lti]") {
  // (s + 2)/(s + 1) = 1 + 1/(s + 1): unit step response 2 - e^{-t} for t > 0.
  const double h = 0.01;
  LtiModel m(Tf({1, 2}, {1, 1}), h, 0);
  CHECK(m.continuous().d == 1.0);
  const std::vector<double> y = Simulate(&m, UnitStep, 300);
  CHECK(y[0] == 0.0);
  double worst = 0;
  for (size_t k = 1; k < y.size(); ++k) {
    worst = std::max(worst, std::abs(y[k] - (2.0 - std::exp(-static_cast<double>(k) * h))));
  }
  CHECK(worst <= 1e-12);
}

TEST_CASE("pure gain with dead time (order 0)", "[lti]") {
  const double h = 0.001;
  LtiModel m(Tf({2}, {1}, 3 * h), h, 0);
  REQUIRE(m.order() == 0);
  CHECK(m.truth().size() == 1);
  const Input u = [](int k) { return 0.1 * k; };
  const std::vector<double> y = Simulate(&m, u, 50);
  for (int k = 3; k <= 50; ++k) CHECK(y[k] == Approx(2 * u(k - 3)).margin(1e-15));
  for (int k = 0; k < 3; ++k) CHECK(y[k] == 0.0);
}

TEST_CASE("disturbances: input after the dead time, output added (held last step)", "[lti]") {
  const double h = 0.01, T = 0.3;
  LtiModel m(Tf({1}, {T, 1}, 5 * h), h, 0);
  const std::vector<double> y = Simulate(
      &m, [](int) { return 0.0; }, 200, UnitStep, [](int k) { return k >= 10 ? 0.5 : 0; });
  // The input disturbance is not delayed; the output disturbance applied over step k
  // appears in the sample k + 1.
  for (int k = 0; k <= 200; ++k) {
    const double t = static_cast<double>(k) * h;
    const double ref = 1.0 - std::exp(-t / T) + (k >= 11 ? 0.5 : 0.0);
    CHECK(y[k] == Approx(ref).margin(1e-12));
  }
  REQUIRE(m.disturbances().size() == 2);
  CHECK(m.disturbances()[0].name == "w/plant/input");
  CHECK(m.disturbances()[1].name == "w/plant/output");
}

TEST_CASE("initial_output starts at the equilibrium", "[lti]") {
  LtiParams p;
  p.initial_output = 2.0;
  p.delay = 0.01;
  const double h = 0.002;
  LtiModel m(p, h, 0);
  CHECK(m.equilibrium_input() == Approx(2.0).epsilon(1e-14));
  const std::vector<double> held = Simulate(
      &m, [](int) { return 2.0; }, 2000);
  double worst = 0;
  for (double v : held) worst = std::max(worst, std::abs(v - 2.0));
  // The continuous equilibrium is the discrete fixed point up to the rounding of expm.
  CHECK(worst <= 1e-11);

  // Commanding 0: the dead time (5 steps) still delivers the held equilibrium input.
  m.Reset();
  const std::vector<double> drop = Simulate(
      &m, [](int) { return 0.0; }, 5000);
  for (int k = 0; k <= 5; ++k) CHECK(std::abs(drop[k] - 2.0) <= 1e-12);
  CHECK(drop[6] < 2.0);
  CHECK(std::abs(drop.back()) < 1e-3);

  // An integrator has no finite DC gain: it rests at any output with zero input.
  LtiParams integ = Tf({3}, {1, 0});
  integ.initial_output = 1.5;
  LtiModel mi(integ, 0.01, 0);
  CHECK(mi.equilibrium_input() == 0.0);
  const std::vector<double> yi = Simulate(
      &mi, [](int) { return 0.0; }, 100);
  for (double v : yi) CHECK(v == Approx(1.5).epsilon(1e-14));
}

TEST_CASE("Reset restores the initial state and the noise stream", "[lti]") {
  LtiParams p;
  p.noise_std = 0.01;
  p.delay = 0.0073;
  LtiModel m(p, 0.002, 11);
  const Input u = [](int k) { return std::cos(0.02 * k); };
  Eigen::VectorXd x(5);
  const std::vector<double> first = Simulate(&m, u, 500);
  m.GetTruth(x);
  CHECK(x.norm() > 0);
  m.Reset();
  m.GetTruth(x);
  CHECK(x.norm() == 0.0);
  const std::vector<double> second = Simulate(&m, u, 500);
  CHECK(first == second);
}

TEST_CASE("noise: deterministic per seed, different between seeds, right std", "[lti]") {
  LtiParams p;
  p.noise_std = 0.05;
  const Input zero = [](int) { return 0.0; };
  LtiModel a(p, 0.002, 1), b(p, 0.002, 1), c(p, 0.002, 2);
  const std::vector<double> ya = Simulate(&a, zero, 4000);
  const std::vector<double> yb = Simulate(&b, zero, 4000);
  const std::vector<double> yc = Simulate(&c, zero, 4000);
  CHECK(ya == yb);
  CHECK(ya != yc);
  double sum = 0, sq = 0;
  for (double v : ya) {
    sum += v;
    sq += v * v;
  }
  const double n = static_cast<double>(ya.size());
  const double mean = sum / n;
  CHECK(std::abs(mean) < 0.005);
  CHECK(std::sqrt(sq / n - mean * mean) == Approx(0.05).epsilon(0.05));
  // The truth is noise-free.
  Eigen::VectorXd x(5);
  a.GetTruth(x);
  CHECK(x(0) == 0.0);
}

TEST_CASE("uniform noise: within +-bound, flat, std bound/sqrt(3), Gaussian stream unchanged",
          "[lti]") {
  LtiParams p;
  p.noise_bound = 0.16;
  const Input zero = [](int) { return 0.0; };
  LtiModel a(p, 0.002, 1);
  const std::vector<double> y = Simulate(&a, zero, 40000);
  double sum = 0, sq = 0, lo = 1, hi = -1;
  int low_quarter = 0;
  for (double v : y) {
    sum += v;
    sq += v * v;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    low_quarter += v < -0.08 ? 1 : 0;
  }
  const double n = static_cast<double>(y.size());
  CHECK(lo >= -0.16);
  CHECK(hi < 0.16);
  CHECK(lo < -0.159);  // the whole interval is reached
  CHECK(hi > 0.159);
  CHECK(std::abs(sum / n) < 0.002);
  CHECK(std::sqrt(sq / n) == Approx(0.16 / std::sqrt(3.0)).epsilon(0.02));
  // A flat density: a quarter of the samples in [-0.16, -0.08).
  CHECK(low_quarter / n == Approx(0.25).epsilon(0.03));
  // Gaussian-only noise draws what it drew before the uniform option (no uniform draw).
  LtiParams g;
  g.noise_std = 0.05;
  LtiModel b(g, 0.002, 1);
  const std::vector<double> yg = Simulate(&b, zero, 10);
  NoiseStream stream(DeriveSeed(1, "y/plant/output"));
  for (double v : yg) CHECK(v == 0.05 * stream.Normal());
  // Negative or non-finite bounds are configuration errors naming the key.
  LtiParams bad;
  bad.noise_bound = -0.1;
  CHECK_THROWS_WITH(bad.Validate(), Catch::Contains("noise_bound"));
  bad.noise_bound = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(bad.Validate(), Catch::Contains("noise_bound"));
}

TEST_CASE("SplitDelay snaps near-integer ratios only", "[lti]") {
  int d = -1;
  double f = -1;
  SplitDelay(0.006, 0.002, &d, &f);
  CHECK(d == 3);
  CHECK(f == 0);
  SplitDelay(3 * 0.002 * (1 + 1e-10), 0.002, &d, &f);
  CHECK(d == 3);
  CHECK(f == 0);
  SplitDelay(3 * 0.002 * (1 + 1e-7), 0.002, &d, &f);
  CHECK(d == 3);
  CHECK(f == Approx(3e-7).epsilon(1e-3));
  SplitDelay(0.0, 0.002, &d, &f);
  CHECK(d == 0);
  CHECK(f == 0);
}

TEST_CASE("registry entry: describe, expand, make, channels", "[lti]") {
  const ModelEntry e = LtiModelEntry();
  CHECK(e.name == "lti");
  CHECK(ModelEngines(e) == std::vector<std::string>{"reference"});
  std::vector<std::string> keys;
  for (const ParamRow& r : e.describe()) keys.push_back(r.key);
  CHECK(keys == std::vector<std::string>{"num", "den", "zeros", "poles", "complex_zeros",
                                         "complex_poles", "gain", "delay", "noise_std",
                                         "noise_bound", "initial_output", "input_unit",
                                         "output_unit"});
  const toml::table expanded = e.expand(nullptr, "model.params", "test.toml");
  REQUIRE(expanded["den"].as_array());
  CHECK(expanded["den"].as_array()->size() == 5);

  ModelBuild build;
  build.engine = "reference";
  build.step = 0.002;
  build.seed = 7;
  std::unique_ptr<Model> m = MakeModel(e, expanded, build);
  CHECK(m->step() == 0.002);
  CHECK(m->spec() == nullptr);
  CHECK(m->commands().size() == 1);
  CHECK(m->commands()[0].name == "u/plant/input");
  CHECK(m->measurements()[0].name == "y/plant/output");
  REQUIRE(m->truth().size() == 5);
  CHECK(m->truth()[0].name == "x/plant/output");
  CHECK(m->truth()[4].name == "x/plant/state4");
  CHECK(m->EngineDescription().find("order 4") != std::string::npos);
  // Without unit labels every channel is "-", as before the labels existed.
  CHECK(m->commands()[0].unit == "-");
  CHECK(m->disturbances()[0].unit == "-");
  CHECK(m->disturbances()[1].unit == "-");
  CHECK(m->measurements()[0].unit == "-");
  for (int i = 0; i < m->truth().size(); ++i) CHECK(m->truth()[i].unit == "-");
  CHECK(expanded["input_unit"].value<std::string>() == "-");
  CHECK(expanded["output_unit"].value<std::string>() == "-");

  build.engine = "bullet";
  CHECK_THROWS_WITH(MakeModel(e, expanded, build), Catch::Matchers::Contains("reference"));
}

TEST_CASE("input_unit labels the input channels, output_unit the output channels", "[lti]") {
  LtiParams p = Tf({22.0}, {1.0, 4.0, 0.0});
  p.input_unit = std::string("V");  // (std::string: GCC 12 -Wrestrict false positive)
  p.output_unit = "rad";
  const LtiModel m(p, 0.001, 1);
  REQUIRE(m.commands().size() == 1);
  CHECK(m.commands()[0].name == "u/plant/input");
  CHECK(m.commands()[0].unit == "V");
  REQUIRE(m.disturbances().size() == 2);
  CHECK(m.disturbances()[0].name == "w/plant/input");
  CHECK(m.disturbances()[0].unit == "V");
  CHECK(m.disturbances()[1].name == "w/plant/output");
  CHECK(m.disturbances()[1].unit == "rad");
  CHECK(m.measurements()[0].name == "y/plant/output");
  CHECK(m.measurements()[0].unit == "rad");
  REQUIRE(m.truth().size() == 3);
  CHECK(m.truth()[0].name == "x/plant/output");
  CHECK(m.truth()[0].unit == "rad");
  // The realisation's states are not physical quantities: no label.
  CHECK(m.truth()[1].unit == "-");
  CHECK(m.truth()[2].unit == "-");
}

TEST_CASE(
    "unit labels: empty, whitespace, commas, quotes, '|', non-ASCII are errors naming the key",
    "[lti]") {
  for (const std::string bad : {"", "N m", "rad\t", "V,A", "\"V\"", "a|b", "\xc2\xb5m"}) {
    INFO("label \"" << bad << "\"");
    LtiParams in;
    in.input_unit = bad;
    CHECK_THROWS_WITH(in.Validate(), Catch::Contains("input_unit"));
    LtiParams out;
    out.output_unit = bad;
    CHECK_THROWS_WITH(out.Validate(), Catch::Contains("output_unit"));
  }
  LtiParams ok;
  ok.input_unit = "N*m";
  ok.output_unit = "m/s^2";
  CHECK_NOTHROW(ok.Validate());
  // Read from a scenario table: the error names the file and the key.
  const toml::table t =
      toml::parse(std::string_view("output_unit = \"r a d\"\n"), std::string_view("plant.toml"));
  const ModelEntry e = LtiModelEntry();
  CHECK_THROWS_WITH(e.expand(&t, "model.params", "plant.toml"),
                    Catch::Contains("output_unit") && Catch::Contains("plant.toml"));
}

TEST_CASE("the shipped DC-motor scenarios label the input V and the output rad", "[lti]") {
  const ModelEntry e = LtiModelEntry();
  for (const char* name : {"dc_motor_pid.toml", "dc_motor_mrpid.toml", "dc_motor_wavenet.toml"}) {
    INFO(name);
    const std::string file = std::string(LB_SOURCE_DIR) + "/bench/scenarios/" + name;
    const toml::table scenario = toml::parse_file(file);
    REQUIRE(scenario["model"]["type"].value<std::string>() == "lti");
    const toml::table* params = scenario["model"]["params"].as_table();
    REQUIRE(params != nullptr);
    ModelBuild build;
    build.engine = "reference";
    build.step = 0.001;
    const std::unique_ptr<Model> m = MakeModel(e, e.expand(params, "model.params", file), build);
    CHECK(m->commands()[0].unit == "V");
    CHECK(m->disturbances()[0].unit == "V");
    CHECK(m->disturbances()[1].unit == "rad");
    CHECK(m->measurements()[0].unit == "rad");
    CHECK(m->truth()[0].unit == "rad");
  }
}

}  // namespace
}  // namespace lb
