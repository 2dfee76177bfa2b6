#include "bench/core/params.h"

#include <algorithm>
#include <limits>
#include <sstream>

namespace lb {

std::string Bounds::Describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (!has_lo && !has_hi) return lo_open && hi_open ? "finite" : "any number but NaN";
  if (has_lo && !has_hi) {
    return fmt::format("{} {:g}{}", lo_open ? ">" : ">=", lo, hi_open ? " and finite" : "");
  }
  if (!has_lo && has_hi) return fmt::format("{} {:g}", hi_open ? "<" : "<=", hi);
  return fmt::format("{}{:g}, {:g}{}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]");
}

namespace {

/// The source name of the nodes SetByPath puts in a table; WhereIs recognises it.
constexpr std::string_view kSetOrigin = "from --set ";

}  // namespace

std::string WhereIs(const std::string& file, const toml::source_region& region) {
  if (region.path && region.path->rfind(kSetOrigin, 0) == 0) {
    return file.empty() ? *region.path : fmt::format("{} (applied to {})", *region.path, file);
  }
  if (region.begin.line == 0) return file;
  return fmt::format("{}:{}:{}", file, region.begin.line, region.begin.column);
}

std::string TomlTypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}

std::string TomlReader::WhereKey(const char* key) const {
  const toml::node* node = table_ ? table_->get(key) : nullptr;
  return WhereIs(file_, node ? node->source() : where_);
}

void TomlReader::Fail(const toml::node& node, const std::string& path,
                      const std::string& what) const {
  throw ConfigError(fmt::format("{}: {}: {}", WhereIs(file_, node.source()), path, what));
}

static std::optional<double> AsNumber(const toml::node& node) {
  if (auto v = node.value_exact<double>()) return *v;
  if (auto v = node.value_exact<int64_t>()) return static_cast<double>(*v);
  return std::nullopt;
}

void TomlReader::Read(const toml::node& node, const std::string& path, double* v, Bounds b) {
  auto x = AsNumber(node);
  if (!x) Fail(node, path, "expected a number, got " + TomlTypeName(node));
  if (!b.Contains(*x)) {
    Fail(node, path, fmt::format("value {:g} is out of range; allowed: {}", *x, b.Describe()));
  }
  *v = *x;
}

void TomlReader::Read(const toml::node& node, const std::string& path, int* v, Bounds b) {
  auto x = node.value_exact<int64_t>();
  if (!x) Fail(node, path, "expected an integer, got " + TomlTypeName(node));
  if (!b.Contains(static_cast<double>(*x))) {
    Fail(node, path, fmt::format("value {} is out of range; allowed: {}", *x, b.Describe()));
  }
  if (*x < std::numeric_limits<int>::min() || *x > std::numeric_limits<int>::max()) {
    Fail(node, path,
         fmt::format("value {} does not fit an integer of 32 bits ({} to {})", *x,
                     std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  }
  *v = static_cast<int>(*x);
}

void TomlReader::Read(const toml::node& node, const std::string& path, bool* v, Bounds) {
  auto x = node.value_exact<bool>();
  if (!x) Fail(node, path, "expected true or false, got " + TomlTypeName(node));
  *v = *x;
}

void TomlReader::Read(const toml::node& node, const std::string& path, std::string* v, Bounds) {
  auto x = node.value_exact<std::string>();
  if (!x) Fail(node, path, "expected a string, got " + TomlTypeName(node));
  *v = *x;
}

void TomlReader::Read(const toml::node& node, const std::string& path, std::vector<double>* v,
                      Bounds b) {
  v->clear();
  // A scalar is accepted as a one-element list ("one value for every loop").
  if (auto x = AsNumber(node)) {
    if (!b.Contains(*x)) {
      Fail(node, path, fmt::format("value {:g} is out of range; allowed: {}", *x, b.Describe()));
    }
    v->push_back(*x);
    return;
  }
  const toml::array* arr = node.as_array();
  if (!arr) Fail(node, path, "expected a number or an array of numbers, got " + TomlTypeName(node));
  for (size_t i = 0; i < arr->size(); ++i) {
    auto x = AsNumber((*arr)[i]);
    const std::string p = fmt::format("{}[{}]", path, i);
    if (!x) Fail((*arr)[i], p, "expected a number, got " + TomlTypeName((*arr)[i]));
    if (!b.Contains(*x)) {
      Fail((*arr)[i], p, fmt::format("value {:g} is out of range; allowed: {}", *x, b.Describe()));
    }
    v->push_back(*x);
  }
}

void TomlReader::Read(const toml::node& node, const std::string& path, std::vector<std::string>* v,
                      Bounds) {
  v->clear();
  if (auto x = node.value_exact<std::string>()) {
    v->push_back(*x);
    return;
  }
  const toml::array* arr = node.as_array();
  if (!arr) Fail(node, path, "expected a string or an array of strings, got " + TomlTypeName(node));
  for (size_t i = 0; i < arr->size(); ++i) {
    auto x = (*arr)[i].value_exact<std::string>();
    if (!x) {
      Fail((*arr)[i], fmt::format("{}[{}]", path, i),
           "expected a string, got " + TomlTypeName((*arr)[i]));
    }
    v->push_back(*x);
  }
}

void TomlReader::Read(const toml::node& node, const std::string& path,
                      std::vector<std::vector<double>>* v, Bounds b) {
  v->clear();
  const toml::array* arr = node.as_array();
  if (!arr) {
    Fail(node, path,
         "expected a matrix as an array of rows, e.g. [[1, 2], [3, 4]], got " + TomlTypeName(node));
  }
  for (size_t i = 0; i < arr->size(); ++i) {
    const toml::array* row = (*arr)[i].as_array();
    const std::string pi = fmt::format("{}[{}]", path, i);
    if (!row) {
      Fail((*arr)[i], pi,
           "expected a row (an array of numbers), got " + TomlTypeName((*arr)[i]) +
               "; a matrix is an array of rows, e.g. [[1, 2], [3, 4]], a column [[1], [2]]");
    }
    if (i > 0 && row->size() != v->front().size()) {
      Fail((*arr)[i], pi,
           fmt::format("row has {} entries, row 0 has {}; every row of a matrix has the same "
                       "length",
                       row->size(), v->front().size()));
    }
    std::vector<double> values;
    for (size_t j = 0; j < row->size(); ++j) {
      auto x = AsNumber((*row)[j]);
      const std::string pij = fmt::format("{}[{}]", pi, j);
      if (!x) Fail((*row)[j], pij, "expected a number, got " + TomlTypeName((*row)[j]));
      if (!b.Contains(*x)) {
        Fail((*row)[j], pij,
             fmt::format("value {:g} is out of range; allowed: {}", *x, b.Describe()));
      }
      values.push_back(*x);
    }
    v->push_back(std::move(values));
  }
}

void TomlReader::VisitEnum(const char* key, std::string* value,
                           const std::vector<std::string>& allowed, const char* doc) {
  Visit(key, value, "-", doc);
  for (const std::string& a : allowed) {
    if (a == *value) return;
  }
  std::string list;
  for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw ConfigError(fmt::format("{}: {}: unknown value '{}'; allowed: {}", WhereKey(key), Path(key),
                                *value, list));
}

void TomlReader::Require(const char* key) const {
  if (Has(key)) return;
  throw ConfigError(
      fmt::format("{}: missing required key '{}'", WhereIs(file_, where_), Path(key)));
}

void TomlReader::Finish() const {
  if (!table_) return;
  for (const auto& [k, node] : *table_) {
    const std::string key(k.str());
    if (visited_.count(key)) continue;
    std::string known;
    for (const std::string& v : visited_) known += (known.empty() ? "" : ", ") + v;
    throw ConfigError(fmt::format("{}: unknown key '{}'; known keys here: {}",
                                  WhereIs(file_, node.source()), Path(key),
                                  known.empty() ? "(none)" : known));
  }
}

void Describer::Add(const char* key, std::string type, const char* unit, std::string value,
                    Bounds b, const char* doc) {
  const bool unbounded = !std::isfinite(b.lo) && !std::isfinite(b.hi);
  rows_.push_back({Path(key), std::move(type), unit && *unit ? unit : "-", std::move(value),
                   unbounded ? std::string() : b.Describe(), doc ? doc : ""});
}

void Describer::VisitEnum(const char* key, std::string* value,
                          const std::vector<std::string>& allowed, const char* doc) {
  std::string list;
  for (const std::string& a : allowed) list += (list.empty() ? "" : " | ") + a;
  rows_.push_back({Path(key), "string", "-", "\"" + *value + "\"", list, doc});
}

void Describer::Row(const char* key, double v, const char* unit, const char* doc, Bounds b) {
  Add(key, "number", unit, fmt::format("{:g}", v), b, doc);
}
void Describer::Row(const char* key, int v, const char* unit, const char* doc, Bounds b) {
  Add(key, "integer", unit, fmt::format("{}", v), b, doc);
}
void Describer::Row(const char* key, bool v, const char* unit, const char* doc, Bounds b) {
  Add(key, "bool", unit, v ? "true" : "false", b, doc);
}
void Describer::Row(const char* key, const std::string& v, const char* unit, const char* doc,
                    Bounds b) {
  Add(key, "string", unit, "\"" + v + "\"", b, doc);
}
void Describer::Row(const char* key, const std::vector<double>& v, const char* unit,
                    const char* doc, Bounds b) {
  Add(key, "number or array", unit, fmt::format("[{:g}]", fmt::join(v, ", ")), b, doc);
}
void Describer::Row(const char* key, const std::vector<std::string>& v, const char* unit,
                    const char* doc, Bounds b) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "\"" : ", \"") + x + "\"";
  Add(key, "array of strings", unit, "[" + s + "]", b, doc);
}

void Describer::Row(const char* key, const std::vector<std::vector<double>>& v, const char* unit,
                    const char* doc, Bounds b) {
  std::string s;
  for (const std::vector<double>& row : v) {
    s += fmt::format("{}[{:g}]", s.empty() ? "" : ", ", fmt::join(row, ", "));
  }
  Add(key, "matrix (array of rows)", unit, "[" + s + "]", b, doc);
}

std::string FormatParamRows(const std::vector<ParamRow>& rows) {
  size_t wk = 3, wu = 4, wv = 7;
  for (const ParamRow& r : rows) {
    wk = std::max(wk, r.key.size());
    wu = std::max(wu, r.unit.size());
    wv = std::max(wv, r.value.size());
  }
  std::string out = fmt::format("  {:<{}}  {:<{}}  {:<{}}  {}\n", "key", wk, "unit", wu, "default",
                                wv, "meaning");
  for (const ParamRow& r : rows) {
    std::string meaning = r.doc;
    if (!r.allowed.empty()) meaning += " (allowed: " + r.allowed + ")";
    out +=
        fmt::format("  {:<{}}  {:<{}}  {:<{}}  {}\n", r.key, wk, r.unit, wu, r.value, wv, meaning);
  }
  return out;
}

std::vector<std::string> SplitKeyPath(const std::string& key) {
  std::vector<std::string> parts;
  size_t i = 0;
  const auto fail = [&](const std::string& why) -> ConfigError {
    return ConfigError("malformed key '" + key + "': " + why +
                       "; expected a dotted key path such as model.params.load_inertia_scale "
                       "or references.\"r/load/angle\".final");
  };
  while (true) {
    while (i < key.size() && key[i] == ' ') ++i;
    std::string part;
    if (i < key.size() && (key[i] == '"' || key[i] == '\'')) {
      const char q = key[i];
      const size_t end = key.find(q, i + 1);
      if (end == std::string::npos) throw fail("unterminated quote");
      part = key.substr(i + 1, end - i - 1);
      if (part.empty()) throw fail("empty quoted part");
      i = end + 1;
    } else {
      const size_t end = key.find('.', i);
      part = key.substr(i, end == std::string::npos ? std::string::npos : end - i);
      while (!part.empty() && part.back() == ' ') part.pop_back();
      if (part.empty()) throw fail("empty part");
      if (part.find_first_of("\"' ") != std::string::npos) {
        throw fail("malformed part '" + part + "'");
      }
      i = end == std::string::npos ? key.size() : end;
    }
    parts.push_back(part);
    while (i < key.size() && key[i] == ' ') ++i;
    if (i >= key.size()) break;
    if (key[i] != '.') throw fail("expected '.' after '" + part + "'");
    ++i;
  }
  return parts;
}

namespace {

/// A TOML basic string holding `s` ("..." with \\, \" and control characters escaped).
std::string TomlQuoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += fmt::format("\\u{:04X}", static_cast<unsigned char>(c));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// [A-Za-z_][A-Za-z0-9_-]*: the words `--set` takes as strings without quotes.
bool IsPlainWord(const std::string& s) {
  const auto letter = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
  };
  if (s.empty() || !letter(s[0])) return false;
  return std::all_of(s.begin() + 1, s.end(),
                     [&](char c) { return letter(c) || (c >= '0' && c <= '9') || c == '-'; });
}

}  // namespace

void SetByPath(toml::table* root, const std::string& path, const std::string& text) {
  const std::string arg = path + "=" + text;
  const std::string origin = std::string(kSetOrigin) + arg;
  if (path.empty()) throw ConfigError("--set '" + arg + "': empty key; expected key.path=value");
  std::vector<std::string> parts;
  try {
    parts = SplitKeyPath(path);
  } catch (const ConfigError& e) {
    throw ConfigError("--set '" + arg + "': " + e.what());
  }
  // The assignment as a one-line TOML document named after the argument: every node the parser
  // makes (the value and the tables of the dotted key) has the argument as its source.
  std::string key;
  for (const std::string& part : parts) {
    if (!key.empty()) key += '.';
    key += TomlQuoted(part);
  }
  toml::table doc;
  try {
    doc = toml::parse(std::string_view(key + " = " + text), std::string_view(origin));
  } catch (const toml::parse_error& e) {
    if (!IsPlainWord(text)) {
      throw ConfigError(fmt::format(
          "{}: {}: '{}' is not a TOML value ({}); write a number (0.5, 1e-3, inf), true or "
          "false, an array ([0.5, 3]) or a table ({{ a = 1 }}); a string needs quotes unless it "
          "is a plain word [A-Za-z_][A-Za-z0-9_-]*: --set '{}=\"...\"'",
          origin, path, text, e.description(), path));
    }
    // A bare word is a string: --set physics.engine=ode.
    doc = toml::parse(std::string_view(key + " = " + TomlQuoted(text)), std::string_view(origin));
  }
  // Exactly the one key path: a value such as "1\nx = 2" would set a second key.
  const toml::table* check = &doc;
  for (size_t k = 0; k < parts.size(); ++k) {
    const toml::node* next = check && check->size() == 1 ? check->get(parts[k]) : nullptr;
    if (!next) {
      throw ConfigError(fmt::format("{}: {}: '{}' is more than one TOML value; give one value",
                                    origin, path, text));
    }
    check = next->as_table();
  }
  // Merge the document's path into root: walk the tables root has, move in the rest.
  toml::table* dst = root;
  toml::table* src = &doc;
  for (size_t k = 0; k < parts.size(); ++k) {
    toml::node* from = src->get(parts[k]);
    toml::node* to = dst->get(parts[k]);
    if (k + 1 == parts.size() || !to) {
      dst->insert_or_assign(parts[k], std::move(*from));
      return;
    }
    if (!to->is_table()) {
      std::string prefix;
      for (size_t i = 0; i <= k; ++i) {
        if (i) prefix += '.';
        prefix += parts[i];
      }
      throw ConfigError(fmt::format("{}: '{}' is {}, not a table, so it has no key '{}'", origin,
                                    prefix, TomlTypeName(*to), parts[k + 1]));
    }
    dst = to->as_table();
    src = from->as_table();
  }
}

void ApplyOverride(toml::table* root, const std::string& arg) {
  // The first '=' outside quotes: a quoted key part may hold one (references."a=b".x=1).
  size_t eq = std::string::npos;
  char quote = 0;
  for (size_t i = 0; i < arg.size() && eq == std::string::npos; ++i) {
    if (quote) {
      if (arg[i] == quote) quote = 0;
    } else if (arg[i] == '"' || arg[i] == '\'') {
      quote = arg[i];
    } else if (arg[i] == '=') {
      eq = i;
    }
  }
  // An unterminated quote: split at the first '=' and let SplitKeyPath say what is wrong.
  if (eq == std::string::npos && quote) eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set '" + arg + "': expected key.path=value");
  }
  SetByPath(root, arg.substr(0, eq), arg.substr(eq + 1));
}

std::string TomlToString(const toml::table& table) {
  std::ostringstream os;
  os << toml::toml_formatter(table, toml::format_flags::none);
  return os.str();
}

}  // namespace lb
