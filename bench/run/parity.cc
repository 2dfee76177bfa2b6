#include "bench/run/parity.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "bench/record/recorder.h"
#include "bench/report/tube.h"
#include "bench/run/evaluate.h"

namespace lb {

std::vector<EngineParity> CompareWithReference(const RunResult& reference,
                                               const std::vector<const RunResult*>& others,
                                               double tolerance) {
  std::vector<EngineParity> out;
  const Recording& ref = reference.recording;
  for (const RunResult* run : others) {
    EngineParity ep;
    ep.engine = run->engine;
    const Recording& test = run->recording;
    for (size_t c = 0; c < ref.channels.size(); ++c) {
      const int ti = test.Find(ref.channels[c].name);
      if (ti < 0) continue;
      ChannelParity cp;
      cp.channel = ref.channels[c].name;
      cp.unit = ref.channels[c].unit;
      cp.tolerance = tolerance;
      TubeOptions o;
      o.tolerance = tolerance;
      const TubeResult r = CompareTube(ref.time, ref.columns[c], test.time, test.columns[ti], o);
      // A run that stopped early (diverged) fails parity even where its rows are inside.
      const bool complete = test.rows() == ref.rows() && !run->diverged && !reference.diverged;
      cp.passed = r.passed && complete;
      cp.max_excursion = r.max_excursion;
      cp.at_time = r.passed ? (complete ? NAN : test.time.empty() ? 0 : test.time.back())
                            : r.at_time;
      ep.passed &= cp.passed;
      ep.channels.push_back(cp);
    }
    out.push_back(ep);
  }
  return out;
}

void WriteParity(const std::vector<EngineParity>& parity, const std::string& scenario_name,
                 double tolerance, const std::string& dir) {
  bool passed = true;
  for (const EngineParity& ep : parity) passed &= ep.passed;
  nlohmann::ordered_json j = JsonVersionFields();
  j["scenario"] = scenario_name;
  j["tolerance"] = tolerance;
  j["passed"] = passed;
  nlohmann::ordered_json engines = nlohmann::ordered_json::object();
  std::string md = fmt::format(
      "# Parity: {}\n\nEvery recorded channel of each engine compared with the analytic "
      "reference by the csv-compare tube of the Modelica Standard Library and the FMI "
      "cross-check (README, 'Metric definitions'): a rectangle of half-width tol x max(time "
      "range, |t_min|) and half-height tol x max(value range, |y_min|, 1e-3) on every reference "
      "sample, tol = {:g}. `max excursion` is the largest distance outside the tube in the "
      "channel's unit (0 = inside everywhere).\n\n",
      scenario_name, tolerance);
  std::vector<std::string> failed_engines;
  for (const EngineParity& ep : parity) {
    if (!ep.passed) failed_engines.push_back(ep.engine);
  }
  md += passed ? std::string("Verdict: **PASS**, every engine inside the tube on every "
                             "channel.\n\n")
               : fmt::format("Verdict: **FAIL**, outside the tube: {}.\n\n",
                             fmt::join(failed_engines, ", "));
  for (const EngineParity& ep : parity) {
    nlohmann::ordered_json channels = nlohmann::ordered_json::object();
    int failed = 0;
    for (const ChannelParity& c : ep.channels) failed += !c.passed;
    md += fmt::format("## {} vs reference: {} ({} of {} channels inside)\n\n", ep.engine,
                      ep.passed ? "PASS" : "FAIL", ep.channels.size() - failed,
                      ep.channels.size());
    md += "| channel | unit | tolerance | max excursion | at time (s) | passed |\n";
    md += "|---|---|---|---|---|---|\n";
    for (const ChannelParity& c : ep.channels) {
      channels[c.channel] = {{"unit", c.unit},
                             {"tolerance", c.tolerance},
                             {"max_excursion", c.max_excursion},
                             {"at_time", JsonNumber(c.at_time)},
                             {"passed", c.passed}};
      md += fmt::format("| `{}` | {} | {:g} | {:.3g} | {} | {} |\n", c.channel, c.unit, c.tolerance,
                        c.max_excursion,
                        std::isfinite(c.at_time) ? fmt::format("{:.4g}", c.at_time) : "-",
                        c.passed ? "yes" : "**no**");
    }
    md += "\n";
    engines[ep.engine] = {{"passed", ep.passed}, {"channels", std::move(channels)}};
  }
  j["engines"] = std::move(engines);
  WriteFileAtomically(dir + "/parity.json", j.dump(2) + "\n");
  WriteFileAtomically(dir + "/parity.md", md);
}

void JudgeParity(const std::vector<EngineParity>& parity, const std::string& scenario_name,
                 double tolerance, Verdicts* verdicts) {
  for (const EngineParity& ep : parity) {
    std::vector<std::string> outside;
    for (const ChannelParity& c : ep.channels) {
      if (!c.passed) outside.push_back(c.channel);
    }
    verdicts->Judge(ep.passed, fmt::format("{}/parity {} vs reference", scenario_name, ep.engine),
                    fmt::format("{} of {} channels outside the {:g} tube: {}", outside.size(),
                                ep.channels.size(), tolerance, fmt::join(outside, ", ")));
  }
}

}  // namespace lb
