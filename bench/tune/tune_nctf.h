#pragma once
/// `loopbench tune nctf`: the practical NCTF design of seed 001 ch. 8 Sec. 3 run on the
/// simulated plant of a scenario. The scenario is the open-loop stepwise-input experiment
/// (e.g. bench/scenarios/two_mass_step_input.toml); the design steps are the functions of
/// bench/tune/nctf_design.h; the practical stability limit is found with closed-loop runs of
/// the `nctf` controller on the same plant. Procedure and choices: bench/tune/README.md.

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "bench/tune/nctf_design.h"

namespace lb {

/// Options of TuneNctf. Every field can be set from the command line as `--tune key=value`
/// (SetNctfTuneOption); messages name them `tune.<key>`.
struct NctfTuneOptions {
  // The experiment's channels; empty = defaults from the recording: the angle is the first
  // measurement y/E/angle, the rate y/E/rate of the same element if recorded (else the
  // backward difference of the angle), the command the only u/E/* of element E (or the only
  // command). u_r is the largest |command| of the run (the stepwise input's height).
  std::string angle;    ///< y/E/angle (rad)
  std::string rate;     ///< y/E/rate (rad/s)
  std::string command;  ///< u/E/*

  // The design (DesignNctf).
  double resonance_hz = 0;  ///< 0 = identify from the experiment; < 0 = none (rigid).
  double notch_zeta = 0.7;       ///< ζ_f of the notch zeros.
  double notch_pole_hz = 100;    ///< ω_o/2π (Hz) of the notch poles (chapter text: 100).
  double notch_pole_zeta = 0.9;  ///< ζ_o.
  double margin = 0.4;           ///< ζ = margin · ζ_prac(ω_n) (chapter: 40 %).
  /// ω_n (rad/s); 0 = search: ζ_prac is found at wn_points values from wn_min to wn_max
  /// (geometric) and the ω_n whose design is best on the probe steps is chosen (max_overshoot).
  double wn = 0;
  double wn_min = 5;
  double wn_max = 160;
  int wn_points = 11;
  /// The search prefers designs whose probe steps all end at the target (within 1.5 counts or
  /// 2 % of the smallest step) with at most this overshoot (%), then the fastest settling.
  double max_overshoot = 5;

  // The practical stability probe: closed-loop runs of `nctf` on the scenario's plant.
  std::string probe = "closed_loop";  ///< closed_loop | linear (LinearStabilityProbe).
  /// Target steps (rad) of the runs of one probe: a design is stable if it is stable on every
  /// step. Default 0.5, 1 and 5 degrees: small moves, where friction dominates, and a large
  /// one, where the NCT saturates at h and the drive at its limit.
  std::vector<double> probe_steps{0.008726646259971648, 0.017453292519943295,
                                  0.08726646259971647};
  double probe_duration = 3;  ///< s per run (the step is at 0.05 s).
  /// Stable: the run did not diverge and the measured angle over the last third of the run
  /// stays within a band of this peak-to-peak width (rad); 0 = max(5 counts of the
  /// experiment's angle resolution, 2 % of the smallest probe step).
  double stable_band = 0;
  double zeta_start = 0.01;  ///< First ζ of the ζ_prac search.
  double zeta_max = 1e4;     ///< No unstable ζ up to here: ConfigError naming tune.zeta_max.
};

/// Sets one option from "key=value" (a leading "tune." is accepted). Throws ConfigError naming
/// the key and listing the keys that exist, or naming the value that does not parse.
void SetNctfTuneOption(NctfTuneOptions* options, const std::string& assignment);

/// Checks ranges. Throws ConfigError naming `tune.<key>` and its value.
void ValidateNctfTuneOptions(const NctfTuneOptions& options);

/// One candidate ω_n of the search (or the one given).
struct NctfWnCandidate {
  double wn = 0;         ///< rad/s
  bool ok = false;       ///< A stable design exists at this ω_n.
  std::string message;   ///< Why not, if !ok.
  double zeta_prac = 0;  ///< Practical stability limit ζ_prac(ω_n).
  double zeta_min = 0;   ///< Lower end of the stable ζ range.
  double zeta = 0;       ///< margin · ζ_prac
  double kp = 0, ki = 0;
  /// The probe steps at (ζ, ω_n), worst over the steps: 2 % settling time of the true angle
  /// (s from the step; NaN if one does not settle), overshoot (%), |final error| of the
  /// measured angle (rad), IAE (rad·s, summed).
  double settling_time = 0, overshoot = 0, final_error = 0, iae = 0;
};

/// One closed-loop run of a design on one probe step.
struct NctfProbeRun {
  bool diverged = false;
  bool stable = false;
  double band = 0;  ///< Peak-to-peak of the measured angle over the last third (rad).
  /// 2 % settling time of the true angle (s from the step), overshoot (%), |final error| of the
  /// measured angle (rad), IAE (rad·s); NaN where undefined.
  double settling_time = std::numeric_limits<double>::quiet_NaN();
  double overshoot = std::numeric_limits<double>::quiet_NaN();
  double final_error = std::numeric_limits<double>::quiet_NaN();
  double iae = std::numeric_limits<double>::quiet_NaN();
  RunResult run;
};

/// What TuneNctf found.
struct NctfTuneResult {
  std::string angle, rate, command;  ///< The experiment's channels used.
  NctfExperiment experiment;         ///< The recorded samples the design used.
  RunResult experiment_run;          ///< The experiment's run (for its run folder).
  double u_r = 0;                    ///< Stepwise input height (command unit).
  double resolution = 0;             ///< Smallest step of the recorded angle (rad); 0 = exact.
  double stable_band = 0;            ///< The band used (rad).
  NctfDesign design;                 ///< With the chosen ω_n.
  std::vector<NctfWnCandidate> candidates;  ///< The ω_n search (one entry if wn was given).
  int probes = 0;                           ///< Closed-loop probe runs.
  std::string controller_toml;              ///< A ready `[controller]` block (type "nctf").
  /// The chosen design's probe runs, one per probe step in option order: the verification.
  std::vector<NctfProbeRun> verify;
};

/// Progress lines (for printing as the search runs).
using NctfTuneProgress = std::function<void(const std::string&)>;

/// Runs the experiment scenario, designs the NCTF (DesignNctf) with the practical stability
/// limit from closed-loop probes at each candidate ω_n, picks ω_n, returns the design and the
/// controller block. Throws ConfigError naming the quantity and its value (no command or
/// angle, a zero input, an experiment that never decelerates or does not end at rest, eq. 26,
/// no stable design at any ω_n, ...).
/// If no ω_n gives a stable design and `partial` is given, it receives what was found (channels,
/// experiment, the design without PI, every candidate) before the ConfigError.
NctfTuneResult TuneNctf(const Scenario& experiment, const NctfTuneOptions& options,
                        const NctfTuneProgress& progress = nullptr,
                        NctfTuneResult* partial = nullptr);

/// tune.json of `loopbench tune nctf` without the verification and plots: scenario, file,
/// channels, u_r, resolution, resonance, M, NCT, notch, probe settings, the ω_n candidates, and
/// the design once one was chosen.
nlohmann::ordered_json NctfTuneJson(const Scenario& experiment, const NctfTuneOptions& options,
                                    const NctfTuneResult& result);

/// The closed-loop scenario of the probes and the verification runs: the experiment's model,
/// physics, seed and controller period/latency, `controller_toml` as controller, the
/// experiment's references replaced by a step of `step` rad at 0.05 s on r/E/angle of the
/// design's element, `duration` s, recording r, y, u, x of that element.
Scenario NctfClosedLoopScenario(const Scenario& experiment, const NctfTuneResult& tuned,
                                const std::string& controller_toml, double step, double duration);

/// The CLI entry of `loopbench tune nctf`: loads the scenario (with `--set` overrides), runs
/// TuneNctf (printing the ω_n search), writes OUT/<scenario>/tune_nctf/{controller.toml,
/// nct.csv, tune.json, experiment/, verify/step_<k>/ (one per probe step), plots/}; without a
/// stable design only tune.json (with "error") before the ConfigError. Returns 0,
/// or 1 if a verification run diverges or is not stable; ConfigError propagates (exit 2).
int RunTuneNctf(const std::string& scenario_path, const std::vector<std::string>& overrides,
                const NctfTuneOptions& options, const std::string& out_dir);

}  // namespace lb
