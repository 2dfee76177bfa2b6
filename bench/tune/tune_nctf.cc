#include "bench/tune/tune_nctf.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "bench/core/error.h"
#include "bench/tune/tune_error.h"
#include "bench/core/signal.h"
#include "bench/record/recorder.h"
#include "bench/report/metrics.h"
#include "bench/tune/nctf_tune_steps.h"
#include "bench/tune/tune_options.h"

namespace lb {

void NctfTuneOptions::Validate() const {
  const auto bad = [](const std::string& key, double v, const std::string& want) {
    throw ConfigError(fmt::format("tune.{} = {:g}: expected {}", key, v, want));
  };
  if (wn == 0 && !(wn_max >= wn_min)) {
    bad("wn_max", wn_max, fmt::format(">= tune.wn_min = {:g}", wn_min));
  }
  if (probe_steps.empty()) {
    throw ConfigError("tune.probe_steps is empty: give at least one target step (rad)");
  }
  for (double step : probe_steps) {
    if (!(step != 0) || !std::isfinite(step)) {
      bad("probe_steps", step, "non-zero finite target steps (rad)");
    }
  }
  if (!(zeta_max > zeta_start)) {
    bad("zeta_max", zeta_max, fmt::format("> tune.zeta_start = {:g}", zeta_start));
  }
}

void ValidateNctfTuneOptions(const NctfTuneOptions& options) { CheckTuneOptions(options); }

void ResolveNctfChannels(const Recording& rec, const NctfTuneOptions& o,
                         const std::string& where, NctfTuneResult* out) {
  out->angle = o.angle;
  if (out->angle.empty()) {
    for (const Channel& c : rec.channels) {
      const ChannelName n = SplitChannelName(c.name);
      if (n.role == "y" && n.quantity == "angle") {
        out->angle = c.name;
        break;
      }
    }
    if (out->angle.empty()) {
      throw ConfigError(fmt::format(
          "tune nctf on {}: no measured angle y/<element>/angle is recorded; record it or give "
          "tune.angle",
          where));
    }
  }
  const ChannelName an = SplitChannelName(out->angle);
  if (an.role != "y") {
    throw ConfigError(fmt::format(
        "tune nctf on {}: tune.angle = '{}' must be a measurement y/<element>/<quantity>", where,
        out->angle));
  }
  out->rate = o.rate;
  if (out->rate.empty() && rec.Find("y/" + an.element + "/rate") >= 0) {
    out->rate = "y/" + an.element + "/rate";
  }
  out->command = o.command;
  if (out->command.empty()) {
    std::vector<std::string> all, same;
    for (const Channel& c : rec.channels) {
      const ChannelName n = SplitChannelName(c.name);
      if (n.role != "u") continue;
      all.push_back(c.name);
      if (n.element == an.element) same.push_back(c.name);
    }
    if (same.size() == 1) {
      out->command = same.front();
    } else if (all.size() == 1) {
      out->command = all.front();
    } else {
      throw ConfigError(fmt::format(
          "tune nctf on {}: cannot choose the command among [{}] (record u/{}/* or give "
          "tune.command)",
          where, fmt::join(all, ", "), an.element));
    }
  }
}

namespace {

/// Step (i): runs the open-loop stepwise-input experiment and reads its samples: channels, u_r,
/// the angle's resolution, the probes' stable band.
void RunExperiment(const Scenario& exp, const NctfTuneOptions& o, const std::string& where,
                   NctfTuneResult* r) {
  if (exp.controller.type != "open_loop") {
    throw ConfigError(fmt::format(
        "tune nctf on {}: controller.type = '{}': the scenario must be the open-loop "
        "stepwise-input experiment (an open_loop controller driving the command with a pulse "
        "and recording until the object is at rest, e.g. bench/scenarios/"
        "two_mass_step_input.toml); the closed-loop scenario takes the block it writes",
        where, exp.controller.type));
  }
  r->experiment_run = RunScenario(exp, "");
  const RunResult& run = r->experiment_run;
  if (run.diverged) {
    throw ConfigError(fmt::format(
        "tune nctf on {}: the open-loop experiment diverged at t = {:g} s on {}: lower the "
        "stepwise input",
        where, run.diverged_at, run.diverged_channel));
  }
  const Recording& rec = run.recording;
  ResolveNctfChannels(rec, o, where, r);
  const std::vector<double>& u = RecordedColumn(rec, r->command, where, "tune.command");
  double peak = 0;
  for (double v : u) {
    if (std::abs(v) > std::abs(peak)) peak = v;
  }
  r->u_r = peak;
  if (!(r->u_r != 0)) {
    throw ConfigError(fmt::format(
        "tune nctf on {}: the command {} is 0 throughout (u_r = 0): the experiment needs a "
        "stepwise input (e.g. a square reference of the open_loop controller)",
        where, r->command));
  }
  r->experiment.t = rec.time;
  r->experiment.angle = RecordedColumn(rec, r->angle, where, "tune.angle");
  if (!r->rate.empty()) r->experiment.rate = RecordedColumn(rec, r->rate, where, "tune.rate");
  r->experiment.u_r = r->u_r;
  r->resolution = EstimateResolution(r->experiment.angle);
  r->stable_band = o.stable_band > 0 ? o.stable_band
                                     : std::max(5 * r->resolution, 0.02 * SmallestProbeStep(o));
}

/// The design options of the options and the experiment (its period and latency for the
/// linear probe).
NctfDesignOptions DesignOptions(const Scenario& exp, const NctfTuneOptions& o,
                                const NctfTuneResult& r) {
  NctfDesignOptions d;
  d.resonance_hz = o.resonance_hz;
  d.notch_zeta = o.notch_zeta;
  d.notch_pole_hz = o.notch_pole_hz;
  d.notch_pole_zeta = o.notch_pole_zeta;
  d.margin = o.margin;
  d.period = exp.controller.period;
  d.delay_steps = exp.controller.delay_steps;
  d.rate_from_difference = r.rate.empty();
  d.stability.zeta_start = o.zeta_start;
  d.stability.zeta_max = o.zeta_max;
  return d;
}

/// Steps (ii), (iii), (6): resonance, averaging, NCT, notch; messages name the options.
NctfDesign DesignObject(const NctfTuneResult& r, const NctfDesignOptions& d,
                        const std::string& where) {
  try {
    return DesignNctfObject(r.experiment, d);
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    throw ConfigError(fmt::format(
        "tune nctf on {}: {}{}", where, what,
        what.find("notch_pole") != std::string::npos
            ? " (the options are tune.notch_pole_hz and tune.notch_pole_zeta)"
            : ""));
  }
}

/// The omega_n values tried: the given one, or the geometric grid.
std::vector<double> WnGrid(const NctfTuneOptions& o) {
  if (o.wn > 0) return {o.wn};
  std::vector<double> wns;
  for (int i = 0; i < o.wn_points; ++i) {
    wns.push_back(o.wn_points == 1
                      ? o.wn_min
                      : o.wn_min * std::pow(o.wn_max / o.wn_min,
                                            static_cast<double>(i) / (o.wn_points - 1)));
  }
  return wns;
}

/// Step (5) at one omega_n: zeta_prac by `probe`, the design zeta = margin zeta_prac, and that
/// design on the probe steps (`runs` gets them).
NctfWnCandidate TryWn(double wn, const Scenario& exp, const NctfTuneOptions& o,
                      const NctfTuneResult& r, const NctfDesign& design,
                      const NctfDesignOptions& d, const StabilityProbe& probe,
                      std::vector<NctfProbeRun>* runs) {
  NctfWnCandidate c;
  c.wn = wn;
  try {
    std::string failure;
    const PiDesign pi =
        PracticalPiDesign(design.alpha2, design.k, wn, probe, o.margin, d.stability, &failure);
    c.zeta_prac = pi.zeta_prac;
    c.zeta_min = pi.zeta_min;
    c.zeta = pi.zeta;
    if (!failure.empty()) throw ConfigError(failure);
    c.kp = pi.gains.kp;
    c.ki = pi.gains.ki;
    NctfProbeSet p = RunNctfProbeSet(exp, r, NctfDesignParams(r, design, c.kp, c.ki), o);
    c.settling_time = p.settling_time;
    c.overshoot = p.overshoot;
    c.final_error = p.final_error;
    c.iae = p.iae;
    c.ok = p.stable;
    if (!p.stable) {
      c.message = fmt::format("the design at zeta = {:.4g} is not stable on the probe steps "
                              "(angle band {:.3g} rad)",
                              c.zeta, p.band);
    }
    *runs = std::move(p.runs);
  } catch (const ConfigError& e) {
    c.message = e.what();
  }
  return c;
}

std::string CandidateLine(const NctfWnCandidate& c) {
  return c.ok ? fmt::format("omega_n = {:<8.4g} zeta_prac = {:<9.4g} (stable from {:.3g}) zeta = "
                            "{:<8.4g} kp = {:<9.4g} ki = {:<9.4g} worst of the steps: settling "
                            "{:.4g} s, overshoot {:.3g} %, |e_end| {:.3g} rad",
                            c.wn, c.zeta_prac, c.zeta_min, c.zeta, c.kp, c.ki, c.settling_time,
                            c.overshoot, c.final_error)
              : fmt::format("omega_n = {:<8.4g} no design: {}", c.wn, c.message);
}

}  // namespace

NctfTuneResult TuneNctf(const Scenario& exp, const NctfTuneOptions& o,
                        const NctfTuneProgress& progress, NctfTuneResult* partial) {
  ValidateNctfTuneOptions(o);
  const auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  const std::string where = NctfWhere(exp);
  NctfTuneResult r;
  RunExperiment(exp, o, where, &r);
  say(fmt::format("experiment {}: {} samples, u_r = {:g} on {}, angle {}{}, rate {}", where,
                  r.experiment.t.size(), r.u_r, r.command, r.angle,
                  r.resolution > 0 ? fmt::format(" (resolution {:.4g} rad)", r.resolution) : "",
                  r.rate.empty() ? "backward difference" : r.rate));
  const NctfDesignOptions d = DesignOptions(exp, o, r);
  NctfDesign design = DesignObject(r, d, where);
  say(fmt::format(
      "resonance {:.4g} Hz, M = {}, NCT: h = {:.5g} rad/s, m = {:.5g} 1/s (alpha2 = {:.5g}), "
      "e_max = {:.4g} rad, K = h/u_r = {:.5g}",
      design.resonance_hz, design.average_window, design.nct.h, design.nct.m, design.alpha2,
      design.nct.e_max, design.k));
  if (design.has_notch) {
    say(fmt::format("notch: zeros {:.4g} Hz (zeta_f {:g}), poles {:g} Hz (zeta_o {:g}); eq. 26: "
                    "2 zeta_o omega_o = {:.4g} >= alpha2 = {:.4g}",
                    design.notch.wf / (2 * std::numbers::pi), design.notch.zeta_f,
                    design.notch.wo / (2 * std::numbers::pi), design.notch.zeta_o,
                    2 * design.notch.zeta_o * design.notch.wo, design.alpha2));
  }

  // Step (5): the practical stability limit at each candidate omega_n, by closed-loop runs of
  // the design on the plant (or the linear loop).
  const auto closed_loop = [&](double zeta, double wn) {
    const PiGains g = PiFromDesign(design.alpha2, design.k, zeta, wn);
    ++r.probes;
    return RunNctfProbeSet(exp, r, NctfDesignParams(r, design, g.kp, g.ki), o).stable;
  };
  const StabilityProbe probe =
      o.probe == "linear" ? DefaultLinearProbe(design, d) : StabilityProbe(closed_loop);
  // Step (6) of the choice: settled at the target (within one and a half counts, or 2 % of the
  // step) with at most max_overshoot, then settled at the target, then settled elsewhere, then
  // the rest; within each, the fastest worst-case settling (else the least IAE).
  const double at_target = std::max(1.5 * r.resolution, 0.02 * SmallestProbeStep(o));
  const auto score = [&](const NctfWnCandidate& c) {
    if (!std::isfinite(c.settling_time)) return 3e9 + c.iae;
    if (!(c.final_error <= at_target)) return 2e9 + c.settling_time;
    return (c.overshoot <= o.max_overshoot ? 0 : 1e9) + c.settling_time;
  };
  int best = -1;
  for (double wn : WnGrid(o)) {
    std::vector<NctfProbeRun> runs;
    const NctfWnCandidate c = TryWn(wn, exp, o, r, design, d, probe, &runs);
    say(CandidateLine(c));
    r.candidates.push_back(c);
    if (c.ok && (best < 0 || score(c) < score(r.candidates[best]))) {
      best = static_cast<int>(r.candidates.size()) - 1;
      r.verify = std::move(runs);
    }
  }
  if (best < 0) {
    if (partial) {
      r.design = design;
      *partial = r;
    }
    throw NoDesignError(
        o.wn > 0
            ? fmt::format("tune nctf on {}: no stable design at tune.wn = {:g}: {}", where, o.wn,
                          r.candidates.front().message)
            : fmt::format("tune nctf on {}: no stable design for omega_n in [tune.wn_min = {:g}, "
                          "tune.wn_max = {:g}] rad/s ({} points); see the lines above",
                          where, o.wn_min, o.wn_max, o.wn_points));
  }
  const NctfWnCandidate& c = r.candidates[best];
  design.pi.wn = c.wn;
  design.pi.zeta_prac = c.zeta_prac;
  design.pi.zeta_min = c.zeta_min;
  design.pi.margin = o.margin;
  design.pi.zeta = c.zeta;
  design.pi.gains = {c.kp, c.ki};
  r.design = design;
  r.params = NctfDesignParams(r, design, c.kp, c.ki);
  r.controller = MakeTunedController(
      "nctf", r.params, exp,
      {fmt::format("NCTF designed by `loopbench tune nctf` on {} (the NCTF chapter, Yakub et "
                   "al. 2012, Sec. 3):",
                   where),
       fmt::format("experiment u_r = {:g} on {}; resonance {:.4g} Hz; moving average M = {};",
                   r.u_r, r.command, design.resonance_hz, design.average_window),
       fmt::format("NCT h = {:.5g} rad/s, m = {:.5g} 1/s (alpha2 = {:.5g}), K = h/u_r = {:.5g};",
                   design.nct.h, design.nct.m, design.alpha2, design.k),
       fmt::format("practical stability limit zeta_prac({:.4g} rad/s) = {:.4g} ({} probe: steps "
                   "{:g} rad);",
                   c.wn, c.zeta_prac, o.probe, fmt::join(o.probe_steps, ", ")),
       fmt::format("zeta = {:g} x zeta_prac = {:.4g}; kp = 2 zeta wn/(alpha2 K), ki = "
                   "wn^2/(alpha2 K) (eqs. 20-21).",
                   o.margin, c.zeta)});
  return r;
}

namespace {

/// A study's tuning: the design on the experiment scenario, a summary of the result.
TuneOutcome TuneForStudy(const TuneRequest& request, const NctfTuneOptions& options) {
  const Scenario& experiment = *request.scenario;
  const NctfTuneResult r = TuneNctf(experiment, options, request.progress);
  const NctfDesign& d = r.design;
  TuneOutcome out;
  out.tuned = r.controller;
  out.summary = fmt::format(
      "nctf: h = {:.4g} rad/s, alpha2 = {:.4g} 1/s, K = {:.4g}, wn = {:.4g} rad/s, zeta = {:.4g} "
      "-> kp = {:.4g}, ki = {:.4g}{}",
      d.nct.h, d.alpha2, d.k, d.pi.wn, d.pi.zeta, d.pi.gains.kp, d.pi.gains.ki,
      d.has_notch
          ? fmt::format(", notch {:.4g} Hz / {:.4g} Hz", d.notch.wf / (2 * std::numbers::pi),
                        d.notch.wo / (2 * std::numbers::pi))
          : std::string());
  out.json = NctfTuneJson(experiment, options, r);
  return out;
}

}  // namespace

TunerEntry NctfTunerEntry() {
  return MakeTunerEntry<NctfTuneOptions>(
      "nctf",
      "NCTF design from an open-loop stepwise-input experiment: NCT, notch, PI from the "
      "practical stability limit -> nctf",
      {{"experiment",
        "the open-loop stepwise-input experiment scenario the design runs (relative to the "
        "study file, e.g. \"../scenarios/two_mass_step_input.toml\")",
        "", true, nullptr}},
      TuneForStudy,
      [](const TuneCommand& c, const NctfTuneOptions& o) {
        return RunTuneNctf(c.settings.at("experiment"), c.overrides, o, c.out_dir);
      });
}

}  // namespace lb
