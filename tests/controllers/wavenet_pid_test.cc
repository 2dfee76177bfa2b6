// wavenet_pid: the mother wavelets' derivatives, one step of the chapter's LMS (eqs. 54-62)
// and gain rule (75) by hand, identification on a known plant, the gain direction, bad input,
// no allocation in Step, Reset, and a diverging learner that never outputs a non-finite command.

#include "controllers/wavenet_pid/wavenet_pid.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "bench/core/error.h"
#include "controllers/mrpid/wavelet_bank.h"
#include "tests/common/alloc_counter.h"
#include "tests/controllers/controller_test_util.h"

namespace lb {
namespace {

using test::Driver;
using test::JointSetup;
using test::ReadParams;

Driver MakeWavenet(const std::string& toml, int loops = 1, double period = 0.01) {
  return Driver(std::make_unique<WavenetPid>(ReadParams<WavenetPidParams>(toml)),
                JointSetup(period, loops));
}

WavenetPid& AsWavenet(Driver& d) { return static_cast<WavenetPid&>(d.controller()); }

TEST_CASE("wavenet_pid: every mother wavelet's d psi / d b matches a central difference",
          "[wavenet_pid]") {
  const double omega0 = 5, a = 2.5, t = 1.3;
  for (MotherWavelet m : {MotherWavelet::kMorlet, MotherWavelet::kMexicanHat,
                          MotherWavelet::kRasp1, MotherWavelet::kRasp2,
                          MotherWavelet::kPolywog1}) {
    for (double b = -6; b <= 6; b += 0.37) {
      const double tau = (t - b) / a;
      const double analytic = -WaveletSlope(m, tau, omega0) / a;  // d psi / d b
      const double db = 1e-5;
      const double numeric = (WaveletValue(m, (t - b - db) / a, omega0) -
                              WaveletValue(m, (t - b + db) / a, omega0)) /
                             (2 * db);
      INFO("wavelet " << static_cast<int>(m) << " b = " << b);
      CHECK(analytic == Approx(numeric).margin(1e-8));
    }
  }
  // Table 11's printed forms for Morlet and RASP1.
  for (double tau = -3; tau <= 3; tau += 0.25) {
    const double psi = std::cos(omega0 * tau) * std::exp(-0.5 * tau * tau);
    CHECK(-WaveletSlope(MotherWavelet::kMorlet, tau, omega0) / a ==
          Approx((omega0 * std::sin(omega0 * tau) * std::exp(-0.5 * tau * tau) + tau * psi) / a)
              .margin(1e-14));
    CHECK(-WaveletSlope(MotherWavelet::kRasp1, tau, omega0) / a ==
          Approx((3 * tau * tau - 1) / (a * std::pow(tau * tau + 1, 3))).margin(1e-14));
  }
}

TEST_CASE("wavenet_pid: the first steps' updates equal a hand computation of eqs. (42)-(75)",
          "[wavenet_pid]") {
  // The chapter's Tables 12-13 (the defaults), T = 0.01 s.
  const double T = 0.01, mu = 0.2, mu_k = 0.05, omega0 = 5;
  Driver d = MakeWavenet("");
  const double y0 = 0.02, r0 = 1.0, y1 = 0.05, r1 = 1.0;
  const double u0 = d.Step(y0, r0);
  WaveletBank bank;
  bank.Configure(2, 3);
  const std::vector<double> e0_bands = bank.Push(r0 - y0);
  const std::vector<double> k0{0.1, 0.5, 0.5, 0.1};
  double u0_hand = 0;
  for (int i = 0; i < 4; ++i) u0_hand += k0[i] * e0_bands[i];
  // k = 0: no past command, so yhat = 0, e_n = y and nothing learns (every gradient has u(-1)
  // or yhat(-j) = 0 as a factor).
  CHECK(u0 == u0_hand);
  const WavenetPid::Learner& n = AsWavenet(d).learner(0);
  CHECK(n.model_output == 0);
  CHECK(n.identification_error == y0);
  CHECK(n.w == std::vector<double>(5, -0.5));
  CHECK(n.c == std::vector<double>{0.1, 0.1});

  d.Step(y1, r1);
  // k = 1 by hand: the wavenet at t_(k-1-m) = 0, -T, with W = -0.5, A = 10, B = 0, 30, ..., 120.
  const double b0[5] = {0, 30, 60, 90, 120};
  double psi[2][5], dpsi[2][5], tau[2][5], z[2] = {0, 0};
  for (int m = 0; m < 2; ++m) {
    for (int l = 0; l < 5; ++l) {
      tau[m][l] = (-m * T - b0[l]) / 10;
      psi[m][l] = std::cos(omega0 * tau[m][l]) * std::exp(-0.5 * tau[m][l] * tau[m][l]);
      dpsi[m][l] = (omega0 * std::sin(omega0 * tau[m][l]) *
                        std::exp(-0.5 * tau[m][l] * tau[m][l]) +
                    tau[m][l] * psi[m][l]) /
                   10;  // Table 11
      z[m] += -0.5 * psi[m][l];
    }
  }
  const double gamma = 0.1 * z[0] + 0.1 * z[1];       // eq. (72)
  const double yhat = 0.1 * 0 + 0.1 * 0 + gamma * u0;  // eq. (42), v = 1, yhat(0), yhat(-1) = 0
  const double en = y1 - yhat;                         // eq. (45)
  CHECK(n.jacobian == Approx(gamma).epsilon(1e-14));
  CHECK(n.model_output == Approx(yhat).epsilon(1e-14));
  CHECK(n.identification_error == Approx(en).epsilon(1e-14));
  for (int l = 0; l < 5; ++l) {
    double gw = 0, gb = 0, ga = 0;
    for (int m = 0; m < 2; ++m) {
      gw += 0.1 * psi[m][l];
      gb += 0.1 * dpsi[m][l];
      ga += tau[m][l] * 0.1 * dpsi[m][l];
    }
    const double dE_dw = -en * gw * u0;          // (55)
    const double dE_db = -en * gb * -0.5 * u0;   // (57)
    const double dE_da = -en * ga * -0.5 * u0;   // (59)-(60), per lag
    INFO("neuron " << l);
    CHECK(n.w[l] == Approx(-0.5 - mu * dE_dw).epsilon(1e-13));  // (54)
    CHECK(n.b[l] == Approx(b0[l] - mu * dE_db).epsilon(1e-13).margin(1e-15));
    CHECK(n.a[l] == Approx(10 - mu * dE_da).epsilon(1e-13));
  }
  for (int m = 0; m < 2; ++m) {
    CHECK(n.c[m] == Approx(0.1 - mu * (-en * z[m] * u0)).epsilon(1e-13));  // (62)
  }
  CHECK(n.d == std::vector<double>{0.1, 0.1});  // (61): yhat(0) = yhat(-1) = 0
  // Gains, eq. (75) as printed (the default, the identification error):
  // K_i += mu_K e_n(1) Gamma E_i(0).
  for (int i = 0; i < 4; ++i) {
    CHECK(n.gain[i] == Approx(k0[i] + mu_k * en * gamma * e0_bands[i]).epsilon(1e-13));
  }
  // With the tracking error instead: K_i += mu_K e(1) Gamma E_i(0).
  {
    Driver t = MakeWavenet("gain_error = \"tracking\"\n");
    t.Step(y0, r0);
    t.Step(y1, r1);
    const WavenetPid::Learner& nt = AsWavenet(t).learner(0);
    for (int i = 0; i < 4; ++i) {
      CHECK(nt.gain[i] ==
            Approx(k0[i] + mu_k * (r1 - y1) * gamma * e0_bands[i]).epsilon(1e-13));
    }
  }

  // k = 2: the feedback coefficients learn from yhat(1): d_1 += mu e_n(2) yhat(1) v.
  const std::vector<double> d1 = n.d;
  const double yhat1 = n.model_output;
  d.Step(0.07, 1.0);
  CHECK(n.d[0] == Approx(d1[0] + mu * n.identification_error * yhat1).epsilon(1e-13));
  CHECK(n.d[1] == Approx(d1[1]).epsilon(1e-15));  // yhat(0) = 0
}

/// Closed loop on the plant y(k+1) = 0.9 y(k) + 0.1 u(k); returns |e_n| averaged over samples
/// [from, to).
struct PlantRun {
  std::vector<double> en, u, y, r;
};
PlantRun RunFirstOrderPlant(Driver& d, int samples, double period_s) {
  PlantRun out;
  double y = 0;
  for (int k = 0; k < samples; ++k) {
    const double t = k * 0.01;
    const double r = std::fmod(t, period_s) < period_s / 2 ? 1.0 : 0.0;
    const double u = d.Step(y, r);
    out.en.push_back(AsWavenet(d).learner(0).identification_error);
    out.u.push_back(u);
    out.y.push_back(y);
    out.r.push_back(r);
    y = 0.9 * y + 0.1 * u;
  }
  return out;
}

double MeanAbs(const std::vector<double>& v, size_t from, size_t to) {
  double s = 0;
  for (size_t i = from; i < to; ++i) s += std::abs(v[i]);
  return s / static_cast<double>(to - from);
}

TEST_CASE("wavenet_pid: the identification error falls on a known linear plant",
          "[wavenet_pid]") {
  // Gains held (rate_gains = 0): only the identifier learns (Table 13's rates), on a fixed
  // MRPID loop around y(k+1) = 0.9 y(k) + 0.1 u(k), a 4 s square-wave reference, 60 s.
  // Series-parallel model (past y): e_n falls by more than 10x (measured: 0.029 -> 0.0018).
  {
    Driver d = MakeWavenet("rate_gains = 0.0\nmodel_feedback = \"measured\"\n");
    const PlantRun run = RunFirstOrderPlant(d, 6000, 4.0);
    const double early = MeanAbs(run.en, 0, 400), late = MeanAbs(run.en, 5600, 6000);
    INFO("measured: mean |e_n| first 4 s " << early << ", last 4 s " << late);
    CHECK(late < 0.1 * early);
  }
  // The chapter's parallel model (past yhat, eq. 41) learns far more slowly: with the
  // chapter's gains e_n hardly falls in 60 s (0.048 -> 0.047); with equal gains 0.5 (a livelier
  // loop) it falls by 30 %.
  {
    Driver d = MakeWavenet("rate_gains = 0.0\ninitial_gains = [0.5, 0.5, 0.5, 0.5]\n");
    const PlantRun run = RunFirstOrderPlant(d, 6000, 4.0);
    const double early = MeanAbs(run.en, 0, 400), late = MeanAbs(run.en, 5600, 6000);
    INFO("model: mean |e_n| first 4 s " << early << ", last 4 s " << late);
    CHECK(late < 0.8 * early);
  }
}

TEST_CASE("wavenet_pid: the gains move so that the last command would have reduced the error",
          "[wavenet_pid]") {
  // Positive weights: Gamma_hat = C^T Z > 0 near t = 0, the sign of this plant's dy/du.
  for (const char* source : {"tracking", "identification"}) {
    Driver d = MakeWavenet(fmt::format("initial_weights = [0.5, 0.5, 0.5, 0.5, 0.5]\n"
                                       "gain_error = \"{}\"\n",
                                       source));
    WaveletBank bank;
    bank.Configure(2, 3);
    double y = 0;
    for (int k = 0; k < 60; ++k) {
      const std::vector<double> before = AsWavenet(d).learner(0).gain;
      const std::vector<double> bands_previous = bank.bands_now();
      const double r = 1.0;
      const double u = d.Step(y, r);
      bank.Push(r - y);
      const WavenetPid::Learner& n = AsWavenet(d).learner(0);
      // Change of the previous command had it used the new gains: sum_i dK_i E_i(k-1).
      double du = 0;
      for (int i = 0; i < 4; ++i) du += (n.gain[i] - before[i]) * bands_previous[i];
      const double e = std::string(source) == "tracking" ? r - y : n.identification_error;
      // dy = Gamma du must have the sign of e: the change pushes y towards r (towards y for
      // the identification error, as the chapter's text writes it).
      if (k >= 2) {
        INFO(source << " k = " << k << " e = " << e << " Gamma = " << n.jacobian);
        CHECK(n.jacobian * du * e >= 0);
        if (std::abs(e * n.jacobian) > 1e-6) CHECK(std::abs(du) > 0);
      }
      y = 0.9 * y + 0.1 * u;
    }
  }
}

/// The message of the ConfigError thrown by `f`, or "" if none.
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST_CASE("wavenet_pid: bad parameters throw ConfigError naming the key and what is allowed",
          "[wavenet_pid]") {
  using Catch::Matchers::Contains;
  CHECK_THAT(ErrorOf([] { MakeWavenet("wavelet = \"haar\"\n"); }),
             Contains("wavelet") && Contains("morlet") && Contains("polywog1"));
  for (const char* rate : {"rate_weights", "rate_dilations", "rate_translations", "rate_c",
                           "rate_d", "rate_gains"}) {
    for (const char* value : {"-0.1", "nan", "inf"}) {
      const std::string m = ErrorOf([&] { MakeWavenet(fmt::format("{} = {}\n", rate, value)); });
      INFO(m);
      CHECK_THAT(m, Contains(rate));
    }
  }
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_weights = [1.0, 2.0]\n"); }),
             Contains("initial_weights") && Contains("expected 5"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_dilations = [10.0, 0.0, 10.0, 10.0, 10.0]\n"); }),
             Contains("initial_dilations"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_dilations = [10.0, -1.0, 10.0, 10.0, 10.0]\n"); }),
             Contains("initial_dilations"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("neurons = 3\n"); }),
             Contains("initial_weights") && Contains("neurons = 3"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_c = [0.1, 0.1, 0.1]\n"); }),
             Contains("initial_c") && Contains("feedforward_order = 2"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_d = [0.1]\n"); }),
             Contains("initial_d") && Contains("feedback_order = 2"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_gains = [0.1, 0.5, 0.5]\n"); }),
             Contains("initial_gains") && Contains("level + 1 = 4"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_gains = [0.1, nan, 0.5, 0.1]\n"); }),
             Contains("initial_gains") && (Contains("finite") || Contains("NaN")));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_weights = [0.1, inf, 0.5, 0.1, 1.0]\n"); }),
             Contains("initial_weights") && Contains("finite"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("initial_gains = [1, 2, 3, 4, 5, 6, 7, 8]\n", 3); }),
             Contains("initial_gains") && Contains("3 loop(s)"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("level = 0\n"); }), Contains("level"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("wavelet_bank = \"db7\"\n"); }),
             Contains("wavelet_bank") && Contains("db4"));
  CHECK_THAT(ErrorOf([] { MakeWavenet("gain_error = \"both\"\n"); }),
             Contains("gain_error") && Contains("identification"));
  // A bank deeper than the run: level 8 of db2 delays 765 samples = 7.65 s at T = 0.01 s.
  ControllerSetup short_run = JointSetup(0.01);
  short_run.duration = 5;
  WavenetPidParams deep = ReadParams<WavenetPidParams>(
      "level = 8\ninitial_gains = [1, 1, 1, 1, 1, 1, 1, 1, 1]\n");
  const std::string m = ErrorOf([&] { WavenetPid(deep).Configure(short_run); });
  CHECK_THAT(m, Contains("level") && Contains("765 samples") && Contains("7.65 s") &&
                    Contains("5 s") && Contains("deepest level allowed for db2 is 7"));
}

TEST_CASE("wavenet_pid: Step does not allocate", "[wavenet_pid]") {
  Driver d = MakeWavenet("wavelet = \"rasp1\"\nfeedforward_order = 3\ninitial_c = [0.1, 0.1, "
                         "0.1]\ninitial_gains = [0.1, 0.5, 0.5, 0.1]\n",
                         3);
  Eigen::VectorXd internals(AsWavenet(d).internals().size());
  lb::testing::allocations = 0;
  lb::testing::count_allocations = true;
  for (int k = 0; k < 300; ++k) {
    d.r()[0] = 0.01 * k;
    d.y()[1] = 0.002 * k;
    d.StepVectors();
    AsWavenet(d).ReadInternals(internals);
  }
  lb::testing::count_allocations = false;
  REQUIRE(lb::testing::allocations == 0);
}

TEST_CASE("wavenet_pid: Reset restores behaviour, runs are deterministic", "[wavenet_pid]") {
  Driver d = MakeWavenet("");
  const PlantRun first = RunFirstOrderPlant(d, 3000, 4.0);
  d.controller().Reset();
  const PlantRun second = RunFirstOrderPlant(d, 3000, 4.0);
  Driver fresh = MakeWavenet("");
  const PlantRun third = RunFirstOrderPlant(fresh, 3000, 4.0);
  REQUIRE(first.u == second.u);
  REQUIRE(first.en == second.en);
  REQUIRE(first.u == third.u);
}

TEST_CASE("wavenet_pid: internals are named per loop and read back the learner",
          "[wavenet_pid]") {
  Driver d = MakeWavenet("", 2);
  const SignalLayout& c = AsWavenet(d).internals();
  // 4 gains, e_n, yhat, Gamma, 5 weights, 5 dilations, 5 translations, 2 c, 2 d per loop.
  REQUIRE(c.size() == 2 * 26);
  CHECK(c[0].name == "c/joint1/gain_a3");
  CHECK(c[3].name == "c/joint1/gain_d1");
  CHECK(c[4].name == "c/joint1/identification_error");
  CHECK(c[6].name == "c/joint1/jacobian");
  CHECK(c[7].name == "c/joint1/weight1");
  CHECK(c[12].name == "c/joint1/dilation1");
  CHECK(c[12].unit == "s");
  CHECK(c[17].name == "c/joint1/translation1");
  CHECK(c[22].name == "c/joint1/c0");
  CHECK(c[25].name == "c/joint1/d2");
  CHECK(c[26].name == "c/joint2/gain_a3");
  CHECK(c[0].unit == "N*m/rad");
  d.r()[0] = 1;
  for (int k = 0; k < 5; ++k) d.StepVectors();
  Eigen::VectorXd v(c.size());
  AsWavenet(d).ReadInternals(v);
  const WavenetPid::Learner& n = AsWavenet(d).learner(0);
  CHECK(v[0] == n.gain[0]);
  CHECK(v[4] == n.identification_error);
  CHECK(v[7] == n.w[0]);
  CHECK(v[21] == n.b[4]);
  CHECK(v[25] == n.d[1]);
}

TEST_CASE("wavenet_pid: a diverging learner never outputs a non-finite command",
          "[wavenet_pid]") {
  Driver d = MakeWavenet("rate_weights = 1e6\nrate_c = 1e6\nrate_d = 1e6\nrate_gains = 1e6\n");
  Eigen::VectorXd v(AsWavenet(d).internals().size());
  double y = 0;
  bool non_finite_internal = false;
  for (int k = 0; k < 2000; ++k) {
    const double u = d.Step(y, 1.0);
    REQUIRE(std::isfinite(u));
    AsWavenet(d).ReadInternals(v);
    non_finite_internal |= !v.allFinite();
    y = 0.9 * y + 0.1 * u;
  }
  CHECK(non_finite_internal);  // the runner stops such a run as diverged on a c/ channel
}

}  // namespace
}  // namespace lb
