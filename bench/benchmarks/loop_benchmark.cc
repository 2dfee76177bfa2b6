// Prints, per model and engine: bare steps/s (the realisation alone: the engine's Plant::Step
// with fixed joint efforts, or the analytic reference's Dynamics::Step with fixed commands),
// full-loop steps/s (sources, actuators, force elements, sensors, controller, divergence
// checks, recording: RunScenario), their ratio, and the real-time factor of the scenario.
//
//   build/bench/benchmarks/loop_benchmark [scenario.toml ...] [--repeats N]
//
// Default: one closed-loop scenario per multibody model (scara_tdc_step, two_mass_nctf_step,
// quarter_car_bump_pid: the hydraulic valve-cylinder with its RK4 sub-steps), and the passive
// quarter car (quarter_car_bump_passive: no actuator, so the difference between the two quarter-car
// loops is the valve's cost), and the haptic arm's 1 kHz wall loop (haptic_arm_wall: the closed
// parallelogram, the hand, encoder kinematics and the virtual wall every millisecond).

#include <fmt/format.h>

#include <chrono>
#include <string>
#include <vector>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/engines.h"
#include "models/forces.h"
#include "models/registry.h"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// Best-of-`repeats` steps/s of `steps` calls of `step` after `reset`.
template <class Reset, class Step>
double BestRate(int repeats, int64_t steps, const Reset& reset, const Step& step) {
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    reset();
    const auto t0 = Clock::now();
    for (int64_t k = 0; k < steps; ++k) step();
    best = std::min(best, Seconds(t0, Clock::now()));
  }
  return static_cast<double>(steps) / best;
}

void Benchmark(const std::string& path, int repeats) {
  const lb::Scenario s = lb::LoadScenario(path);
  const lb::ModelEntry entry = lb::FindModel(s.model.type);
  const int64_t steps = s.TotalSteps();
  fmt::print("scenario {} ({}), h = {:g} s, {} steps per run, best of {}\n", s.name,
             s.model.type, s.physics.step, steps, repeats);
  fmt::print("{:<10} {:>16} {:>16} {:>8} {:>10}\n", "engine", "bare steps/s", "loop steps/s",
             "ratio", "RTF");
  const std::optional<lb::ModelSpec> spec = lb::ModelSpecOf(entry, s.model.params);
  for (const std::string& engine : lb::ModelEngines(entry)) {
    double bare = 0;
    if (spec && engine != lb::kReferenceEngine) {
      auto plant = lb::MakePlant(engine, *spec, s.physics.options, s.physics.step);
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(plant->num_q());
      const Eigen::VectorXd tau = Eigen::VectorXd::Constant(plant->num_q(), 0.5);
      bare = BestRate(repeats, steps, [&] { plant->SetState(zero, zero); },
                      [&] { plant->Step(tau); });
    } else if (spec) {
      auto dynamics = entry.reference(s.model.params, *spec, s.physics.step);
      const int n = spec->num_joints();
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
      const Eigen::VectorXd u = Eigen::VectorXd::Constant(spec->actuators.size(), 0.5);
      const Eigen::VectorXd w = Eigen::VectorXd::Zero(lb::ForceDisturbanceLayout(*spec).size());
      bare = BestRate(repeats, steps, [&] { dynamics->Reset(zero, zero); },
                      [&] { dynamics->Step(u, w, w); });
    }
    double best = 1e30, rtf = 0;
    for (int r = 0; r < repeats; ++r) {
      const lb::RunResult run = lb::RunScenario(s, engine);
      if (run.wall_time_s < best) {
        best = run.wall_time_s;
        rtf = run.simulated_s / run.wall_time_s;
      }
    }
    const double loop = static_cast<double>(steps) / best;
    fmt::print("{:<10} {:>16.0f} {:>16.0f} {:>8.3f} {:>10.1f}\n", engine, bare, loop,
               bare > 0 ? bare / loop : 0.0, rtf);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> paths;
  int repeats = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeats" && i + 1 < argc) {
      repeats = std::stoi(argv[++i]);
    } else {
      paths.push_back(a);
    }
  }
  if (paths.empty()) {
    for (const char* name : {"scara_tdc_step", "two_mass_nctf_step", "quarter_car_bump_pid",
                             "quarter_car_bump_passive", "haptic_arm_wall"}) {
      paths.push_back(std::string(LB_SOURCE_DIR) + "/bench/scenarios/" + name + ".toml");
    }
  }
  for (const std::string& p : paths) Benchmark(p, repeats);
  fmt::print("ratio = bare steps/s / loop steps/s (the loop's cost per physics step relative "
             "to the realisation alone)\n");
  return 0;
}
