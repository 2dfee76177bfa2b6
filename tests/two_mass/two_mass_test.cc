// The two-mass model (models/two_mass, Yakub et al. 2012) on every realisation (Bullet, ODE, the
// hand-derived reference): shaft ringing frequency, static twist, blocked-rotor current step
// against the closed form, LuGre stick and slip, encoder quantisation, the rate estimate,
// voltage saturation, channel names and auto-pairing, parameter errors.

#include "models/two_mass/two_mass.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/registry.h"

namespace lb {
namespace {

constexpr double kPi = std::numbers::pi;
const TwoMassParams kDefaults;

std::vector<std::string> Engines() { return ModelEngines(FindModel("two_mass")); }

/// One open-loop run: constant drive voltage and load torque.
struct RunSpec {
  std::string params;      ///< Lines of [model.params].
  double h = 1e-4;         ///< s
  double duration = 1.0;   ///< s
  double voltage = 0;      ///< V, r/motor/voltage (open loop)
  double load_torque = 0;  ///< N*m, w/load/torque
  double period = 1e-3;    ///< s, controller period
  double record = 0;       ///< s, record period (0 = h)
};

Recording Run(const RunSpec& r, const std::string& engine) {
  const std::string text = fmt::format(
      R"(name = "two_mass_test"
description = "test"
duration = {:.17g}
[physics]
engine = "{}"
step = {:.17g}
[model]
type = "two_mass"
[model.params]
{}
[controller]
type = "open_loop"
period = {:.17g}
[references."r/motor/voltage"]
type = "constant"
value = {:.17g}
[disturbances."w/load/torque"]
type = "constant"
value = {:.17g}
[record]
period = {:.17g}
)",
      r.duration, engine, r.h, r.params, r.period, r.voltage, r.load_torque,
      r.record > 0 ? r.record : r.h);
  const Scenario s = ParseScenario(text, "two_mass_test.toml");
  RunResult result = RunScenario(s, engine);
  REQUIRE_FALSE(result.diverged);
  return std::move(result.recording);
}

const std::vector<double>& Column(const Recording& rec, const std::string& name) {
  const int i = rec.Find(name);
  INFO("channel " << name);
  REQUIRE(i >= 0);
  return rec.columns[i];
}

/// Frequency (Hz) of an oscillation from its zero crossings (linear interpolation).
double FrequencyFromZeroCrossings(const std::vector<double>& t, const std::vector<double>& x) {
  std::vector<double> crossings;
  for (size_t k = 1; k < x.size(); ++k) {
    if ((x[k - 1] < 0) != (x[k] < 0)) {
      crossings.push_back(t[k - 1] + (t[k] - t[k - 1]) * x[k - 1] / (x[k - 1] - x[k]));
    }
  }
  REQUIRE(crossings.size() >= 6);
  // Two crossings per period.
  const double half_period =
      (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  return 1 / (2 * half_period);
}

// -------------------------------------------------------------------------------------------

TEST_CASE("two_mass: the unforced shaft rings at (1/2pi) sqrt(K_s (1/J_m + 1/J_l)) within 1 %",
          "[two_mass]") {
  // Friction, damping and back-EMF off: the free-free two-mass oscillator, started twisted.
  const std::string undamped =
      "friction = \"none\"\nshaft_damping = 0.0\nmotor_viscous = 0.0\nload_viscous = 0.0\n"
      "back_emf_constant = 0.0\nload_encoder_counts = 0\ninitial_angles = [0.01, 0.0]\n";
  struct Variant {
    const char* name;
    std::string extra;
    double ks, scale;
  };
  const std::vector<Variant> variants = {
      {"Table 1 (9.9 Hz)", "", 0.039, 1},
      {"40 Hz variant K_s = 0.634", "shaft_stiffness = 0.634\n", 0.634, 1},
      {"load inertia x10", "load_inertia_scale = 10.0\n", 0.039, 10},
  };
  for (const Variant& v : variants) {
    TwoMassParams p;
    p.shaft_stiffness = v.ks;
    p.load_inertia_scale = v.scale;
    const double f_formula = ShaftFrequencyHz(p);
    for (const std::string& engine : Engines()) {
      INFO(v.name << " on " << engine << ": formula " << f_formula << " Hz");
      RunSpec r;
      r.params = undamped + v.extra;
      const Recording rec = Run(r, engine);
      const std::vector<double>& qm = Column(rec, "x/motor/angle");
      const std::vector<double>& ql = Column(rec, "x/load/angle");
      std::vector<double> twist(qm.size());
      for (size_t k = 0; k < qm.size(); ++k) twist[k] = qm[k] - ql[k];
      const double f = FrequencyFromZeroCrossings(rec.time, twist);
      INFO("measured " << f << " Hz");
      CHECK(std::abs(f / f_formula - 1) < 0.01);
    }
  }
}

/// Damped shaft frequency (Hz): the complex pair of the linear 5-state model
/// (theta_m, theta_l, omega_m, omega_l, i) at V = 0, no Coulomb friction.
double DampedShaftFrequencyHz(const TwoMassParams& p) {
  const double jm = p.motor_inertia, jl = p.EffectiveLoadInertia(), ks = p.shaft_stiffness,
               bs = p.shaft_damping;
  Eigen::Matrix<double, 5, 5> a = Eigen::Matrix<double, 5, 5>::Zero();
  a(0, 2) = 1;
  a(1, 3) = 1;
  a.row(2) << -ks / jm, ks / jm, -(bs + p.motor_viscous) / jm, bs / jm, p.torque_constant / jm;
  a.row(3) << ks / jl, -ks / jl, bs / jl, -(bs + p.load_viscous) / jl, 0;
  a.row(4) << 0, 0, -p.back_emf_constant / p.inductance, 0, -p.resistance / p.inductance;
  Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(a);
  double im = 0;
  for (int k = 0; k < 5; ++k) im = std::max(im, es.eigenvalues()[k].imag());
  return im / (2 * kPi);
}

TEST_CASE("two_mass: with the default dampings the shaft rings at the damped eigenfrequency",
          "[two_mass]") {
  // The shorted winding (V = 0) damps the motor by K_t K_b / R = 3.1e-4 N*m*s/rad, 12 x B_s:
  // the ring is 1.6 % below the undamped formula, at the linear model's complex pair.
  const double fd = DampedShaftFrequencyHz(kDefaults);
  CHECK(fd / ShaftFrequencyHz(kDefaults) < 0.99);
  for (const std::string& engine : Engines()) {
    INFO(engine);
    RunSpec r;
    r.params = "friction = \"none\"\nload_encoder_counts = 0\ninitial_angles = [0.01, 0.0]\n";
    r.duration = 0.5;
    const Recording rec = Run(r, engine);
    const std::vector<double>& qm = Column(rec, "x/motor/angle");
    const std::vector<double>& ql = Column(rec, "x/load/angle");
    std::vector<double> twist(qm.size());
    for (size_t k = 0; k < qm.size(); ++k) twist[k] = qm[k] - ql[k];
    const double f = FrequencyFromZeroCrossings(rec.time, twist);
    INFO("measured " << f << " Hz, damped eigenfrequency " << fd << " Hz, undamped formula "
                     << ShaftFrequencyHz(kDefaults) << " Hz");
    CHECK(std::abs(f / fd - 1) < 0.002);
  }
}

TEST_CASE("two_mass: a load torque balanced by the motor at rest twists the shaft by tau/K_s",
          "[two_mass]") {
  // w/load/torque = +tau about +z on the load; the motor holds it with i = -tau/K_t, i.e.
  // V = -R tau / K_t at rest. Equilibrium: K_s (theta_m - theta_l) = -tau.
  const double tau = 0.01;
  for (const double ks : {0.039, 0.634}) {
    for (const std::string& engine : Engines()) {
      INFO("K_s = " << ks << " on " << engine);
      RunSpec r;
      r.params =
          fmt::format("friction = \"none\"\nload_encoder_counts = 0\nshaft_stiffness = {}\n", ks);
      r.duration = 3.0;
      r.voltage = -kDefaults.resistance * tau / kDefaults.torque_constant;
      r.load_torque = tau;
      r.record = 1e-3;
      const Recording rec = Run(r, engine);
      const size_t last = rec.rows() - 1;
      const double twist = Column(rec, "x/motor/angle")[last] - Column(rec, "x/load/angle")[last];
      INFO("twist " << twist << " rad, tau/K_s " << tau / ks);
      CHECK(std::abs(twist + tau / ks) < 1e-3 * tau / ks);
      CHECK(std::abs(Column(rec, "x/load/rate")[last]) < 1e-3);
      CHECK(std::abs(Column(rec, "x/motor/rate")[last]) < 1e-3);
      CHECK(std::abs(Column(rec, "x/motor/current")[last] + tau / kDefaults.torque_constant) <
            1e-4);
    }
  }
}

TEST_CASE("two_mass: blocked-rotor current step is (V/R)(1 - exp(-t R/L)), stable for h > L/R",
          "[two_mass]") {
  // Huge inertias block the rotor (the back-EMF stays below 1e-8 V).
  const double v = 6.0, r_ohm = kDefaults.resistance, tau_e = kDefaults.inductance / r_ohm;
  for (const double h : {1e-4, 5e-4}) {  // 5e-4 s > 2 L/R: explicit Euler would diverge
    for (const std::string& engine : Engines()) {
      INFO("h = " << h << " on " << engine);
      RunSpec r;
      r.params = "friction = \"none\"\nmotor_inertia = 1000.0\nload_inertia = 1000.0\n";
      r.h = h;
      r.period = h;
      r.duration = 40 * h;
      r.voltage = v;
      const Recording rec = Run(r, engine);
      const std::vector<double>& i = Column(rec, "x/motor/current");
      const std::vector<double>& effort = Column(rec, "x/motor/effort");
      double worst = 0, worst_effort = 0;
      for (size_t k = 1; k < rec.rows(); ++k) {
        const double t = rec.time[k];
        worst = std::max(worst, std::abs(i[k] - v / r_ohm * (1 - std::exp(-t / tau_e))));
        // The torque over the step ending at t is K_t times the step-average current.
        const double avg =
            v / r_ohm * (1 - tau_e / h * (std::exp(-(t - h) / tau_e) - std::exp(-t / tau_e)));
        worst_effort =
            std::max(worst_effort, std::abs(effort[k] - kDefaults.torque_constant * avg));
      }
      INFO("max current error " << worst << " A, effort error " << worst_effort << " N*m");
      CHECK(worst < 1e-6 * v / r_ohm);
      CHECK(worst_effort < 1e-6 * kDefaults.torque_constant * v / r_ohm);
    }
  }
}

TEST_CASE("two_mass: the drive voltage saturates at voltage_limit", "[two_mass]") {
  for (const std::string& engine : Engines()) {
    INFO(engine);
    RunSpec r;
    r.params = "friction = \"none\"\nmotor_inertia = 1000.0\nload_inertia = 1000.0\n";
    r.duration = 0.01;
    r.voltage = 30.0;
    const Recording rec = Run(r, engine);
    CHECK(Column(rec, "u/motor/voltage").back() == 30.0);  // the command as sent
    CHECK(std::abs(Column(rec, "x/motor/current").back() - 12.0 / kDefaults.resistance) < 1e-6);
  }
}

/// Velocity sign changes among samples with |v| above `floor` (rad/s).
int SignChanges(const std::vector<double>& v, size_t from, double floor) {
  int changes = 0, last = 0;
  for (size_t k = from; k < v.size(); ++k) {
    if (std::abs(v[k]) <= floor) continue;
    const int s = v[k] > 0 ? 1 : -1;
    if (last != 0 && s != last) ++changes;
    last = s;
  }
  return changes;
}

TEST_CASE("two_mass: LuGre holds the load below Fs without chatter and slips above it",
          "[two_mass]") {
  const double fs = kDefaults.load_static;
  for (const std::string& engine : Engines()) {
    INFO(engine);
    {
      RunSpec r;  // 0 V, load torque 0.8 Fs: stick
      r.params = "load_encoder_counts = 0\n";
      r.load_torque = 0.8 * fs;
      const Recording rec = Run(r, engine);
      const std::vector<double>& v = Column(rec, "x/load/rate");
      const std::vector<double>& q = Column(rec, "x/load/angle");
      const int changes = SignChanges(v, 0, 1e-6);
      INFO("stick: " << changes << " sign changes, final rate " << v.back() << " rad/s, angle "
                     << q.back() << " rad");
      CHECK(changes <= 2);               // a sign() model flips nearly every step
      CHECK(std::abs(v.back()) < 1e-5);  // at rest
      // Presliding only: below one encoder count.
      double worst = 0;
      for (double x : q) worst = std::max(worst, std::abs(x));
      CHECK(worst < 2 * kPi / 10000);
    }
    {
      RunSpec r;  // 0 V, load torque 1.5 Fs: slip
      r.params = "load_encoder_counts = 0\n";
      r.load_torque = 1.5 * fs;
      const Recording rec = Run(r, engine);
      const std::vector<double>& v = Column(rec, "x/load/rate");
      INFO("slip: final rate " << v.back() << " rad/s");
      CHECK(v.back() > 1.0);
      CHECK(SignChanges(v, 0, 1e-6) == 0);
    }
  }
}

TEST_CASE("two_mass: the load encoder reports whole counts of 2*pi/10000 (floor)", "[two_mass]") {
  const double res = 2 * kPi / 10000;
  for (const std::string& engine : Engines()) {
    INFO(engine);
    RunSpec r;
    r.duration = 0.3;
    r.voltage = 1.0;
    r.record = 1e-3;
    const Recording rec = Run(r, engine);
    const std::vector<double>& y = Column(rec, "y/load/angle");
    const std::vector<double>& x = Column(rec, "x/load/angle");
    std::vector<double> levels;
    for (size_t k = 0; k < rec.rows(); ++k) {
      const double n = y[k] / res;
      CHECK(std::abs(n - std::round(n)) < 1e-6);
      CHECK(x[k] - y[k] >= -1e-12);
      CHECK(x[k] - y[k] < res * (1 + 1e-9));
      if (levels.empty() || levels.back() != y[k]) levels.push_back(y[k]);
    }
    CHECK(levels.size() > 100);
  }
}

TEST_CASE("two_mass: y/load/rate is the backward difference of the encoder angle per sample",
          "[two_mass]") {
  for (const std::string& engine : Engines()) {
    INFO(engine);
    RunSpec r;
    r.params = "motor_encoder = true\nmotor_encoder_counts = 2000\n";
    r.duration = 0.3;
    r.voltage = 1.5;
    r.period = 2.5e-3;  // 25 physics steps per sample
    r.record = 2.5e-3;
    const Recording rec = Run(r, engine);
    for (const std::string e : {"load", "motor"}) {
      INFO(e);
      const double res = 2 * kPi / (e == "load" ? 10000 : 2000);
      const std::vector<double>& y = Column(rec, "y/" + e + "/angle");
      const std::vector<double>& rate = Column(rec, "y/" + e + "/rate");
      const std::vector<double>& x = Column(rec, "x/" + e + "/angle");
      CHECK(rate[0] == 0.0);  // no earlier sample
      double top = 0;
      for (size_t k = 1; k < rec.rows(); ++k) {
        const double expected = (y[k] - y[k - 1]) / r.period;
        CHECK(std::abs(rate[k] - expected) <= 1e-9 * (1 + std::abs(expected)));
        // Within one count per sample of the true mean rate over the sample.
        CHECK(std::abs(rate[k] - (x[k] - x[k - 1]) / r.period) <= res / r.period * (1 + 1e-9));
        top = std::max(top, rate[k]);
      }
      CHECK(top > 5.0);
    }
  }
}

TEST_CASE("two_mass: the rate estimate divides by the physics time since the last Measure",
          "[two_mass]") {
  const ModelEntry entry = FindModel("two_mass");
  toml::table params;
  params.insert("initial_rates", toml::array{3.0, 3.0});
  params.insert("friction", "none");
  const toml::table expanded = entry.expand(&params, "model.params", "test");
  for (const std::string& engine : Engines()) {
    INFO(engine);
    ModelBuild b;
    b.engine = engine;
    b.step = 1e-4;
    std::unique_ptr<Model> m = MakeModel(entry, expanded, b);
    const int iy = m->measurements().Find("y/load/angle");
    const int ir = m->measurements().Find("y/load/rate");
    REQUIRE(iy >= 0);
    REQUIRE(ir >= 0);
    Eigen::VectorXd y(m->measurements().size()), u = Eigen::VectorXd::Zero(1),
                                                 w = Eigen::VectorXd::Zero(1);
    m->Reset();
    m->Measure(y);
    CHECK(y[ir] == 0.0);
    const double y0 = y[iy];
    for (int k = 0; k < 7; ++k) m->Step(u, w, w);
    m->Measure(y);
    const double est = y[ir];
    CHECK(std::abs(est - (y[iy] - y0) / (7 * 1e-4)) < 1e-9);
    CHECK(est > 0);
    m->Measure(y);  // no step since: the estimate is repeated
    CHECK(y[ir] == est);
  }
}

TEST_CASE("two_mass: channels are the same on every engine, a load loop names its command",
          "[two_mass]") {
  const ModelEntry entry = FindModel("two_mass");
  const toml::table expanded = entry.expand(nullptr, "model.params", "test");
  std::vector<std::string> truth_names;
  for (const std::string& engine : Engines()) {
    INFO(engine);
    ModelBuild b;
    b.engine = engine;
    std::unique_ptr<Model> m = MakeModel(entry, expanded, b);
    REQUIRE(m->commands().size() == 1);
    CHECK(m->commands()[0].name == "u/motor/voltage");
    CHECK(m->commands()[0].unit == "V");
    CHECK(m->commands()[0].max == 12.0);
    CHECK(m->commands()[0].min == -12.0);
    CHECK(m->disturbances().Names() == "w/load/torque");
    CHECK(m->measurements().Names() == "y/load/angle, y/load/rate");
    CHECK(m->truth().Names() ==
          "x/motor/angle, x/motor/rate, x/load/angle, x/load/rate, x/motor/effort, "
          "x/motor/current");
    for (const Channel& c : m->truth().channels()) CHECK_FALSE(c.unit.empty());
    REQUIRE(m->spec() != nullptr);
    CHECK(m->spec()->bodies.size() == 2);
  }
  // The drive is named for what it drives (u/motor/voltage); a PID positioning the load names
  // its loop explicitly. Without the loop, pairing by element finds no command for the load
  // and says which commands exist.
  const std::string text = R"(name = "pair"
description = "auto-pairing"
duration = 0.05
[physics]
engine = "reference"
step = 1e-4
[model]
type = "two_mass"
[controller]
type = "pid"
period = 1e-3
[controller.params]
k = 5.0
loops = [{measurement = "y/load/angle", reference = "r/load/angle", command = "u/motor/voltage"}]
[references."r/load/angle"]
type = "step"
initial = 0.0
final = 0.1
)";
  {
    std::string unpaired = text;
    const size_t from = unpaired.find("loops = "), to = unpaired.find("[references");
    unpaired.erase(from, to - from);
    CHECK_THROWS_WITH(RunScenario(ParseScenario(unpaired, "pair.toml"), "reference"),
                      Catch::Contains("u/motor/voltage"));
  }
  for (const std::string& engine : Engines()) {
    INFO(engine);
    const Scenario s = ParseScenario(text, "pair.toml");
    const RunResult run = RunScenario(s, engine);
    CHECK_FALSE(run.diverged);
    // 5 V/rad * 0.1 rad = 0.5 V at the first sample.
    CHECK(Column(run.recording, "u/motor/voltage")[0] == Approx(0.5));
    CHECK(Column(run.recording, "x/load/angle").back() > 0);
  }
}

TEST_CASE("two_mass: Table 4 load variants and the 40 Hz variant", "[two_mass]") {
  TwoMassParams p;
  CHECK(ShaftFrequencyHz(p) == Approx(9.92).epsilon(2e-3));
  p.shaft_stiffness = 0.634;
  CHECK(ShaftFrequencyHz(p) == Approx(40.0).epsilon(1e-3));
  p.shaft_stiffness = 0.039;
  for (const double scale : {1.0, 2.0, 5.0, 10.0}) {
    p.load_inertia_scale = scale;
    const ModelSpec spec = BuildTwoMassSpec(p);
    CHECK(spec.bodies[1].inertia(2, 2) == Approx(24.17e-6 * scale));
    CHECK(spec.bodies[0].inertia(2, 2) == Approx(17.16e-6));
  }
}

void CheckError(const std::string& toml_text, const std::vector<std::string>& words) {
  INFO("params: " << toml_text);
  const toml::table t = toml::parse(std::string_view(toml_text), std::string_view("params.toml"));
  const ModelEntry entry = FindModel("two_mass");
  try {
    entry.expand(&t, "model.params", "params.toml");
    FAIL("no ConfigError");
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    INFO("message: " << msg);
    for (const std::string& w : words) CHECK(msg.find(w) != std::string::npos);
  }
}

TEST_CASE("two_mass: parameter errors name the key", "[two_mass]") {
  CheckError("load_inertia_scale = 0.0", {"model.params.load_inertia_scale", "params.toml:1"});
  CheckError("shaft_stiffness = -0.039", {"model.params.shaft_stiffness"});
  CheckError("resistance = 0.0", {"model.params.resistance"});
  CheckError("load_encoder_counts = -1", {"model.params.load_encoder_counts"});
  CheckError("load_static = 0.001", {"load_static", "load_coulomb"});
  CheckError("motor_static = 0.001", {"motor_static", "motor_coulomb"});
  CheckError("initial_angles = [0.1]", {"initial_angles"});
  CheckError("friction = \"sign\"", {"model.params.friction", "lugre", "none"});
  CheckError("Ks = 0.6", {"Ks", "shaft_stiffness"});  // unknown key lists the known ones
  CheckError("voltage_limit = \"12\"", {"model.params.voltage_limit"});
}

TEST_CASE("two_mass: the spec's JointEffortInput is validated", "[two_mass]") {
  ModelSpec spec = BuildTwoMassSpec(kDefaults);
  REQUIRE_NOTHROW(spec.Validate());
  for (ForceElement& f : spec.forces) {
    if (auto* t = std::get_if<JointEffortInput>(&f)) t->disturbance = "load/torque";
  }
  CHECK_THROWS_WITH(spec.Validate(), Catch::Contains("w/<element>/<quantity>"));
  for (ForceElement& f : spec.forces) {
    if (auto* t = std::get_if<JointEffortInput>(&f)) *t = JointEffortInput{2, "w/load/torque"};
  }
  CHECK_THROWS_WITH(spec.Validate(), Catch::Contains("joint effort input w/load/torque"));
}

}  // namespace
}  // namespace lb
