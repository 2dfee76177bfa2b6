#include "controllers/mrpid/mrpid.h"

#include <gsl/gsl_wavelet.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <random>

#include "bench/core/error.h"
#include "tests/common/alloc_counter.h"
#include "tests/controllers/controller_test_util.h"

namespace lb {
namespace {

using test::Driver;
using test::JointSetup;
using test::ReadParams;

Driver MakeMrpid(const std::string &toml, int loops = 1) {
  return Driver(std::make_unique<Mrpid>(ReadParams<MrpidParams>(toml)),
                JointSetup(0.001, loops));
}

Mrpid &AsMrpid(Driver &d) { return static_cast<Mrpid &>(d.controller()); }

TEST_CASE(
    "mrpid: the Daubechies tables equal GSL's gsl_wavelet_daubechies low-pass",
    "[mrpid]") {
  for (int order = 1; order <= 4; ++order) {
    // GSL has db1 as its Haar wavelet; its daubechies family starts at 4 taps.
    gsl_wavelet *w = order == 1
                         ? gsl_wavelet_alloc(gsl_wavelet_haar, 2)
                         : gsl_wavelet_alloc(gsl_wavelet_daubechies, 2 * order);
    REQUIRE(w != nullptr);
    const std::vector<double> h = Mrpid::DaubechiesLowPass(order);
    REQUIRE(h.size() == w->nc);
    for (size_t n = 0; n < h.size(); ++n) {
      INFO("db" << order << " h[" << n << "]");
      REQUIRE(h[n] == Approx(w->h1[n]).margin(1e-16));
    }
    gsl_wavelet_free(w);
  }
  // The chapter's db2 in closed form.
  const double s3 = std::sqrt(3.0), d = 4 * std::sqrt(2.0);
  const std::vector<double> h = Mrpid::DaubechiesLowPass(2);
  const double closed[4] = {(1 + s3) / d, (3 + s3) / d, (3 - s3) / d,
                            (1 - s3) / d};
  for (int n = 0; n < 4; ++n)
    REQUIRE(h[n] == Approx(closed[n]).margin(1e-16));
}

TEST_CASE("mrpid: total delay (2M - 1)(2^N - 1), db2 at level 3 is 21 samples",
          "[mrpid]") {
  REQUIRE(Mrpid::BankDelay(2, 3) == 21);
  for (int order = 1; order <= 4; ++order) {
    for (int level = 1; level <= 4; ++level) {
      const auto taps = Mrpid::BandTaps(order, level);
      const int d = Mrpid::BankDelay(order, level);
      REQUIRE(static_cast<int>(taps.size()) == level + 1);
      // The bands sum to z^-d, and A_N's outermost taps are not zero (the delay
      // is needed).
      for (int n = 0; n <= 2 * d; ++n) {
        double s = 0;
        for (const auto &t : taps)
          s += t[n];
        REQUIRE(s == Approx(n == d ? 1.0 : 0.0).margin(1e-14));
      }
      REQUIRE(std::abs(taps[0][0]) > 1e-12);
      REQUIRE(std::abs(taps[0][2 * d]) > 1e-12);
    }
  }
}

TEST_CASE("mrpid: the components sum to e(k - 21) on random input", "[mrpid]") {
  Driver d = MakeMrpid("");
  Mrpid &c = AsMrpid(d);
  REQUIRE(c.delay() == 21);
  REQUIRE(c.bands() == 4);
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> dist(-2, 2);
  std::vector<double> e;
  for (int k = 0; k < 500; ++k) {
    const double y = dist(gen), r = dist(gen);
    e.push_back(r - y);
    d.Step(y, r);
    double sum = 0;
    for (int b = 0; b < 4; ++b)
      sum += c.component(0, b);
    REQUIRE(sum == Approx(k >= 21 ? e[k - 21] : 0.0).margin(1e-14));
  }
}

TEST_CASE(
    "mrpid: DC gains, D1 taps and unit-step values of the db2 level-3 bank",
    "[mrpid]") {
  const auto taps = Mrpid::BandTaps(2, 3); // A3, D3, D2, D1
  const double dc_expected[4] = {1, 0, 0, 0};
  for (int b = 0; b < 4; ++b) {
    double dc = 0;
    for (double t : taps[b])
      dc += t;
    REQUIRE(dc == Approx(dc_expected[b]).margin(1e-14));
  }
  // D1 = z^-21 (1 - P(z)), P the db2 half-band product filter (-1, 0, 9, 16, 9,
  // 0, -1)/32.
  const double d1[7] = {1, 0, -9, 16, -9, 0, 1};
  for (int n = 0; n < 43; ++n) {
    const double expected = (n >= 18 && n <= 24) ? d1[n - 18] / 32 : 0.0;
    REQUIRE(taps[3][n] == Approx(expected).margin(1e-15));
  }
  // Unit step of the error from rest, through the controller.
  Driver d = MakeMrpid("");
  Mrpid &c = AsMrpid(d);
  std::vector<std::vector<double>> step(4);
  for (int k = 0; k < 60; ++k) {
    d.Step(0, 1);
    for (int b = 0; b < 4; ++b)
      step[b].push_back(c.component(0, b));
  }
  const double at20[4] = {0.4375, -0.0625, -0.125, -0.25};
  const double at21[4] = {0.5625, 0.0625, 0.125, 0.25};
  for (int b = 0; b < 4; ++b) {
    INFO("band " << b);
    REQUIRE(step[b][20] == Approx(at20[b]).margin(1e-14));
    REQUIRE(step[b][21] == Approx(at21[b]).margin(1e-14));
    // Settled: the DC gain once the whole response has passed (k >= 42).
    REQUIRE(step[b][59] == Approx(dc_expected[b]).margin(1e-14));
  }
}

TEST_CASE("mrpid: equal gains K give the pure delay K e(k - d)", "[mrpid]") {
  for (const char *wavelet : {"db1", "db2", "db3", "db4"}) {
    for (int level : {1, 3, 5}) {
      INFO(wavelet << " level " << level);
      std::string gains = "gains = [2.5";
      for (int b = 0; b < level; ++b)
        gains += ", 2.5";
      gains += "]\n";
      Driver d = MakeMrpid(
          fmt::format("wavelet = \"{}\"\nlevel = {}\n", wavelet, level) +
          gains);
      const int delay = AsMrpid(d).delay();
      REQUIRE(delay == Mrpid::BankDelay(wavelet[2] - '0', level));
      std::mt19937 gen(3);
      std::uniform_real_distribution<double> dist(-1, 1);
      std::vector<double> e;
      for (int k = 0; k < delay + 200; ++k) {
        const double r = dist(gen);
        e.push_back(r);
        const double u = d.Step(0, r);
        REQUIRE(u ==
                Approx(k >= delay ? 2.5 * e[k - delay] : 0.0).margin(1e-12));
      }
    }
  }
}

TEST_CASE("mrpid: the incremental form equals the positional form from rest",
          "[mrpid]") {
  const std::string gains = "gains = [7, 6, 5, 3]\n";
  Driver pos = MakeMrpid(gains);
  Driver inc = MakeMrpid(gains + "form = \"incremental\"\n");
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> dist(-1, 1);
  double max_u = 0;
  for (int k = 0; k < 2000; ++k) {
    const double y = dist(gen), r = std::sin(0.01 * k);
    const double up = pos.Step(y, r), ui = inc.Step(y, r);
    max_u = std::max(max_u, std::abs(up));
    REQUIRE(ui == Approx(up).margin(1e-11));
  }
  REQUIRE(max_u > 1);
}

TEST_CASE("mrpid: output limits saturate, the incremental form leaves "
          "saturation at once",
          "[mrpid]") {
  Driver pos = MakeMrpid("gains = [1, 1, 1, 1]\nu_max = 0.5\n");
  Driver inc =
      MakeMrpid("gains = [1, 1, 1, 1]\nu_max = 0.5\nform = \"incremental\"\n");
  for (int k = 0; k < 100; ++k) {
    REQUIRE(pos.Step(0, 2) <= 0.5);
    REQUIRE(inc.Step(0, 2) <= 0.5);
  }
  REQUIRE(pos.Step(0, 2) == 0.5);
  // Error back to 0: the positional output follows e(k - 21) = 0 after the
  // delay; the incremental one from the held 0.5 goes down by the full change
  // of the sum (2), to -1.5.
  double up = 0, ui = 0;
  for (int k = 0; k < 60; ++k) {
    up = pos.Step(0, 0);
    ui = inc.Step(0, 0);
  }
  REQUIRE(up == Approx(0).margin(1e-14));
  REQUIRE(ui == Approx(-1.5).margin(1e-12));
}

TEST_CASE("mrpid: per-loop gains and Reset restore the behaviour", "[mrpid]") {
  Driver d = MakeMrpid("gains = [1, 0, 0, 0, 0, 0, 0, 2]\n", 2);
  std::vector<Eigen::VectorXd> first;
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> dist(-1, 1);
  std::vector<std::pair<double, double>> inputs;
  for (int k = 0; k < 100; ++k)
    inputs.emplace_back(dist(gen), dist(gen));
  for (auto [a, b] : inputs) {
    d.r()[0] = a;
    d.r()[1] = b;
    first.push_back(d.StepVectors());
  }
  // Loop 0 is A3 alone (settles to the DC error), loop 1 is 2 D1 (zero DC).
  d.controller().Reset();
  for (size_t k = 0; k < inputs.size(); ++k) {
    d.r()[0] = inputs[k].first;
    d.r()[1] = inputs[k].second;
    const Eigen::VectorXd &u = d.StepVectors();
    REQUIRE(u[0] == first[k][0]);
    REQUIRE(u[1] == first[k][1]);
  }
  Driver c = MakeMrpid("gains = [1, 0, 0, 0, 0, 0, 0, 2]\n", 2);
  for (int k = 0; k < 60; ++k) {
    c.r()[0] = 1;
    c.r()[1] = 1;
    c.StepVectors();
  }
  REQUIRE(c.StepVectors()[0] == Approx(1).margin(1e-14));
  REQUIRE(c.StepVectors()[1] == Approx(0).margin(1e-14));
}

TEST_CASE("mrpid: Step does not allocate", "[mrpid]") {
  Driver d =
      MakeMrpid("wavelet = \"db4\"\nlevel = 8\nform = \"incremental\"\n", 3);
  lb::testing::allocations = 0;
  lb::testing::count_allocations = true;
  for (int k = 0; k < 200; ++k) {
    d.r()[0] = 0.01 * k;
    d.StepVectors();
  }
  lb::testing::count_allocations = false;
  REQUIRE(lb::testing::allocations == 0);
}

/// The message of the ConfigError thrown by `f`, or "" if none.
std::string ErrorOf(const std::function<void()> &f) {
  try {
    f();
  } catch (const ConfigError &e) {
    return e.what();
  }
  return "";
}

TEST_CASE("mrpid: bad parameters throw ConfigError naming the key and what is "
          "allowed",
          "[mrpid]") {
  using Catch::Matchers::Contains;
  const std::string wavelet = ErrorOf([] { MakeMrpid("wavelet = \"db5\"\n"); });
  REQUIRE_THAT(wavelet,
               Contains("wavelet") && Contains("db1") && Contains("db4"));
  for (const char *level : {"level = 0\n", "level = 9\n"}) {
    const std::string m = ErrorOf([&] { MakeMrpid(level); });
    INFO(m);
    REQUIRE_THAT(m, Contains("level") && Contains("8"));
  }
  const std::string gains = ErrorOf([] { MakeMrpid("gains = [1, 2, 3]\n"); });
  REQUIRE_THAT(gains, Contains("gains") && Contains("level + 1 = 4"));
  // A multiple of level + 1 that is not the loop count: caught at Configure.
  const std::string loops =
      ErrorOf([] { MakeMrpid("gains = [1, 2, 3, 4, 5, 6, 7, 8]\n", 3); });
  REQUIRE_THAT(loops,
               Contains("gains") && Contains("3 loop(s)") && Contains("12"));
  const std::string level_gains =
      ErrorOf([] { MakeMrpid("level = 2\ngains = [1, 2, 3, 4]\n"); });
  REQUIRE_THAT(level_gains, Contains("gains") && Contains("level + 1 = 3"));
  for (const char *bad :
       {"gains = [1, 2, nan, 4]\n", "gains = [1, inf, 3, 4]\n"}) {
    const std::string m = ErrorOf([&] { MakeMrpid(bad); });
    INFO(m);
    REQUIRE_THAT(m,
                 Contains("gains") && (Contains("finite") || Contains("NaN")));
  }
  const std::string form = ErrorOf([] { MakeMrpid("form = \"velocity\"\n"); });
  REQUIRE_THAT(form, Contains("form") && Contains("incremental"));
  REQUIRE_THAT(ErrorOf([] { MakeMrpid("gain = [1, 2, 3, 4]\n"); }),
               Contains("gain"));
}

} // namespace
} // namespace lb
