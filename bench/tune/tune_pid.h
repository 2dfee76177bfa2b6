#pragma once
/// `loopbench tune pid`: the ultimate-gain experiment on the simulated plant of a scenario
/// (bench/tune/ultimate_gain.h) and a Ziegler–Nichols / Tyreus–Luyben rule, or a FOPTD model
/// (bench/tune/foptd.h) and a rule of Li et al. (2012) Table 1 (bench/tune/pid_rules.h), give a
/// tuned `pid` controller, a PidParams written by its Serialize. Outputs, options and sources:
/// bench/tune/README.md.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "bench/scenario/scenario.h"
#include "bench/tune/foptd.h"
#include "bench/tune/pid_rules.h"
#include "bench/tune/tuned_controller.h"
#include "bench/tune/tuners.h"
#include "bench/tune/ultimate_gain.h"
#include "controllers/pid/pid.h"

namespace lb {

/// What `tune pid` found on one scenario: one loop, or with `tune.loops` every loop named
/// (decentralized tuning: each loop's own experiments and rule, one `pid` with all of them).
/// An ultimate-gain rule fills `results`, a FOPTD rule `models` and `warnings`.
struct PidTuning {
  std::vector<UltimateGainResult> results;  ///< Ultimate-gain rules: per loop, in order tuned.
  std::vector<FoptdIdentification> models;  ///< FOPTD rules: per loop, the model and method.
  std::vector<std::string> warnings;        ///< FOPTD rules: per loop the rule's warning or "".
  PidRule rule;
  std::vector<PidGains> gains;  ///< The rule's settings per loop, unrounded.
  PidParams params;             ///< TunedPidParams of the gains.
  TunedController controller;   ///< "pid" with `params` at the base's period and latency.
};

/// The `pid` parameters of `gains` (k, ti, td, b, c, n rounded to kTunedDigits; the other keys
/// at their defaults), with an explicit loop when the model has more than one command.
PidParams TunedPidParams(const UltimateGainResult& result, const PidGains& gains);
/// The same for several loops (one entry per loop in k, ti, td, b, c, n; explicit loops when
/// there are several or TunedPidParams would write one).
PidParams TunedPidParams(const std::vector<UltimateGainResult>& results,
                         const std::vector<PidGains>& gains);
/// The same for loops with FOPTD models. A negative T_i (ist2e far outside its range) is
/// written in the parallel form, kp = K, ki = K/T_i < 0, kd = K T_d, with anti_windup = none
/// (no tracking time exists for an integral of the wrong sign): the same control law.
PidParams TunedPidParams(const std::vector<FoptdIdentification>& models,
                         const std::vector<PidGains>& gains);

/// Called when the experiments of a loop begin (index, reference channel), for printing.
using PidLoopProgress = std::function<void(size_t, const std::string&)>;

/// An ultimate-gain rule: FindUltimateGain on `base` for each loop of PerLoopOptions (one, or
/// those of `tune.loops`), the rule per loop, and the controller (provenance: scenario, per loop
/// K_u, T_u, method and the loop, the rule and its source). A FOPTD rule: IdentifyFoptd (the
/// model per loop by tune.foptd), the rule per loop (with its warning), the controller
/// (provenance: the model, its method, the warning). Throws ConfigError as PerLoopOptions,
/// FindUltimateGain, IdentifyFoptd and FindPidRule, and for tune.foptd with an ultimate-gain
/// rule.
PidTuning TunePid(const Scenario& base, const std::string& rule, const UltimateGainOptions& options,
                  const UltimateGainProgress& progress = nullptr,
                  const PidLoopProgress& on_loop = nullptr,
                  const std::function<void(const std::string&)>& on_note = nullptr);

/// tune.json of `loopbench tune pid` without the verification: scenario, file, method; for one
/// loop: loop, ku, tu, bracket, note, rule, gains, experiments (the log); for several: rule and
/// `loops`, one object per loop with loop, ku, tu, bracket, note, gains, experiments. A FOPTD
/// rule has `foptd` (k, t, l, method, note, latency, and for step the step, duration and runs)
/// and `warning` in place of ku, tu, bracket, note and experiments.
nlohmann::ordered_json PidTuneJson(const Scenario& base, const PidTuning& tuning);

/// The CLI entry of `loopbench tune pid`: loads the scenario (with `--set` overrides), tunes
/// (one line per experiment: K, classification, decay ratio), writes
/// OUT/<scenario>/tune_pid/{controller.toml, tune.json} and a verification run of the tuned
/// controller to OUT/<scenario>/tune_pid/verify/. Returns 0, or 1 if the verification run
/// diverges or fails a check of the scenario; ConfigError propagates (the CLI exits 2).
int RunTunePid(const std::string& scenario_path, const std::vector<std::string>& overrides,
               const std::string& rule, const UltimateGainOptions& options,
               const std::string& out_dir);

/// The tuner table's entry "pid" (setting `rule`, options UltimateGainOptions).
TunerEntry PidTunerEntry();

/// What the verification run says of each tuned loop, beyond the scenario's own checks.
struct LoopVerdicts {
  std::vector<std::string> problems;  ///< Failed: the loop is unstable or never got there.
  std::vector<std::string> warnings;  ///< Printed: the loop did not settle at the end.
};

/// Per tuned loop (r -> y) of the verification run:
///  - its error |r - y| grows at the end: the mean over the run's last quarter is more than twice
///    that over the quarter before and more than 2 % of the largest |r| (any size when r is 0
///    throughout) -> a problem (unstable, or leaving its operating range);
///  - where r changed over the run (a step of dr): a final error above dr/2 is a problem (the loop
///    did not get there, e.g. stalled in friction), above 2 % of dr a warning (not settled at the
///    end of the scenario).
/// A slowly converging loop or a sustained oscillation is not a problem.
LoopVerdicts VerifyLoops(const Recording& rec, const PidTuning& t);

}  // namespace lb
