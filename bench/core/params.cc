#include "bench/core/params.h"

#include <algorithm>
#include <sstream>

namespace lb {

std::string Bounds::Describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (!has_lo && !has_hi) return "any number but NaN";
  if (has_lo && !has_hi) {
    return fmt::format("{} {:g}{}", lo_open ? ">" : ">=", lo, hi_open ? " and finite" : "");
  }
  if (!has_lo && has_hi) return fmt::format("{} {:g}", hi_open ? "<" : "<=", hi);
  return fmt::format("{}{:g}, {:g}{}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]");
}

std::string WhereIs(const std::string& file, const toml::source_region& region) {
  if (region.begin.line == 0) return file;
  return fmt::format("{}:{}:{}", file, region.begin.line, region.begin.column);
}

std::string TomlTypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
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

void TomlReader::Read(const toml::node& node, const std::string& path,
                      std::vector<std::string>* v, Bounds) {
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

void TomlReader::VisitEnum(const char* key, std::string* value,
                           const std::vector<std::string>& allowed, const char* doc) {
  Visit(key, value, "-", doc);
  for (const std::string& a : allowed) {
    if (a == *value) return;
  }
  std::string list;
  for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw ConfigError(fmt::format("{}: {}: unknown value '{}'; allowed: {}", WhereKey(key),
                                Path(key), *value, list));
}

void TomlReader::Require(const char* key) const {
  if (Has(key)) return;
  throw ConfigError(fmt::format("{}: missing required key '{}'", WhereIs(file_, where_),
                                Path(key)));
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

std::string FormatParamRows(const std::vector<ParamRow>& rows) {
  size_t wk = 3, wu = 4, wv = 7;
  for (const ParamRow& r : rows) {
    wk = std::max(wk, r.key.size());
    wu = std::max(wu, r.unit.size());
    wv = std::max(wv, r.value.size());
  }
  std::string out = fmt::format("  {:<{}}  {:<{}}  {:<{}}  {}\n", "key", wk, "unit", wu,
                                "default", wv, "meaning");
  for (const ParamRow& r : rows) {
    std::string meaning = r.doc;
    if (!r.allowed.empty()) meaning += " (allowed: " + r.allowed + ")";
    out += fmt::format("  {:<{}}  {:<{}}  {:<{}}  {}\n", r.key, wk, r.unit, wu, r.value, wv,
                       meaning);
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

void SetByPath(toml::table* root, const std::string& path, const std::string& text) {
  if (path.empty()) throw ConfigError("--set: empty key in '" + path + "=" + text + "'");
  toml::table parsed;
  try {
    parsed = toml::parse(std::string_view("v = " + text), std::string_view("--set"));
  } catch (const toml::parse_error&) {
    // A bare word is taken as a string: --set physics.engine=ode.
    toml::table t;
    t.insert("v", text);
    parsed = std::move(t);
  }
  std::vector<std::string> parts;
  try {
    parts = SplitKeyPath(path);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("--set: ") + e.what());
  }
  // Walk the parts, creating tables as needed.
  toml::table* table = root;
  for (size_t k = 0; k + 1 < parts.size(); ++k) {
    toml::node* next = table->get(parts[k]);
    if (!next) {
      table->insert(parts[k], toml::table{});
      next = table->get(parts[k]);
    }
    if (!next->is_table()) {
      throw ConfigError("--set " + path + ": '" + parts[k] + "' is not a table");
    }
    table = next->as_table();
  }
  table->insert_or_assign(parts.back(), *parsed.get("v"));
}

std::string TomlToString(const toml::table& table) {
  std::ostringstream os;
  os << toml::toml_formatter(table, toml::format_flags::none);
  return os.str();
}

}  // namespace lb
