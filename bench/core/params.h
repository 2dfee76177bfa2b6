#pragma once
/// Strict typed configuration. Every parameter struct has one
///
///   template <class A> void Serialize(A* a) {
///     a->Visit("m1", &m1, "kg", "mass of link 1", Positive());
///   }
///
/// which the three archives below use to read TOML strictly (TomlReader), write the effective
/// configuration back (TomlWriter), and list every parameter for `loopbench describe`
/// (Describer). A struct may also have `void Validate() const` for cross-field checks; it
/// throws ConfigError naming the parameters.

#include <fmt/format.h>

#include <cmath>
#include <concepts>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "bench/core/error.h"

namespace lb {

/// Allowed range of a numeric parameter (inclusive or exclusive bounds).
struct Bounds {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< true: value must be > lo; false: value >= lo.
  bool hi_open = false;
  bool Contains(double v) const {
    if (std::isnan(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  std::string Describe() const;
};
inline Bounds AnyValue() { return {}; }
/// > 0 and finite.
inline Bounds Positive() { return {0, std::numeric_limits<double>::infinity(), true, true}; }
/// >= 0 and finite.
inline Bounds NonNegative() { return {0, std::numeric_limits<double>::infinity(), false, true}; }
inline Bounds Range(double lo, double hi) { return {lo, hi, false, false}; }
/// Any finite number (not NaN, not +-inf).
inline Bounds Finite() {
  return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), true,
          true};
}

template <class T>
concept HasValidate = requires(const T& t) { t.Validate(); };

/// "file:line:col" of a node, or the file name alone when the node has no source. A node that a
/// `--set` argument put there (SetByPath) is located by that argument instead:
/// "from --set model.params.m2=abc (applied to file)".
std::string WhereIs(const std::string& file, const toml::source_region& region);
/// Type name of a TOML node for error messages.
std::string TomlTypeName(const toml::node& node);

/// Reads a TOML table into a struct, strictly: wrong types, out-of-range values and unknown
/// keys throw ConfigError with file:line:col, the key path, and what is allowed.
class TomlReader {
 public:
  /// `table` may be null (then everything keeps its default). `prefix` is the key path of the
  /// table ("model.params"), `file` the file name for messages.
  TomlReader(const toml::table* table, std::string prefix, std::string file,
             toml::source_region where = {})
      : table_(table), prefix_(std::move(prefix)), file_(std::move(file)), where_(where) {}

  template <class T>
  void Visit(const char* key, T* value, const char* unit, const char* doc,
             Bounds bounds = AnyValue()) {
    visited_.insert(key);
    const toml::node* node = table_ ? table_->get(key) : nullptr;
    if (!node) return;
    Read(*node, Path(key), value, bounds);
  }

  /// A string parameter restricted to `allowed`.
  void VisitEnum(const char* key, std::string* value, const std::vector<std::string>& allowed,
                 const char* doc);

  /// Marks a key as handled by the caller (read by hand), so Finish() does not report it.
  void Claim(const char* key) { visited_.insert(key); }

  /// Marks a key as required: throws if the table does not have it.
  void Require(const char* key) const;
  /// True if the table has this key (read or not).
  bool Has(const char* key) const { return table_ && table_->contains(key); }

  /// Throws for any key of the table that was not visited, listing the known keys.
  void Finish() const;

  const std::string& file() const { return file_; }
  std::string Path(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  std::string WhereKey(const char* key) const;

 private:
  [[noreturn]] void Fail(const toml::node& node, const std::string& path,
                         const std::string& what) const;

  void Read(const toml::node& node, const std::string& path, double* v, Bounds b);
  void Read(const toml::node& node, const std::string& path, int* v, Bounds b);
  void Read(const toml::node& node, const std::string& path, bool* v, Bounds b);
  void Read(const toml::node& node, const std::string& path, std::string* v, Bounds b);
  void Read(const toml::node& node, const std::string& path, std::vector<double>* v, Bounds b);
  void Read(const toml::node& node, const std::string& path, std::vector<std::string>* v,
            Bounds b);
  /// A matrix as an array of rows (arrays of numbers), e.g. [[1, 0.01], [0, 1]]; rows of
  /// unequal length are an error; [] is the empty matrix. Every entry is checked against `b`.
  void Read(const toml::node& node, const std::string& path,
            std::vector<std::vector<double>>* v, Bounds b);

  template <class T>
    requires requires(T t, TomlReader* r) { t.Serialize(r); }
  void Read(const toml::node& node, const std::string& path, T* v, Bounds) {
    const toml::table* sub = node.as_table();
    if (!sub) Fail(node, path, "expected a table, got " + TomlTypeName(node));
    ReadStruct(*sub, path, file_, v);
  }

  template <class T>
    requires requires(T t, TomlReader* r) { t.Serialize(r); }
  void Read(const toml::node& node, const std::string& path, std::vector<T>* v, Bounds) {
    const toml::array* arr = node.as_array();
    if (!arr) Fail(node, path, "expected an array of tables, got " + TomlTypeName(node));
    v->clear();
    for (size_t i = 0; i < arr->size(); ++i) {
      const toml::table* sub = (*arr)[i].as_table();
      const std::string p = fmt::format("{}[{}]", path, i);
      if (!sub) Fail((*arr)[i], p, "expected a table, got " + TomlTypeName((*arr)[i]));
      T item;
      ReadStruct(*sub, p, file_, &item);
      v->push_back(std::move(item));
    }
  }

  template <class T>
    requires requires(T t, TomlReader* r) { t.Serialize(r); }
  void Read(const toml::node& node, const std::string& path, std::map<std::string, T>* v,
            Bounds) {
    const toml::table* sub = node.as_table();
    if (!sub) Fail(node, path, "expected a table, got " + TomlTypeName(node));
    v->clear();
    for (const auto& [k, child] : *sub) {
      const std::string p = path + ".\"" + std::string(k.str()) + "\"";
      const toml::table* ct = child.as_table();
      if (!ct) Fail(child, p, "expected a table, got " + TomlTypeName(child));
      T item;
      ReadStruct(*ct, p, file_, &item);
      v->emplace(std::string(k.str()), std::move(item));
    }
  }

 public:
  /// Reads `table` into `value` (Serialize, Finish, Validate), prefixing messages with the
  /// file and key path.
  template <class T>
  static void ReadStruct(const toml::table& table, const std::string& path,
                         const std::string& file, T* value) {
    TomlReader reader(&table, path, file, table.source());
    value->Serialize(&reader);
    reader.Finish();
    if constexpr (HasValidate<T>) {
      try {
        value->Validate();
      } catch (const KeyError& e) {
        // At the key's own location when it is in the table.
        const toml::node_view<const toml::node> node = table.at_path(e.key());
        throw ConfigError(WhereIs(file, node ? node.node()->source() : table.source()) + ": " +
                          (path.empty() ? std::string() : "in [" + path + "]: ") + e.what());
      } catch (const ConfigError& e) {
        throw ConfigError(WhereIs(file, table.source()) + ": " +
                          (path.empty() ? std::string() : "in [" + path + "]: ") + e.what());
      }
    }
  }

 private:
  const toml::table* table_;
  std::string prefix_;
  std::string file_;
  toml::source_region where_;
  std::set<std::string> visited_;
};

/// Writes a struct's effective values into a TOML table.
class TomlWriter {
 public:
  explicit TomlWriter(toml::table* out) : out_(out) {}

  template <class T>
  void Visit(const char* key, T* value, const char* unit, const char* doc, Bounds b = AnyValue()) {
    Write(key, *value);
  }
  void VisitEnum(const char* key, std::string* value, const std::vector<std::string>&,
                 const char*) {
    Write(key, *value);
  }
  bool Has(const char*) const { return true; }

  /// Serializes `value` into a fresh table.
  template <class T>
  static toml::table ToTable(const T& value) {
    toml::table t;
    TomlWriter w(&t);
    const_cast<T&>(value).Serialize(&w);
    return t;
  }

 private:
  void Write(const char* key, double v) { out_->insert_or_assign(key, v); }
  void Write(const char* key, int v) { out_->insert_or_assign(key, static_cast<int64_t>(v)); }
  void Write(const char* key, bool v) { out_->insert_or_assign(key, v); }
  void Write(const char* key, const std::string& v) { out_->insert_or_assign(key, v); }
  void Write(const char* key, const std::vector<double>& v) {
    toml::array a;
    for (double x : v) a.push_back(x);
    out_->insert_or_assign(key, std::move(a));
  }
  void Write(const char* key, const std::vector<std::string>& v) {
    toml::array a;
    for (const std::string& x : v) a.push_back(x);
    out_->insert_or_assign(key, std::move(a));
  }
  void Write(const char* key, const std::vector<std::vector<double>>& v) {
    toml::array a;
    for (const std::vector<double>& row : v) {
      toml::array r;
      for (double x : row) r.push_back(x);
      a.push_back(std::move(r));
    }
    out_->insert_or_assign(key, std::move(a));
  }
  template <class T>
    requires requires(T t, TomlWriter* w) { t.Serialize(w); }
  void Write(const char* key, const T& v) {
    out_->insert_or_assign(key, ToTable(v));
  }
  template <class T>
    requires requires(T t, TomlWriter* w) { t.Serialize(w); }
  void Write(const char* key, const std::vector<T>& v) {
    toml::array a;
    for (const T& x : v) a.push_back(ToTable(x));
    out_->insert_or_assign(key, std::move(a));
  }
  template <class T>
    requires requires(T t, TomlWriter* w) { t.Serialize(w); }
  void Write(const char* key, const std::map<std::string, T>& v) {
    toml::table t;
    for (const auto& [k, x] : v) t.insert_or_assign(k, ToTable(x));
    out_->insert_or_assign(key, std::move(t));
  }

  toml::table* out_;
};

/// One row of `loopbench describe`.
struct ParamRow {
  std::string key;      ///< Dotted key path.
  std::string type;     ///< "number", "integer", "bool", "string", "array of numbers", ...
  std::string unit;     ///< SI unit or "-".
  std::string value;    ///< Default value as TOML text.
  std::string allowed;  ///< Allowed range or values, or "".
  std::string doc;      ///< Meaning.
};

/// Lists every parameter of a struct with its default (the struct's current values).
class Describer {
 public:
  explicit Describer(std::string prefix = "") : prefix_(std::move(prefix)) {}

  template <class T>
  void Visit(const char* key, T* value, const char* unit, const char* doc, Bounds b = AnyValue()) {
    Row(key, *value, unit, doc, b);
  }
  void VisitEnum(const char* key, std::string* value, const std::vector<std::string>& allowed,
                 const char* doc);
  bool Has(const char*) const { return true; }

  const std::vector<ParamRow>& rows() const { return rows_; }

  template <class T>
  static std::vector<ParamRow> Describe(const T& value, const std::string& prefix = "") {
    Describer d(prefix);
    T copy = value;
    copy.Serialize(&d);
    return d.rows_;
  }

 private:
  std::string Path(const char* key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  void Add(const char* key, std::string type, const char* unit, std::string value, Bounds b,
           const char* doc);
  void Row(const char* key, double v, const char* unit, const char* doc, Bounds b);
  void Row(const char* key, int v, const char* unit, const char* doc, Bounds b);
  void Row(const char* key, bool v, const char* unit, const char* doc, Bounds b);
  void Row(const char* key, const std::string& v, const char* unit, const char* doc, Bounds b);
  void Row(const char* key, const std::vector<double>& v, const char* unit, const char* doc,
           Bounds b);
  void Row(const char* key, const std::vector<std::string>& v, const char* unit,
           const char* doc, Bounds b);
  void Row(const char* key, const std::vector<std::vector<double>>& v, const char* unit,
           const char* doc, Bounds b);
  template <class T>
    requires requires(T t, Describer* d) { t.Serialize(d); }
  void Row(const char* key, const T& v, const char*, const char*, Bounds) {
    auto sub = Describe(v, Path(key));
    rows_.insert(rows_.end(), sub.begin(), sub.end());
  }
  template <class T>
    requires requires(T t, Describer* d) { t.Serialize(d); }
  void Row(const char* key, const std::vector<T>& v, const char*, const char* doc, Bounds) {
    Add(key, "array of tables", "-", fmt::format("{} entries", v.size()), {}, doc);
    auto sub = Describe(T{}, Path(key) + "[]");
    rows_.insert(rows_.end(), sub.begin(), sub.end());
  }
  template <class T>
    requires requires(T t, Describer* d) { t.Serialize(d); }
  void Row(const char* key, const std::map<std::string, T>& v, const char*, const char* doc,
           Bounds) {
    Add(key, "table of tables", "-", fmt::format("{} entries", v.size()), {}, doc);
    auto sub = Describe(T{}, Path(key) + ".<name>");
    rows_.insert(rows_.end(), sub.begin(), sub.end());
  }

  std::string prefix_;
  std::vector<ParamRow> rows_;
};

/// Formats rows as an aligned plain-text table.
std::string FormatParamRows(const std::vector<ParamRow>& rows);

/// The parts of a TOML dotted key path, each bare or quoted ("..." or '...', which may hold
/// dots and slashes): references."r/load/angle".final -> {references, r/load/angle, final}.
/// Spaces around the dots are allowed. Throws ConfigError naming the key for empty parts,
/// unterminated quotes and stray characters.
std::vector<std::string> SplitKeyPath(const std::string& key);

/// Sets the TOML value `text` at the dotted key `path` (SplitKeyPath: parts may be quoted)
/// inside `root`, creating tables as needed: what `--set path=text` does. `text` is parsed as a
/// TOML value ("0.5", "[1, 2]", "\"a b\"", "true", "{ kp = 2 }"); a value that is not valid
/// TOML but is a plain word, [A-Za-z_][A-Za-z0-9_-]*, is taken as that string
/// (`physics.engine=ode`). Anything else that does not parse, or holds more than one value, is
/// a ConfigError naming the argument, the key and the parse error. Every node set here (and
/// every table created for it) carries the argument as its source, so WhereIs, and with it
/// every later error about these keys, names the `--set` argument instead of the file.
/// Throws ConfigError on malformed input or when a part of the path is not a table.
void SetByPath(toml::table* root, const std::string& path, const std::string& text);

/// One `--set` argument "key.path=value" (split at the first '=' outside quotes of the key),
/// applied by SetByPath. Throws ConfigError naming the argument when it has no '=' or no key.
void ApplyOverride(toml::table* root, const std::string& arg);

/// Serializes a TOML table as text (keys in insertion order).
std::string TomlToString(const toml::table& table);

}  // namespace lb
