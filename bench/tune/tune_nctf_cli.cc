// `loopbench tune nctf`: the printing and the files of the command (bench/tune/tune_nctf.h).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>

#include "bench/core/error.h"
#include "bench/run/evaluate.h"
#include "bench/run/exit_codes.h"
#include "bench/run/staged_output.h"
#include "bench/tune/tune_error.h"
#include "bench/tune/nctf_tune_steps.h"
#include "renders/plots.h"
#include "renders/render_error.h"

namespace lb {

int RunTuneNctf(const std::string& scenario_path, const std::vector<std::string>& overrides,
                const NctfTuneOptions& options, const std::string& out_dir) {
  namespace fs = std::filesystem;
  ValidateNctfTuneOptions(options);
  const Scenario exp = LoadScenario(scenario_path, overrides);
  fmt::print("{}: {}\n", exp.name, exp.source_file);
  fmt::print("  tune nctf: {} probe, margin {:g}, {}\n", options.probe, options.margin,
             options.wn > 0 ? fmt::format("omega_n = {:g} rad/s", options.wn)
                            : fmt::format("omega_n search {:g} ... {:g} rad/s ({} points)",
                                          options.wn_min, options.wn_max, options.wn_points));
  // Built beside OUT/<scenario>/tune_nctf/ and swapped in when complete: no controller.toml of
  // an earlier design survives a search that found none.
  StagedOutput stage(out_dir + "/" + exp.name + "/tune_nctf");
  const std::string dir = stage.dir().string();
  const std::string where = exp.name + "/tune_nctf";
  Verdicts verdicts;
  NctfTuneResult r;
  NctfTuneResult partial;
  try {
    r = TuneNctf(exp, options, [](const std::string& line) { fmt::print("  {}\n", line); },
                 &partial);
  } catch (const NoDesignError& e) {
    // No stable design: a result (exit 1); tune.json keeps what the search measured (every
    // candidate and why it failed).
    nlohmann::ordered_json j = JsonVersionFields();
    if (!partial.candidates.empty()) {
      j.update(NctfTuneJson(exp, options, partial));
    } else {
      j["scenario"] = exp.name;
      j["file"] = exp.source_file;
    }
    return EndWithoutDesign(e, std::move(j), &stage, where, &verdicts);
  }
  verdicts.Pass();
  const NctfDesign& d = r.design;
  fmt::print("  chosen omega_n = {:.4g} rad/s, zeta = {:.4g} ({:g} x zeta_prac {:.4g}): kp = "
             "{:.5g}, ki = {:.5g} ({} closed-loop probes)\n",
             d.pi.wn, d.pi.zeta, d.pi.margin, d.pi.zeta_prac, d.pi.gains.kp, d.pi.gains.ki,
             r.probes);

  WriteControllerFile(r.controller, dir);
  WriteFileAtomically(dir + "/nct.csv", NctCsv(d.nct));

  // The experiment as a run folder (the run TuneNctf analysed).
  const Summary exp_sum = Evaluate(exp, r.experiment_run);
  WriteRunFolder(exp, exp_sum, dir + "/experiment");

  // Verification: the chosen design's probe runs (the search ran them with these gains).
  const std::vector<NctfProbeRun>& v = r.verify;
  std::vector<Summary> vsums;
  std::vector<std::string> vdirs;
  for (size_t k = 0; k < v.size(); ++k) {
    const double step = options.probe_steps[k];
    const Scenario verify =
        NctfClosedLoopScenario(exp, r, r.params, step, options.probe_duration);
    vsums.push_back(Evaluate(verify, v[k].run));
    vdirs.push_back(fmt::format("{}/verify/step_{}", dir, k + 1));
    WriteRunFolder(verify, vsums.back(), vdirs.back());
    const NctfProbeRun& p = v[k];
    const std::string at = fmt::format("{}/verify/step_{}", where, k + 1);
    JudgeRun(vsums.back(), at, &verdicts);
    verdicts.Judge(p.stable || p.run.diverged, at,
                   fmt::format("not stable: angle band {:.3g} rad > {:.3g}", p.band,
                               r.stable_band));
    fmt::print("  verify step {} ({:g} rad): {}; settling {:.4g} s, overshoot {:.3g} %, |e_end| "
               "{:.3g} rad, angle band {:.3g} rad (stable if <= {:.3g})\n",
               k + 1, step, vsums.back().status, p.settling_time, p.overshoot, p.final_error,
               p.band, r.stable_band);
  }

  // Plots: experiment, averaged response, NCT, practical stability limit, the verification runs.
  std::vector<std::string> plots;
  try {
    plots = WriteNctfPlots(exp, options, r, dir);
    for (size_t k = 0; k < v.size(); ++k) {
      for (const std::string& f : WritePlots(v[k].run.recording, vsums[k].units,
                                             vdirs[k] + "/plots", exp.name + " NCTF")) {
        plots.push_back(f);
      }
    }
  } catch (const RenderError& e) {
    fmt::print("  plots: failed: {}\n", e.what());
    verdicts.Fail(where + "/plots", std::string("plots failed: ") + e.what());
  }

  using nlohmann::ordered_json;
  const auto num = JsonNumber;
  ordered_json j = JsonVersionFields();
  j.update(NctfTuneJson(exp, options, r));
  ordered_json ver = ordered_json::array();
  for (size_t k = 0; k < v.size(); ++k) {
    const NctfProbeRun& p = v[k];
    ver.push_back({{"step", num(options.probe_steps[k])},
                   {"status", vsums[k].status},
                   {"stable", p.stable},
                   {"band", num(p.band)},
                   {"settling_time", num(p.settling_time)},
                   {"overshoot", num(p.overshoot)},
                   {"final_error", num(p.final_error)}});
  }
  j["verify"] = std::move(ver);
  for (std::string& p : plots) p = stage.Final(p);
  j["plots"] = plots;
  j["passed"] = verdicts.exit_code() == kExitOk;
  WriteFileAtomically(dir + "/tune.json", j.dump(2) + "\n");
  stage.Commit();
  fmt::print("  -> {}/\n", stage.target().string());
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace lb
