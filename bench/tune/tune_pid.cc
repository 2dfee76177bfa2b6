#include "bench/tune/tune_pid.h"

#include <fmt/format.h>

#include "bench/run/evaluate.h"

namespace lb {

PidParams TunedPidParams(const UltimateGainResult& res, const PidGains& g) {
  return TunedPidParams(std::vector<UltimateGainResult>{res}, std::vector<PidGains>{g});
}

PidParams TunedPidParams(const std::vector<UltimateGainResult>& results,
                         const std::vector<PidGains>& gains) {
  PidParams p;
  p.k.clear();
  p.ti.clear();
  p.td.clear();
  p.b.clear();
  p.c.clear();
  p.n.clear();
  bool explicit_loops = results.size() > 1;
  for (size_t i = 0; i < results.size() && i < gains.size(); ++i) {
    const UltimateGainResult& res = results[i];
    const PidGains& g = gains[i];
    p.k.push_back(RoundTuned(g.k));
    p.ti.push_back(RoundTuned(g.ti));
    p.td.push_back(RoundTuned(g.td));
    p.b.push_back(RoundTuned(g.b));
    p.c.push_back(RoundTuned(g.c));
    p.n.push_back(RoundTuned(g.n));
    // Explicit loops where pairing by element would not find them: several commands, or a
    // command named for another element than the reference (u/motor/voltage positions
    // r/load/angle).
    explicit_loops |= res.multi_loop || SplitChannelName(res.command).element !=
                                            SplitChannelName(res.reference).element;
  }
  if (explicit_loops) {
    for (const UltimateGainResult& res : results) {
      p.loops.push_back(LoopChannels{res.measurement, res.reference, res.command});
    }
  }
  return p;
}

PidTuning TunePid(const Scenario& base, const std::string& rule, const UltimateGainOptions& options,
                  const UltimateGainProgress& progress, const PidLoopProgress& on_loop) {
  PidTuning t;
  t.rule = FindPidRule(rule);
  const std::vector<UltimateGainOptions> per_loop = PerLoopOptions(base, options);
  std::vector<std::string> provenance = {
      fmt::format("[controller] tuned by `loopbench tune pid` on scenario '{}' ({})", base.name,
                  base.source_file.empty() ? "built in code" : base.source_file)};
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
  return {{"k", num(g.k)}, {"ti", num(g.ti)}, {"td", num(g.td)},
          {"b", num(g.b)}, {"c", num(g.c)},   {"n", num(g.n)}};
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
  j["method"] = t.results.empty() ? std::string() : t.results.front().method;
  const ordered_json rule = {{"name", t.rule.name},
                             {"structure", t.rule.structure},
                             {"formula", t.rule.formula},
                             {"source", t.rule.source}};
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
      "Tyreus-Luyben rule -> pid",
      {{"rule",
        "tuning rule: " + AllowedList(PidRuleNames()) + " (bench/tune/README.md)",
        "zn",
        false,
        [](const std::string& rule) { FindPidRule(rule); }}},
      TuneForStudy,
      [](const TuneCommand& c, const UltimateGainOptions& o) {
        return RunTunePid(c.scenario_path, c.overrides, c.settings.at("rule"), o, c.out_dir);
      });
  e.check_on_scenario = [](const std::vector<std::string>& options, const Scenario& base) {
    PerLoopOptions(base, ParseTuneOptions<UltimateGainOptions>(options));
  };
  return e;
}

}  // namespace lb
