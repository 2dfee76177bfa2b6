// The haptic-arm experiment of the wavelet-PID chapter (Cruz Tolentino et al. (2012), "Wavelet
// PID and Wavenet PID: Theory and Applications", ch. 1 of M. Vagia (ed.), PID Controller Design
// Approaches, InTech, 2012, Sec. 3.3) on the PHANToM 1.5 model of Cavusoglu, Feygin & Tendick
// (2002): bench/scenarios/haptic_arm_ch1_pd.toml (Table 9) and haptic_arm_ch1_mrpid.toml
// (Table 10), without gravity compensation. At rest a law with DC gain K holds the arm where
// K e = N(theta) + f, N the gravity torque of the closed form and |f| <= F_c the Coulomb
// friction that holds the joint: the steady-state error is N/K within +-F_c/K. The PD's DC gain
// is k_P; the MRPID's is k_H alone (its detail bands have DC gain 0). And the angle noise of
// model.params.angle_noise_bound lies within +-bound before the encoder quantises it.

#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/haptic_arm/haptic_arm.h"
#include "models/haptic_arm/haptic_arm_dynamics.h"

namespace lb {
namespace {

constexpr double kPi = std::numbers::pi;

std::string ScenarioPath(const std::string& name) {
  return std::string(LB_SOURCE_DIR) + "/bench/scenarios/" + name;
}

std::span<const double> Column(const Recording& rec, const std::string& name) {
  const int i = rec.Find(name);
  INFO("channel " << name);
  REQUIRE(i >= 0);
  return rec.columns[i];
}

std::string Joint(int j) { return fmt::format("joint{}", j + 1); }

/// The end of a run: per joint the true angle, the encoder reading, the reference, the command
/// (rad, N*m) at the last recorded sample, and whether the encoder stood still over the last
/// `still_samples` samples.
struct FinalState {
  Eigen::Vector3d angle, measured, reference, command;
  bool encoders_still = true;
};

FinalState Final(const Recording& rec, size_t still_samples) {
  FinalState f;
  const size_t last = rec.rows() - 1;
  REQUIRE(rec.rows() > still_samples);
  for (int j = 0; j < 3; ++j) {
    f.angle[j] = Column(rec, "x/" + Joint(j) + "/angle")[last];
    const auto y = Column(rec, "y/" + Joint(j) + "/angle");
    f.measured[j] = y[last];
    f.reference[j] = Column(rec, "r/" + Joint(j) + "/angle")[last];
    f.command[j] = Column(rec, "u/" + Joint(j) + "/torque")[last];
    for (size_t k = last - still_samples; k < last; ++k) f.encoders_still &= y[k] == y[last];
  }
  return f;
}

/// Checks the rest balance of a law of DC gain `gain` (N*m/rad): the command is gain times the
/// measured error, it equals the gravity torque N(theta) within the Coulomb friction, and the
/// true error lies in [(N - F_c)/K, (N + F_c)/K] widened by one encoder count.
void CheckRestBalance(const Scenario& s, const FinalState& f, double gain) {
  const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
  const HapticArmParams d = HapticArmDynamicsParams(p);
  const Eigen::Vector3d gravity = HapticArmGravity(d, f.angle);
  for (int j = 0; j < 3; ++j) {
    const double resolution = 2 * kPi / (p.encoder_counts * p.gear[j]);
    const double e_measured = f.reference[j] - f.measured[j];
    const double e_true = f.reference[j] - f.angle[j];
    INFO(Joint(j) << ": e = " << e_true << " rad, N = " << gravity[j]
                  << " N*m, u = " << f.command[j] << " N*m, N/K = " << gravity[j] / gain << " rad");
    // At rest the law is its DC gain on the (constant) measured error.
    CHECK(f.command[j] == Approx(gain * e_measured).margin(1e-12));
    // Gravity within the friction that holds the joint.
    CHECK(std::abs(f.command[j] - gravity[j]) <= p.joint_coulomb * (1 + 1e-6));
    CHECK(e_true >= (gravity[j] - p.joint_coulomb) / gain - resolution);
    CHECK(e_true <= (gravity[j] + p.joint_coulomb) / gain + resolution);
  }
}

TEST_CASE("haptic_arm ch1: the Table 9 PD leaves the steady-state error N(theta)/k_P",
          "[haptic_arm][ch1]") {
  const double kp = 0.9;
  SECTION("without friction: e_ss = N(theta)/k_P to an encoder count") {
    // Without friction nothing holds the joint between two counts: the encoders flicker by a
    // count at rest, so the balance is the mean over the last 0.5 s (the mean of M theta'' and
    // of the derivative term over a bounded motion are ~0).
    const Scenario s =
        LoadScenario(ScenarioPath("haptic_arm_ch1_pd.toml"), {"model.params.joint_coulomb=0"});
    const RunResult run = RunScenario(s, "reference");
    REQUIRE_FALSE(run.diverged);
    const Recording& rec = run.recording;
    const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
    const HapticArmParams d = HapticArmDynamicsParams(p);
    const std::vector<double>& time = rec.time;
    Eigen::Vector3d mean_error = Eigen::Vector3d::Zero(), mean_gravity = Eigen::Vector3d::Zero();
    Eigen::Vector3d swing_lo = Eigen::Vector3d::Constant(1e9), swing_hi = -swing_lo;
    int samples = 0;
    for (size_t k = 0; k < rec.rows(); ++k) {
      if (time[k] < s.duration - 0.5) continue;
      Eigen::Vector3d angle, reference;
      for (int j = 0; j < 3; ++j) {
        angle[j] = Column(rec, "x/" + Joint(j) + "/angle")[k];
        reference[j] = Column(rec, "r/" + Joint(j) + "/angle")[k];
      }
      mean_error += reference - angle;
      mean_gravity += HapticArmGravity(d, angle);
      swing_lo = swing_lo.cwiseMin(angle);
      swing_hi = swing_hi.cwiseMax(angle);
      ++samples;
    }
    REQUIRE(samples > 400);
    mean_error /= samples;
    mean_gravity /= samples;
    for (int j = 0; j < 3; ++j) {
      const double resolution = 2 * kPi / (p.encoder_counts * p.gear[j]);
      INFO(Joint(j) << ": mean e_ss = " << mean_error[j] << " rad, N/k_P = " << mean_gravity[j] / kp
                    << " rad, swing " << swing_hi[j] - swing_lo[j] << " rad");
      CHECK(std::abs(mean_error[j] - mean_gravity[j] / kp) <= resolution);
      // At rest up to the flicker: within two counts.
      CHECK(swing_hi[j] - swing_lo[j] < 2 * resolution);
    }
    // The over-balanced forearm: N3 = -0.0738 sin(theta3) N*m, some -30 mrad at 0.35 rad.
    CHECK(mean_error[2] < -0.025);
  }
  SECTION("the scenario as shipped (Coulomb friction 0.01 N*m): in the friction band") {
    const Scenario s = LoadScenario(ScenarioPath("haptic_arm_ch1_pd.toml"));
    const RunResult run = RunScenario(s, "reference");
    REQUIRE_FALSE(run.diverged);
    const FinalState f = Final(run.recording, 5);
    REQUIRE(f.encoders_still);
    CheckRestBalance(s, f, kp);
    // The error the chapter reports for its PD: tens of encoder counts on joint 3.
    CHECK(std::abs(f.reference[2] - f.angle[2]) > 0.01);
  }
}

TEST_CASE(
    "haptic_arm ch1: the Table 10 MRPID holds the target within N(theta)/k_H (DC gain k_H) and "
    "is unstable at 1 kHz",
    "[haptic_arm][ch1]") {
  const double k_h = 7;
  SECTION("10 kHz, as shipped: rest balance with the DC gain k_H = 7") {
    const Scenario s = LoadScenario(ScenarioPath("haptic_arm_ch1_mrpid.toml"));
    REQUIRE(s.controller.period == 1e-4);
    const RunResult run = RunScenario(s, "reference");
    REQUIRE_FALSE(run.diverged);
    // Still over more than the bank's 43 taps: every band sees a constant error, the details
    // give 0 and the approximation gives k_H e.
    const FinalState f = Final(run.recording, 60);
    REQUIRE(f.encoders_still);
    CheckRestBalance(s, f, k_h);
    // Within (|N| + F_c)/k_H of the target: a few mrad, against the PD's tens.
    for (int j = 0; j < 3; ++j) {
      INFO(Joint(j));
      CHECK(std::abs(f.reference[j] - f.angle[j]) < 0.0055);
    }
    // The tracking during the move: the worst true error stays below 10 mrad on every joint.
    for (int j = 0; j < 3; ++j) {
      const auto r = Column(run.recording, "r/" + Joint(j) + "/angle");
      const auto x = Column(run.recording, "x/" + Joint(j) + "/angle");
      double worst = 0;
      for (size_t k = 0; k < r.size(); ++k) worst = std::max(worst, std::abs(r[k] - x[k]));
      INFO(Joint(j) << ": max |e| = " << worst);
      CHECK(worst < 0.010);
    }
  }
  SECTION("1 kHz: the 21-sample delay destabilises the loop, the torques saturate") {
    const Scenario s =
        LoadScenario(ScenarioPath("haptic_arm_ch1_mrpid.toml"), {"controller.period=1e-3"});
    const RunResult run = RunScenario(s, "reference");
    const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
    for (int j = 0; j < 3; ++j) {
      const auto u = Column(run.recording, "u/" + Joint(j) + "/torque");
      const auto r = Column(run.recording, "r/" + Joint(j) + "/angle");
      const auto x = Column(run.recording, "x/" + Joint(j) + "/angle");
      double u_peak = 0, e_peak = 0;
      for (size_t k = 0; k < u.size(); ++k) {
        u_peak = std::max(u_peak, std::abs(u[k]));
        e_peak = std::max(e_peak, std::abs(r[k] - x[k]));
      }
      const double stall = p.stall_torque * p.gear[j];
      INFO(Joint(j) << ": peak |u| = " << u_peak << " N*m (stall " << stall
                    << "), peak |e| = " << e_peak << " rad");
      CHECK(u_peak >= stall);
      CHECK(e_peak > 0.3);
    }
  }
}

TEST_CASE("haptic_arm: angle_noise_bound adds uniform noise within +-bound before the encoder",
          "[haptic_arm][ch1]") {
  const double bound = 1e-3;
  SECTION("exact angles (encoder_counts = 0): y - x is the noise, uniform on +-bound") {
    const Scenario s = LoadScenario(ScenarioPath("haptic_arm_ch1_pd.toml"),
                                    {"duration=1.5", "model.params.encoder_counts=0",
                                     fmt::format("model.params.angle_noise_bound={}", bound)});
    const RunResult run = RunScenario(s, "reference");
    REQUIRE_FALSE(run.diverged);
    std::vector<std::vector<double>> noise(3);
    for (int j = 0; j < 3; ++j) {
      const auto y = Column(run.recording, "y/" + Joint(j) + "/angle");
      const auto x = Column(run.recording, "x/" + Joint(j) + "/angle");
      double sum = 0, sum2 = 0, peak = 0;
      for (size_t k = 0; k < y.size(); ++k) {
        const double n = y[k] - x[k];
        noise[j].push_back(n);
        REQUIRE(std::abs(n) <= bound * (1 + 1e-12));
        sum += n;
        sum2 += n * n;
        peak = std::max(peak, std::abs(n));
      }
      const double count = static_cast<double>(y.size());
      const double mean = sum / count, rms = std::sqrt(sum2 / count);
      const double sigma = bound / std::sqrt(3.0);  // std of U(-b, b)
      INFO(Joint(j) << ": " << count << " samples, mean " << mean << ", rms " << rms
                    << " (uniform: " << sigma << "), peak " << peak);
      CHECK(peak > 0.99 * bound);
      CHECK(std::abs(mean) < 5 * sigma / std::sqrt(count));
      CHECK(rms == Approx(sigma).epsilon(0.05));
    }
    // One stream per channel: the joints' noises are uncorrelated.
    for (int a = 0; a < 3; ++a) {
      for (int b = a + 1; b < 3; ++b) {
        double cross = 0;
        for (size_t k = 0; k < noise[a].size(); ++k) cross += noise[a][k] * noise[b][k];
        const double correlation =
            cross / static_cast<double>(noise[a].size()) / (bound * bound / 3);
        INFO("joints " << a + 1 << ", " << b + 1 << ": correlation " << correlation);
        CHECK(std::abs(correlation) < 0.1);
      }
    }
  }
  SECTION("with the encoders: y = floor((x + n)/res) res, so x - bound - res < y <= x + bound") {
    const Scenario s =
        LoadScenario(ScenarioPath("haptic_arm_ch1_pd.toml"),
                     {"duration=1.5", fmt::format("model.params.angle_noise_bound={}", bound)});
    const RunResult run = RunScenario(s, "reference");
    REQUIRE_FALSE(run.diverged);
    const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
    for (int j = 0; j < 3; ++j) {
      const double resolution = 2 * kPi / (p.encoder_counts * p.gear[j]);
      const auto y = Column(run.recording, "y/" + Joint(j) + "/angle");
      const auto x = Column(run.recording, "x/" + Joint(j) + "/angle");
      double lowest = 0, highest = 0;
      for (size_t k = 0; k < y.size(); ++k) {
        const double d = y[k] - x[k];
        // A whole number of counts.
        REQUIRE(std::abs(y[k] / resolution - std::round(y[k] / resolution)) < 1e-6);
        REQUIRE(d > -bound - resolution - 1e-12);
        REQUIRE(d <= bound + 1e-12);
        lowest = std::min(lowest, d);
        highest = std::max(highest, d);
      }
      INFO(Joint(j) << ": y - x in [" << lowest << ", " << highest << "] rad");
      // The noise spans several counts either way (bound = 7-9 counts).
      CHECK(lowest < -bound + resolution);
      CHECK(highest > bound - 2 * resolution);
    }
  }
  SECTION("bound 0 (the default) draws nothing: y is the floor-quantised true angle") {
    const Scenario s = LoadScenario(ScenarioPath("haptic_arm_ch1_pd.toml"), {"duration=1.5"});
    const RunResult run = RunScenario(s, "reference");
    const HapticArmModelParams p = HapticArmParamsFromTable(s.model.params);
    REQUIRE(p.angle_noise_bound == 0);
    for (int j = 0; j < 3; ++j) {
      const double resolution = 2 * kPi / (p.encoder_counts * p.gear[j]);
      const auto y = Column(run.recording, "y/" + Joint(j) + "/angle");
      const auto x = Column(run.recording, "x/" + Joint(j) + "/angle");
      for (size_t k = 0; k < y.size(); ++k) {
        REQUIRE(y[k] == std::floor(x[k] / resolution) * resolution);
      }
    }
  }
}

TEST_CASE("haptic_arm: angle_noise_bound must be >= 0 and finite", "[haptic_arm][ch1]") {
  for (const char* value : {"-1e-3", "inf", "nan"}) {
    INFO("angle_noise_bound = " << value);
    REQUIRE_THROWS_WITH(
        RunScenario(LoadScenario(ScenarioPath("haptic_arm_ch1_pd.toml"),
                                 {fmt::format("model.params.angle_noise_bound={}", value)}),
                    "reference"),
        Catch::Contains("angle_noise_bound"));
  }
}

}  // namespace
}  // namespace lb
