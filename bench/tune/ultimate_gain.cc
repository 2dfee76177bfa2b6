#include "bench/tune/ultimate_gain.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "bench/core/error.h"
#include "bench/core/signal.h"
#include "bench/record/recorder.h"
#include "bench/run/runner.h"
#include "bench/tune/tune_error.h"
#include "bench/tune/tune_options.h"
#include "bench/tune/ultimate_gain_steps.h"
#include "models/registry.h"

namespace lb {

void UltimateGainOptions::Validate() const {
  if (!(k_max > k_min) || !std::isfinite(k_max)) {
    throw ConfigError(
        fmt::format("tune.k_max = {:g}: must be finite and > tune.k_min = {:g}", k_max, k_min));
  }
  for (auto [key, v] : {std::pair{"step", step}, std::pair{"relay_bias", relay_bias}}) {
    if (!std::isfinite(v)) throw ConfigError(fmt::format("tune.{} = {:g}: must be finite", key, v));
  }
  if (foptd == "given") {
    std::string missing;
    for (auto [key, v] : {std::pair{"foptd_k", foptd_k}, std::pair{"foptd_t", foptd_t},
                          std::pair{"foptd_l", foptd_l}}) {
      if (v == 0) missing += (missing.empty() ? "tune." : ", tune.") + std::string(key);
    }
    if (!missing.empty()) {
      throw ConfigError(
          fmt::format("tune.foptd = given needs the model k e^(-Ls)/(Ts+1) as tune.foptd_k (!= 0), "
                      "tune.foptd_t (s, > 0) and tune.foptd_l (s, > 0), all three; missing: {}",
                      missing));
    }
    if (!loops.empty()) {
      throw ConfigError(fmt::format(
          "tune.foptd = given with tune.loops = '{}': a given FOPTD model is one loop's; "
          "identify each loop (tune.foptd = step) or tune the loops one at a time",
          loops));
    }
  } else {
    for (auto [key, v] : {std::pair{"foptd_k", foptd_k}, std::pair{"foptd_t", foptd_t},
                          std::pair{"foptd_l", foptd_l}}) {
      if (v != 0) {
        throw ConfigError(fmt::format(
            "tune.{} = {:g}: only used with tune.foptd = given (tune.foptd = {})", key, v, foptd));
      }
    }
  }
  if (foptd_damping != 0 && foptd != "step" && foptd != "auto") {
    throw ConfigError(
        fmt::format("tune.foptd_damping = {:g}: the inner rate loop is part of the step experiment "
                    "(tune.foptd = step or auto), not of tune.foptd = {}",
                    foptd_damping, foptd));
  }
  if (foptd_step == 0) {
    throw ConfigError("tune.foptd_step = 0: the step of the FOPTD step experiment must be != 0");
  }
  if (!loops.empty() && !(reference.empty() && measurement.empty() && command.empty())) {
    throw ConfigError(fmt::format(
        "tune.loops = '{}': not combined with tune.reference, tune.measurement, tune.command "
        "(each loop is the element's reference, measurement and command)",
        loops));
  }
}

void ValidateUltimateGainOptions(const UltimateGainOptions& options) { CheckTuneOptions(options); }

std::string ScenarioFile(const Scenario& s) {
  return s.source_file.empty() ? s.name : s.source_file;
}

std::unique_ptr<Model> BaseModel(const Scenario& base) {
  const ModelEntry entry = FindModel(base.model.type);
  try {
    return MakeModel(
        entry, base.model.params,
        ModelBuild{base.physics.engine, base.physics.step, base.physics.options, base.seed});
  } catch (const ConfigError& e) {
    throw ConfigError(
        fmt::format("{}: [model] {}: {}", ScenarioFile(base), base.model.type, e.what()));
  }
}

namespace {

/// The first reference r/E/q of `base` (alphabetical) whose measurement y/E/q exists, or "".
std::string FirstReferenceOf(const Scenario& base, const SignalLayout& ys,
                             const std::string& element) {
  for (const auto& [name, spec] : base.references) {
    const ChannelName p = SplitChannelName(name);
    if (p.element == element && ys.Find("y/" + p.element + "/" + p.quantity) >= 0) return name;
  }
  return "";
}

std::string Trimmed(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

}  // namespace

std::vector<std::string> TunableLoops(const Scenario& base) {
  const std::unique_ptr<Model> model = BaseModel(base);
  const SignalLayout& ys = model->measurements();
  const SignalLayout& us = model->commands();
  std::vector<std::string> out;
  for (const auto& [name, spec] : base.references) {
    const std::string e = SplitChannelName(name).element;
    if (std::find(out.begin(), out.end(), e) != out.end()) continue;
    if (FirstReferenceOf(base, ys, e).empty()) continue;
    int commands = 0;
    for (const Channel& c : us.channels()) commands += SplitChannelName(c.name).element == e;
    if (commands == 1) out.push_back(e);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<UltimateGainOptions> PerLoopOptions(const Scenario& base,
                                                const UltimateGainOptions& options) {
  if (options.loops.empty()) return {options};
  options.Validate();
  const std::vector<std::string> allowed = TunableLoops(base);
  const std::unique_ptr<Model> model = BaseModel(base);
  std::string allowed_list;
  for (const std::string& a : allowed) allowed_list += (allowed_list.empty() ? "" : ", ") + a;
  if (allowed_list.empty()) allowed_list = "(none)";
  std::vector<UltimateGainOptions> out;
  std::vector<std::string> seen;
  std::string rest = options.loops;
  for (;;) {
    const size_t comma = rest.find(',');
    const std::string element = Trimmed(rest.substr(0, comma));
    if (element.empty() || std::find(allowed.begin(), allowed.end(), element) == allowed.end()) {
      throw ConfigError(fmt::format(
          "tune.loops = '{}': {} is not a loop of {}; loops (elements with a reference "
          "r/E/q, its measurement y/E/q and one command u/E/*): {}",
          options.loops, element.empty() ? std::string("an empty entry") : "'" + element + "'",
          ScenarioFile(base), allowed_list));
    }
    if (std::find(seen.begin(), seen.end(), element) != seen.end()) {
      throw ConfigError(
          fmt::format("tune.loops = '{}': '{}' is named twice", options.loops, element));
    }
    seen.push_back(element);
    UltimateGainOptions o = options;
    o.loops.clear();
    o.reference = FirstReferenceOf(base, model->measurements(), element);
    out.push_back(std::move(o));
    if (comma == std::string::npos) break;
    rest = rest.substr(comma + 1);
  }
  return out;
}

TuneLoop ResolveTuneLoop(const Scenario& base, const UltimateGainOptions& o) {
  const std::unique_ptr<Model> model = BaseModel(base);
  const SignalLayout& ys = model->measurements();
  const SignalLayout& us = model->commands();
  TuneLoop loop;
  loop.r = o.reference;
  if (loop.r.empty() && !o.measurement.empty()) {
    // The measurement's own reference: y/E/q is compared with r/E/q, never with another
    // element's reference by default.
    const ChannelName mp = SplitChannelName(o.measurement);
    loop.r = "r/" + mp.element + "/" + mp.quantity;
  }
  if (loop.r.empty()) {
    for (const auto& [name, spec] : base.references) {
      const ChannelName p = SplitChannelName(name);
      if (ys.Find("y/" + p.element + "/" + p.quantity) >= 0) {
        loop.r = name;
        break;
      }
    }
    if (loop.r.empty()) {
      std::string refs;
      for (const auto& [name, spec] : base.references) refs += (refs.empty() ? "" : ", ") + name;
      throw ConfigError(fmt::format(
          "{}: tune pid: no reference r/<element>/<quantity> of the scenario has a measurement "
          "y/<element>/<quantity> (references: {}; measurements: {}); give tune.reference",
          ScenarioFile(base), refs.empty() ? "(none)" : refs, ys.Names()));
    }
  }
  const ChannelName rp = SplitChannelName(loop.r);
  if (rp.role != "r" || rp.element.empty() || rp.quantity.empty()) {
    throw ConfigError(fmt::format(
        "tune.reference = '{}': expected a reference channel r/<element>/<quantity>", loop.r));
  }
  if (!base.references.contains(loop.r)) {
    std::string refs;
    for (const auto& [name, spec] : base.references) refs += (refs.empty() ? "" : ", ") + name;
    throw ConfigError(fmt::format(
        "{}: tune.reference = '{}': the scenario has no source for it under [references] "
        "(references: {}); the tuned controller is verified on the scenario, which needs one: "
        "add [references.\"{}\"] (e.g. type = \"constant\") or tune another reference",
        ScenarioFile(base), loop.r, refs.empty() ? "(none)" : refs, loop.r));
  }
  loop.y = o.measurement.empty() ? "y/" + rp.element + "/" + rp.quantity : o.measurement;
  ys.Require(loop.y, "tune.measurement");
  loop.u = o.command;
  if (loop.u.empty()) {
    std::vector<std::string> same;
    for (const Channel& c : us.channels()) {
      if (SplitChannelName(c.name).element == rp.element) same.push_back(c.name);
    }
    if (same.size() == 1) {
      loop.u = same[0];
    } else if (us.size() == 1) {
      loop.u = us[0].name;
    } else {
      throw ConfigError(fmt::format(
          "{}: tune pid: cannot choose the command of the loop {} -> {} (commands: {}); give "
          "tune.command",
          ScenarioFile(base), loop.r, loop.y, us.Names()));
    }
  }
  const Channel& command = us[us.Require(loop.u, "tune.command")];
  loop.u_min = command.min;
  loop.u_max = command.max;
  loop.multi = us.size() > 1;

  // The perturbation: a step of the reference from its initial value.
  loop.step = o.step;
  const auto it = base.references.find(loop.r);
  if (it != base.references.end()) {
    const SourceSpec& s = it->second;
    if (s.type == "step") {
      loop.r0 = s.initial;
      if (loop.step == 0) loop.step = s.final - s.initial;
    } else if (s.type == "constant") {
      loop.r0 = s.value;
    } else if (s.type == "ramp" || s.type == "quintic") {
      loop.r0 = s.initial;
    }
  }
  if (loop.step == 0) loop.step = 1;
  return loop;
}

Scenario ExperimentBase(const Scenario& base, const TuneLoop& loop, const SourceSpec& reference,
                        double duration) {
  Scenario s = base;
  const double h = base.physics.step;
  s.duration = std::ceil(duration / h - 1e-6) * h;
  s.references[loop.r] = reference;
  s.record = RecordSection{base.controller.period, {loop.r, loop.y, loop.u}};
  s.report = ReportSection{};
  s.sweep = SweepSection{};
  return s;
}

SourceSpec StepSource(double initial, double final) {
  SourceSpec s;
  s.type = "step";
  s.initial = initial;
  s.final = final;
  s.start = 0;
  return s;
}

SourceSpec ConstantSource(double value) {
  SourceSpec s;
  s.type = "constant";
  s.value = value;
  return s;
}

Response RunResponse(const Scenario& exp, const TuneLoop& loop) {
  const RunResult run = RunScenario(exp, "");
  const Recording& rec = run.recording;
  const int ir = rec.Find(loop.r), iy = rec.Find(loop.y), iu = rec.Find(loop.u);
  if (ir < 0 || iy < 0) {
    throw ConfigError(
        fmt::format("tune pid: channels {} and {} were not recorded", loop.r, loop.y));
  }
  Response out;
  out.diverged = run.diverged;
  const double u_lo = iu >= 0 ? rec.channels[iu].min : -INFINITY;
  const double u_hi = iu >= 0 ? rec.channels[iu].max : INFINITY;
  out.t.reserve(rec.rows());
  out.e.reserve(rec.rows());
  for (size_t i = 0; i < rec.rows(); ++i) {
    const double e = rec.columns[ir][i] - rec.columns[iy][i];
    if (!std::isfinite(e)) break;  // the diverged sample
    out.t.push_back(rec.time[i]);
    out.e.push_back(e);
    if (iu >= 0) {
      const double u = rec.columns[iu][i];
      const double tol = 1e-9 * std::max(1.0, std::abs(u));
      if (u >= u_hi - tol || u <= u_lo + tol) out.last_saturated_t = rec.time[i];
    }
  }
  return out;
}

namespace {

double ThresholdFor(const Response& r, const UltimateGainOptions& o) {
  if (o.peak_threshold > 0) return o.peak_threshold;
  if (r.e.empty()) return 1e-300;
  const auto [lo, hi] = std::minmax_element(r.e.begin(), r.e.end());
  return std::max(1e-7 * (*hi - *lo), 1e-300);
}

}  // namespace

Analysed RunUntilAnalysable(const std::function<Response(double)>& run_at, double* duration,
                            const UltimateGainOptions& o, const std::string& what) {
  const int skip = 2 * o.transient_periods;
  const size_t needed = static_cast<size_t>(2 * (o.transient_periods + o.periods) + 1);
  for (;;) {
    Analysed r;
    r.response = run_at(*duration);
    r.a = AnalyseOscillation(r.response.t, r.response.e, ThresholdFor(r.response, o), skip);
    const size_t m = r.a.peak_times.size();
    if (r.response.diverged || m >= needed || r.a.settled) return r;
    if (*duration >= o.max_duration) {
      throw NoDesignError(fmt::format(
          "tune pid: {}: the response neither settles nor shows {} peaks within "
          "tune.max_duration = {:g} s ({} peaks found); give a larger tune.max_duration",
          what, needed, o.max_duration, m));
    }
    double next = 4 * *duration;
    if (m >= 3) {
      const double half =
          (r.a.peak_times.back() - r.a.peak_times.front()) / static_cast<double>(m - 1);
      next = std::max(2 * *duration,
                      r.a.peak_times.front() + static_cast<double>(needed) * half * 1.25);
    }
    *duration = std::min(next, o.max_duration);
  }
}

UltimateGainExperiment ExperimentRecord(double k, const Analysed& r) {
  UltimateGainExperiment x;
  x.k = k;
  x.diverged = r.response.diverged;
  x.peaks = static_cast<int>(r.a.peak_times.size());
  x.period = r.a.period;
  x.amplitude = r.a.amplitude;
  x.duration = r.response.t.empty() ? 0 : r.response.t.back();
  x.decay_ratio = r.a.decay_ratio;
  return x;
}

double NextDuration(const OscillationAnalysis& a, double first, const UltimateGainOptions& o) {
  if (!std::isfinite(a.period) || a.peak_times.empty()) return first;
  const double needed = 2.0 * (o.transient_periods + o.periods) + 1;
  return std::min(o.max_duration,
                  std::max(first, a.peak_times.front() + needed * 0.5 * a.period * 1.25));
}

UltimateGainResult FindUltimateGain(const Scenario& base, const UltimateGainOptions& options,
                                    const UltimateGainProgress& progress) {
  ValidateUltimateGainOptions(options);
  if (!options.loops.empty()) {
    const std::vector<UltimateGainOptions> per = PerLoopOptions(base, options);
    if (per.size() != 1) {
      throw ConfigError(
          fmt::format("tune.loops = '{}': FindUltimateGain measures one loop; "
                      "TunePid tunes several (PerLoopOptions)",
                      options.loops));
    }
    return FindUltimateGain(base, per.front(), progress);
  }
  const TuneLoop loop = ResolveTuneLoop(base, options);
  UltimateGainResult res = options.method == "relay"
                               ? RelayExperiment(base, loop, options, progress)
                               : GainSearch(base, loop, options, progress);
  res.reference = loop.r;
  res.measurement = loop.y;
  res.command = loop.u;
  res.multi_loop = loop.multi;
  return res;
}

}  // namespace lb
