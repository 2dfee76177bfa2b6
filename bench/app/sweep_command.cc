// `loopbench sweep`: a grid of scenario variants, run in parallel (bench/run/sweep.h).

#include <fmt/format.h>

#include <string>
#include <vector>

#include "bench/app/commands.h"
#include "bench/core/error.h"
#include "bench/run/sweep.h"

namespace lb {
namespace {

/// The grid: the --vary axes, or the scenario's [sweep] vary list without them. Throws
/// ConfigError when both are empty.
SweepOptions SweepOptionsOf(const SweepArgs& args) {
  SweepOptions o;
  o.scenario_path = args.scenario_path;
  o.overrides = args.overrides;
  const Scenario base = LoadScenario(args.scenario_path, args.overrides);
  const std::vector<std::string>& varies = args.varies.empty() ? base.sweep.vary : args.varies;
  if (varies.empty()) {
    throw ConfigError(args.scenario_path +
                      ": nothing to sweep: give --vary key=v1,v2,... or a [sweep] vary list "
                      "in the scenario");
  }
  for (const std::string& v : varies) o.axes.push_back(ParseVary(v));
  if (!args.engine.empty()) o.engines = EnginesFor(base, args.engine);
  o.out_dir = args.out_dir;
  o.jobs = args.jobs;
  return o;
}

}  // namespace

int SweepCommand(const SweepArgs& args) {
  const Verdicts verdicts = RunSweep(SweepOptionsOf(args));
  fmt::print("{}\n", verdicts.SummaryLine());
  return verdicts.exit_code();
}

}  // namespace lb
