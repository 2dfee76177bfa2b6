#pragma once
/// Pieces shared by the tuners (`loopbench tune pid`, `loopbench tune nctf`).

#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace lb {

/// A settable option field of a tuner's options struct.
/// A list is given as comma-separated numbers: probe_steps=0.01,0.02.
using TuneFieldPtr = std::variant<double*, int*, std::string*, std::vector<double>*>;

/// Sets the field named by "key=value" (a leading "tune." is accepted; a string value may be
/// quoted; a list is comma-separated numbers, optionally in [...]). Throws ConfigError naming `tune.<key>` and listing the keys that exist, or naming
/// the value that does not parse; `example` is shown for a malformed assignment.
void SetTuneField(const std::vector<std::pair<std::string, TuneFieldPtr>>& fields,
                  const std::string& assignment, const std::string& example);

/// A TOML number literal with 12 significant digits (always with a '.' or exponent).
std::string TomlNumber(double v);

}  // namespace lb
