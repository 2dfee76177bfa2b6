// The FOPTD rules of `loopbench tune pid` (bench/tune/foptd.h, pid_rules.h): the method of
// moments (Li et al. 2012, eqs. 9-14) against closed forms, the step-response identification
// against the moments, each rule's settings against its formula written out here, the IMC
// filter time of eq. (8), the IST2E range warning, the margins the GPM PI gives, and the
// rules through TunePid and the tuner table.

#include "bench/tune/foptd.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

#include "bench/core/error.h"
#include "bench/scenario/scenario.h"
#include "bench/tune/pid_rules.h"
#include "bench/tune/tune_options.h"
#include "bench/tune/tune_pid.h"
#include "bench/tune/tuners.h"

namespace lb {
namespace {

using Catch::Matchers::Contains;

constexpr double kPi = std::numbers::pi;

/// An `lti` scenario (physics step = controller period = `h`) with the plant's [model.params]
/// lines and a unit set-point step.
Scenario LtiPlant(const std::string& model_params, double duration, double h = 0.01) {
  std::ostringstream s;
  s << "name = \"foptd_lti\"\nduration = " << duration << "\n"
    << "[physics]\nengine = \"reference\"\nstep = " << h << "\n"
    << "[model]\ntype = \"lti\"\n[model.params]\n"
    << model_params << "\n"
    << "[controller]\ntype = \"pid\"\nperiod = " << h << "\n[controller.params]\nk = 1.0\n"
    << "[references.\"r/plant/output\"]\ntype = \"step\"\ninitial = 0.0\nfinal = 1.0\n"
    << "start = 0.0\n";
  return ParseScenario(s.str(), "foptd_lti.toml");
}

UltimateGainOptions Options(const std::vector<std::string>& assignments) {
  return ParseTuneOptions<UltimateGainOptions>(assignments);
}

TEST_CASE("foptd: the moments of 1/(20s+1)^3 are those of Li et al. (2012) eq. (14)",
          "[tune][foptd]") {
  // (20s + 1)^3 = 8000 s^3 + 1200 s^2 + 60 s + 1.
  const FoptdModel m = FoptdFromMoments({1.0}, {8000, 1200, 60, 1}, 0, 1);
  // As printed: G_1(s) = e^(-25.36 s)/(34.64 s + 1).
  CHECK(m.k == Approx(1).epsilon(1e-15));
  CHECK(std::abs(m.t - 34.64) < 0.005);
  CHECK(std::abs(m.l - 25.36) < 0.005);
  // To three decimals: 34.641 and 25.359.
  CHECK(std::abs(m.t - 34.641) < 0.0005);
  CHECK(std::abs(m.l - 25.359) < 0.0005);
  // Closed form: T_ar = 60, T^2 = 3 * 20^2 (a chain of three lags: variance 3 tau^2).
  CHECK(std::abs(m.t - 20 * std::sqrt(3.0)) < 1e-12);
  CHECK(std::abs(m.l - (60 - 20 * std::sqrt(3.0))) < 1e-12);
  // The same plant by its gain folded differently: 2/(2 (20s+1)^3).
  const FoptdModel m2 = FoptdFromMoments({2.0}, {16000, 2400, 120, 2}, 0, 1);
  CHECK(std::abs(m2.t - m.t) < 1e-12);
  CHECK(std::abs(m2.l - m.l) < 1e-12);
}

TEST_CASE("foptd: the moments of an exact FOPTD plant give it back", "[tune][foptd]") {
  // k e^(-Ls)/(Ts+1) with k = 1.5 * 2 = 3, T = 20, L = 5.
  const FoptdModel m = FoptdFromMoments({2.0}, {20, 1}, 5, 1.5);
  CHECK(std::abs(m.k - 3) < 1e-14);
  CHECK(std::abs(m.t - 20) < 1e-12);
  CHECK(std::abs(m.l - 5) < 1e-12);
  // A zero: (1 + 5 s)/(20 s + 1)^3 has T_ar = 60 - 5, T^2 = 1200 - 25.
  const FoptdModel z = FoptdFromMoments({5, 1}, {8000, 1200, 60, 1}, 0, 1);
  CHECK(std::abs(z.t - std::sqrt(1175.0)) < 1e-12);
  CHECK(std::abs(z.l - (55 - std::sqrt(1175.0))) < 1e-12);
  // A first-order lag without delay: L = 0 (the rules then refuse it: they divide by L).
  const FoptdModel lag = FoptdFromMoments({1.0}, {7, 1}, 0, 1);
  CHECK(lag.l == 0);
  CHECK(std::abs(lag.t - 7) < 1e-12);
  CHECK_THROWS_WITH(PidGainsFromFoptd("imc", lag), Contains("L > 0"));
}

TEST_CASE("foptd: plants without a FOPTD model are refused, saying why", "[tune][foptd]") {
  // 1/s is integrating without a lag: L = 0, which the rules cannot use.
  const FoptdModel integrator = FoptdFromMoments({1.0}, {1, 0}, 0, 1, "plant 1/s");
  CHECK(integrator.integrating);
  CHECK(integrator.l == 0);
  CHECK_THROWS_WITH(CheckFoptdModel(integrator, "plant 1/s"),
                    Contains("plant 1/s") && Contains("L = 0") && Contains("pure integrator"));
  // A ramp that leads: (2s + 1)/(s (s + 1)), L = 1 - 2 < 0.
  CHECK_THROWS_WITH(FoptdFromMoments({2, 1}, {1, 1, 0}, 0, 1, "the lead"),
                    Contains("the lead") && Contains("one pole at s = 0") && Contains("< 0"));
  // Two integrators.
  CHECK_THROWS_WITH(FoptdFromMoments({1.0}, {1, 0, 0}, 0, 1, "the inertia"),
                    Contains("the inertia") && Contains("double integrator") &&
                        Contains("self-regulating") && Contains("integrating one"));
  // Lightly damped poles: T^2 = G''(0)/G(0) - T_ar^2 < 0.
  CHECK_THROWS_WITH(FoptdFromMoments({1.0}, {1, 0.2, 1}, 0, 1, "the resonance"),
                    Contains("the resonance") && Contains("T^2") && Contains("not FOPTD-like"));
  // A lead (1 + 0.5 s)/(1 + 2 s): T = sqrt(3.75) > T_ar = 1.5, so L < 0.
  CHECK_THROWS_WITH(FoptdFromMoments({0.5, 1}, {2, 1}, 0, 1, "the lead"),
                    Contains("the lead") && Contains("L = T_ar - T") && Contains("< 0"));
  // A zero at s = 0.
  CHECK_THROWS_WITH(FoptdFromMoments({1, 0}, {2, 1}, 0, 1), Contains("G(0) = 0"));
}

TEST_CASE("foptd: the step-response moments of the lti plant agree with the analytic ones",
          "[tune][foptd]") {
  SECTION("1/(20s+1)^3") {
    const Scenario s = LtiPlant("num = [1.0]\nden = [8000.0, 1200.0, 60.0, 1.0]", 200);
    const std::vector<FoptdIdentification> ids = IdentifyFoptd(s, Options({"foptd=step"}));
    REQUIRE(ids.size() == 1);
    const FoptdIdentification& id = ids[0];
    CHECK(id.method == "step");
    CHECK(id.measurement == "y/plant/output");
    CHECK(id.command == "u/plant/input");
    CHECK(id.runs == 2);  // 200 s is too short to settle to 1e-6; 800 s is long enough
    const FoptdModel exact = FoptdFromMoments({1.0}, {8000, 1200, 60, 1}, 0, 1);
    // Samples every 10 ms, the trapezoidal rule and a response settled to 1e-6 of its change:
    // agreement to 1e-6 (relative) or better.
    CHECK(id.model.k == Approx(exact.k).epsilon(1e-6));
    CHECK(id.model.t == Approx(exact.t).epsilon(1e-6));
    CHECK(id.model.l == Approx(exact.l).epsilon(1e-6));
    // The auto method on an lti plant is the exact one.
    const FoptdIdentification m = IdentifyFoptd(s, Options({})).front();
    CHECK(m.method == "moments");
    CHECK(std::abs(m.model.t - exact.t) < 1e-12);
  }
  SECTION("an exact FOPTD plant with a dead time and a controller latency") {
    Scenario s = LtiPlant("num = [2.0]\nden = [20.0, 1.0]\ndelay = 20.0", 400);
    s.controller.delay_steps = 50;  // 0.5 s of latency, part of the loop's dead time
    const FoptdIdentification step = IdentifyFoptd(s, Options({"foptd=step"})).front();
    const FoptdIdentification moments = IdentifyFoptd(s, Options({"foptd=moments"})).front();
    CHECK(moments.latency == Approx(0.5).epsilon(1e-12));
    CHECK(std::abs(moments.model.l - 20.5) < 1e-12);
    CHECK(std::abs(moments.model.t - 20) < 1e-12);
    CHECK(std::abs(moments.model.k - 2) < 1e-14);
    CHECK(step.model.k == Approx(2).epsilon(1e-6));
    CHECK(step.model.t == Approx(20).epsilon(1e-5));
    CHECK(step.model.l == Approx(20.5).epsilon(1e-5));
  }
}

TEST_CASE("foptd: the step identification runs on a multibody model too", "[tune][foptd]") {
  // The shipped mass-spring cart made overdamped (c = 100 N s/m, k = 100 N/m, m = 1 kg: poles
  // -1.01 and -98.99 1/s) with an exact encoder: x/F = 1/(m s^2 + c s + k).
  const std::string file =
      std::string(LB_SOURCE_DIR) + "/bench/scenarios/mass_spring_pid_step.toml";
  const FoptdModel exact = FoptdFromMoments({1.0}, {1, 100, 100}, 0, 1);
  const UltimateGainOptions o = Options({"foptd_step=10"});  // auto: not lti, so step
  const std::vector<std::string> set = {"model.params.damping=100",
                                        "model.params.encoder_counts=0"};
  std::vector<std::string> reference = set;
  reference.push_back("physics.engine=reference");
  const FoptdIdentification exact_engine = IdentifyFoptd(LoadScenario(file, reference), o).front();
  CHECK(exact_engine.method == "step");
  CHECK(exact_engine.command == "u/cart/force");
  // The analytic engine (exact samples every 1 ms): 1e-5.
  CHECK(exact_engine.model.k == Approx(exact.k).epsilon(1e-6));
  CHECK(exact_engine.model.t == Approx(exact.t).epsilon(1e-5));
  CHECK(exact_engine.model.l == Approx(exact.l).epsilon(1e-5));
  // Bullet (first order in its 0.25 ms step): T to 1e-3, the small L = 10 ms to 5 %.
  std::vector<std::string> bullet = set;
  bullet.push_back("physics.engine=bullet");
  const FoptdIdentification b = IdentifyFoptd(LoadScenario(file, bullet), o).front();
  CHECK(b.model.k == Approx(exact.k).epsilon(1e-4));
  CHECK(b.model.t == Approx(exact.t).epsilon(1e-3));
  CHECK(b.model.l == Approx(exact.l).epsilon(0.05));
}

TEST_CASE("foptd: an integrating plant gets the integrating model, by moments and by step",
          "[tune][foptd]") {
  // G = 2 e^{-0.5 s}/(s (3 s + 1)): the rate 2 e^{-0.5 s}/(3 s + 1) has static gain 2 and first
  // moment 0.5 + 3 s, so the ramp's asymptote is 2 (t - 3.5) per unit step.
  const FoptdModel m = FoptdFromMoments({2.0}, {3, 1, 0}, 0.5, 1);
  CHECK(m.integrating);
  CHECK(std::abs(m.k - 2) < 1e-14);
  CHECK(std::abs(m.l - 3.5) < 1e-14);
  CHECK(m.t == 0);
  const Scenario s = LtiPlant("num = [2.0]\nden = [3.0, 1.0, 0.0]\ndelay = 0.5", 50);
  const FoptdIdentification moments = IdentifyFoptd(s, Options({})).front();
  CHECK(moments.method == "moments");
  CHECK(moments.model.integrating);
  CHECK_THAT(moments.note, Contains("one pole at s = 0"));
  const FoptdIdentification step = IdentifyFoptd(s, Options({"foptd=step"})).front();
  CHECK(step.model.integrating);
  // At 50 s the slope over the last quarter still changes by ~e^{-37/3} ~ 4e-6: one longer run.
  CHECK(step.runs == 2);
  CHECK(RampSlopeChange({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, {1, 3, 5, 7, 9, 11, 13, 15, 17, 19}) == 0);
  CHECK(step.model.k == Approx(2).epsilon(1e-6));
  CHECK(step.model.l == Approx(3.5).epsilon(1e-6));
  CHECK_THAT(step.note, Contains("integrating") && Contains("slope"));
  // The same from FoptdFromStepResponse on the closed form, sampled every 1 ms for 120 s.
  std::vector<double> t, y;
  for (int i = 0; i <= 120000; ++i) {
    const double ti = i * 1e-3, tau = std::max(0.0, ti - 0.5);
    t.push_back(ti);
    y.push_back(3 * 2 * (tau - 3 * (1 - std::exp(-tau / 3))));  // step 3
  }
  const FoptdModel fit = FoptdFromStepResponse(t, y, 3, "closed form", true);
  CHECK(fit.k == Approx(2).epsilon(1e-8));
  CHECK(fit.l == Approx(3.5).epsilon(1e-7));
}

TEST_CASE("foptd: what neither settles nor ramps with a lag has no model", "[tune][foptd]") {
  // A pure integrator ramps from the start: L = 0 divides the rules' gains by zero.
  const Scenario integrator = LtiPlant("num = [1.0]\nden = [1.0, 0.0]", 50);
  CHECK_THROWS_WITH(IdentifyFoptd(integrator, Options({"foptd=step"})),
                    Contains("y/plant/output") && Contains("L = ") && Contains("pure integrator"));
  CHECK_THROWS_WITH(IdentifyFoptd(integrator, Options({})), Contains("pure integrator"));
  // A double integrator: its rate ramps. The moments name it; the step experiment says what
  // it saw and how to close an inner rate loop.
  CHECK_THROWS_WITH(FoptdFromMoments({1.0}, {1, 0, 0}, 0, 1),
                    Contains("double integrator") && Contains("D'(0) = 0"));
  const Scenario inertia = LtiPlant("num = [1.0]\nden = [2.0, 0.0, 0.0]\ndelay = 0.1", 20);
  CHECK_THROWS_WITH(IdentifyFoptd(inertia, Options({"foptd=step", "max_duration=80"})),
                    Contains("y/plant/output") && Contains("u/plant/input") &&
                        Contains("still moving") && Contains("double integrator") &&
                        Contains("tune.foptd_damping") && Contains("self-regulating"));
  // A zero step identifies nothing.
  CHECK_THROWS_WITH(Options({"foptd_step=0"}), Contains("tune.foptd_step = 0"));
  // The inner loop is the step experiment's.
  CHECK_THROWS_WITH(Options({"foptd=moments", "foptd_damping=1"}),
                    Contains("tune.foptd_damping") && Contains("tune.foptd = moments"));
}

TEST_CASE("foptd: a free inertia is identified inside an inner rate loop, kept in the PID",
          "[tune][foptd]") {
  // 1/(2 s^2) with a 0.1 s dead time inside the inner loop u = step - D dy/dt (D = 4): the rate
  // responds as R(s) = e^{-0.1 s}/(2 s + 4 e^{-0.1 s}), so k = R(0) = 1/D = 0.25 /s and
  // L = -R'(0)/R(0) = 0.1 + (2 - 4 * 0.1)/4 = J/D = 0.5 s (the delay in the loop cancels to
  // first order), up to the lag of order h of the sampled, held loop (h = 1 ms).
  const Scenario inertia = LtiPlant("num = [1.0]\nden = [2.0, 0.0, 0.0]\ndelay = 0.1", 20, 1e-3);
  const FoptdIdentification id =
      IdentifyFoptd(inertia, Options({"foptd_damping=4"})).front();  // auto: step, not moments
  CHECK(id.method == "step");
  CHECK(id.damping == 4);
  CHECK(id.model.integrating);
  CHECK(id.model.k == Approx(0.25).epsilon(1e-6));
  CHECK(id.model.l == Approx(0.5).epsilon(2e-3));
  CHECK_THAT(id.note, Contains("inner-loop (tune.foptd_damping = 4)"));
  // The tuned PID: the rule's settings with D/K added to T_d.
  const PidTuning t = TunePid(inertia, "zn_step", Options({"foptd_damping=4"}));
  REQUIRE(t.gains.size() == 1);
  const double k = 1.2 / (id.model.k * id.model.l);
  CHECK(t.gains[0].k == Approx(k).epsilon(1e-12));
  CHECK(t.gains[0].ti == Approx(2 * id.model.l).epsilon(1e-12));
  CHECK(t.gains[0].td == Approx(id.model.l / 2 + 4 / k).epsilon(1e-12));
  // The closed loop on the free inertia is stable: s^3 2 + K T_d s^2 + K s + K/T_i (Routh:
  // a2 a1 > a3 a0), with margin.
  const double a2 = k * t.gains[0].td, a1 = k, a0 = k / t.gains[0].ti;
  CHECK(a2 * a1 > 2 * a0 * 2);
  CHECK(id.warning.empty());  // the 0.1 s dead time is small beside J/D = 0.5 s
  // The rule as applied: GPM's P limit with the damping kept is a PD.
  const RuleForm gpm = RuleFormFor(FindPidRule("gpm"), id.model, 4);
  CHECK(gpm.limit);
  CHECK(gpm.structure == "PD");
  CHECK_THAT(gpm.formula, Contains("T_d + D/K"));
  CHECK(RuleFormFor(FindPidRule("zn_step"), id.model, 0).structure == "PID");
  // Progress: one line per run that did not conclude.
  std::vector<std::string> lines;
  const FoptdIdentification again =
      IdentifyFoptd(inertia, Options({"foptd_damping=4"}), [&](const std::string& l) {
        lines.push_back(l);
      }).front();
  CHECK(lines.size() == static_cast<size_t>(again.runs - 1));
  if (!lines.empty()) CHECK_THAT(lines.front(), Contains("step run 1") && Contains("next"));
}

TEST_CASE("foptd: an inner loop that hides the plant's dead time warns, one that rings is refused",
          "[tune][foptd]") {
  // 1/s^2 (J = 1) with a dead time tau inside the loop, D = 2: the rate's moments give
  // T^2 = (J/D)^2 - 2 tau J/D: tau = 0.2 s -> T = 0.224 s and a dead time 0.276 s inside the loop
  // (the asymptote still says J/D = 0.5 s); tau = 0.5 s -> T^2 < 0, the loop rings.
  const FoptdIdentification hidden =
      IdentifyFoptd(LtiPlant("num = [1.0]\nden = [1.0, 0.0, 0.0]\ndelay = 0.2", 20, 1e-3),
                    Options({"foptd_damping=2"}))
          .front();
  CHECK(hidden.model.l == Approx(0.5).epsilon(3e-3));
  CHECK_THAT(hidden.warning, Contains("hides a dead time") && Contains("a smaller D"));
  CHECK_THAT(hidden.note, Contains("the rate: a lag"));
  CHECK_THROWS_WITH(
      IdentifyFoptd(LtiPlant("num = [1.0]\nden = [1.0, 0.0, 0.0]\ndelay = 0.5", 20, 1e-3),
                    Options({"foptd_damping=2"})),
      Contains("the rate oscillates") && Contains("smaller tune.foptd_damping"));
}

TEST_CASE("foptd: each rule on an integrating model is its FOPTD formula's limit T -> inf",
          "[tune][foptd]") {
  // k e^{-Ls}/(Ts+1) with k/T = k_v fixed: at T = 1e9 L the FOPTD settings agree with the
  // integrating ones to ~L/T (an absent integral, T_i = 0, is the limit of 1/T_i -> 0).
  const double kv = 0.7, l = 0.3;
  FoptdModel integrating;
  integrating.integrating = true;
  integrating.k = kv;
  integrating.l = l;
  const double big = 1e9 * l;
  const FoptdModel near{kv * big, big, l};
  for (const char* rule : {"zn_step", "chr", "cohen_coon", "imc", "gpm"}) {
    INFO(rule);
    const PidGains a = PidGainsFromFoptd(rule, integrating);
    const PidGains b = PidGainsFromFoptd(rule, near);
    CHECK(a.k == Approx(b.k).epsilon(1e-6));
    CHECK(a.td == Approx(b.td).epsilon(1e-6));
    if (a.ti == 0) {
      CHECK(l / b.ti < 1e-6);  // the FOPTD T_i grows with T
    } else {
      CHECK(a.ti == Approx(b.ti).epsilon(1e-6));
    }
  }
  // Written out: Z-N's reaction curve, and the GPM P that has both margins.
  CHECK(PidGainsFromFoptd("zn_step", integrating).k == Approx(1.2 / (kv * l)).epsilon(1e-15));
  const PidGains gpm = PidGainsFromFoptd("gpm", integrating);
  CHECK(gpm.ti == 0);
  CHECK(gpm.k == Approx(kPi / (6 * kv * l)).epsilon(1e-14));
  // On kv e^{-Ls}/s the P loop crosses -180 deg at w = pi/(2L), where |L(jw)| = 1/3, and unity
  // at w = K kv, where the phase margin is pi/2 - K kv L = 60 deg.
  CHECK(gpm.k * kv / (kPi / (2 * l)) == Approx(1.0 / 3).epsilon(1e-14));
  CHECK(kPi / 2 - gpm.k * kv * l == Approx(kPi / 3).epsilon(1e-14));
  // IST2E has no limit: refused, naming the rules that have one.
  CHECK_THROWS_WITH(PidGainsFromFoptd("ist2e", integrating),
                    Contains("no integrating form") && Contains("zn_step"));
  // The rule's description names the limit's structure.
  CHECK_THAT(DescribeRule(FindPidRule("chr"), integrating), Contains("PD") && Contains("limit"));
}

TEST_CASE("foptd: each rule's settings at one FOPTD point, formulas written out here",
          "[tune][foptd]") {
  const double k = 2, t = 30, l = 12;  // L/T = 0.4, inside every rule's range
  const FoptdModel m{k, t, l};
  struct Row {
    const char* rule;
    double kp, ti, td;
  };
  const double tf = -1.7385e-5 * l * l * l + 3.0807e-3 * l * l + 0.3376 * l + 5.64;
  const double r = l / t;
  const double wp = (3 * kPi / 3 + 0.5 * kPi * 3 * 2) / (8 * l);
  const Row rows[] = {
      {"zn_step", 1.2 * t / (k * l), 2 * l, l / 2},
      {"chr", 0.6 * t / (k * l), t, l / 2},
      {"cohen_coon", 1.35 * t / (k * l) * (1 + 0.18 * l / t),
       (0.5 * l + 2.5 * t) / (0.61 * l + t) * l, 0.37 * t / (0.19 * l + t) * l},
      {"imc", (0.5 * l + t) / (k * (l + tf)), t + l / 2, l * t / (l + 2 * t)},
      {"ist2e", 0.968 / k * std::pow(r, -0.904), t / (0.977 - 0.253 * r),
       0.316 * t * std::pow(r, 0.892)},
      {"gpm", wp * t / (3 * k), 1 / (2 * wp - 4 * wp * wp * l / kPi + 1 / t), 0},
  };
  CHECK(FoptdPidRules().size() == std::size(rows));
  for (const Row& row : rows) {
    INFO(row.rule);
    const PidRule& rule = FindPidRule(row.rule);
    CHECK(rule.kind == PidRuleKind::kFoptd);
    CHECK_FALSE(rule.source.empty());
    std::string warning = "unset";
    const PidGains g = PidGainsFromFoptd(rule, m, &warning);
    if (row.rule == std::string("imc") && l < 18) {
      // Below the chapter's dead times the T_f fit's 5.64 s dominates: said.
      CHECK_THAT(warning, Contains("imc: L = ") && Contains("T_f fit of eq. (8)"));
    } else {
      CHECK(warning.empty());
    }
    CHECK(g.k == Approx(row.kp).epsilon(1e-12));
    CHECK(g.ti == Approx(row.ti).epsilon(1e-12));
    CHECK(g.td == Approx(row.td).margin(1e-12));
    // The chapter's controller: 1-DOF, derivative on the measurement, no filter.
    CHECK(g.b == 1);
    CHECK(g.c == 0);
    CHECK(std::isinf(g.n));
    // Not an ultimate-gain rule.
    CHECK_THROWS_WITH(PidGainsFromRule(rule, 8, 4), Contains("FOPTD") && Contains("zn_classic"));
  }
  // GPM at A_m = 3, Phi_m = 60 deg: w_p L = pi/2, so T_i = T exactly and K = pi T/(6 k L).
  CHECK(PidGainsFromFoptd("gpm", m).ti == Approx(t).epsilon(1e-12));
  CHECK(PidGainsFromFoptd("gpm", m).k == Approx(kPi * t / (6 * k * l)).epsilon(1e-12));
  CHECK(FindPidRule("gpm").structure == "PI");
  // An ultimate-gain rule is not a FOPTD rule.
  CHECK_THROWS_WITH(PidGainsFromFoptd("zn", m), Contains("ultimate gain") && Contains("imc"));
  // The one table: an unknown rule lists every rule of both kinds.
  CHECK_THROWS_WITH(FindPidRule("pole_assignment"), Contains("zn_classic") && Contains("tl_pi") &&
                                                        Contains("zn_step") && Contains("chr") &&
                                                        Contains("cohen_coon") && Contains("imc") &&
                                                        Contains("ist2e") && Contains("gpm"));
  CHECK(PidRuleNames().size() == PidRules().size() + FoptdPidRules().size());
}

TEST_CASE("foptd: the IMC filter time of eq. (8)", "[tune][foptd]") {
  // -1.7385e-5 * 8000 + 3.0807e-3 * 400 + 0.3376 * 20 + 5.64
  CHECK(ImcFilterTime(20) == Approx(13.4852).epsilon(1e-12));
  CHECK(ImcFilterTime(200) == Approx(100).epsilon(1e-15));
  CHECK(ImcFilterTime(100) == Approx(-17.385 + 30.807 + 33.76 + 5.64).epsilon(1e-12));
  CHECK(ImcFilterTime(100.001) == Approx(50.0005).epsilon(1e-12));
  // The rule uses it: K = (0.5 L + T)/(k (L + T_f)) at L = 200, T = 20.
  CHECK(PidGainsFromFoptd("imc", FoptdModel{1, 20, 200}).k ==
        Approx((100.0 + 20) / (200 + 100)).epsilon(1e-12));
}

TEST_CASE("foptd: ist2e warns outside 0.1 <= L/T <= 1 and still returns the controller",
          "[tune][foptd]") {
  std::string w;
  PidGainsFromFoptd("ist2e", FoptdModel{1, 200, 20}, &w);  // L/T = 0.1
  CHECK(w.empty());
  PidGainsFromFoptd("ist2e", FoptdModel{1, 20, 20}, &w);  // L/T = 1
  CHECK(w.empty());
  const PidGains low = PidGainsFromFoptd("ist2e", FoptdModel{1, 200, 10}, &w);  // 0.05
  CHECK_THAT(w, Contains("L/T = 0.05") && Contains("outside 0.1 <= L/T <= 1"));
  CHECK(low.ti > 0);
  // L/T = 10 (the L > T point of Table 2): T_i = T/(0.977 - 2.53) < 0.
  const PidGains high = PidGainsFromFoptd("ist2e", FoptdModel{1, 20, 200}, &w);
  CHECK_THAT(w, Contains("L/T = 10") && Contains("outside") && Contains("wrong sign"));
  CHECK(high.ti == Approx(20 / (0.977 - 2.53)).epsilon(1e-12));
  // Written in the parallel form (the standard form has no T_i < 0): the same law.
  FoptdIdentification id;
  id.reference = "r/plant/output";
  id.measurement = "y/plant/output";
  id.command = "u/plant/input";
  const PidParams p = TunedPidParams(std::vector<FoptdIdentification>{id}, {high});
  REQUIRE(p.Parallel());
  CHECK(p.kp[0] == Approx(high.k).epsilon(1e-11));
  CHECK(p.ki[0] == Approx(high.k / high.ti).epsilon(1e-11));
  CHECK(p.ki[0] < 0);
  CHECK(p.kd[0] == Approx(high.k * high.td).epsilon(1e-11));
  CHECK(p.anti_windup == "none");
}

/// Gain and phase margins of the loop PI(s) k e^{-Ls}/(Ts+1), from its frequency response:
/// phase crossover and gain crossover found by a log scan and bisection.
struct Margins {
  double gain, phase_deg;
};
Margins LoopMargins(const FoptdModel& m, const PidGains& g) {
  const auto loop = [&](double w) {
    const std::complex<double> s(0, w);
    const std::complex<double> c = g.k * (1.0 + 1.0 / (g.ti * s) + g.td * s);
    return c * m.k * std::exp(-m.l * s) / (m.t * s + 1.0);
  };
  // Continuous (unwrapped) phase: PI lag, dead time, first-order lag.
  const auto phase = [&](double w) {
    return -std::atan(1 / (w * g.ti)) - w * m.l - std::atan(w * m.t);
  };
  const auto bisect = [](auto f, double lo, double hi) {
    for (int i = 0; i < 200; ++i) {
      const double mid = std::sqrt(lo * hi);
      ((f(lo) > 0) == (f(mid) > 0) ? lo : hi) = mid;
    }
    return std::sqrt(lo * hi);
  };
  const auto first_crossing = [&](auto f) {
    double w = 1e-6 / m.l;
    for (; w < 1e3 / m.l; w *= 1.01) {
      if ((f(w) > 0) != (f(w * 1.01) > 0)) return bisect(f, w, w * 1.01);
    }
    FAIL("no crossing");
    return 0.0;
  };
  const double wp = first_crossing([&](double w) { return phase(w) + kPi; });
  const double wg = first_crossing([&](double w) { return std::abs(loop(w)) - 1; });
  return {1 / std::abs(loop(wp)), 180 + phase(wg) * 180 / kPi};
}

TEST_CASE("foptd: the GPM PI gives the gain and phase margins it is designed for",
          "[tune][foptd]") {
  // A_m = 3, Phi_m = 60 deg: T_i = T cancels the lag, the loop is (pi/(6L)) e^{-Ls}/s, and the
  // Ho-Hang-Cao approximations are exact: GM = 3 and PM = 60 deg at every L/T.
  for (const FoptdModel& m : {FoptdModel{1, 200, 20}, FoptdModel{1, 20, 20}, FoptdModel{1, 20, 200},
                              FoptdModel{2.5, 7, 3}}) {
    INFO("L/T = " << m.l / m.t);
    const Margins mg = LoopMargins(m, PidGainsFromFoptd("gpm", m));
    CHECK(mg.gain == Approx(3).epsilon(1e-9));
    CHECK(mg.phase_deg == Approx(60).epsilon(1e-9));
  }
  // The formulas rest on arctan x ~ pi x/4 (|x| <= 1) and pi/2 - pi/(4x) (x > 1). They are
  // exact whenever w_p L = pi/2, i.e. Phi_m = (pi/2)(1 - 1/A_m) (3 and 60 deg, 2 and 45 deg);
  // elsewhere approximate. A_m = 4, Phi_m = 60 deg at the three Table 2 points gives
  // GM 3.960, 3.930, 4.061 and PM 58.15, 65.42, 67.84 deg (computed when this test was
  // written): within 2.5 % and 8 deg.
  for (const FoptdModel& m :
       {FoptdModel{1, 200, 20}, FoptdModel{1, 20, 20}, FoptdModel{1, 20, 200}}) {
    INFO("L/T = " << m.l / m.t);
    const Margins exact = LoopMargins(m, GpmPi(m, 2, kPi / 4));
    CHECK(exact.gain == Approx(2).epsilon(1e-9));
    CHECK(exact.phase_deg == Approx(45).epsilon(1e-9));
    const Margins mg = LoopMargins(m, GpmPi(m, 4, kPi / 3));
    INFO("GM " << mg.gain << " PM " << mg.phase_deg);
    CHECK(std::abs(mg.gain - 4) < 0.1);
    CHECK(std::abs(mg.phase_deg - 60) < 8);
    CHECK(std::abs(mg.phase_deg - 60) > 1);  // really approximate here
  }
}

TEST_CASE("foptd: TunePid and the tuner table run the FOPTD rules", "[tune][foptd]") {
  const Scenario s = LtiPlant("num = [1.0]\nden = [20.0, 1.0]\ndelay = 20.0", 300);
  const PidTuning t = TunePid(s, "imc", Options({}));
  REQUIRE(t.models.size() == 1);
  CHECK(t.results.empty());
  CHECK(t.models[0].method == "moments");
  CHECK(t.models[0].model.t == Approx(20).epsilon(1e-12));
  CHECK(t.models[0].model.l == Approx(20).epsilon(1e-12));
  const double tf = ImcFilterTime(20);
  CHECK(t.gains[0].k == Approx(30 / (20 + tf)).epsilon(1e-12));
  CHECK(t.params.k[0] == RoundTuned(t.gains[0].k));
  CHECK(std::isinf(t.params.n[0]));
  CHECK(t.params.c[0] == 0);
  const nlohmann::ordered_json j = PidTuneJson(s, t);
  CHECK(j["method"] == "foptd_moments");
  CHECK(j["foptd"]["method"] == "moments");
  CHECK(j["foptd"]["l"].get<double>() == Approx(20).epsilon(1e-12));
  CHECK(j["gains"]["n"] == "inf");
  CHECK(j["warning"] == "");
  CHECK(j["rule"]["name"] == "imc");

  // A study's entry: tune = "pid", rule = "ist2e", the model given (L/T = 10: the warning).
  const TunerEntry& pid = FindTuner("pid");
  TuneRequest request;
  request.scenario = &s;
  request.settings = {{"rule", "ist2e"}};
  request.options = {"foptd=given", "foptd_k=1", "foptd_t=20", "foptd_l=200"};
  std::vector<std::string> lines;
  request.progress = [&](const std::string& line) { lines.push_back(line); };
  const TuneOutcome out = pid.tune(request);
  CHECK(out.tuned.controller.type == "pid");
  CHECK_THAT(out.summary,
             Contains("FOPTD k e^(-Ls)/(Ts+1): k = 1, T = 20 s, L = 200 s (L/T = 10) (given)") &&
                 Contains("warning") && Contains("outside 0.1 <= L/T <= 1"));
  CHECK(out.json["foptd"]["method"] == "given");
  CHECK_THAT(out.json["warning"].get<std::string>(), Contains("L/T = 10"));
  REQUIRE(lines.size() == 1);
  CHECK_THAT(lines[0], Contains("warning"));
  // Every rule name the Monte Carlo study uses goes through the table.
  for (const char* rule : {"zn_step", "chr", "cohen_coon", "imc", "ist2e", "gpm"}) {
    INFO(rule);
    request.settings = {{"rule", rule}};
    request.options = {};
    CHECK(pid.tune(request).tuned.controller.type == "pid");
  }
}

TEST_CASE("foptd: bad FOPTD options name the key", "[tune][foptd]") {
  CHECK_THROWS_WITH(Options({"foptd=given", "foptd_k=1", "foptd_t=20"}),
                    Contains("tune.foptd = given") && Contains("missing: tune.foptd_l"));
  CHECK_THROWS_WITH(Options({"foptd=given", "foptd_k=1", "foptd_t=0", "foptd_l=3"}),
                    Contains("missing: tune.foptd_t"));
  CHECK_THROWS_WITH(Options({"foptd=given", "foptd_k=1", "foptd_t=-5", "foptd_l=3"}),
                    Contains("tune.foptd_t") && Contains("-5"));
  CHECK_THROWS_WITH(Options({"foptd_k=2"}),
                    Contains("tune.foptd_k = 2") && Contains("only used with tune.foptd = given"));
  CHECK_THROWS_WITH(Options({"foptd=guess"}), Contains("tune.foptd") && Contains("moments"));
  const Scenario s = LtiPlant("num = [1.0]\nden = [20.0, 1.0]\ndelay = 20.0", 300);
  CHECK_THROWS_WITH(TunePid(s, "zn", Options({"foptd=step"})),
                    Contains("tune.foptd = step") && Contains("imc"));
}

}  // namespace
}  // namespace lb
