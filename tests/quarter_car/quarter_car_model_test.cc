// The quarter-car model (models/quarter_car, Senthilkumar 2012 ch. 4; the hydraulic actuator of
// Lin & Kanellakopoulos 1997) on Bullet and ODE through MakeModel / RunScenario: static
// equilibrium and the sag M g / K of the preloaded springs; the body and wheel-hop natural
// frequencies from free vibration against the 2x2 eigenproblem; the energy balance with the
// dampers (kinetic + potential + dissipated = initial, first order in h); the unilateral tyre
// never pulls and the wheel leaves the road on a large drop, the linear tyre pulls after the
// pothole; channels, parameter sets and the effective table.

#include "models/quarter_car/quarter_car.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/forces.h"
#include "models/kinematics.h"
#include "models/registry.h"

namespace lb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kG = 9.81;
const std::vector<std::string> kEngines = {"bullet", "ode"};

/// One open-loop run of the quarter car: `params` lines of [model.params], `road` the lines of
/// the w/road/height source table ("" = no road), no command (the actuator is off or u = 0).
Recording Run(const std::string& engine, const std::string& params, const std::string& road,
              double h, double duration, const std::string& references = "") {
  const std::string text = fmt::format(
      R"(name = "quarter_car_test"
description = "test"
duration = {:.17g}
[physics]
engine = "{}"
step = {:.17g}
[model]
type = "quarter_car"
[model.params]
{}
[controller]
type = "open_loop"
period = {:.17g}
{}
{}
[record]
period = {:.17g}
)",
      duration, engine, h, params, h, references,
      road.empty() ? std::string() : "[disturbances.\"w/road/height\"]\n" + road, h);
  const Scenario s = ParseScenario(text, "quarter_car_test.toml");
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

toml::table Expand(const std::string& params) {
  const toml::table given = toml::parse(params);
  return FindModel("quarter_car").expand(&given, "model.params", "test");
}

std::unique_ptr<MultibodyModel> Build(const std::string& engine, const std::string& params,
                                      double h) {
  ModelBuild b;
  b.engine = engine;
  b.step = h;
  std::unique_ptr<Model> model = MakeModel(FindModel("quarter_car"), Expand(params), b);
  auto* mb = dynamic_cast<MultibodyModel*>(model.get());
  REQUIRE(mb != nullptr);
  model.release();
  return std::unique_ptr<MultibodyModel>(mb);
}

/// The undamped modes of the 2-DOF car: M x'' + K x = 0 in (z_s, z_us).
struct Modes {
  Eigen::Vector2d hz;              // body, wheel hop (ascending)
  Eigen::Matrix2d shapes;          // columns: (z_s, z_us) mode shapes
};
Modes UndampedModes(const QuarterCarParams& p) {
  Eigen::Matrix2d m = Eigen::Vector2d(p.sprung_mass, p.unsprung_mass).asDiagonal();
  Eigen::Matrix2d k;
  k << p.suspension_stiffness, -p.suspension_stiffness, -p.suspension_stiffness,
      p.suspension_stiffness + p.tyre_stiffness;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d> es(k, m);
  Modes out;
  out.hz = es.eigenvalues().cwiseSqrt() / (2 * kPi);
  out.shapes = es.eigenvectors();
  return out;
}

/// The damped modes: eigenvalues of the 4x4 state matrix in (z_s, z_us, z_s', z_us').
Eigen::Vector4cd DampedEigenvalues(const QuarterCarParams& p) {
  Eigen::Matrix2d m = Eigen::Vector2d(p.sprung_mass, p.unsprung_mass).asDiagonal();
  Eigen::Matrix2d k, c;
  k << p.suspension_stiffness, -p.suspension_stiffness, -p.suspension_stiffness,
      p.suspension_stiffness + p.tyre_stiffness;
  c << p.suspension_damping, -p.suspension_damping, -p.suspension_damping,
      p.suspension_damping + p.tyre_damping;
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a.topRightCorner<2, 2>().setIdentity();
  a.bottomLeftCorner<2, 2>() = -m.inverse() * k;
  a.bottomRightCorner<2, 2>() = -m.inverse() * c;
  return Eigen::EigenSolver<Eigen::Matrix4d>(a).eigenvalues();
}

/// Zero crossings (linear interpolation) of x(t).
std::vector<double> ZeroCrossings(const std::vector<double>& t, const std::vector<double>& x) {
  std::vector<double> out;
  for (size_t k = 1; k < x.size(); ++k) {
    if ((x[k - 1] < 0) != (x[k] < 0)) {
      out.push_back(t[k - 1] + (t[k] - t[k - 1]) * x[k - 1] / (x[k - 1] - x[k]));
    }
  }
  return out;
}

double FrequencyFromCrossings(const std::vector<double>& crossings) {
  REQUIRE(crossings.size() >= 6);
  return 0.5 * static_cast<double>(crossings.size() - 1) /
         (crossings.back() - crossings.front());
}

// ---------------------------------------------------------------------------------------------

TEST_CASE("quarter_car: at static equilibrium nothing moves, and the preload is the sag M g / K",
          "[quarter_car]") {
  const QuarterCarParams p;
  const ModelSpec spec = BuildQuarterCarSpec(p);
  // The preloads: the spring rests are the static sags.
  const auto& tyre = std::get<DrivenSpring>(spec.forces[0]);
  const auto& spring = std::get<JointSpringDamper>(spec.forces[1]);
  CHECK(tyre.rest == Approx((p.sprung_mass + p.unsprung_mass) * kG / p.tyre_stiffness));
  CHECK(spring.rest == Approx(p.sprung_mass * kG / p.suspension_stiffness));
  CHECK(QuarterCarStaticTyreCompression(p) == Approx(tyre.rest));
  for (const std::string& engine : kEngines) {
    INFO(engine);
    for (const std::string actuator : {"none", "hydraulic", "ideal_force"}) {
      INFO("actuator " << actuator);
      // The actuator's command held at 0.
      const std::string command = actuator == "hydraulic"     ? "r/valve/input"
                                  : actuator == "ideal_force" ? "r/actuator/force"
                                                              : "";
      const std::string zero =
          command.empty() ? "" : "[references.\"" + command + "\"]\ntype = \"constant\"\nvalue = 0.0\n";
      const Recording rec =
          Run(engine, fmt::format("actuator = \"{}\"", actuator), "", 1e-3, 2.0, zero);
      for (const char* c : {"x/wheel/position", "x/suspension/position", "x/body/position",
                            "x/body/acceleration", "x/tyre/deflection"}) {
        INFO(c);
        for (double x : Column(rec, c)) REQUIRE(std::abs(x) < 1e-9);
      }
      // The tyre carries the whole car.
      for (double load : Column(rec, "x/tyre/load")) {
        REQUIRE(load == Approx(QuarterCarStaticTyreLoad(p)).epsilon(1e-12));
      }
    }
    // Released from where both springs are relaxed (the car lifted by the sags), with the
    // dampers on, it settles at q = 0: it sags by M_s g / K_s in the suspension and
    // (M_s + M_us) g / K_t in the tyre. (The bump stop is off: 0.175 m of sag is beyond it.)
    const double tyre_sag = (p.sprung_mass + p.unsprung_mass) * kG / p.tyre_stiffness;
    const double spring_sag = p.sprung_mass * kG / p.suspension_stiffness;
    const Recording rec = Run(engine,
                              fmt::format("actuator = \"none\"\nbump_stop = false\n"
                                          "initial_wheel_displacement = {:.17g}\n"
                                          "initial_body_displacement = {:.17g}",
                                          tyre_sag, tyre_sag + spring_sag),
                              "", 1e-3, 15.0);
    const std::vector<double>& travel = Column(rec, "x/suspension/position");
    const std::vector<double>& wheel = Column(rec, "x/wheel/position");
    CHECK(travel.front() == Approx(spring_sag));
    CHECK(wheel.front() == Approx(tyre_sag));
    CHECK(std::abs(travel.back()) < 1e-6);
    CHECK(std::abs(wheel.back()) < 1e-6);
  }
}

TEST_CASE("quarter_car: body and wheel-hop frequencies from free vibration match the 2x2 "
          "eigenproblem within 1 %",
          "[quarter_car]") {
  const QuarterCarParams p;
  const Modes modes = UndampedModes(p);
  // The chapter's modes (Senthilkumar 2012's set: 1.151 Hz and 9.284 Hz, the magnitudes of
  // the damped eigenvalues) follow from the same matrices with the dampers.
  const Eigen::Vector4cd lambda = DampedEigenvalues(p);
  std::vector<double> damped_hz;
  for (int i = 0; i < 4; ++i) {
    if (lambda[i].imag() > 0) damped_hz.push_back(std::abs(lambda[i]) / (2 * kPi));
  }
  REQUIRE(damped_hz.size() == 2);
  std::sort(damped_hz.begin(), damped_hz.end());
  INFO("undamped " << modes.hz[0] << ", " << modes.hz[1] << " Hz; damped |lambda| "
                   << damped_hz[0] << ", " << damped_hz[1] << " Hz");
  CHECK(damped_hz[0] == Approx(1.151).epsilon(1e-3));
  CHECK(damped_hz[1] == Approx(9.284).epsilon(1e-3));
  for (const std::string& engine : kEngines) {
    for (int mode = 0; mode < 2; ++mode) {
      INFO(engine << " mode " << mode);
      // Undamped, started in the mode shape (1 cm on the larger component): a pure mode.
      const Eigen::Vector2d shape = modes.shapes.col(mode) / modes.shapes.col(mode).cwiseAbs().maxCoeff();
      const Eigen::Vector2d x0 = 0.01 * shape;
      const Recording rec = Run(engine,
                                fmt::format("actuator = \"none\"\nsuspension_damping = 0.0\n"
                                            "initial_body_displacement = {:.17g}\n"
                                            "initial_wheel_displacement = {:.17g}",
                                            x0[0], x0[1]),
                                "", 1e-4, mode == 0 ? 6.0 : 1.0);
      // The mode's dominant coordinate: z_s in the body mode, z_us in the wheel hop.
      const std::string channel = mode == 0 ? "x/body/position" : "x/wheel/position";
      const double f = FrequencyFromCrossings(ZeroCrossings(rec.time, Column(rec, channel)));
      INFO("shape (z_s, z_us) = (" << shape[0] << ", " << shape[1] << "); measured " << f
                                   << " Hz on " << channel << ", expected " << modes.hz[mode]);
      CHECK(f == Approx(modes.hz[mode]).epsilon(0.01));
      // Measured to much better than the 1 % asked: the engines' phase error is O((omega h)^2).
      WARN(engine << " mode " << mode << ": " << f << " Hz measured, " << modes.hz[mode]
                  << " Hz expected, relative error " << (f / modes.hz[mode] - 1));
    }
  }
}

TEST_CASE("quarter_car: the damped body and wheel-hop modes (1.151 Hz, 9.284 Hz for the chapter "
          "set) from free vibration within 1 %",
          "[quarter_car]") {
  const QuarterCarParams p;
  Eigen::Matrix2d m = Eigen::Vector2d(p.sprung_mass, p.unsprung_mass).asDiagonal();
  Eigen::Matrix2d k, c;
  k << p.suspension_stiffness, -p.suspension_stiffness, -p.suspension_stiffness,
      p.suspension_stiffness + p.tyre_stiffness;
  c << p.suspension_damping, -p.suspension_damping, -p.suspension_damping, p.suspension_damping;
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a.topRightCorner<2, 2>().setIdentity();
  a.bottomLeftCorner<2, 2>() = -m.inverse() * k;
  a.bottomRightCorner<2, 2>() = -m.inverse() * c;
  Eigen::EigenSolver<Eigen::Matrix4d> es(a);
  // The two modes (eigenvalues with Im > 0), slower first.
  std::vector<int> modes;
  for (int i = 0; i < 4; ++i) {
    if (es.eigenvalues()[i].imag() > 0) modes.push_back(i);
  }
  REQUIRE(modes.size() == 2);
  if (std::abs(es.eigenvalues()[modes[0]]) > std::abs(es.eigenvalues()[modes[1]])) {
    std::swap(modes[0], modes[1]);
  }
  for (const std::string& engine : kEngines) {
    for (int mode = 0; mode < 2; ++mode) {
      const std::complex<double> lambda = es.eigenvalues()[modes[mode]];
      const Eigen::Vector4cd shape = es.eigenvectors().col(modes[mode]);
      // Started on the real part of the mode: x(t) = Re(shape e^{lambda t}), a damped
      // sinusoid in every coordinate. Coordinates (z_s, z_us, z_s', z_us').
      const int dominant = mode == 0 ? 0 : 1;
      const std::complex<double> scale = 0.01 / shape[dominant];
      const Eigen::Vector4d x0 = (shape * scale).real();
      const double h = 1e-4, duration = mode == 0 ? 4.0 : 0.5;
      auto model = Build(engine, "actuator = \"none\"", h);
      Eigen::VectorXd q(2), v(2);
      q << x0[1], x0[0] - x0[1];  // joints: z_us, z_s - z_us
      v << x0[3], x0[2] - x0[3];
      model->dynamics().Reset(q, v);
      std::vector<double> t, z;
      const int steps = static_cast<int>(std::round(duration / h));
      for (int n = 0; n <= steps; ++n) {
        if (n > 0) {
          const Eigen::VectorXd none = Eigen::VectorXd::Zero(1);
          model->dynamics().Step(Eigen::VectorXd::Zero(0), none, none);
        }
        model->dynamics().GetJointState(q, v);
        t.push_back(n * h);
        z.push_back(mode == 0 ? q[0] + q[1] : q[0]);
      }
      // Damped frequency from the zero crossings (pi / omega_d apart), decay from the peaks.
      const double fd = FrequencyFromCrossings(ZeroCrossings(t, z));
      std::vector<size_t> peaks;
      for (size_t i = 1; i + 1 < z.size(); ++i) {
        if (z[i] > 0 && z[i] > z[i - 1] && z[i] >= z[i + 1]) peaks.push_back(i);
      }
      REQUIRE(peaks.size() >= 2);
      const double sigma = std::log(z[peaks.back()] / z[peaks.front()]) /
                           (t[peaks.back()] - t[peaks.front()]);
      const double wd = 2 * kPi * fd;
      const double fn = std::sqrt(wd * wd + sigma * sigma) / (2 * kPi);
      const double zeta = -sigma / (2 * kPi * fn);
      const double fn_expected = std::abs(lambda) / (2 * kPi);
      const double zeta_expected = -lambda.real() / std::abs(lambda);
      INFO(engine << " mode " << mode << ": measured f_n " << fn << " Hz, zeta " << zeta
                  << "; eigenvalue " << fn_expected << " Hz, zeta " << zeta_expected);
      WARN(engine << " damped mode " << mode << ": f_n " << fn << " Hz (expected "
                  << fn_expected << "), zeta " << zeta << " (" << zeta_expected << ")");
      CHECK(fn == Approx(fn_expected).epsilon(0.01));
      CHECK(zeta == Approx(zeta_expected).epsilon(0.02));
    }
  }
}

TEST_CASE("quarter_car: with the dampers, kinetic + potential + dissipated energy stays the "
          "initial energy, first order in h",
          "[quarter_car]") {
  QuarterCarParams p;
  const double c_s = p.suspension_damping, c_t = 300;
  for (const std::string& engine : kEngines) {
    std::vector<double> errors;
    for (double h : {2e-4, 1e-4}) {
      INFO(engine << " h = " << h);
      auto model = Build(engine,
                         "actuator = \"none\"\nbump_stop = false\ntyre_damping = 300.0\n", h);
      const ModelSpec& spec = *model->spec();
      const SignalLayout disturbances = ForceDisturbanceLayout(spec);
      const ForceElements springs(spec, disturbances, h);
      const Eigen::VectorXd u = Eigen::VectorXd::Zero(0);
      const Eigen::VectorXd w = Eigen::VectorXd::Zero(disturbances.size());
      Eigen::VectorXd q(2), v(2), v_start(2);
      q << 0.01, 0.04;  // wheel 1 cm up, suspension extended 4 cm
      v << 0.3, -0.2;
      Dynamics& dynamics = model->dynamics();
      dynamics.Reset(q, v);
      const auto stored = [&] {
        return KineticEnergy(spec, q, v) + GravityPotential(spec, q) +
               springs.PotentialEnergy(q, w);
      };
      const double e0 = stored();
      const double motion = KineticEnergy(spec, q, v) +
                            0.5 * p.tyre_stiffness * q[0] * q[0] +
                            0.5 * p.suspension_stiffness * q[1] * q[1];  // J, the scale
      double dissipated = 0, worst = 0;
      const int steps = static_cast<int>(std::round(3.0 / h));
      for (int k = 0; k < steps; ++k) {
        v_start = v;
        dynamics.Step(u, w, w);
        dynamics.GetJointState(q, v);
        // The dampers act with the rates at the start of the step (the engines hold efforts
        // over a step): power c v_start . v_mid over the step.
        const double vm0 = 0.5 * (v_start[0] + v[0]), vm1 = 0.5 * (v_start[1] + v[1]);
        dissipated += h * (c_t * v_start[0] * vm0 + c_s * v_start[1] * vm1);
        worst = std::max(worst, std::abs(stored() + dissipated - e0));
      }
      // Most of the energy is gone after 3 s: the balance is tested, not the conservation.
      CHECK(dissipated > 0.8 * motion);
      errors.push_back(worst / motion);
    }
    INFO(engine << ": balance error / initial mechanical energy " << errors[0] << " at 2e-4 s, "
                << errors[1] << " at 1e-4 s");
    CHECK(errors[1] < 1e-2);
    CHECK(errors[0] / errors[1] > 2.0 * 0.8);
    CHECK(errors[0] / errors[1] < 2.0 * 1.2);
  }
}

TEST_CASE("quarter_car: the unilateral tyre never pulls and the wheel leaves the road on a large "
          "drop, the linear one pulls",
          "[quarter_car]") {
  const QuarterCarParams p;
  const double static_load = QuarterCarStaticTyreLoad(p);
  // The road drops 0.1 m at 0.2 s (five static tyre compressions): the wheel falls freely
  // until it meets the road again.
  const std::string drop = "type = \"step\"\ninitial = 0.0\nfinal = -0.1\nstart = 0.2\n";
  for (const std::string& engine : kEngines) {
    INFO(engine);
    const Recording rec = Run(engine, "actuator = \"none\"\ntyre_contact = \"unilateral\"\n"
                                      "tyre_damping = 500.0",
                              drop, 1e-4, 6.0);
    const std::vector<double>& load = Column(rec, "x/tyre/load");
    const std::vector<double>& deflection = Column(rec, "x/tyre/deflection");
    double airborne = 0, min_load = 1e9, max_gap = 0;
    for (size_t k = 0; k < load.size(); ++k) {
      min_load = std::min(min_load, load[k]);
      if (load[k] == 0) airborne += 1e-4;
      if (deflection[k] > QuarterCarStaticTyreCompression(p)) {
        CHECK(load[k] == 0);  // above the relaxed tyre: no contact, no force
      }
      max_gap = std::max(max_gap, deflection[k] - QuarterCarStaticTyreCompression(p));
    }
    INFO("airborne " << airborne << " s, largest gap " << max_gap << " m, min load " << min_load);
    CHECK(min_load >= 0);
    // Free fall of the wheel through the 0.1 m drop minus the tyre's relaxation takes
    // sqrt(2 * 0.08 / g) = 0.13 s at least (the suspension spring pushes it down too).
    CHECK(airborne > 0.05);
    CHECK(max_gap > 0.01);
    CHECK(load.back() == Approx(static_load).epsilon(1e-2));  // back on the road, settling
  }
  // The pothole (0.05 m step up at 1 s) on the chapter's linear tyre: the rebound exceeds the
  // static compression, so the tyre pulls (the chapter's car would leave the road).
  for (const std::string& engine : kEngines) {
    INFO(engine << ", pothole, linear tyre");
    const Recording rec = Run(engine, "actuator = \"none\"",
                              "type = \"step\"\ninitial = 0.0\nfinal = 0.05\nstart = 1.0\n", 1e-4,
                              2.0);
    double rebound = -1, min_load = 1e9;
    for (double d : Column(rec, "x/tyre/deflection")) rebound = std::max(rebound, d);
    for (double l : Column(rec, "x/tyre/load")) min_load = std::min(min_load, l);
    INFO("rebound peak " << rebound << " m, min load " << min_load << " N");
    CHECK(rebound > QuarterCarStaticTyreCompression(p));
    CHECK(min_load < 0);
  }
}

TEST_CASE("quarter_car: the bump stop engages beyond travel_limit and cuts the overtravel",
          "[quarter_car]") {
  // A 0.15 m step up of the road at 0.2 s (a crash): the passive suspension compresses to
  // 0.206 m; the stop (1e6 N/m beyond 0.08 m) cuts the overtravel from 0.126 m to 0.037 m
  // (measured, Bullet and ODE alike).
  const std::string step = "type = \"step\"\ninitial = 0.0\nfinal = 0.15\nstart = 0.2\n";
  for (const std::string& engine : kEngines) {
    INFO(engine);
    double peak[2] = {0, 0};
    for (int stop = 0; stop < 2; ++stop) {
      const Recording rec = Run(engine,
                                std::string("actuator = \"none\"\nbump_stop = ") +
                                    (stop ? "true" : "false"),
                                step, 1e-4, 1.5);
      for (double x : Column(rec, "x/suspension/position")) peak[stop] = std::max(peak[stop], -x);
    }
    INFO("peak compression without the stop " << peak[0] << " m, with it " << peak[1] << " m");
    CHECK(peak[0] > 0.1);
    CHECK(peak[1] > 0.08);
    CHECK(peak[1] - 0.08 < 0.5 * (peak[0] - 0.08));
  }
}

TEST_CASE("quarter_car: the hydraulic car's open-loop response to a held spool command",
          "[quarter_car][hydraulic]") {
  // Lin & Kanellakopoulos's set, at rest, no road, the spool command k_v u held from t = 0
  // (u = 0.1 and 1: 1e-4 m and 1e-3 m). Values from an error-controlled solver of the same
  // equations (models/quarter_car/README.md, "Open-loop check"), printed to 2-3 digits:
  // (t, z_s, z_us, P_L).
  struct Expected {
    double u, t, zs, zus, pl;
  };
  const std::vector<Expected> expected = {
      {0.1, 0.05, 2.0e-4, -5.5e-4, 4.49e5}, {0.1, 0.10, 1.24e-3, -9.1e-4, 6.31e5},
      {1.0, 0.05, 1.85e-3, -4.88e-3, 3.42e6}, {1.0, 0.10, 1.058e-2, -6.97e-3, 4.92e6}};
  for (const std::string& engine : kEngines) {
    for (double u : {0.1, 1.0}) {
      const double h = 1e-5;
      const std::string text = fmt::format(
          R"(name = "quarter_car_open_loop_check"
description = "test"
duration = 0.1
[physics]
engine = "{}"
step = {:.17g}
[model]
type = "quarter_car"
[model.params]
parameter_set = "lin_kanellakopoulos"
actuator = "hydraulic"
[controller]
type = "open_loop"
period = {:.17g}
[references."r/valve/input"]
type = "constant"
value = {:.17g}
[record]
period = 1e-3
)",
          engine, h, h, u);
      const RunResult run = RunScenario(ParseScenario(text, "check.toml"), engine);
      REQUIRE_FALSE(run.diverged);
      const Recording& rec = run.recording;
      for (const Expected& e : expected) {
        if (e.u != u) continue;
        const size_t k = static_cast<size_t>(std::llround(e.t / 1e-3));
        REQUIRE(std::abs(rec.time[k] - e.t) < 1e-9);
        const double zs = Column(rec, "x/body/position")[k];
        const double zus = Column(rec, "x/wheel/position")[k];
        const double pl = Column(rec, "x/suspension/pressure")[k];
        INFO(engine << " u = " << u << " at " << e.t << " s: z_s " << zs << " (" << e.zs
                    << "), z_us " << zus << " (" << e.zus << "), P_L " << pl << " (" << e.pl
                    << ")");
        WARN(engine << " u = " << u << " at " << e.t << " s: z_s " << zs << " (" << e.zs
                    << "), z_us " << zus << " (" << e.zus << "), P_L " << pl << " (" << e.pl
                    << ")");
        // The printed digits: 2 significant digits are +-2.5 % of 2.0e-4, 3 digits +-1 %.
        CHECK(zs == Approx(e.zs).epsilon(0.03));
        CHECK(zus == Approx(e.zus).epsilon(0.03));
        CHECK(pl == Approx(e.pl).epsilon(0.03));
      }
    }
  }
}

TEST_CASE("quarter_car: channels of the layout contract", "[quarter_car]") {
  struct Variant {
    std::string params;
    std::vector<std::string> commands;
    std::vector<std::string> extra_y, extra_x;
  };
  const std::vector<Variant> variants = {
      {"actuator = \"none\"", {}, {}, {}},
      {"actuator = \"ideal_force\"", {"u/actuator/force"}, {"y/actuator/force"},
       {"x/suspension/effort"}},
      {"actuator = \"hydraulic\"", {"u/valve/input"}, {"y/actuator/force", "y/valve/spool"},
       {"x/suspension/effort", "x/suspension/pressure", "x/suspension/spool",
        "x/suspension/flow"}},
      {"actuator = \"hydraulic\"\nforce_loop_gain = 1e-8", {"u/actuator/force"},
       {"y/actuator/force", "y/valve/spool"},
       {"x/suspension/effort", "x/suspension/pressure", "x/suspension/spool",
        "x/suspension/flow"}},
  };
  for (const Variant& v : variants) {
    INFO(v.params);
    auto model = Build("bullet", v.params, 1e-3);
    REQUIRE(model->commands().size() == static_cast<int>(v.commands.size()));
    for (size_t i = 0; i < v.commands.size(); ++i) CHECK(model->commands()[i].name == v.commands[i]);
    CHECK(model->disturbances().size() == 1);
    CHECK(model->disturbances()[0].name == "w/road/height");
    CHECK(model->disturbances()[0].unit == "m");
    std::vector<std::string> y = {"y/body/acceleration", "y/body/velocity", "y/wheel/velocity",
                                  "y/suspension/position", "y/tyre/deflection"};
    y.insert(y.end(), v.extra_y.begin(), v.extra_y.end());
    REQUIRE(model->measurements().size() == static_cast<int>(y.size()));
    for (const std::string& c : y) CHECK(model->measurements().Find(c) >= 0);
    std::vector<std::string> x = {"x/wheel/position", "x/wheel/velocity", "x/suspension/position",
                                  "x/suspension/velocity", "x/body/position", "x/body/velocity",
                                  "x/body/acceleration", "x/tyre/deflection", "x/tyre/load"};
    x.insert(x.end(), v.extra_x.begin(), v.extra_x.end());
    REQUIRE(model->truth().size() == static_cast<int>(x.size()));
    for (const std::string& c : x) {
      INFO(c);
      CHECK(model->truth().Find(c) >= 0);
    }
    // The model declares its metrics on channels it has.
    const auto metrics = FindModel("quarter_car").metrics(Expand(v.params));
    for (const ModelMetric& m : metrics) {
      INFO(m.name);
      CHECK(model->truth().Find(m.channel) >= 0);
      if (!m.channel2.empty()) CHECK(model->truth().Find(m.channel2) >= 0);
    }
    // 12 without an actuator, 3 actuator metrics, the supply power with the valve.
    const bool valve = v.params.find("hydraulic") != std::string::npos;
    CHECK(metrics.size() == (v.commands.empty() ? 12u : valve ? 16u : 15u));
  }
}

TEST_CASE("quarter_car: parameter sets start the table, keys given override them", "[quarter_car]") {
  const toml::table lin = Expand("parameter_set = \"lin_kanellakopoulos\"");
  const QuarterCarParams p = ParamsFromTable<QuarterCarParams>(lin);
  CHECK(p.sprung_mass == 290);
  CHECK(p.unsprung_mass == 59);
  CHECK(p.suspension_stiffness == 16812);
  CHECK(p.supply_pressure == 10342500);
  // The effective table holds every value and reads back to the same table.
  CHECK(lin["sprung_mass"].value<double>() == 290.0);
  CHECK(Expand(TomlToString(lin)) == lin);
  const QuarterCarParams q = ParamsFromTable<QuarterCarParams>(
      Expand("parameter_set = \"lin_kanellakopoulos\"\nsprung_mass = 250.0"));
  CHECK(q.sprung_mass == 250);
  CHECK(q.unsprung_mass == 59);
  CHECK_THROWS_WITH(Expand("parameter_set = \"sedan\""),
                    Catch::Contains("chapter") && Catch::Contains("lin_kanellakopoulos"));
  CHECK_THROWS_WITH(QuarterCarParameterSet("sedan"), Catch::Contains("lin_kanellakopoulos"));
}

}  // namespace
}  // namespace lb
