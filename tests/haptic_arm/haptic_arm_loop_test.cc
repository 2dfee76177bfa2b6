// The haptic arm in the loop (models/haptic_arm/README.md): the encoder-derived
// sensors against the closed form of Cavusoglu, Feygin & Tendick ("A critical
// study of the mechanical and electrical properties of the PHANToM haptic
// interface and improvements for high-performance control", Presence 11(6),
// 2002) at the quantised angles; the current amplifier and its
// continuous-torque limit; the velocity-source user's power and the sign change
// of the energy per cycle at K = 2 b / T (Colgate & Schenkel, "Passivity of a
// class of sampled-data systems: application to haptic interfaces", J. Robotic
// Systems 14(1), 1997); the wall with the simulated hand settling where the
// wall balances the hand.

#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/haptic_arm/haptic_arm.h"
#include "models/haptic_arm/haptic_arm_dynamics.h"

namespace lb {
namespace {

constexpr double kPi = std::numbers::pi;

std::string ScenarioPath(const std::string &name) {
  return std::string(LB_SOURCE_DIR) + "/bench/scenarios/" + name;
}

std::span<const double> Column(const Recording &rec, const std::string &name) {
  const int i = rec.Find(name);
  INFO("channel " << name);
  REQUIRE(i >= 0);
  return rec.columns[i];
}

/// The encoder reading of a joint angle (rad): floor-quantised to 2 pi /
/// (counts eta); exact when counts = 0.
double Quantise(double angle, int counts, double gear) {
  if (counts == 0)
    return angle;
  const double resolution = 2 * kPi / (counts * gear);
  return std::floor(angle / resolution) * resolution;
}

TEST_CASE("haptic_arm: the encoder-derived tip, Jacobian and gravity torque "
          "are the closed form "
          "at the encoder angles",
          "[haptic_arm][loop]") {
  // The reference realisation (on the parallelogram manifold) with gravity on,
  // the arm released at a few configurations; every recorded row is checked.
  const char *configurations[] = {"[0.0, 0.0, 0.0]", "[0.3, 0.2, -0.25]",
                                  "[-0.6, 0.7, 0.4]", "[0.8, -0.2, 0.9]"};
  for (const int counts : {4096, 0}) {
    for (const char *angles : configurations) {
      INFO("encoder_counts = " << counts << ", initial_angles = " << angles);
      const Scenario s = LoadScenario(
          ScenarioPath("haptic_arm_open_loop.toml"),
          {"duration=0.05", "record.period=1e-3", "model.params.gravity=9.81",
           fmt::format("model.params.encoder_counts={}", counts),
           fmt::format("model.params.initial_angles={}", angles)});
      const RunResult run = RunScenario(s, "reference");
      REQUIRE_FALSE(run.diverged);
      const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
      REQUIRE(p.encoder_counts == counts);
      const HapticArmParams d = HapticArmDynamicsParams(p);
      REQUIRE(d.g == 9.81);
      const Recording &rec = run.recording;
      REQUIRE(rec.rows() > 40);
      const char *axes[3] = {"x", "y", "z"};
      double worst = 0;
      bool quantisation_seen = false;
      for (size_t k = 0; k < rec.rows(); ++k) {
        Eigen::Vector3d truth, encoder;
        for (int j = 0; j < 3; ++j) {
          truth[j] = Column(rec, fmt::format("x/joint{}/angle", j + 1))[k];
          encoder[j] = Quantise(truth[j], counts, p.gear[j]);
          // The encoder channel itself reads the floor-quantised angle.
          REQUIRE(
              std::abs(Column(rec, fmt::format("y/joint{}/angle", j + 1))[k] -
                       encoder[j]) < 1e-12);
        }
        if ((encoder - truth).norm() > 1e-6)
          quantisation_seen = true;
        const Eigen::Vector3d tip = HapticArmTip(d, encoder);
        const Eigen::Matrix3d jac = HapticArmJacobian(d, encoder);
        const Eigen::Vector3d gravity = HapticArmGravity(d, encoder);
        for (int a = 0; a < 3; ++a) {
          const double e = std::abs(
              Column(rec, fmt::format("y/tip/{}", axes[a]))[k] - tip[a]);
          worst = std::max(worst, e);
          REQUIRE(e < 1e-9);
        }
        for (int a = 0; a < 3; ++a) {
          for (int j = 0; j < 3; ++j) {
            const double e =
                std::abs(Column(rec, fmt::format("y/tip/jacobian_{}_joint{}",
                                                 axes[a], j + 1))[k] -
                         jac(a, j));
            worst = std::max(worst, e);
            REQUIRE(e < 1e-9);
          }
        }
        for (int j = 0; j < 3; ++j) {
          const double e = std::abs(
              Column(rec, fmt::format("y/joint{}/gravity_torque", j + 1))[k] -
              gravity[j]);
          worst = std::max(worst, e);
          REQUIRE(e < 1e-9);
        }
      }
      INFO("worst deviation from the closed form " << worst);
      CHECK(worst < 1e-9);
      // With encoders the readings are at the quantised angles, not the true
      // ones (a quarter count at the tip is ~6 um, far above 1e-9): the check
      // above tells them apart.
      CHECK(quantisation_seen == (counts != 0));
    }
  }
}

TEST_CASE("haptic_arm: the current amplifier: i = clamp(u / (K_t eta), "
          "+-i_lim), effort K_t eta i",
          "[haptic_arm][loop]") {
  const double gears[3] = {13.3, 11.2, 11.2};
  const double kt = 0.0234;
  // The actuator truth of a row is the amplifier's state during the step that
  // led to it: the command held since the previous row (record period =
  // controller period here).
  SECTION("stall limit, the open-loop torques (tens of mN*m) pass unclipped") {
    const Scenario s = LoadScenario(ScenarioPath("haptic_arm_open_loop.toml"),
                                    {"duration=0.5", "record.period=1e-3"});
    const RunResult run = RunScenario(s, "bullet");
    REQUIRE_FALSE(run.diverged);
    const Recording &rec = run.recording;
    for (int j = 0; j < 3; ++j) {
      const std::string joint = fmt::format("joint{}", j + 1);
      const auto u = Column(rec, "u/" + joint + "/torque");
      const auto i = Column(rec, "x/" + joint + "/current");
      const auto effort = Column(rec, "x/" + joint + "/effort");
      double peak = 0;
      for (size_t k = 1; k < rec.rows(); ++k) {
        const double expected =
            std::clamp(u[k - 1] / (kt * gears[j]), -0.129 / kt, 0.129 / kt);
        REQUIRE(i[k] == Approx(expected).margin(1e-12));
        REQUIRE(effort[k] == Approx(kt * gears[j] * i[k]).margin(1e-12));
        peak = std::max(peak, std::abs(i[k]));
      }
      INFO(joint << ": peak current " << peak << " A");
      CHECK(peak > 0.5 * 0.003 /
                       (kt * gears[j])); // the commands do reach the amplifier
    }
  }
  SECTION("continuous limit: a command above 0.0286 eta saturates the effort "
          "at 0.0286 eta") {
    // joint1 asked for 0.5 N*m (> 0.0286 * 13.3 = 0.380 N*m) for 0.05 s.
    const Scenario s =
        LoadScenario(ScenarioPath("haptic_arm_open_loop.toml"),
                     {"duration=0.05", "record.period=1e-3",
                      "model.params.torque_limit=\"continuous\"",
                      "references.\"r/joint1/torque\".amplitude=0.5"});
    const RunResult run = RunScenario(s, "bullet");
    REQUIRE_FALSE(run.diverged);
    const Recording &rec = run.recording;
    const auto r = Column(rec, "r/joint1/torque");
    int saturated = 0;
    for (int j = 0; j < 3; ++j) {
      const std::string joint = fmt::format("joint{}", j + 1);
      const auto u = Column(rec, "u/" + joint + "/torque");
      const auto i = Column(rec, "x/" + joint + "/current");
      const auto effort = Column(rec, "x/" + joint + "/effort");
      const double limit = 0.0286 * gears[j];
      for (size_t k = 1; k < rec.rows(); ++k) {
        const double expected =
            std::clamp(u[k - 1] / (kt * gears[j]), -0.0286 / kt, 0.0286 / kt);
        REQUIRE(i[k] == Approx(expected).margin(1e-12));
        REQUIRE(effort[k] == Approx(kt * gears[j] * i[k]).margin(1e-12));
        REQUIRE(std::abs(effort[k]) <= limit * (1 + 1e-12));
        if (j == 0 && r[k - 1] > limit) {
          ++saturated;
          REQUIRE(effort[k] == Approx(limit).epsilon(1e-12));
          REQUIRE(i[k] == Approx(0.0286 / kt).epsilon(1e-12));
        }
      }
    }
    INFO("rows with joint1 asked above its limit: " << saturated);
    CHECK(saturated > 40);
  }
}

/// The wall-energy run: the summary's user.energy_per_cycle (J) and the
/// recording.
struct WallEnergy {
  double energy_per_cycle = 0;
  RunResult run;
};

WallEnergy RunWallEnergy(double stiffness) {
  const Scenario s = LoadScenario(
      ScenarioPath("haptic_arm_wall_energy.toml"),
      {fmt::format("controller.params.stiffness={:.17g}", stiffness)});
  WallEnergy out;
  out.run = RunScenario(s, "bullet");
  REQUIRE_FALSE(out.run.diverged);
  out.energy_per_cycle =
      Evaluate(s, out.run).metrics.at("user.energy_per_cycle");
  return out;
}

TEST_CASE("haptic_arm: the velocity-source user's power is F . v_tip, the "
          "energy per cycle "
          "changes sign at K = 2 b / T",
          "[haptic_arm][loop]") {
  const Scenario s = LoadScenario(ScenarioPath("haptic_arm_wall_energy.toml"));
  const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
  const double b =
      p.joint_damping / (p.l2 * p.l2); // N*s/m along z at theta = 0
  const double period = s.controller.period;
  const double bound = 2 * b / period;
  const double v = 0.05, f = 10.0; // m/s, Hz of the user's motion (the scenario's)
  // The sampled gravity compensation N3(theta_k) is one more sampled spring along z:
  // K_g = |dN3/dtheta3| / l2^2 at theta = 0, N3 = 1/2 g (l2 m_a + 2 l3 m_c - 2 l6 m_df) sin th3.
  const double k_gravity =
      0.5 * p.gravity * std::abs(p.l2 * p.m_a + 2 * p.l3 * p.m_c - 2 * p.l6 * p.m_df) /
      (p.l2 * p.l2);
  INFO("b = " << b << " N*s/m, bound 2 b / T = " << bound << " N/m");
  REQUIRE(bound == Approx(34.6).margin(0.1));

  const WallEnergy soft = RunWallEnergy(20);
  {
    // The power: F . v_tip at rows where it is large (central differences of
    // the tip).
    const Recording &rec = soft.run.recording;
    const auto t = std::span<const double>(rec.time);
    const auto power = Column(rec, "x/user/power");
    const char *axes[3] = {"x", "y", "z"};
    // The peak after the grip's start-up transient (the first quarter of the
    // run).
    double peak = 0;
    for (size_t k = rec.rows() / 4; k < rec.rows(); ++k)
      peak = std::max(peak, std::abs(power[k]));
    REQUIRE(peak > 0);
    int checked = 0;
    double worst = 0;
    for (size_t k = rec.rows() / 4; k + 1 < rec.rows() && checked < 20;
         k += 397) {
      if (std::abs(power[k]) < 0.3 * peak)
        continue;
      double dot = 0;
      for (int a = 0; a < 3; ++a) {
        const auto x = Column(rec, fmt::format("x/tip/{}", axes[a]));
        const double rate = (x[k + 1] - x[k - 1]) / (t[k + 1] - t[k - 1]);
        dot += Column(rec, fmt::format("x/user/force_{}", axes[a]))[k] * rate;
      }
      worst = std::max(worst, std::abs(dot - power[k]) / std::abs(power[k]));
      INFO("t = " << t[k] << ": power " << power[k] << " W, F . v_tip " << dot
                  << " W");
      CHECK(dot == Approx(power[k]).epsilon(0.02));
      ++checked;
    }
    INFO("worst relative |F . v - power| " << worst);
    CHECK(checked >= 5);
  }
  const WallEnergy stiff = RunWallEnergy(50);
  const WallEnergy free = RunWallEnergy(0);
  const double viscous = (b - k_gravity * period / 2) * v * v / (2 * f);
  INFO("energy per cycle: K = 0: "
       << free.energy_per_cycle << " J ((b - K_g T / 2) V^2 / (2 f) = " << viscous
       << " J), K = 20: " << soft.energy_per_cycle
       << " J, K = 50: " << stiff.energy_per_cycle << " J");
  CHECK(soft.energy_per_cycle >
        0); // below the bound: the user puts energy in (passive)
  CHECK(stiff.energy_per_cycle <
        0); // above it: the wall gives energy out (active)
  // Measured 1.94e-6 J against 2.00e-6 J: the engine's first-order step and the grip.
  CHECK(std::abs(free.energy_per_cycle - viscous) < 0.06 * viscous);
  // The ordering (b - K T / 2) * integral of v^2: the energy falls with K.
  CHECK(free.energy_per_cycle > soft.energy_per_cycle);
}

TEST_CASE("haptic_arm: the hand pushes the tip into the wall until K p "
          "balances its force",
          "[haptic_arm][loop]") {
  const Scenario s = LoadScenario(ScenarioPath("haptic_arm_wall.toml"));
  const RunResult run = RunScenario(s, "bullet");
  REQUIRE_FALSE(run.diverged);
  const double k = s.controller.params["stiffness"].value_or(0.0);
  const double wall = -0.02; // m, the wall plane z of the scenario
  REQUIRE(k == 1000.0);
  const Recording &rec = run.recording;
  const auto z = Column(rec, "x/tip/z");
  const auto force = Column(rec, "x/hand/force_z");
  const size_t last = rec.rows() - 1;
  const double penetration = -(z[last] - wall);
  const double hand = std::abs(force[last]);
  double deepest = 0;
  for (double zk : z)
    deepest = std::max(deepest, wall - zk);
  INFO("hand force " << hand << " N, penetration " << penetration
                     << " m, force / K " << hand / k << " m, deepest "
                     << deepest << " m");
  CHECK(penetration > 0); // the tip is in the wall
  CHECK(force[last] < 0); // the hand pushes toward -z
  CHECK(hand / k == Approx(penetration).epsilon(0.05));
  CHECK(deepest < 0.005);
  // Settled: the last 0.1 s moves the tip by less than 1 % of the penetration.
  double lo = z[last], hi = z[last];
  for (size_t i = last - 100; i <= last; ++i) {
    lo = std::min(lo, z[i]);
    hi = std::max(hi, z[i]);
  }
  CHECK(hi - lo < 0.01 * penetration);
}

/// Worst and final |r - x| (rad) of joint j in a run of the quintic PD scenario.
struct Tracking {
  double worst = 0, final = 0;
};
Tracking JointTracking(const RunResult& run, int j) {
  const auto r = Column(run.recording, fmt::format("r/joint{}/angle", j));
  const auto x = Column(run.recording, fmt::format("x/joint{}/angle", j));
  Tracking out;
  for (size_t k = 0; k < r.size(); ++k) out.worst = std::max(out.worst, std::abs(r[k] - x[k]));
  out.final = std::abs(r.back() - x.back());
  return out;
}

TEST_CASE("haptic_arm: the chapter's joint PD tracks the quintic, gravity compensation removes "
          "the gravity sag, the Coulomb dead band remains",
          "[haptic_arm][loop]") {
  const Scenario s = LoadScenario(ScenarioPath("haptic_arm_quintic_pd.toml"));
  const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
  const RunResult with = RunScenario(s, "bullet");
  REQUIRE_FALSE(with.diverged);
  const Scenario no_ff = LoadScenario(ScenarioPath("haptic_arm_quintic_pd.toml"),
                                      {"controller.params.feedforward=[\"\", \"\", \"\"]"});
  const RunResult without = RunScenario(no_ff, "bullet");
  REQUIRE_FALSE(without.diverged);
  const double kp = 0.9;  // N*m/rad, the chapter's Table 9
  // The Karnopp stiction holds a joint while |k_P e| <= F_c: the dead band F_c / k_P, plus one
  // encoder count.
  for (int j = 1; j <= 3; ++j) {
    const Tracking a = JointTracking(with, j), b = JointTracking(without, j);
    const double count = 2 * std::numbers::pi / (4096 * p.gear[j - 1]);
    INFO("joint" << j << ": worst " << a.worst << " rad, final " << a.final
                 << " rad with gravity compensation; final " << b.final << " rad without");
    CHECK(a.worst < 0.03);  // a 0.4 rad move in 1 s (measured 0.024, 0.018, 0.013)
    CHECK(a.final <= p.joint_coulomb / kp + count);
  }
  // Without compensation the over-balanced forearm sags by about |N3| / k_P at theta3 = 0.25:
  // 0.018 rad more than the dead band allows.
  const double sag = 0.5 * p.gravity *
                     std::abs(p.l2 * p.m_a + 2 * p.l3 * p.m_c - 2 * p.l6 * p.m_df) *
                     std::sin(0.25) / kp;
  // The gravity torque -N3 > 0 pushes theta3 beyond the reference: the PD holds it there, past
  // the target by at least the sag less the dead band (0.020 - 0.011 rad).
  const auto r3 = Column(without.recording, "r/joint3/angle");
  const auto x3 = Column(without.recording, "x/joint3/angle");
  INFO("joint3 without compensation: r - x = " << r3.back() - x3.back() << " rad, sag " << sag);
  CHECK(r3.back() - x3.back() < -(sag - p.joint_coulomb / kp));
}

}  // namespace
}  // namespace lb
