#pragma once
/// Loop bindings shared by the decentralized (one loop per channel pair) controllers.

#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"

namespace lb {

/// Channels of one SISO loop, by name. Empty names are filled automatically (see
/// ResolveLoops).
struct LoopChannels {
  std::string measurement;  ///< e.g. "y/joint1/angle".
  std::string reference;    ///< e.g. "r/joint1/angle".
  std::string command;      ///< e.g. "u/joint1/torque".
  template <class A>
  void Serialize(A* a) {
    a->Visit("measurement", &measurement, "-", "measured channel y");
    a->Visit("reference", &reference, "-", "reference channel r");
    a->Visit("command", &command, "-", "command channel u");
  }
};

/// Indices of one loop in the y, r and u vectors.
struct LoopIndex {
  int y = -1, r = -1, u = -1;
};

/// Resolves loops against `setup`. With an empty `loops`, one loop per command u/E/*: the
/// reference r/E/<q> with the same element E (when E has several references, the only one whose
/// quantity is measured), and the measurement y/E/<q> of the same quantity. In an explicit
/// loop, an empty command is the only command of the reference's element, an empty reference
/// is paired as above and an empty measurement is y/E/<q> of the reference. A command driven
/// by two loops is an error. Throws ConfigError naming the controller and listing the channels
/// that exist.
std::vector<LoopIndex> ResolveLoops(const std::vector<LoopChannels>& loops,
                                    const ControllerSetup& setup, const std::string& controller);

/// Per-loop value from a list that holds either one value for every loop or one per loop;
/// throws ConfigError naming `key` otherwise.
std::vector<double> PerLoop(const std::vector<double>& values, size_t loops,
                            const std::string& key);

/// Index in setup.measurements of each of `names`, one per loop ("" = none: -1; an empty list:
/// every loop -1). `key` is the parameter (controller.params.<key>), `unit` what a loop is
/// ("loop", "command"), `controller` the controller's name. Throws ConfigError for a list of
/// another length or a name that is no measurement, listing the measurements.
std::vector<int> PerLoopMeasurements(const ControllerSetup& setup,
                                     const std::vector<std::string>& names, size_t loops,
                                     const std::string& key, const std::string& unit,
                                     const std::string& controller);

}  // namespace lb
