#pragma once
/// Cross-engine parity: every recorded channel of each engine against the reference run,
/// by the csv-compare tube (bench/report/tube.h, README "Metric definitions").

#include <string>
#include <vector>

#include "bench/run/exit_codes.h"
#include "bench/run/runner.h"

namespace lb {

struct ChannelParity {
  std::string channel;
  std::string unit;          ///< The channel's unit (of max_excursion).
  double tolerance = 0;      ///< Relative tube tolerance used.
  double max_excursion = 0;  ///< Largest distance outside the tube (channel unit); 0 inside.
  double at_time = 0;        ///< s, where (NaN if inside everywhere).
  bool passed = false;
};

struct EngineParity {
  std::string engine;
  bool passed = true;
  std::vector<ChannelParity> channels;
};

/// Compares each non-reference run with `reference` channel by channel.
std::vector<EngineParity> CompareWithReference(const RunResult& reference,
                                               const std::vector<const RunResult*>& others,
                                               double tolerance);

/// Writes parity.json and parity.md into `dir` (atomically). parity.json: loopbench_version,
/// schema_version, scenario, tolerance, passed (the verdict: every engine passed), and per
/// engine its verdict and every channel (unit, tolerance, max_excursion, at_time, passed).
void WriteParity(const std::vector<EngineParity>& parity, const std::string& scenario_name,
                 double tolerance, const std::string& dir);

/// The parity verdict of each engine, named "<scenario>/parity <engine> vs reference"; a
/// failed one says how many channels left the tube and which.
void JudgeParity(const std::vector<EngineParity>& parity, const std::string& scenario_name,
                 double tolerance, Verdicts* verdicts);

}  // namespace lb
