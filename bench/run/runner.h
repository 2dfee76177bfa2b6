#pragma once
/// RunScenario: builds model and controller from a scenario and runs the loop of
/// README ("Time") on integer ticks: sources, control at its period with the command held,
/// recording, frames, then one model step.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "bench/scenario/scenario.h"
#include "controllers/controller.h"
#include "models/model.h"

namespace lb {

/// Outcome of the loop (before metrics and checks).
struct RunResult {
  std::string engine;              ///< Engine name as given (bullet | ode | reference).
  std::string engine_description;  ///< Version and precision.
  bool diverged = false;
  double diverged_at = 0;          ///< s, time of the first non-finite or out-of-limit value.
  std::string diverged_channel;
  double wall_time_s = 0;
  double simulated_s = 0;          ///< Simulated time reached (s).
  int64_t steps = 0;               ///< Physics steps taken.
  Recording recording;
};

/// Everything built for one run, kept together so renderers and benchmarks can reuse it.
struct RunSetup {
  std::string engine;  ///< Engine name (bullet | ode | reference).
  std::unique_ptr<Model> model;
  std::unique_ptr<Controller> controller;
  std::vector<Source> references, disturbances;   ///< In layout order.
  SignalLayout reference_layout;                  ///< r/... channels.
  std::vector<int> disturbance_source;            ///< per model disturbance: source or -1.
  std::vector<Channel> recorded;                  ///< Recorded channels (r, u, y, w, x, c).
  std::vector<int> recorded_index;                ///< Index into the full row.
};

/// Builds model, controller and sources for `engine` (empty = the scenario's engine). The
/// controller is built from the scenario's [controller] through the registry, or is
/// `controller` when the caller gives one (built by the caller: a controller outside the
/// registry, or one whose state it reads after the run); either is configured here against the
/// model's channels at the scenario's controller period (`delay_steps` applies as well).
/// Throws ConfigError.
RunSetup BuildRun(const Scenario& scenario, const std::string& engine,
                  std::unique_ptr<Controller> controller = nullptr);

/// Called with the fraction done (0..1) at most a few times a second.
using ProgressFn = std::function<void(double fraction)>;

/// Per-frame hook for renderers: called at the given ticks (ascending) with the time and the
/// model, after the tick's measurement, control and recording; it may only read the model.
struct FrameHook {
  std::vector<int64_t> ticks;  ///< Physics ticks to call at; empty = no hook.
  std::function<void(double t, const Model& model)> on_frame;
};

/// Runs the loop. The loop itself neither throws nor allocates; a non-finite or
/// out-of-limit state, measurement, controller internal (c/..., checked right after the
/// controller's Step) or command stops it as diverged, keeping what was recorded.
RunResult RunScenario(const Scenario& scenario, const std::string& engine,
                      const ProgressFn& progress = nullptr, const FrameHook& frames = {});

/// The same loop on a prepared setup of `scenario` (BuildRun, e.g. with the caller's
/// controller). Model and controller are reset first; `setup` keeps their state after the run.
RunResult RunScenario(const Scenario& scenario, RunSetup& setup,
                      const ProgressFn& progress = nullptr, const FrameHook& frames = {});

}  // namespace lb
