#pragma once
/// Scenario: the immutable description of one experiment, read strictly from TOML.

#include <cstdint>
#include <map>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "bench/core/params.h"
#include "bench/scenario/sources.h"
#include "models/plant.h"
#include "renders/render_options.h"

namespace lb {

/// [physics]: engine, step and engine options.
struct PhysicsSection {
  std::string engine = "reference";  ///< bullet | ode | reference (the model lists its own).
  double step = 1e-3;                ///< s, physics step h.
  double divergence_limit = 1e8;     ///< |value| beyond which a state or signal has diverged.
  EngineOptions options;             ///< [physics.bullet], [physics.ode].
  template <class A>
  void Serialize(A* a) {
    a->Visit("engine", &engine, "-", "physics engine: bullet | ode | reference (the model's list)");
    a->Visit("step", &step, "s", "physics step h; every period is a whole multiple of it",
             Positive());
    a->Visit("divergence_limit", &divergence_limit, "SI",
             "a state, measurement or command beyond +-this (or not finite) ends the run as "
             "diverged",
             Positive());
    a->Visit("bullet", &options.bullet, "-", "Bullet options");
    a->Visit("ode", &options.ode, "-", "ODE options");
  }
};

/// [model]: type and parameters (validated against the model's own struct at load time;
/// `params` holds the full effective table).
struct ModelSection {
  std::string type;
  toml::table params;
};

/// [controller]: type, period, latency and parameters (full effective table).
struct ControllerSection {
  std::string type = "open_loop";
  double period = 0;     ///< s; 0 = every physics step.
  int delay_steps = 0;   ///< Physics steps between sampling y and applying u (latency).
  toml::table params;
};

/// [record]: what is stored in signals.csv.
struct RecordSection {
  double period = 0;                  ///< s; 0 = the controller period.
  std::vector<std::string> channels;  ///< Names or prefixes ending in '*'; empty = all.
  template <class A>
  void Serialize(A* a) {
    a->Visit("period", &period, "s", "record period; 0 = the controller period", NonNegative());
    a->Visit("channels", &channels, "-",
             "channels to record (exact names, or prefixes ending in '*'); empty = all");
  }
};

/// One reference/output pair the report evaluates.
struct TrackingSpec {
  std::string reference;   ///< r/E/Q
  std::string output;      ///< default: x/E/Q (true), else y/E/Q
  double desired_wn = 0;   ///< rad/s; > 0: compare with y_m = 1-(1+wn t)e^{-wn t} (scaled)
  template <class A>
  void Serialize(A* a) {
    a->Visit("reference", &reference, "-", "reference channel r/E/Q");
    a->Visit("output", &output, "-", "output channel; default x/E/Q (truth), else y/E/Q");
    a->Visit("desired_wn", &desired_wn, "rad/s",
             "> 0: also the error against the critically damped y_m = 1-(1+wn t)e^(-wn t)",
             NonNegative());
  }
};

/// A pass/fail limit on one metric of summary.json.
struct CheckSpec {
  std::string metric;  ///< e.g. "joint1.overshoot".
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  template <class A>
  void Serialize(A* a) {
    a->Visit("metric", &metric, "-", "metric name as in summary.json");
    a->Visit("min", &min, "-", "lower limit (inclusive)");
    a->Visit("max", &max, "-", "upper limit (inclusive)");
  }
};

/// [[report.regression_channel_tolerance]]: a wider (or tighter) regression tube for some
/// channels of a scenario, e.g. the commands of a loop on a coarse encoder, with the reason.
struct RegressionChannelTolerance {
  /// Channel names or glob patterns ('*' matches any run of characters, '/' included), e.g.
  /// "u/*" or "y/*/rate".
  std::vector<std::string> channels;
  double tolerance = 0.002;  ///< Relative tube half-size for those channels (-).
  std::string reason;        ///< Why this tube (shown in regression.md).
  template <class A>
  void Serialize(A* a) {
    a->Visit("channels", &channels, "-",
             "channel names or glob patterns ('*' = any characters) this tolerance applies to");
    a->Visit("tolerance", &tolerance, "-", "relative tube half-size for these channels",
             Positive());
    a->Visit("reason", &reason, "-", "why these channels need this tube");
  }
};

/// [report]: metric options, pairs, checks and the parity tolerance.
struct ReportSection {
  std::vector<TrackingSpec> tracking;  ///< empty = one per reference with a matching output.
  double step_time = -1;               ///< s; < 0: the first change of each reference.
  std::string final_value = "output";  ///< output (MATLAB stepinfo) | reference.
  double settling_threshold = 0.02;
  bool python_control_compat = false;
  double steady_state_window = 0.1;    ///< s, window for the steady-state error.
  double parity_tolerance = 0.02;      ///< relative tube half-size for --engine all.
  /// Relative tube half-size (dimensionless) of `loopbench check` against the stored reference
  /// of the same engine (README "Regression"): 0.002, csv-compare's tight tier.
  double regression_tolerance = 0.002;
  /// Per-channel exceptions to regression_tolerance; the first entry that matches wins.
  std::vector<RegressionChannelTolerance> regression_channel_tolerance;
  std::vector<CheckSpec> checks;
  template <class A>
  void Serialize(A* a) {
    a->Visit("tracking", &tracking, "-", "reference/output pairs to evaluate");
    a->Visit("step_time", &step_time, "s",
             "step time for step info; < 0 = first change of each reference");
    a->VisitEnum("final_value", &final_value, {"output", "reference"},
                 "y_final of step info: final output sample (MATLAB) or final reference");
    a->Visit("settling_threshold", &settling_threshold, "-", "settling band (fraction)",
             Range(1e-6, 1));
    a->Visit("python_control_compat", &python_control_compat, "-",
             "step info as python-control computes it instead of MATLAB");
    a->Visit("steady_state_window", &steady_state_window, "s",
             "last window over which the steady-state error is averaged", Positive());
    a->Visit("parity_tolerance", &parity_tolerance, "-",
             "relative tolerance of the cross-engine tube (README: Metric definitions)", Positive());
    a->Visit("regression_tolerance", &regression_tolerance, "-",
             "relative tolerance of the tube of `loopbench check` against the stored reference "
             "(README: Regression)",
             Positive());
    a->Visit("regression_channel_tolerance", &regression_channel_tolerance, "-",
             "per-channel exceptions to regression_tolerance (first match wins)");
    a->Visit("checks", &checks, "-", "limits on metrics; a failed check exits 1");
  }
};

/// [sweep]: the grid `loopbench sweep` runs when no --vary is given (the grid is data).
struct SweepSection {
  std::vector<std::string> vary;  ///< "key.path=v1,v2,..." like --vary.
  template <class A>
  void Serialize(A* a) {
    a->Visit("vary", &vary, "-",
             "grid axes as for --vary, e.g. [\"controller.params.bhat_scale=0.5,1,2\"]");
  }
};

struct Scenario {
  std::string name;
  std::string description;
  std::vector<std::string> tags;
  double duration = 1;   ///< s.
  uint64_t seed = 1;
  PhysicsSection physics;
  ModelSection model;
  ControllerSection controller;
  std::map<std::string, SourceSpec> references;    ///< r/... channel -> source.
  std::map<std::string, SourceSpec> disturbances;  ///< w/... channel -> source.
  RecordSection record;
  ReportSection report;
  SweepSection sweep;
  RenderOptions render;     ///< [render]: video, poster, plots (renders/README.md).
  std::string source_file;  ///< The file it was read from ("" if built in code).
  /// "file:line:col" of sections (model, controller, record, references, disturbances), for
  /// errors found when the run is built.
  std::map<std::string, std::string> locations;
  /// Location of a key path for messages ("file:line:col"), else of its closest enclosing
  /// section, else the file name. Paths: "controller.params.loops", "record.channels",
  /// "references.<channel>", ...
  std::string Where(std::string key) const {
    while (true) {
      const auto it = locations.find(key);
      if (it != locations.end()) return it->second;
      const size_t dot = key.rfind('.');
      if (dot == std::string::npos) return source_file.empty() ? name : source_file;
      key = key.substr(0, dot);
    }
  }
  std::string base_dir;     ///< Directory relative table paths are resolved against.

  int64_t StepsPerControl() const;  ///< Controller period in physics steps.
  int64_t StepsPerRecord() const;   ///< Record period in physics steps.
  int64_t TotalSteps() const;       ///< duration / step.
};

/// Reads, overrides (`--set a.b=v`, each applied by ApplyOverride before reading) and validates
/// a scenario file: every section strictly, model and controller parameters against their
/// registries, periods as whole multiples of the physics step. Throws ConfigError with
/// file:line:col for what the file says, and naming the `--set` argument for what an override
/// set ("from --set model.params.m2=abc (applied to file): model.params.m2: ...").
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same from TOML text (for tests); `file` names it in messages.
Scenario ParseScenario(const std::string& text, const std::string& file,
                       const std::vector<std::string>& overrides = {});

/// The full effective scenario as TOML (every default written out), in a form that re-runs
/// from any working directory and any folder: a relative table `file` is written resolved
/// against `base_dir` and made absolute (lexically normal).
toml::table ScenarioToToml(const Scenario& s);

/// Reads a [controller] table strictly: `type` (a registered controller), `period` (s, >= 0;
/// 0 is kept, the caller resolves it to the physics step), `delay_steps`, and `params` read by
/// the controller's registry entry into its full effective table. `ctrl` may be null (every
/// default); `fallback` then locates messages. Records in `locations` where "controller",
/// "controller.period", "controller.delay_steps" and "controller.params.loops" are. Throws
/// ConfigError with `file`:line:col, the key path and what is allowed.
ControllerSection ReadControllerSection(const toml::table* ctrl,
                                        const toml::source_region& fallback,
                                        const std::string& file,
                                        std::map<std::string, std::string>* locations);

/// A [controller] section as TOML (type, period, delay_steps, params): what ScenarioToToml and
/// a controller file (`controller.toml` of the tuners) hold.
toml::table ControllerToToml(const ControllerSection& controller);

/// `base` with `controller` in place of its [controller]: the params re-validated through the
/// controller registry into the full effective table, period 0 = the physics step, the period a
/// whole multiple of the physics step, delay_steps within the run. `origin` names where the
/// controller came from in messages (a file, or e.g. "tune pid experiment"); "" = the
/// scenario's file. Throws ConfigError.
Scenario WithController(const Scenario& base, const ControllerSection& controller,
                        const std::string& origin = "");

/// `base` with a controller of `type` whose parameters are the struct `params` (the params
/// struct of that controller, e.g. PidParams for "pid"), written through its Serialize and then
/// installed as above; the period and delay_steps stay the base's. A struct of another
/// controller is a ConfigError naming its keys.
template <class P>
Scenario WithController(const Scenario& base, const std::string& type, const P& params,
                        const std::string& origin = "") {
  ControllerSection c = base.controller;
  c.type = type;
  c.params = TomlWriter::ToTable(params);
  return WithController(base, c, origin);
}

/// Whole multiple of the step, or ConfigError naming `key` and both values.
int64_t TicksOf(double period, double step, const std::string& key, const std::string& where);

}  // namespace lb
