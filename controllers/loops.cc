#include "controllers/loops.h"

#include <fmt/format.h>

namespace lb {
namespace {

/// The reference paired with a command of element `element`: the only r/<element>/* channel,
/// or, when there are several, the only one whose quantity is also measured (y/<element>/q).
int PairReference(const ControllerSetup& setup, const std::string& element,
                  const std::string& where, const std::string& command) {
  std::vector<int> candidates;
  for (int r = 0; r < setup.references.size(); ++r) {
    if (SplitChannelName(setup.references[r].name).element == element) candidates.push_back(r);
  }
  if (candidates.empty()) {
    throw ConfigError(fmt::format(
        "{}: no reference for command '{}': add a source for r/{}/<quantity> under "
        "[references] (references given: {})",
        where, command, element, setup.references.empty() ? "none" : setup.references.Names()));
  }
  if (candidates.size() == 1) return candidates[0];
  // Several references for this element: keep those whose quantity is measured.
  std::vector<int> measured;
  std::string names;
  for (int r : candidates) {
    const ChannelName cr = SplitChannelName(setup.references[r].name);
    if (setup.measurements.Find("y/" + cr.element + "/" + cr.quantity) >= 0) measured.push_back(r);
    names += (names.empty() ? "" : ", ") + setup.references[r].name;
  }
  if (measured.size() == 1) return measured[0];
  throw ConfigError(fmt::format(
      "{}: more than one reference for element '{}' ({}) and {} of them with a matching "
      "measurement; list the loops explicitly in controller.params.loops",
      where, element, names, measured.empty() ? "none" : "more than one"));
}

/// The only command of element `element`.
int PairCommand(const ControllerSetup& setup, const std::string& element,
                const std::string& where) {
  int found = -1;
  for (int u = 0; u < setup.commands.size(); ++u) {
    if (SplitChannelName(setup.commands[u].name).element != element) continue;
    if (found >= 0) {
      throw ConfigError(
          fmt::format("{}: more than one command for element '{}' ({} and {}); "
                      "give the loop's command",
                      where, element, setup.commands[found].name, setup.commands[u].name));
    }
    found = u;
  }
  if (found < 0) {
    throw ConfigError(fmt::format("{}: no command u/{}/<quantity>; commands are: {}", where,
                                  element,
                                  setup.commands.empty() ? "(none)" : setup.commands.Names()));
  }
  return found;
}

}  // namespace

std::vector<LoopIndex> ResolveLoops(const std::vector<LoopChannels>& loops,
                                    const ControllerSetup& setup, const std::string& controller) {
  const std::string what = "controller '" + controller + "'";
  // Auto-pairing: one loop per command, everything else filled below.
  std::vector<LoopChannels> named = loops;
  if (named.empty()) {
    for (const Channel& c : setup.commands.channels()) named.push_back({"", "", c.name});
  }
  std::vector<LoopIndex> out;
  for (size_t k = 0; k < named.size(); ++k) {
    const LoopChannels& l = named[k];
    const std::string where =
        loops.empty() ? what : fmt::format("{} (controller.params.loops[{}])", what, k);
    LoopIndex i;
    // Command: given, or the only command of the reference's (or measurement's) element.
    if (!l.command.empty()) {
      i.u = setup.commands.Require(l.command, where + " loop command");
    } else if (!l.reference.empty() || !l.measurement.empty()) {
      i.u = PairCommand(setup,
                        SplitChannelName(l.reference.empty() ? l.measurement : l.reference).element,
                        where);
    } else {
      throw ConfigError(where +
                        ": a loop needs at least one of command, reference, "
                        "measurement");
    }
    const std::string& command = setup.commands[i.u].name;
    // Reference: given, or paired by the command's element.
    if (!l.reference.empty()) {
      i.r = setup.references.Require(l.reference, where + " loop reference");
    } else {
      i.r = PairReference(setup, SplitChannelName(command).element, where, command);
    }
    // Measurement: given, or y/<element>/<quantity> of the reference.
    if (!l.measurement.empty()) {
      i.y = setup.measurements.Require(l.measurement, where + " loop measurement");
    } else {
      const ChannelName cr = SplitChannelName(setup.references[i.r].name);
      i.y = setup.measurements.Require("y/" + cr.element + "/" + cr.quantity,
                                       where + " measurement for " + setup.references[i.r].name);
    }
    for (const LoopIndex& o : out) {
      if (o.u == i.u) {
        throw ConfigError(
            fmt::format("{}: command '{}' is driven by more than one loop", where, command));
      }
    }
    out.push_back(i);
  }
  return out;
}

std::vector<double> PerLoop(const std::vector<double>& values, size_t loops,
                            const std::string& key) {
  if (values.size() == 1) return std::vector<double>(loops, values[0]);
  if (values.size() == loops) return values;
  throw ConfigError(
      fmt::format("controller.params.{}: has {} values; give one value for "
                  "every loop or exactly one per loop ({} loop{})",
                  key, values.size(), loops, loops == 1 ? "" : "s"));
}

std::vector<int> PerLoopMeasurements(const ControllerSetup& setup,
                                     const std::vector<std::string>& names, size_t loops,
                                     const std::string& key, const std::string& unit,
                                     const std::string& controller) {
  std::vector<int> index(loops, -1);
  if (names.empty()) return index;
  if (names.size() != loops) {
    throw ConfigError(fmt::format(
        "controller.params.{}: {} channel(s) given for {} {}(s); give one measurement channel "
        "per {} (\"\" = none)",
        key, names.size(), loops, unit, unit));
  }
  for (size_t i = 0; i < loops; ++i) {
    if (names[i].empty()) continue;
    index[i] = setup.measurements.Find(names[i]);
    if (index[i] < 0) {
      throw ConfigError(fmt::format(
          "controller '{}': controller.params.{}[{}] = '{}': no such measurement channel; "
          "measurement channels: {}",
          controller, key, i, names[i],
          setup.measurements.empty() ? std::string("(none)") : setup.measurements.Names()));
    }
  }
  return index;
}

}  // namespace lb
