// `loopbench tune pid`: the printing and the files of the command (bench/tune/tune_pid.h).

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "bench/run/evaluate.h"
#include "bench/run/exit_codes.h"
#include "bench/run/runner.h"
#include "bench/run/staged_output.h"
#include "bench/tune/tune_error.h"
#include "bench/tune/tune_pid.h"

namespace lb {
int RunTunePid(const std::string& scenario_path, const std::vector<std::string>& overrides,
               const std::string& rule_name, const UltimateGainOptions& options,
               const std::string& out_dir) {
  const PidRule& rule = FindPidRule(rule_name);
  const bool foptd = rule.kind == PidRuleKind::kFoptd;
  ValidateUltimateGainOptions(options);
  const Scenario base = LoadScenario(scenario_path, overrides);
  PerLoopOptions(base, options);  // an unknown tune.loops entry is a configuration error (exit 2)
  fmt::print("{}: {}\n", base.name, base.source_file);
  if (foptd) {
    fmt::print("  tune pid: FOPTD rule {}, model by tune.foptd = {}\n", rule.name, options.foptd);
  } else if (options.method == "relay") {
    fmt::print("  tune pid: relay (d = {:g}, hysteresis {:g}, bias {:g})\n",
               options.relay_amplitude, options.relay_hysteresis, options.relay_bias);
  } else {
    fmt::print("  tune pid: {} (k from {:g} by x{:g} up to k_max = {:g}, rel_tol {:g})\n",
               options.method, options.k_min, options.k_factor, options.k_max, options.rel_tol);
  }
  int n = 0;
  const auto print = [&](const UltimateGainExperiment& x) {
    fmt::print(
        "  {:>3}  {} = {:<12.7g} {:<11} decay ratio {:<10.6g} period {:<10.6g} s  "
        "({} peaks, {:g} s{})\n",
        ++n, options.method == "relay" ? "d" : "k", x.k, x.classification, x.decay_ratio, x.period,
        x.peaks, x.duration, x.diverged ? ", diverged" : "");
  };
  // Built beside OUT/<scenario>/tune_pid/ and swapped in when complete: no controller.toml of
  // an earlier tuning survives a tuning that found none.
  StagedOutput stage(out_dir + "/" + base.name + "/tune_pid");
  const std::string dir = stage.dir().string();
  const std::string where = base.name + "/tune_pid";
  Verdicts verdicts;
  PidTuning t;
  try {
    const auto loop_header = [&](size_t i, const std::string& reference) {
      fmt::print("  loop {} ({}):\n", i + 1, reference);
      n = 0;
    };
    t = TunePid(base, rule_name, options, print,
                options.loops.empty() ? nullptr : PidLoopProgress(loop_header),
                [](const std::string& line) { fmt::print("  {}\n", line); });
  } catch (const NoDesignError& e) {
    // The experiments ran and found no ultimate gain: a result (exit 1), kept in tune.json.
    nlohmann::ordered_json j = JsonVersionFields();
    j["scenario"] = base.name;
    j["file"] = base.source_file;
    j["method"] = options.method;
    return EndWithoutDesign(e, std::move(j), &stage, where, &verdicts);
  }
  verdicts.Pass();
  for (size_t i = 0; i < t.models.size(); ++i) {
    const FoptdIdentification& m = t.models[i];
    fmt::print("  {} ({}; loop {} -> {} -> {})\n  {}\n", DescribeFoptdModel(m.model, 7), m.method,
               m.reference, m.measurement, m.command, m.note);
    const PidGains& g = t.gains[i];
    fmt::print("  {}\n  -> k = {:.7g}, ti = {}, td = {:.7g} s\n",
               DescribeRule(t.rule, m.model, m.damping), g.k,
               g.ti == 0 ? std::string("0 (no integral action)") : fmt::format("{:.7g} s", g.ti),
               g.td);
    if (!t.warnings[i].empty()) fmt::print("  warning: {}\n", t.warnings[i]);
  }
  for (size_t i = 0; i < t.results.size(); ++i) {
    const UltimateGainResult& res = t.results[i];
    fmt::print("  K_u = {:.7g}, T_u = {:.7g} s ({} experiments; loop {} -> {} -> {})\n", res.ku,
               res.tu, res.experiments, res.reference, res.measurement, res.command);
    if (!res.note.empty()) fmt::print("  note: {}\n", res.note);
    const PidGains& g = t.gains[i];
    fmt::print("  rule {} ({}): {}\n  -> k = {:.7g}, ti = {:.7g} s, td = {:.7g} s\n", t.rule.name,
               t.rule.structure, t.rule.formula, g.k, g.ti, g.td);
  }

  WriteControllerFile(t.controller, dir);
  nlohmann::ordered_json j = JsonVersionFields();
  j.update(PidTuneJson(base, t));

  // Verification: the scenario with the tuned controller.
  const Scenario tuned =
      WithController(base, t.controller.controller, stage.target().string() + "/controller.toml");
  const RunResult run = RunScenario(tuned, "");
  const Summary sum = Evaluate(tuned, run);
  WriteRunFolder(tuned, sum, dir + "/verify");
  JudgeRun(sum, where + "/verify", &verdicts);
  const LoopVerdicts loops = run.diverged ? LoopVerdicts{} : VerifyLoops(run.recording, t);
  for (const std::string& p : loops.problems) verdicts.Fail(where + "/verify", p);
  j["verify"] = {{"status", sum.status},
                 {"diverged", run.diverged},
                 {"problems", loops.problems},
                 {"warnings", loops.warnings}};
  j["passed"] = verdicts.exit_code() == kExitOk;
  WriteFileAtomically(dir + "/tune.json", j.dump(2) + "\n");
  stage.Commit();
  fmt::print("  verify: {}\n", OneLineResult(sum));
  for (const std::string& p : loops.problems) fmt::print("  verify: {}\n", p);
  for (const std::string& w : loops.warnings) fmt::print("  verify: warning: {}\n", w);
  fmt::print("  -> {}/\n", stage.target().string());
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace lb
