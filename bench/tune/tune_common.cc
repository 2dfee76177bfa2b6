#include "bench/tune/tune_common.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <algorithm>
#include <limits>

#include "bench/core/error.h"

namespace lb {

void SetTuneField(const std::vector<std::pair<std::string, TuneFieldPtr>>& fields,
                  const std::string& assignment, const std::string& example) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--tune '" + assignment + "': expected key=value, e.g. " + example);
  }
  std::string key = assignment.substr(0, eq);
  std::string value = assignment.substr(eq + 1);
  if (key.rfind("tune.", 0) == 0) key = key.substr(5);
  std::string keys;
  for (const auto& [name, ptr] : fields) {
    keys += (keys.empty() ? "" : ", ") + name;
    if (name != key) continue;
    if (std::string* const* s = std::get_if<std::string*>(&ptr)) {
      if (value.size() >= 2 && value.front() == '"' && value.back() == '"') {
        value = value.substr(1, value.size() - 2);
      }
      **s = value;
      return;
    }
    if (std::vector<double>* const* list = std::get_if<std::vector<double>*>(&ptr)) {
      std::string items = value;
      if (items.size() >= 2 && items.front() == '[' && items.back() == ']') {
        items = items.substr(1, items.size() - 2);
      }
      std::vector<double> out;
      size_t start = 0;
      while (start <= items.size()) {
        const size_t comma = std::min(items.find(',', start), items.size());
        const std::string item = items.substr(start, comma - start);
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (item.empty() || *end != '\0') {
          throw ConfigError(fmt::format(
              "--tune {}: tune.{} expects comma-separated numbers, got '{}'", assignment, key,
              item));
        }
        out.push_back(v);
        start = comma + 1;
      }
      **list = out;
      return;
    }
    const char* begin = value.c_str();
    char* end = nullptr;
    if (double* const* d = std::get_if<double*>(&ptr)) {
      const double v = std::strtod(begin, &end);
      if (value.empty() || *end != '\0') {
        throw ConfigError(
            fmt::format("--tune {}: tune.{} expects a number, got '{}'", assignment, key, value));
      }
      **d = v;
      return;
    }
    int* const* i = std::get_if<int*>(&ptr);
    const long v = std::strtol(begin, &end, 10);
    if (value.empty() || *end != '\0' || v < std::numeric_limits<int>::min() ||
        v > std::numeric_limits<int>::max()) {
      throw ConfigError(
          fmt::format("--tune {}: tune.{} expects an integer, got '{}'", assignment, key, value));
    }
    **i = static_cast<int>(v);
    return;
  }
  throw ConfigError(
      fmt::format("--tune {}: unknown option tune.{}; options are: {}", assignment, key, keys));
}

std::string TomlNumber(double v) {
  std::string s = fmt::format("{:.12g}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace lb
