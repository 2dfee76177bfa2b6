#pragma once
/// The `[montecarlo]` section of a study file and its parameter distributions
/// (`[[montecarlo.parameters]]`, `[[cases.montecarlo_parameters]]`): read strictly through one
/// Serialize each, like the rest of the study file. What they mean: bench/study/README.md,
/// "Monte Carlo".

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "bench/core/error.h"
#include "bench/core/params.h"

namespace lb {

/// The distributions a Monte Carlo parameter may follow.
inline const std::vector<std::string>& MonteCarloDistributions() {
  static const std::vector<std::string> names = {"uniform", "percent", "normal", "list"};
  return names;
}

/// One drawn scenario parameter. `distribution` decides the other keys (like a source's
/// `type`): uniform takes lo and hi, percent takes percent, normal takes std and mean, list
/// takes values.
struct MonteCarloParameter {
  /// Scenario key path, TOML dotted-key syntax as a study axis (model.params.delay); it may
  /// end in [i] to draw element i of a numeric array (model.params.den[0]: T of den = [T, 1]),
  /// the other elements keeping the condition's values.
  std::string key;
  std::string distribution = "uniform";  ///< uniform | percent | normal | list.
  double lo = 0;                         ///< uniform: lower end (the key's unit); lo <= hi.
  double hi = 0;                         ///< uniform: upper end (the key's unit).
  double percent = 0;                    ///< percent: half-width in % of the nominal value, > 0.
  /// normal: mean (the key's unit); NaN (not given) = the condition scenario's value.
  double mean = std::numeric_limits<double>::quiet_NaN();
  double std_dev = 0;          ///< Key `std`. normal: standard deviation (the key's unit), > 0.
  std::vector<double> values;  ///< list: the values, each drawn with probability 1/size.

  template <class A>
  void Serialize(A* a) {
    constexpr bool kReading = std::is_same_v<A, TomlReader>;
    constexpr bool kWriting = std::is_same_v<A, TomlWriter>;
    if constexpr (kReading) a->Require("key");
    a->Visit("key", &key, "-",
             "scenario key path drawn, e.g. model.params.delay; [i] at the end draws element i "
             "of a numeric array (model.params.den[0])");
    if constexpr (kReading) a->Require("distribution");
    a->VisitEnum("distribution", &distribution, MonteCarloDistributions(),
                 "uniform: on [lo, hi]; percent: uniform on nominal*(1 -+ percent/100); normal: "
                 "mean + std * N(0, 1), not truncated; list: one of values, each equally likely");
    if (distribution == "uniform") {
      if constexpr (kReading) {
        a->Require("lo");
        a->Require("hi");
      }
      a->Visit("lo", &lo, "key unit", "lower end of the interval (<= hi)", Finite());
      a->Visit("hi", &hi, "key unit", "upper end of the interval", Finite());
    } else if (distribution == "percent") {
      if constexpr (kReading) a->Require("percent");
      a->Visit("percent", &percent, "%",
               "half-width in percent of the nominal value (the condition scenario's value)",
               Positive());
    } else if (distribution == "normal") {
      if constexpr (kReading) a->Require("std");
      if (!kWriting || std::isfinite(mean)) {
        a->Visit("mean", &mean, "key unit",
                 "mean; not given = the condition scenario's value of the key", Finite());
      }
      a->Visit("std", &std_dev, "key unit", "standard deviation (> 0); no truncation", Positive());
    } else {
      if constexpr (kReading) a->Require("values");
      a->Visit("values", &values, "key unit", "the values, each drawn with probability 1/n",
               Finite());
    }
  }
  void Validate() const {
    if (key.empty()) throw KeyError("key", "key: must not be empty");
    if (distribution == "uniform" && lo > hi) {
      throw KeyError("lo", fmt::format("key '{}': distribution \"uniform\" needs lo <= hi, got "
                                       "lo = {} > hi = {}",
                                       key, lo, hi));
    }
    if (distribution == "list" && values.empty()) {
      throw KeyError("values", fmt::format("key '{}': values = []: distribution \"list\" needs "
                                           "at least one value",
                                           key));
    }
  }
};

/// `[montecarlo]` of a study (layout "step"): N samples of every condition's distributions.
struct MonteCarloSection {
  int samples = 0;  ///< N >= 1 when the section is given; 0 = no Monte Carlo.
  /// Seed of the draws; -1 (not given) = the seed of the study's nominal base scenario.
  int seed = -1;
  /// Parameters drawn in every condition (before each case's own montecarlo_parameters).
  std::vector<MonteCarloParameter> parameters;

  template <class A>
  void Serialize(A* a) {
    constexpr bool kReading = std::is_same_v<A, TomlReader>;
    constexpr bool kWriting = std::is_same_v<A, TomlWriter>;
    if constexpr (kReading) a->Require("samples");
    a->Visit("samples", &samples, "-", "number of samples N per condition (>= 1)",
             Bounds{1, std::numeric_limits<double>::infinity()});
    if (!kWriting || seed >= 0) {
      a->Visit("seed", &seed, "-",
               "seed of the draws; not given = the seed of the nominal base scenario",
               Range(0, 2147483647));
    }
    a->Visit("parameters", &parameters, "-",
             "distributions {key, distribution, ...} drawn in every condition, in file order");
  }
};

}  // namespace lb
