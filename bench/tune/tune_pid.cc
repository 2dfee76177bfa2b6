#include "bench/tune/tune_pid.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bench/core/error.h"
#include "bench/run/evaluate.h"

namespace lb {

namespace {

/// One loop's channels for the params struct.
struct TunedLoop {
  std::string reference, measurement, command;
  bool multi_loop = false;
};

PidParams ParamsOfLoops(const std::vector<TunedLoop>& loops, const std::vector<PidGains>& gains) {
  PidParams p;
  p.k.clear();
  p.ti.clear();
  p.td.clear();
  p.b.clear();
  p.c.clear();
  p.n.clear();
  bool explicit_loops = loops.size() > 1;
  bool negative_ti = false;
  for (size_t i = 0; i < loops.size() && i < gains.size(); ++i) {
    const TunedLoop& res = loops[i];
    const PidGains& g = gains[i];
    p.k.push_back(RoundTuned(g.k));
    p.ti.push_back(RoundTuned(g.ti));
    p.td.push_back(RoundTuned(g.td));
    p.b.push_back(RoundTuned(g.b));
    p.c.push_back(RoundTuned(g.c));
    p.n.push_back(RoundTuned(g.n));
    negative_ti |= g.ti < 0;
    // Explicit loops where pairing by element would not find them: several commands, or a
    // command named for another element than the reference (u/motor/voltage positions
    // r/load/angle).
    explicit_loops |= res.multi_loop || SplitChannelName(res.command).element !=
                                            SplitChannelName(res.reference).element;
  }
  if (negative_ti) {
    // The standard form has no negative T_i: the same law in the parallel form.
    for (size_t i = 0; i < p.k.size(); ++i) {
      const PidGains& g = gains[i];
      p.kp.push_back(RoundTuned(g.k));
      p.ki.push_back(g.ti != 0 ? RoundTuned(g.k / g.ti) : 0.0);
      p.kd.push_back(RoundTuned(g.k * g.td));
    }
    p.anti_windup = "none";
    const PidParams defaults;
    p.k = defaults.k;
    p.ti = defaults.ti;
    p.td = defaults.td;
  }
  if (explicit_loops) {
    for (const TunedLoop& res : loops) {
      p.loops.push_back(LoopChannels{res.measurement, res.reference, res.command});
    }
  }
  return p;
}

}  // namespace

PidParams TunedPidParams(const UltimateGainResult& res, const PidGains& g) {
  return TunedPidParams(std::vector<UltimateGainResult>{res}, std::vector<PidGains>{g});
}

PidParams TunedPidParams(const std::vector<UltimateGainResult>& results,
                         const std::vector<PidGains>& gains) {
  std::vector<TunedLoop> loops;
  for (const UltimateGainResult& r : results) {
    loops.push_back({r.reference, r.measurement, r.command, r.multi_loop});
  }
  return ParamsOfLoops(loops, gains);
}

PidParams TunedPidParams(const std::vector<FoptdIdentification>& models,
                         const std::vector<PidGains>& gains) {
  std::vector<TunedLoop> loops;
  for (const FoptdIdentification& m : models) {
    loops.push_back({m.reference, m.measurement, m.command, m.multi_loop});
  }
  return ParamsOfLoops(loops, gains);
}

namespace {

/// TunePid for a FOPTD rule.
PidTuning TuneFoptd(const Scenario& base, const PidRule& rule, const UltimateGainOptions& options,
                    std::vector<std::string> provenance,
                    const std::function<void(const std::string&)>& on_note) {
  PidTuning t;
  t.rule = rule;
  t.models = IdentifyFoptd(base, options, on_note);
  if (t.models.size() > 1) {
    provenance.push_back(fmt::format(
        "decentralized: loops {} identified one at a time, the other commands 0", options.loops));
  }
  for (const FoptdIdentification& id : t.models) {
    std::string warning;
    PidGains g = PidGainsFromFoptd(t.rule, id.model, &warning);
    if (!id.warning.empty()) warning = warning.empty() ? id.warning : id.warning + "; " + warning;
    if (id.damping > 0) g = WithInnerDamping(g, id.damping, t.rule.name);
    t.gains.push_back(g);
    t.warnings.push_back(warning);
    provenance.push_back(fmt::format("{} by {}, loop {} -> {} -> {}",
                                     DescribeFoptdModel(id.model, 8), id.method, id.reference,
                                     id.measurement, id.command));
    provenance.push_back(id.note);
    if (id.damping > 0) {
      provenance.push_back(fmt::format(
          "the experiment's inner rate loop u = step - {:g} dy/dt is kept: T_d = the rule's T_d "
          "+ D/K",
          id.damping));
    }
    if (!warning.empty()) provenance.push_back("warning: " + warning);
  }
  t.params = TunedPidParams(t.models, t.gains);
  for (size_t i = 0; i < t.models.size(); ++i) {
    // One line per form in use (an integrating loop takes the rule's limit).
    const std::string form = DescribeRule(t.rule, t.models[i].model, t.models[i].damping);
    if (std::find(provenance.begin(), provenance.end(), form) == provenance.end()) {
      provenance.push_back(form);
    }
  }
  provenance.push_back(fmt::format("source: {}", t.rule.source));
  provenance.push_back(
      "1-DOF PID, derivative on the measurement, no derivative filter (b = 1, c = 0, n = inf)");
  t.controller = MakeTunedController("pid", t.params, base, provenance);
  return t;
}

}  // namespace

PidTuning TunePid(const Scenario& base, const std::string& rule, const UltimateGainOptions& options,
                  const UltimateGainProgress& progress, const PidLoopProgress& on_loop,
                  const std::function<void(const std::string&)>& on_note) {
  PidTuning t;
  t.rule = FindPidRule(rule);
  std::vector<std::string> provenance = {
      fmt::format("[controller] tuned by `loopbench tune pid` on scenario '{}' ({})", base.name,
                  base.source_file.empty() ? "built in code" : base.source_file)};
  if (t.rule.kind == PidRuleKind::kFoptd) {
    return TuneFoptd(base, t.rule, options, provenance, on_note);
  }
  if (options.foptd != "auto") {
    throw ConfigError(fmt::format(
        "tune.foptd = {}: the FOPTD model is for the FOPTD rules ({}); rule {} is computed from "
        "the ultimate gain",
        options.foptd, AllowedList([] {
          std::vector<std::string> names;
          for (const PidRule& r : FoptdPidRules()) names.push_back(r.name);
          return names;
        }()),
        t.rule.name));
  }
  const std::vector<UltimateGainOptions> per_loop = PerLoopOptions(base, options);
  if (per_loop.size() > 1) {
    provenance.push_back(fmt::format(
        "decentralized: loops {} tuned one at a time, the other commands 0", options.loops));
  }
  for (size_t i = 0; i < per_loop.size(); ++i) {
    if (on_loop) on_loop(i, per_loop[i].reference);
    t.results.push_back(FindUltimateGain(base, per_loop[i], progress));
    const UltimateGainResult& res = t.results.back();
    t.gains.push_back(PidGainsFromRule(t.rule, res.ku, res.tu));
    provenance.push_back(fmt::format(
        "K_u = {:.8g}, T_u = {:.8g} s by {} ({} experiments), loop {} -> {} -> {}", res.ku, res.tu,
        res.method, res.experiments, res.reference, res.measurement, res.command));
  }
  t.params = TunedPidParams(t.results, t.gains);
  provenance.push_back(
      fmt::format("rule {} ({}): {}", t.rule.name, t.rule.structure, t.rule.formula));
  provenance.push_back(fmt::format("source: {}", t.rule.source));
  t.controller = MakeTunedController("pid", t.params, base, provenance);
  return t;
}

namespace {

/// One loop's part of tune.json: loop, ku, tu, bracket, note (and gains, experiments after).
nlohmann::ordered_json LoopJson(const UltimateGainResult& res) {
  const auto num = JsonNumber;
  nlohmann::ordered_json j;
  j["loop"] = {
      {"reference", res.reference}, {"measurement", res.measurement}, {"command", res.command}};
  j["ku"] = num(res.ku);
  j["tu"] = num(res.tu);
  j["bracket"] = {num(res.k_lo), num(res.k_hi)};
  j["note"] = res.note;
  return j;
}

nlohmann::ordered_json GainsJson(const PidGains& g) {
  const auto num = JsonNumber;
  // n = inf (no derivative filter) is written as "inf", not as null.
  const nlohmann::ordered_json n = std::isinf(g.n) ? nlohmann::ordered_json("inf") : num(g.n);
  return {{"k", num(g.k)}, {"ti", num(g.ti)}, {"td", num(g.td)},
          {"b", num(g.b)}, {"c", num(g.c)},   {"n", n}};
}

/// One FOPTD loop's part of tune.json: loop, foptd.
nlohmann::ordered_json FoptdLoopJson(const FoptdIdentification& id) {
  const auto num = JsonNumber;
  nlohmann::ordered_json j;
  j["loop"] = {
      {"reference", id.reference}, {"measurement", id.measurement}, {"command", id.command}};
  nlohmann::ordered_json f = {{"form", id.model.integrating ? "integrating" : "foptd"},
                              {"k", num(id.model.k)},
                              {"t", num(id.model.t)},
                              {"l", num(id.model.l)},
                              {"method", id.method},
                              {"note", id.note},
                              {"latency", num(id.latency)}};
  if (id.method == "step") {
    f["step"] = num(id.step);
    f["duration"] = num(id.duration);
    f["runs"] = id.runs;
    f["damping"] = num(id.damping);
  }
  j["foptd"] = std::move(f);
  return j;
}

nlohmann::ordered_json ExperimentsJson(const UltimateGainResult& res) {
  const auto num = JsonNumber;
  nlohmann::ordered_json ex = nlohmann::ordered_json::array();
  for (const UltimateGainExperiment& x : res.log) {
    ex.push_back({{"k", num(x.k)},
                  {"classification", x.classification},
                  {"decay_ratio", num(x.decay_ratio)},
                  {"period", num(x.period)},
                  {"amplitude", num(x.amplitude)},
                  {"peaks", x.peaks},
                  {"duration", num(x.duration)},
                  {"diverged", x.diverged}});
  }
  return ex;
}

}  // namespace

nlohmann::ordered_json PidTuneJson(const Scenario& base, const PidTuning& t) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["scenario"] = base.name;
  j["file"] = base.source_file;
  const ordered_json rule = {{"name", t.rule.name},
                             {"structure", t.rule.structure},
                             {"formula", t.rule.formula},
                             {"source", t.rule.source}};
  if (!t.models.empty()) {
    j["method"] = "foptd_" + t.models.front().method;
    if (t.models.size() == 1) {
      j.update(FoptdLoopJson(t.models.front()));
      j["rule"] = rule;
      const RuleForm form = RuleFormFor(t.rule, t.models.front().model, t.models.front().damping);
      j["rule"]["structure"] = form.structure;
      j["rule"]["formula"] = form.formula;
      j["gains"] = GainsJson(t.gains.front());
      j["warning"] = t.warnings.front();
      return j;
    }
    j["rule"] = rule;
    ordered_json loops = ordered_json::array();
    for (size_t i = 0; i < t.models.size(); ++i) {
      ordered_json l = FoptdLoopJson(t.models[i]);
      const RuleForm form = RuleFormFor(t.rule, t.models[i].model, t.models[i].damping);
      l["rule"] = {{"structure", form.structure}, {"formula", form.formula}};
      l["gains"] = GainsJson(t.gains[i]);
      l["warning"] = t.warnings[i];
      loops.push_back(std::move(l));
    }
    j["loops"] = std::move(loops);
    return j;
  }
  j["method"] = t.results.empty() ? std::string() : t.results.front().method;
  if (t.results.size() == 1) {
    j.update(LoopJson(t.results.front()));
    j["rule"] = rule;
    j["gains"] = GainsJson(t.gains.front());
    j["experiments"] = ExperimentsJson(t.results.front());
    return j;
  }
  j["rule"] = rule;
  ordered_json loops = ordered_json::array();
  for (size_t i = 0; i < t.results.size(); ++i) {
    ordered_json l = LoopJson(t.results[i]);
    l["gains"] = GainsJson(t.gains[i]);
    l["experiments"] = ExperimentsJson(t.results[i]);
    loops.push_back(std::move(l));
  }
  j["loops"] = std::move(loops);
  return j;
}

namespace {

/// A study's tuning: one short line per experiment, a summary of the result.
TuneOutcome TuneForStudy(const TuneRequest& request, const UltimateGainOptions& options) {
  int n = 0;
  const auto say = [&](const UltimateGainExperiment& x) {
    if (!request.progress) return;
    request.progress(fmt::format("experiment {:>2}: k = {:<11.6g} {:<9} decay ratio {:.4g}", ++n,
                                 x.k, x.classification, x.decay_ratio));
  };
  const Scenario& base = *request.scenario;
  const auto loop_says = [&](size_t, const std::string& reference) {
    if (request.progress) request.progress("loop " + reference);
  };
  const PidTuning t = TunePid(base, request.settings.at("rule"), options, say,
                              !options.loops.empty() ? PidLoopProgress(loop_says) : nullptr);
  TuneOutcome out;
  out.tuned = t.controller;
  out.summary = fmt::format("pid rule {}:", t.rule.name);
  for (size_t i = 0; i < t.models.size(); ++i) {
    const FoptdIdentification& m = t.models[i];
    const PidGains& g = t.gains[i];
    out.summary +=
        fmt::format("{} {}{} ({}) -> k = {:.5g}, ti = {:.5g} s, td = {:.5g} s{}", i == 0 ? "" : ";",
                    t.models.size() > 1 ? SplitChannelName(m.reference).element + " " : "",
                    DescribeFoptdModel(m.model, 5), m.method, g.k, g.ti, g.td,
                    t.warnings[i].empty() ? std::string() : " (warning: " + t.warnings[i] + ")");
    if (request.progress && !t.warnings[i].empty()) request.progress("warning: " + t.warnings[i]);
  }
  for (size_t i = 0; i < t.results.size(); ++i) {
    const UltimateGainResult& r = t.results[i];
    const PidGains& g = t.gains[i];
    out.summary += fmt::format(
        "{} {}K_u = {:.5g}, T_u = {:.5g} s -> k = {:.5g}, ti = {:.5g} s, td = {:.5g} s",
        i == 0 ? "" : ";", t.results.size() > 1 ? SplitChannelName(r.reference).element + " " : "",
        r.ku, r.tu, g.k, g.ti, g.td);
  }
  out.json = PidTuneJson(base, t);
  return out;
}

}  // namespace

TunerEntry PidTunerEntry() {
  TunerEntry e = MakeTunerEntry<UltimateGainOptions>(
      "pid",
      "ultimate gain K_u, T_u (P-only gain search or relay) + a Ziegler-Nichols / "
      "Tyreus-Luyben rule, or a FOPTD model (moments, step response or given) + a rule of "
      "Li et al. (2012) Table 1 -> pid",
      {{"rule", "tuning rule: " + AllowedList(PidRuleNames()) + " (bench/tune/README.md)", "zn",
        false, [](const std::string& rule) { FindPidRule(rule); }}},
      TuneForStudy, [](const TuneCommand& c, const UltimateGainOptions& o) {
        return RunTunePid(c.scenario_path, c.overrides, c.settings.at("rule"), o, c.out_dir);
      });
  e.check_on_scenario = [](const std::vector<std::string>& options, const Scenario& base) {
    PerLoopOptions(base, ParseTuneOptions<UltimateGainOptions>(options));
  };
  return e;
}

LoopVerdicts VerifyLoops(const Recording& rec, const PidTuning& t) {
  std::vector<std::pair<std::string, std::string>> loops;
  for (const FoptdIdentification& m : t.models) loops.emplace_back(m.reference, m.measurement);
  for (const UltimateGainResult& r : t.results) loops.emplace_back(r.reference, r.measurement);
  LoopVerdicts out;
  const size_t n = rec.rows();
  if (n < 8) return out;
  for (const auto& [r, y] : loops) {
    const int ir = rec.Find(r), iy = rec.Find(y);
    if (ir < 0 || iy < 0) continue;
    const std::vector<double>& rv = rec.columns[ir];
    const std::vector<double>& yv = rec.columns[iy];
    double third = 0, last = 0, r_max = 0;
    const size_t q3 = n / 2, q4 = n - n / 4;
    for (size_t i = 0; i < n; ++i) {
      const double e = std::abs(rv[i] - yv[i]);
      r_max = std::max(r_max, std::abs(rv[i]));
      if (i >= q3 && i < q4) third += e;
      if (i >= q4) last += e;
    }
    third /= static_cast<double>(q4 - q3);
    last /= static_cast<double>(n - q4);
    if (last > 2 * third && last > 0.02 * r_max) {
      out.problems.push_back(fmt::format(
          "the loop {} -> {} is not stable in the scenario: its error |r - y| grows at the end "
          "(mean {:.4g} over the last quarter of the run, {:.4g} over the quarter before)",
          r, y, last, third));
      continue;
    }
    const double dr = rv.back() - rv.front();
    const double e_end = rv.back() - yv.back();
    if (dr == 0 || !std::isfinite(dr)) continue;
    const double share = std::abs(e_end / dr);
    const std::string what = fmt::format(
        "the loop {} -> {} ends {:.3g} % of its reference change {:.4g} away from it "
        "(r - y = {:.4g} at t = {:g} s)",
        r, y, 100 * share, dr, e_end, rec.time.back());
    if (share > 0.5) {
      out.problems.push_back(what +
                             ": it did not get there (stalled, e.g. in friction, or too "
                             "slow for the scenario's duration)");
    } else if (share > 0.02) {
      out.warnings.push_back(what + ": not settled within 2 % at the end of the run");
    }
  }
  return out;
}

}  // namespace lb
