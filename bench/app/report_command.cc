// `loopbench report <folder>`: one self-contained report.html (inline CSS and SVG, no script, no
// network) and report.md of a study folder (layouts step, metrics, sweep), a run folder, the parity
// folder of `loopbench run --engine all` or the regression folder of `loopbench check`. README
// "Reports".

#include <sys/stat.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "bench/app/commands.h"
#include "bench/core/error.h"
#include "bench/core/version.h"
#include "bench/study/study.h"
#include "renders/overlay.h"

namespace lb {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// One metric column of the comparison table: values are shown as `scale` × the stored value in
/// `unit`.
struct Column {
  std::string key;    ///< The key in study.json / summary.json.
  std::string label;  ///< Header text.
  std::string unit;   ///< Display unit ("" = none).
  double scale = 1;   ///< Display unit per stored unit.
  /// Which value is best: "smaller" (magnitude), "larger" or "none" (study.json's `better`, else
  /// DefaultMetricBetter of the key).
  std::string better = "smaller";
};

/// One table row: a run (condition × controller, value × case, or an engine).
struct Row {
  std::string group;   ///< Best values are chosen among the rows of one group.
  std::string label;   ///< Controller, case or engine.
  std::string status;  ///< ok, unstable, not settled, diverged, not run, error: ...
  std::vector<std::optional<double>> values;  ///< One per column, display unit; empty = n/a.
  std::string folder;                         ///< The run folder, relative to the report.
};

/// One channel of an engine in a regression.json (`loopbench check`).
struct RegressionChannel {
  std::string channel, unit;
  double tolerance = NAN;                        ///< The tube's tol (relative).
  double delta_x = NAN;                          ///< The tube's half-width, s.
  double delta_y = NAN;                          ///< The tube's half-height, the channel's unit.
  std::optional<double> max_excursion, at_time;  ///< Outside the tube; unit, s.
  /// The largest difference from the reference and its time; unit, s.
  std::optional<double> max_abs_difference, difference_at;
  bool passed = false;
  /// Its SVG plots (failing channels), relative to the reported folder.
  std::vector<std::string> plots;
};

/// One engine of a regression.json.
struct RegressionEngine {
  std::string engine;
  bool passed = false, diverged = false;
  std::string reference;  ///< The reference CSV and what its sidecar says.
  /// An external reference (`check --against`): its file, hash, channel map (scales), time column,
  /// scale and offset, interpolation, ranges compared and whether partial; "" = stored.
  std::string external;
  std::vector<std::string> warnings;
  std::vector<RegressionChannel> channels;
};

/// One regression.json, read strictly.
struct Regression {
  std::string file;  ///< Relative to the reported folder.
  std::string scenario;
  bool passed = false;
  /// regression.json's reference_kind: "stored" (the blessed references under bench/references) or
  /// "external" (a CSV given to `check --against`).
  std::string reference_kind = "stored";
  std::vector<RegressionEngine> engines;
};

/// "against its stored references" / "against an external reference" for headings.
std::string AgainstText(const Regression& g) {
  return g.reference_kind == "external" ? "against an external reference"
                                        : "against its stored references";
}

/// Everything the page shows, read from the folder.
struct Report {
  std::string kind;  ///< "study (step)", "study (metrics)", "study (sweep)", "run", "parity".
  std::string title, description;
  std::vector<std::pair<std::string, std::string>> facts;        ///< "what was compared and how".
  std::vector<std::pair<std::string, std::string>> controllers;  ///< label, how obtained.
  std::set<std::string> engines;
  std::string loopbench_version;
  std::string written;  ///< The study's / run's files' date (UTC).
  std::string table_title;
  std::vector<Column> columns;
  std::vector<Row> rows;
  bool mark_best = true;
  std::vector<std::string> verdicts;    ///< Parity, regression or study verdict lines.
  std::optional<bool> parity_passed;    ///< A parity folder's verdict.
  std::optional<bool> study_passed;     ///< study.json's `passed`.
  std::vector<Regression> regressions;  ///< Every regression.json found (ReadRegressions).
  /// The labels in the order of the study's palette: [[controllers]] (step, metrics) or [[cases]]
  /// (sweep); label i is drawn in PaletteColor(i), as in the study's plots.
  std::vector<std::string> colour_order;
  std::vector<std::pair<std::string, std::string>> svgs;    ///< caption, file (relative).
  std::vector<std::pair<std::string, std::string>> videos;  ///< caption, file (relative).
};

const char kKinds[] =
    "a study folder (study.json, written by `loopbench "
    "study`; layouts step, metrics, sweep), a "
    "run folder (summary.json and signals.csv, written by "
    "`loopbench run`), the parity folder "
    "of `loopbench run --engine all` (parity.json) or the "
    "regression folder of `loopbench "
    "check` (regression.json)";

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Parses a JSON file; a missing, unreadable or corrupt one is a ConfigError naming it.
json ReadJsonFile(const fs::path& p, const std::string& what) {
  if (!fs::exists(p)) throw ConfigError(p.string() + ": missing (" + what + ")");
  std::ifstream in(p);
  if (!in) throw ConfigError(p.string() + ": cannot be read (" + what + ")");
  try {
    json j = json::parse(in);
    if (!j.is_object()) throw ConfigError(p.string() + ": not a JSON object (" + what + ")");
    return j;
  } catch (const json::exception& e) {
    throw ConfigError(p.string() + ": corrupt JSON (" + what + "): " + e.what());
  }
}

std::string Str(const json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_string()) return "";
  return it->get<std::string>();
}

std::optional<double> Num(const json& j, const std::string& key) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

std::string FileDateUtc(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return "";
  const std::time_t tt = st.st_mtime;
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string Esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string MdEsc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '|') o += "\\";
    o += c;
  }
  return o;
}

std::vector<fs::path> Sorted(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ext) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

/// A study's plots `<condition>__<role>_<element>_<quantity>` in the order a reader looks at them:
/// the conditions in the study's order (`conditions`, as study.json's runs list them; a condition
/// not in it after them, by name), per condition the responses first (y, x, then r), the commands
/// (u), disturbances (w), controller internals (c) last; anything else after them, by name.
std::vector<fs::path> ResponsesFirst(std::vector<fs::path> plots,
                                     const std::vector<std::string>& conditions) {
  const auto key = [&](const fs::path& p) {
    const std::string stem = p.stem().string();
    // A condition id may hold "__" itself (a case and axis values): the longest known condition the
    // name starts with, else the name up to its last "__".
    std::string condition, channel;
    for (const std::string& c : conditions)
      if (c.size() > condition.size() &&
          (stem == c || (stem.rfind(c + "__", 0) == 0 && stem.size() > c.size() + 2)))
        condition = c;
    if (!condition.empty()) {
      channel = stem.size() > condition.size() ? stem.substr(condition.size() + 2) : "";
    } else {
      const size_t sep = stem.rfind("__");
      condition = sep == std::string::npos ? "" : stem.substr(0, sep);
      channel = sep == std::string::npos ? stem : stem.substr(sep + 2);
    }
    const size_t place =
        std::find(conditions.begin(), conditions.end(), condition) - conditions.begin();
    static const std::string kRoles = "yxruwc";
    size_t rank = kRoles.size();
    if (channel.size() > 1 && channel[1] == '_') rank = std::min(kRoles.find(channel[0]), rank);
    return std::make_tuple(place, condition, rank, stem);
  };
  std::stable_sort(plots.begin(), plots.end(),
                   [&](const fs::path& a, const fs::path& b) { return key(a) < key(b); });
  return plots;
}

/// A TOML value in one line: numbers as Fmt, strings bare, arrays [a, b], tables {k = v, ...}.
std::string TomlText(const toml::node& n) {
  if (const auto* v = n.as_floating_point()) return Fmt(v->get());
  if (const auto* v = n.as_integer()) return std::to_string(v->get());
  if (const auto* v = n.as_boolean()) return v->get() ? "true" : "false";
  if (const auto* v = n.as_string()) return v->get();
  if (const auto* a = n.as_array()) {
    std::string t;
    for (const toml::node& e : *a) t += (t.empty() ? "" : ", ") + TomlText(e);
    return "[" + t + "]";
  }
  if (const auto* tb = n.as_table()) {
    std::string t;
    for (const auto& [k, v] : *tb)
      t += (t.empty() ? "" : ", ") + std::string(k.str()) + " = " + TomlText(v);
    return "{" + t + "}";
  }
  return "?";  // dates and times: no controller parameter is one
}

/// The [controller] of a run folder's scenario.toml in one line: "type every P s: k = v, ..."; ""
/// if the file or the section is missing or does not parse.
std::string ControllerLine(const fs::path& scenario_toml) {
  if (!fs::exists(scenario_toml)) return "";
  toml::table t;
  try {
    t = toml::parse_file(scenario_toml.string());
  } catch (const toml::parse_error&) {
    return "";
  }
  const toml::table* c = t["controller"].as_table();
  if (!c) return "";
  std::string line = (*c)["type"].value_or(std::string("?"));
  const double period = (*c)["period"].value_or(0.0);  // s; 0 = every physics step
  line += period > 0 ? " every " + Fmt(period) + " s" : " every physics step";
  std::string params;
  if (const toml::table* p = (*c)["params"].as_table())
    for (const auto& [k, v] : *p) {
      // Compact: a one-element array (one loop) as its element; an empty one left out.
      const toml::array* a = v.as_array();
      if (a && a->empty()) continue;
      params += (params.empty() ? "" : ", ") + std::string(k.str()) + " = " +
                TomlText(a && a->size() == 1 ? *a->get(0) : v);
    }
  return params.empty() ? line : line + ": " + params;
}

/// For a tune = "scenario" controller: its [controller] in each run's effective scenario.toml, one
/// line when every condition has the same, else per condition.
std::string ScenarioControllers(const fs::path& dir, const json& runs, const std::string& label) {
  std::vector<std::pair<std::string, std::string>> lines;  // condition, controller line
  for (const json& run : runs) {
    if (Str(run, "controller") != label || Str(run, "folder").empty()) continue;
    const std::string line = ControllerLine(dir / Str(run, "folder") / "scenario.toml");
    if (!line.empty()) lines.push_back({Str(run, "condition"), line});
  }
  if (lines.empty()) return "controller parameters not found (no run's scenario.toml)";
  const bool same = std::all_of(lines.begin(), lines.end(),
                                [&](const auto& l) { return l.second == lines.front().second; });
  if (same) return lines.front().second;
  std::string t;
  for (const auto& [condition, line] : lines)
    t += (t.empty() ? "" : "; ") + condition + ": " + line;
  return t;
}

/// "; options a, b" of a tuned controller's tune.json (the tuner options the study gave); "" if
/// none.
std::string TunerOptions(const fs::path& tune_json) {
  std::ifstream in(tune_json);
  if (!in) return "";
  try {
    const json t = json::parse(in);
    std::string o;
    for (const json& x : t.value("options", json::array()))
      if (x.is_string()) o += (o.empty() ? "" : ", ") + x.get<std::string>();
    return o.empty() ? "; tuner defaults (no options)" : "; options " + o;
  } catch (const json::exception&) {
    return "";
  }
}

/// The engine description of a run folder's summary.json, if any.
void AddEngine(const fs::path& run_dir, Report& r) {
  std::ifstream in(run_dir / "summary.json");
  if (!in) return;
  try {
    const json j = json::parse(in);
    const std::string e = Str(j, "engine");
    if (!e.empty()) r.engines.insert(e);
  } catch (const json::exception&) {
  }
}

// ---- Reading the folder kinds ------------------------------------------------------------

void ReadStudy(const fs::path& dir, Report& r) {
  const json j =
      ReadJsonFile(dir / "study.json", "the study's results, written by loopbench study");
  const std::string layout = j.contains("layout") ? Str(j, "layout") : "step";
  if (layout != "step" && layout != "metrics" && layout != "sweep")
    throw ConfigError((dir / "study.json").string() + ": layout \"" + layout +
                      "\" is not one of step, metrics, sweep");
  if (!j.contains("runs") || !j["runs"].is_array())
    throw ConfigError((dir / "study.json").string() + ": corrupt: no \"runs\" array");
  r.kind = "study (" + layout + ")";
  r.title = "Study " + Str(j, "study");
  r.description = Str(j, "description");
  r.loopbench_version = Str(j, "loopbench_version");
  r.written = FileDateUtc(dir / "study.json");
  r.facts.push_back({"Layout", layout});
  if (!Str(j, "scenario").empty()) r.facts.push_back({"Scenario", Str(j, "scenario")});
  if (j.contains("cases") && j["cases"].is_array())
    for (const json& c : j["cases"]) {
      std::string how = Str(c, "scenario");
      if (c.contains("set") && !c["set"].empty()) how += " with " + c["set"].dump();
      r.facts.push_back({"Case " + Str(c, "label"), how.empty() ? "the base scenario" : how});
    }
  if (j.contains("axes") && j["axes"].is_array())
    for (const json& a : j["axes"]) {
      std::string labels;
      const json& shown = a.contains("labels") && !a["labels"].empty() ? a["labels"] : a["values"];
      if (shown.is_array())
        for (const json& l : shown)
          labels +=
              (labels.empty() ? "" : ", ") + (l.is_string() ? l.get<std::string>() : l.dump());
      const std::string title = Str(a, "title");
      r.facts.push_back({"Axis " + (title.empty() ? "" : title + ": ") + Str(a, "key"), labels});
    }
  if (layout == "sweep" && j.contains("sweep")) {
    const json& s = j["sweep"];
    const std::string unit = Str(s, "unit");
    r.facts.push_back({"Swept key", Str(s, "key") + (unit.empty() ? "" : " (" + unit + ")")});
  }
  if (j.contains("overrides") && !j["overrides"].empty())
    r.facts.push_back({"Overrides (--set)", j["overrides"].dump()});
  if (!Str(j, "baseline").empty()) r.facts.push_back({"Baseline", Str(j, "baseline")});
  if (layout != "sweep" && j.contains("controllers") && j["controllers"].is_array())
    for (const json& c : j["controllers"]) r.colour_order.push_back(Str(c, "label"));
  if (layout == "sweep" && j.contains("cases") && j["cases"].is_array())
    for (const json& c : j["cases"]) r.colour_order.push_back(Str(c, "label"));
  if (j.contains("controllers") && j["controllers"].is_array())
    for (const json& c : j["controllers"]) {
      std::string how = Str(c, "tune") + ": " + Str(c, "summary");
      if (Str(c, "tune") == "scenario") {
        // The runs' effective [controller] (its type, period and parameters) says it all.
        how = "scenario: the case scenario's own [controller]: " +
              ScenarioControllers(dir, j["runs"], Str(c, "label"));
      } else if (Str(c, "tune") != "given" && !Str(c, "folder").empty()) {
        how += TunerOptions(dir / Str(c, "folder") / "tune.json");
      }
      if (c.contains("set") && !c["set"].empty()) how += "; set " + c["set"].dump();
      if (!Str(c, "error").empty()) how += "; tuning failed: " + Str(c, "error");
      r.controllers.push_back({Str(c, "label"), how});
    }
  if (layout == "step") {
    // The units study.json gives (the display unit for E_ss and IAE).
    const json units = j.value("units", json::object());
    auto unit = [&](const char* key, const char* fallback) {
      const std::string u = Str(units, key);
      return u.empty() ? std::string(fallback) : u;
    };
    r.columns = {{"overshoot", "Overshoot", unit("overshoot", "%"), 1},
                 {"settling_time", "Settling time", unit("settling_time", "s"), 1},
                 {"e_ss", "E_ss", unit("e_ss", ""), 1},
                 {"iae", "IAE", unit("iae", ""), 1}};
  } else {
    for (const json& m : j.value("metrics", json::array())) {
      std::string better = Str(m, "better");
      if (better.empty()) better = DefaultMetricBetter(Str(m, "name"));
      if (better != "smaller" && better != "larger" && better != "none")
        throw ConfigError((dir / "study.json").string() + ": metric \"" + Str(m, "name") +
                          "\" has better = \"" + better + "\"; expected smaller, larger or none");
      r.columns.push_back({Str(m, "name"), Str(m, "label"), Str(m, "display_unit"),
                           Num(m, "display_scale").value_or(1.0), better});
    }
  }
  std::string sweep_label = "value";
  if (layout == "sweep" && j.contains("sweep")) {
    sweep_label = Str(j["sweep"], "label");
    if (sweep_label.empty()) sweep_label = Str(j["sweep"], "key");
  }
  for (const json& run : j["runs"]) {
    Row row;
    if (layout == "sweep") {
      row.group = sweep_label + " = " + Fmt(Num(run, "value").value_or(NAN));
      row.label = Str(run, "case");
    } else {
      row.group = Str(run, "condition");
      row.label = Str(run, "controller");
    }
    row.folder = Str(run, "folder");
    if (layout == "step") {
      row.status = Str(run, "classification");
      if (row.status.empty()) row.status = Str(run, "status");
    } else {
      row.status = Str(run, "status");
      if (!Str(run, "error").empty()) row.status = "error: " + Str(run, "error");
    }
    const json& src = layout == "step" ? run : run.value("metrics", json::object());
    for (const Column& c : r.columns) {
      const auto v = Num(src, c.key);
      row.values.push_back(v ? std::optional<double>(*v * c.scale) : std::nullopt);
    }
    if (!row.folder.empty()) AddEngine(dir / row.folder, r);
    r.rows.push_back(std::move(row));
  }
  r.table_title = layout == "sweep" ? "Metrics per swept value and case"
                                    : "Metrics per condition and controller";
  if (!Str(j, "verdicts").empty()) r.verdicts.push_back("study: " + Str(j, "verdicts"));
  if (j.contains("passed") && j["passed"].is_boolean()) r.study_passed = j["passed"].get<bool>();
  std::vector<std::string> conditions;  // in the study's order (study.json's runs)
  for (const json& run : j["runs"]) {
    const std::string c = Str(run, "condition");
    if (!c.empty() && std::find(conditions.begin(), conditions.end(), c) == conditions.end())
      conditions.push_back(c);
  }
  for (const fs::path& p : ResponsesFirst(Sorted(dir / "plots", ".svg"), conditions))
    r.svgs.push_back({p.stem().string(), "plots/" + p.filename().string()});
  for (const fs::path& p : Sorted(dir / "videos", ".mp4"))
    r.videos.push_back({p.stem().string(), "videos/" + p.filename().string()});
}

/// Columns = every metric of the summaries, in order of first appearance.
void AddSummaryRow(const fs::path& run_dir, const std::string& rel, const std::string& label,
                   Report& r) {
  const json s =
      ReadJsonFile(run_dir / "summary.json", "the run's summary, written by loopbench run");
  if (r.loopbench_version.empty()) r.loopbench_version = Str(s, "loopbench_version");
  if (r.written.empty()) r.written = FileDateUtc(run_dir / "summary.json");
  if (!Str(s, "engine").empty()) r.engines.insert(Str(s, "engine"));
  const json metrics = s.value("metrics", json::object());
  const json units = s.value("metric_units", json::object());
  for (auto it = metrics.begin(); it != metrics.end(); ++it) {
    const std::string name = it.key();
    const bool known = std::any_of(r.columns.begin(), r.columns.end(),
                                   [&](const Column& c) { return c.key == name; });
    if (!known) r.columns.push_back({name, name, Str(units, name.c_str()), 1});
  }
  Row row;
  row.group = "run";
  row.label = label;
  row.status = Str(s, "status");
  row.folder = rel;
  r.rows.push_back(std::move(row));
}

void FillSummaryValues(const fs::path& base, Report& r) {
  for (Row& row : r.rows) {
    const json s = ReadJsonFile(base / row.folder / "summary.json", "the run's summary");
    const json metrics = s.value("metrics", json::object());
    row.values.clear();
    for (const Column& c : r.columns) row.values.push_back(Num(metrics, c.key));
  }
}

void AddRunMedia(const fs::path& run_dir, const std::string& rel, const std::string& label,
                 Report& r) {
  for (const fs::path& p : Sorted(run_dir / "plots", ".svg"))
    r.svgs.push_back({label + ": " + p.stem().string(), rel + "plots/" + p.filename().string()});
  if (fs::exists(run_dir / "video.mp4")) r.videos.push_back({label, rel + "video.mp4"});
}

void ReadRun(const fs::path& dir, Report& r) {
  r.kind = "run";
  r.title = "Run " + dir.filename().string();
  AddSummaryRow(dir, ".", dir.filename().string(), r);
  FillSummaryValues(dir, r);
  r.mark_best = false;
  r.table_title = "Metrics of the run";
  std::ifstream sc(dir / "scenario.toml");
  std::string line;
  while (std::getline(sc, line))
    if (line.rfind("name = ", 0) == 0 || line.rfind("description = ", 0) == 0)
      r.facts.push_back({line.substr(0, line.find(' ')), line.substr(line.find('=') + 2)});
  r.facts.push_back({"Scenario", "scenario.toml (the effective scenario of the run)"});
  AddRunMedia(dir, "", "run", r);
}

/// A parity folder: parity.json (the compared engines' verdicts) and one run folder per engine run,
/// the reference engine's among them (the parity baseline, not in parity.json's engines). Every run
/// folder gets a row, an engine entry and its media; the baseline's first.
void ReadParity(const fs::path& dir, Report& r) {
  const json p = ReadJsonFile(dir / "parity.json", "the engines' parity, written by loopbench run");
  r.kind = "parity";
  r.title = "Engines compared: " + Str(p, "scenario");
  r.loopbench_version = Str(p, "loopbench_version");
  r.written = FileDateUtc(dir / "parity.json");
  r.facts.push_back({"Scenario", Str(p, "scenario")});
  if (auto t = Num(p, "tolerance")) r.facts.push_back({"Parity tolerance", Fmt(*t)});
  const json engines = p.value("engines", json::object());
  std::vector<std::string> compared;
  for (auto it = engines.begin(); it != engines.end(); ++it) {
    const std::string name = it.key();
    const json& e = it.value();
    if (!e.is_object()) continue;
    compared.push_back(name);
    std::string failed;
    const json channels = e.contains("channels") ? e["channels"] : json::object();
    for (auto ct = channels.begin(); ct != channels.end(); ++ct) {
      const std::string ch = ct.key();
      const json& c = ct.value();
      if (c.is_object() && !c.value("passed", true))
        failed += (failed.empty() ? "" : ", ") + ch + " (max excursion " +
                  Fmt(Num(c, "max_excursion").value_or(NAN)) + " > " +
                  Fmt(Num(c, "tolerance").value_or(NAN)) + " " + Str(c, "unit") + ")";
    }
    r.verdicts.push_back("parity " + name + ": " +
                         (e.value("passed", false) ? "passed" : "FAILED: " + failed));
  }
  // The run folders: the baselines (run, not compared) first, then the compared engines.
  std::vector<std::string> baselines;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_directory() && fs::exists(e.path() / "summary.json")) {
      const std::string name = e.path().filename().string();
      if (std::find(compared.begin(), compared.end(), name) == compared.end())
        baselines.push_back(name);
    }
  std::sort(baselines.begin(), baselines.end());
  for (const std::string& name : baselines) {
    AddSummaryRow(dir / name, name, name + " (parity baseline)", r);
    r.facts.push_back({"Parity baseline", name + ": every other engine is compared with its run"});
  }
  for (const std::string& name : compared)
    if (fs::exists(dir / name / "summary.json")) AddSummaryRow(dir / name, name, name, r);
  r.parity_passed = p.value("passed", false);
  r.verdicts.push_back(std::string("parity: ") + (*r.parity_passed ? "passed" : "FAILED"));
  FillSummaryValues(dir, r);
  r.mark_best = false;
  r.table_title = "Metrics per engine";
  for (const Row& row : r.rows) AddRunMedia(dir / row.folder, row.folder + "/", row.label, r);
  if (fs::exists(dir / "parity.mp4"))
    r.videos.insert(r.videos.begin(), {"engines side by side", "parity.mp4"});
}

// ---- Regression verdicts (regression.json of `loopbench check`) -------------------------

/// Two numbers of a [begin, end] array as "begin .. end s"; "?" if absent.
std::string RangeText(const json& e, const char* key) {
  auto it = e.find(key);
  if (it == e.end() || !it->is_array() || it->size() != 2 || !(*it)[0].is_number() ||
      !(*it)[1].is_number())
    return "?";
  return Fmt((*it)[0].get<double>()) + " .. " + Fmt((*it)[1].get<double>()) + " s";
}

/// One line describing regression.json's engines.<e>.external (check --against).
std::string ExternalText(const json& x) {
  std::string maps;
  for (const json& m : x.value("map", json::array())) {
    if (!m.is_object()) continue;
    const double scale = Num(m, "scale").value_or(1.0);
    maps += (maps.empty() ? "" : ", ") + Str(m, "channel") + " = " +
            (scale == 1 ? "" : Fmt(scale) + " \u00d7 ") + Str(m, "column");
  }
  std::string t = Str(x, "file") + " (FNV-1a " + Str(x, "csv_hash");
  if (auto n = Num(x, "rows")) t += ", " + Fmt(*n) + " rows";
  t += "); run time = " + Str(x, "time_column") + " \u00d7 " +
       Fmt(Num(x, "time_scale").value_or(1.0)) + " + " + Fmt(Num(x, "time_offset").value_or(0.0)) +
       " s; map " + (maps.empty() ? "?" : maps) + "; interpolation: " + Str(x, "interpolation") +
       "; external range " + RangeText(x, "external_range") + ", run " + RangeText(x, "run_range") +
       ", compared " + RangeText(x, "compared_range");
  if (auto n = Num(x, "compared_rows")) t += " (" + Fmt(*n) + " samples)";
  if (auto n = Num(x, "rows_outside_run_range"); n && *n > 0)
    t += "; " + Fmt(*n) + " external samples outside the run's range not compared";
  if (x.value("partial", false)) t += "; partial (--allow-partial)";
  return t;
}

/// Reads `base / rel` (a regression.json) strictly: a missing or corrupt file, or one without the
/// fields check writes (passed, engines{passed, channels{passed, ...}}), is a ConfigError naming
/// it.
Regression ReadRegressionFile(const fs::path& base, const fs::path& rel) {
  const fs::path path = base / rel;
  const json j = ReadJsonFile(path, "the regression verdicts, written by loopbench check");
  const std::string name = path.string();
  auto corrupt = [&](const std::string& what) {
    return ConfigError(name + ": corrupt regression.json: " + what +
                       " (expected what loopbench check writes: passed, engines {<engine>: "
                       "{passed, channels {<channel>: {passed, tolerance, max_excursion, "
                       "...}}}})");
  };
  if (!j.contains("passed") || !j["passed"].is_boolean()) throw corrupt("no boolean \"passed\"");
  if (!j.contains("engines") || !j["engines"].is_object()) throw corrupt("no \"engines\" object");
  Regression g;
  g.file = rel.generic_string();
  g.scenario = Str(j, "scenario");
  g.passed = j["passed"].get<bool>();
  if (j.contains("reference_kind")) {
    g.reference_kind = Str(j, "reference_kind");
    if (g.reference_kind != "stored" && g.reference_kind != "external")
      throw corrupt("reference_kind \"" + g.reference_kind + "\" is not stored or external");
  }
  const fs::path dir = rel.parent_path();
  for (auto it = j["engines"].begin(); it != j["engines"].end(); ++it) {
    const json& e = it.value();
    if (!e.is_object() || !e.contains("passed") || !e["passed"].is_boolean())
      throw corrupt("engine \"" + it.key() + "\" has no boolean \"passed\"");
    if (!e.contains("channels") || !e["channels"].is_object())
      throw corrupt("engine \"" + it.key() + "\" has no \"channels\" object");
    RegressionEngine re;
    re.engine = it.key();
    re.passed = e["passed"].get<bool>();
    re.diverged = e.value("diverged", false);
    re.reference = Str(e, "reference");
    if (e.contains("reference_info") && e["reference_info"].is_object()) {
      const json& ri = e["reference_info"];
      re.reference += ": blessed " + Str(ri, "date") + " by loopbench " +
                      Str(ri, "loopbench_version") + " (" + Str(ri, "build_type") + "), " +
                      Str(ri, "engine_description");
    }
    if (e.contains("external") && e["external"].is_object()) {
      g.reference_kind = "external";
      re.external = ExternalText(e["external"]);
    }
    if (e.contains("warnings") && e["warnings"].is_array())
      for (const json& w : e["warnings"])
        if (w.is_string()) re.warnings.push_back(w.get<std::string>());
    for (auto ct = e["channels"].begin(); ct != e["channels"].end(); ++ct) {
      const json& c = ct.value();
      if (!c.is_object() || !c.contains("passed") || !c["passed"].is_boolean())
        throw corrupt("channel \"" + ct.key() + "\" of engine \"" + it.key() +
                      "\" has no boolean \"passed\"");
      RegressionChannel rc;
      rc.channel = ct.key();
      rc.unit = Str(c, "unit");
      rc.tolerance = Num(c, "tolerance").value_or(NAN);
      rc.delta_x = Num(c, "delta_x").value_or(NAN);
      rc.delta_y = Num(c, "delta_y").value_or(NAN);
      rc.max_excursion = Num(c, "max_excursion");
      rc.at_time = Num(c, "at_time");
      rc.max_abs_difference = Num(c, "max_abs_difference");
      rc.difference_at = Num(c, "max_difference_at");
      rc.passed = c["passed"].get<bool>();
      const std::string plot = Str(c, "plot");  // plots/<engine>__<channel>.png
      if (!plot.empty() && plot.size() > 4) {
        const std::string stem = plot.substr(0, plot.size() - 4);
        for (const std::string& f : {stem + ".svg", stem + "__difference.svg"})
          if (fs::exists(base / dir / f)) rc.plots.push_back((dir / f).generic_string());
      }
      re.channels.push_back(std::move(rc));
    }
    g.engines.push_back(std::move(re));
  }
  return g;
}

/// The verdict lines of one regression.json: per engine, passed or the channels outside.
void AddRegressionVerdicts(const Regression& g, Report& r) {
  for (const RegressionEngine& e : g.engines) {
    size_t outside = 0;
    std::string failed;
    for (const RegressionChannel& c : e.channels) {
      if (c.passed) continue;
      ++outside;
      failed += (failed.empty() ? "" : "; ") + c.channel +
                " at t = " + (c.at_time ? Fmt(*c.at_time) : "?") + " s by " +
                (c.max_excursion ? Fmt(*c.max_excursion) : "?") + " " + c.unit;
    }
    std::string line = "regression " + g.scenario + " " + e.engine + ": ";
    if (e.passed) {
      line += "passed (" + std::to_string(e.channels.size()) + " channels in the tube)";
    } else {
      line += "FAILED: " + std::string(e.diverged ? "the run diverged; " : "") +
              std::to_string(outside) + " of " + std::to_string(e.channels.size()) +
              " channels outside the tube" + (failed.empty() ? "" : ": " + failed);
    }
    r.verdicts.push_back(line + " (" + g.file + ")");
  }
}

/// Every regression.json in `dir` and up to three folder levels below it, sorted by path: where
/// `loopbench check <run folder> --out <folder>` puts one (`<folder>/<scenario>/`), for a run
/// folder, a parity folder's engine folder or a study's run folder (`runs/<run>/<scenario>/`).
void ReadRegressions(const fs::path& dir, Report& r) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_directory() && it.depth() >= 3) it.disable_recursion_pending();
    if (it->is_regular_file() && it->path().filename() == "regression.json")
      found.push_back(fs::relative(it->path(), dir));
  }
  std::sort(found.begin(), found.end());
  for (const fs::path& rel : found) {
    r.regressions.push_back(ReadRegressionFile(dir, rel));
    AddRegressionVerdicts(r.regressions.back(), r);
    for (const RegressionEngine& e : r.regressions.back().engines)
      for (const RegressionChannel& c : e.channels)
        for (const std::string& f : c.plots)
          r.svgs.push_back(
              {"regression " + e.engine + ": " + c.channel +
                   (f.find("__difference") != std::string::npos ? " minus reference" : ""),
               f});
  }
}

/// The regression folder `loopbench check` writes: regression.json, regression.md, plots/ of the
/// failing channels and (for a scenario checked) one run folder per engine.
void ReadRegressionFolder(const fs::path& dir, Report& r) {
  r.kind = "regression";
  r.regressions.push_back(ReadRegressionFile(dir, "regression.json"));
  const Regression& g = r.regressions.back();
  const json j = ReadJsonFile(dir / "regression.json", "the regression verdicts");
  r.title = "Regression: " + g.scenario;
  r.loopbench_version = Str(j, "loopbench_version");
  r.written = FileDateUtc(dir / "regression.json");
  r.facts.push_back({"Scenario", g.scenario});
  r.facts.push_back(
      {"Compared", g.reference_kind == "external"
                       ? "the mapped channels of each engine's run with an external reference "
                         "CSV (`loopbench check --against`), by the csv-compare tube (README "
                         "\"Regression\")"
                       : "every stored channel of each engine's run with the engine's stored "
                         "reference, by the csv-compare tube (README \"Regression\")"});
  for (const RegressionEngine& e : g.engines) {
    if (e.external.empty()) {
      r.facts.push_back({"Reference " + e.engine, e.reference});
    } else {
      r.facts.push_back({"External reference " + e.engine, e.external});
    }
    r.engines.insert(e.engine);
  }
  AddRegressionVerdicts(g, r);
  for (const RegressionEngine& e : g.engines) {
    if (fs::exists(dir / e.engine / "summary.json"))
      AddSummaryRow(dir / e.engine, e.engine, e.engine, r);
    for (const RegressionChannel& c : e.channels)
      for (const std::string& f : c.plots)
        r.svgs.push_back({e.engine + ": " + c.channel +
                              (f.find("__difference") != std::string::npos ? " minus reference"
                                                                           : " against the "
                                                                             "reference and its "
                                                                             "tube"),
                          f});
  }
  if (!r.rows.empty()) {
    r.engines.clear();  // the run folders' engine descriptions are the fuller names
    for (const Row& row : r.rows) AddEngine(dir / row.folder, r);
  }
  FillSummaryValues(dir, r);
  r.mark_best = false;
  r.table_title = "Metrics per engine";
}

// ---- Best values -------------------------------------------------------------------------

/// best[i][c]: row i holds the best value of column c in its group: among the rows of the group
/// whose status is "ok" and whose value is defined, the smallest magnitude (column better =
/// "smaller") or the largest value ("larger"; "none": no best), when the group has at least two
/// rows (ties are all best; a lone ok row among unstable ones is best).
std::vector<std::vector<bool>> BestCells(const Report& r) {
  std::vector<std::vector<bool>> best(r.rows.size(), std::vector<bool>(r.columns.size(), false));
  if (!r.mark_best) return best;
  for (size_t c = 0; c < r.columns.size(); ++c) {
    const std::string& better = r.columns[c].better;
    if (better == "none") continue;
    // The quantity minimised: |v| for smaller-is-better, -v for larger-is-better.
    auto cost = [&](size_t i) {
      const double v = *r.rows[i].values[c];
      return better == "larger" ? -v : std::fabs(v);
    };
    std::map<std::string, std::vector<size_t>> groups;
    std::map<std::string, size_t> group_size;
    for (size_t i = 0; i < r.rows.size(); ++i) {
      const auto& v = r.rows[i].values[c];
      ++group_size[r.rows[i].group];
      if (r.rows[i].status == "ok" && v && std::isfinite(*v)) groups[r.rows[i].group].push_back(i);
    }
    for (const auto& [g, idx] : groups) {
      if (group_size[g] < 2) continue;
      double m = INFINITY;
      for (size_t i : idx) m = std::min(m, cost(i));
      for (size_t i : idx) best[i][c] = cost(i) == m;
    }
  }
  return best;
}

bool Flagged(const Row& row) { return row.status != "ok"; }

// ---- SVG ---------------------------------------------------------------------------------

/// PaletteColor(index) (the study plots' palette, renders/overlay.h) as "#rrggbb".
std::string PaletteHex(int index) {
  const Rgba c = PaletteColor(index);
  const auto byte = [](float v) {
    return static_cast<int>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255));
  };
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(c.r), byte(c.g), byte(c.b));
  return buf;
}

/// The palette index of bar label `labels[k]`: its place in the study's colour order (the
/// controller's or case's colour in the study's plots), else after them.
int ColourIndex(const Report& r, const std::vector<std::string>& labels, size_t k) {
  const auto it = std::find(r.colour_order.begin(), r.colour_order.end(), labels[k]);
  if (it != r.colour_order.end()) return static_cast<int>(it - r.colour_order.begin());
  return static_cast<int>(r.colour_order.size() + k);
}

/// A bar's value label: 3 significant digits.
std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// The study's SVG text without its XML prolog, its ids prefixed with `prefix` (and the
/// references to them), sized by the page's CSS.
std::string InlineSvg(const std::string& text, const std::string& prefix) {
  const size_t start = text.find("<svg");
  if (start == std::string::npos) return "";
  std::string s = text.substr(start);
  s = std::regex_replace(s, std::regex(R"(\bid=")"), "id=\"" + prefix);
  s = std::regex_replace(s, std::regex(R"(url\(#)"), "url(#" + prefix);
  s = std::regex_replace(s, std::regex(R"(href="#)"), "href=\"#" + prefix);
  return s;
}

/// Ticks spanning [lo, hi]: steps of 1, 2 or 5 × 10^k, about five of them.
std::vector<double> Ticks(double lo, double hi) {
  const double span = hi - lo;
  const double raw = span / 5;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * p >= raw) {
      step = f * p;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
    t.push_back(std::fabs(v) < step * 1e-9 ? 0.0 : v);
  return t;
}

/// A grouped bar chart of column `c`: one group of bars per row group, one bar per row label
/// (in its colour), bars from 0; n/a where a row has no value, a hatched outline where the
/// row's status is not ok.
std::string BarChart(const Report& r, size_t c, const std::vector<std::string>& groups,
                     const std::vector<std::string>& labels) {
  // The top margin holds the title (baseline 18) and the labels of the tallest bars.
  const double W = 640, H = 310, left = 70, right = 10, top = 44, bottom = 60;
  double lo = 0, hi = 0;
  for (const Row& row : r.rows)
    if (row.values[c] && std::isfinite(*row.values[c])) {
      lo = std::min(lo, *row.values[c]);
      hi = std::max(hi, *row.values[c]);
    }
  if (hi == lo) hi = lo + 1;
  const std::vector<double> ticks = Ticks(lo, hi);
  lo = std::min(lo, ticks.front());
  hi = std::max(hi, ticks.back());
  // Room below the lowest negative bar for its label, inside the plot area: the bar's end at least
  // kBelow px above the bottom of the axes.
  const double kBelow = 14, plot_h = H - top - bottom, f = kBelow / plot_h;
  double lowest = 0;
  for (const Row& row : r.rows)
    if (row.values[c] && std::isfinite(*row.values[c])) lowest = std::min(lowest, *row.values[c]);
  if (lowest < 0) lo = std::min(lo, (lowest - f * hi) / (1 - f));
  auto y = [&](double v) { return top + (hi - v) / (hi - lo) * (H - top - bottom); };
  const Column& col = r.columns[c];
  const std::string axis = col.label + (col.unit.empty() ? "" : " (" + col.unit + ")");
  std::ostringstream o;
  o << "<svg class=\"bars\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << W << ' ' << H
    << "\" role=\"img\" aria-label=\"" << Esc(axis) << "\">\n";
  o << "<text x=\"" << W / 2 << "\" y=\"18\" text-anchor=\"middle\" font-size=\"14\">" << Esc(axis)
    << "</text>\n";
  for (double t : ticks) {
    o << "<line x1=\"" << left << "\" x2=\"" << W - right << "\" y1=\"" << y(t) << "\" y2=\""
      << y(t) << "\" stroke=\"#ddd\"/>";
    o << "<text x=\"" << left - 4 << "\" y=\"" << y(t) + 4
      << "\" text-anchor=\"end\" font-size=\"11\">" << Fmt(t) << "</text>\n";
  }
  o << "<text transform=\"translate(14," << (top + H - bottom) / 2
    << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"12\">" << Esc(axis) << "</text>\n";
  const double gw = (W - left - right) / std::max<size_t>(1, groups.size());
  const double bw = gw * 0.8 / std::max<size_t>(1, labels.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    const double gx = left + g * gw + gw * 0.1;
    for (const Row& row : r.rows) {
      if (row.group != groups[g]) continue;
      const size_t k = std::find(labels.begin(), labels.end(), row.label) - labels.begin();
      const double x = gx + k * bw;
      const auto& v = row.values[c];
      if (!v || !std::isfinite(*v)) {
        o << "<text x=\"" << x + bw / 2 << "\" y=\"" << y(0) - 3
          << "\" text-anchor=\"middle\" font-size=\"9\">n/a</text>";
        continue;
      }
      const double y0 = y(std::max(0.0, *v)), y1 = y(std::min(0.0, *v));
      o << "<rect x=\"" << x << "\" y=\"" << y0 << "\" width=\"" << bw * 0.9 << "\" height=\""
        << std::max(0.5, y1 - y0) << "\" fill=\"" << PaletteHex(ColourIndex(r, labels, k)) << "\""
        << (Flagged(row) ? " fill-opacity=\"0.35\" stroke=\"#000\" stroke-dasharray=\"3 2\"" : "")
        << "><title>"
        << Esc(row.group + ", " + row.label + ": " + Fmt(*v) + " " + col.unit +
               (Flagged(row) ? " (" + row.status + ")" : ""))
        << "</title></rect><text class=\"value\" x=\"" << x + bw * 0.45 << "\" y=\""
        << (*v >= 0 ? y0 - 3 : y1 + 11) << "\" text-anchor=\"middle\" font-size=\"10\">"
        << Short(*v) << "</text>";
    }
    o << "<text x=\"" << left + g * gw + gw / 2 << "\" y=\"" << H - bottom + 16
      << "\" text-anchor=\"middle\" font-size=\"11\">" << Esc(groups[g]) << "</text>\n";
  }
  o << "<line x1=\"" << left << "\" x2=\"" << W - right << "\" y1=\"" << y(0) << "\" y2=\"" << y(0)
    << "\" stroke=\"#000\"/>";
  o << "<line x1=\"" << left << "\" x2=\"" << left << "\" y1=\"" << top << "\" y2=\"" << H - bottom
    << "\" stroke=\"#000\"/>\n";
  for (size_t k = 0; k < labels.size(); ++k) {
    const double lx = left + k * 110;
    o << "<rect x=\"" << lx << "\" y=\"" << H - 22 << "\" width=\"12\" height=\"12\" fill=\""
      << PaletteHex(ColourIndex(r, labels, k)) << "\"/><text x=\"" << lx + 16 << "\" y=\"" << H - 12
      << "\" font-size=\"11\">" << Esc(labels[k]) << "</text>";
  }
  o << "\n</svg>";
  return o.str();
}

// ---- Writing -----------------------------------------------------------------------------

const char kCss[] = R"(body{font-family:sans-serif;margin:2em;max-width:1200px;color:#222}
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #bbb;padding:3px 8px}
td.num{text-align:right;font-variant-numeric:tabular-nums}td.best{background:#d9f2d9;font-weight:bold}
tr.flag td,tr.fail td{background:#fde2e2}td.status{font-style:italic}
p.outcome{font-size:1.15em;font-weight:bold;padding:.4em .8em;border-left:6px solid}
p.outcome.good{border-color:#2ca02c;background:#eef8ee}p.outcome.bad{border-color:#d62728;background:#fdeeee}
figure{margin:1em 0}figure svg{width:100%;height:auto;max-width:960px;display:block;border:1px solid #eee}
div.wide{overflow-x:auto}video{max-width:100%;display:block}dt{font-weight:bold}dd{margin:0 0 .4em 1.5em})";

std::string StatusText(const Row& row) { return row.status.empty() ? "?" : row.status; }

std::string HeaderOf(const Column& c) {
  return c.label + (c.unit.empty() ? "" : " (" + c.unit + ")");
}

void Unique(std::vector<std::string>& v, const std::string& s) {
  if (std::find(v.begin(), v.end(), s) == v.end()) v.push_back(s);
}

/// The one-line outcome at the top of the page: runs ok / not ok (with the statuses), the parity,
/// regression and study verdicts.
std::string OutcomeLine(const Report& r) {
  std::vector<std::string> parts;
  if (!r.rows.empty()) {
    size_t ok = 0;
    std::map<std::string, int> not_ok;
    for (const Row& row : r.rows) {
      if (Flagged(row)) {
        ++not_ok[row.status.rfind("error", 0) == 0 ? "error" : StatusText(row)];
      } else {
        ++ok;
      }
    }
    std::string runs = std::to_string(ok) + " of " + std::to_string(r.rows.size()) + " runs ok";
    if (ok < r.rows.size()) {
      runs += ", " + std::to_string(r.rows.size() - ok) + " not ok (";
      bool first = true;
      for (const auto& [status, n] : not_ok) {
        runs += (first ? "" : ", ") + status + " " + std::to_string(n);
        first = false;
      }
      runs += ")";
    }
    parts.push_back(runs);
  }
  if (r.parity_passed) parts.push_back(*r.parity_passed ? "parity passed" : "parity FAILED");
  if (!r.regressions.empty()) {
    std::vector<std::string> failed;
    size_t engines = 0, warnings = 0;
    for (const Regression& g : r.regressions)
      for (const RegressionEngine& e : g.engines) {
        ++engines;
        warnings += e.warnings.size();
        if (!e.passed) failed.push_back(g.scenario + " " + e.engine);
      }
    const std::string warned =
        warnings == 0 ? ""
                      : ", " + std::to_string(warnings) + " warning" + (warnings == 1 ? "" : "s");
    if (failed.empty()) {
      parts.push_back("regression passed (" + std::to_string(engines) + " engine check" +
                      (engines == 1 ? "" : "s") + warned + ")");
    } else {
      std::string f;
      for (const std::string& x : failed) f += (f.empty() ? "" : ", ") + x;
      parts.push_back("regression FAILED (" + f + warned + ")");
    }
  }
  if (r.study_passed)
    parts.push_back(*r.study_passed ? "study verdicts passed" : "study verdicts FAILED");
  std::string line = "verdicts: ";
  for (size_t i = 0; i < parts.size(); ++i) line += (i ? "; " : "") + parts[i];
  return parts.empty() ? line + "none" : line;
}

std::string TubeText(const RegressionChannel& c) {
  return "tol " + Fmt(c.tolerance) + ": \u00b1" + Fmt(c.delta_x) + " s \u00d7 \u00b1" +
         Fmt(c.delta_y) + (c.unit.empty() ? "" : " " + c.unit);
}

std::string OptFmt(const std::optional<double>& v) { return v ? Fmt(*v) : "n/a"; }

std::string Html(const Report& r, const fs::path& folder, const fs::path& out_dir) {
  const auto best = BestCells(r);
  const fs::path rel_base = fs::relative(folder, out_dir);
  auto rel = [&](const std::string& f) {
    return (rel_base / f).lexically_normal().generic_string();
  };
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << Esc(r.title) << "</title>\n<style>\n"
    << kCss << "\n</style>\n</head>\n<body>\n";
  o << "<h1>" << Esc(r.title) << "</h1>\n";
  const std::string outcome = OutcomeLine(r);
  const bool all_good =
      outcome.find("not ok") == std::string::npos && outcome.find("FAILED") == std::string::npos;
  o << "<p class=\"outcome " << (all_good ? "good" : "bad") << "\">" << Esc(outcome) << "</p>\n";
  if (!r.description.empty()) o << "<p class=\"description\">" << Esc(r.description) << "</p>\n";
  o << "<h2>What was compared and how</h2>\n<dl class=\"facts\">\n";
  o << "<dt>Folder kind</dt><dd>" << Esc(r.kind) << "</dd>\n";
  for (const auto& [k, v] : r.facts) o << "<dt>" << Esc(k) << "</dt><dd>" << Esc(v) << "</dd>\n";
  o << "<dt>Engines</dt><dd>";
  for (const std::string& e : r.engines) o << Esc(e) << "<br>";
  o << "</dd>\n<dt>loopbench</dt><dd>" << Esc(r.loopbench_version) << " (results written "
    << Esc(r.written) << "; report by " << Esc(LoopbenchVersion()) << ")</dd>\n</dl>\n";
  if (!r.controllers.empty()) {
    o << "<h2>Controllers</h2>\n<table class=\"controllers\"><tr><th>Controller</th><th>How it "
         "was obtained</th></tr>\n";
    for (const auto& [l, h] : r.controllers)
      o << "<tr><td>" << Esc(l) << "</td><td>" << Esc(h) << "</td></tr>\n";
    o << "</table>\n";
  }
  if (!r.rows.empty()) {
    o << "<h2>" << Esc(r.table_title) << "</h2>\n";
    if (r.mark_best)
      o << "<p>Best value per column within each condition (green, bold): "
           "among the runs whose "
           "status is ok, the smallest magnitude, or the largest value in a "
           "column marked "
           "\u2191 (larger is better); a column marked \u2013 has no best. "
           "Rows whose status is "
           "not ok (unstable, not settled, diverged, not run, error) are "
           "shaded red and never "
           "best.</p>\n";
    o << "<div class=\"wide\"><table class=\"metrics\">\n<thead><tr><th>"
      << (r.kind == "study (sweep)" ? "Value" : "Condition") << "</th><th>"
      << (r.kind == "study (sweep)"                                         ? "Case"
          : r.kind == "parity" || r.kind == "run" || r.kind == "regression" ? "Run"
                                                                            : "Controller")
      << "</th><th>Status</th>";
    for (const Column& c : r.columns)
      o << "<th>" << Esc(HeaderOf(c))
        << (r.mark_best && c.better == "larger" ? " <span class=\"better\" title=\"larger is "
                                                  "better\">\u2191</span>"
            : r.mark_best && c.better == "none" ? " <span class=\"better\" title=\"no best "
                                                  "value\">\u2013</span>"
                                                : "")
        << "</th>";
    o << "</tr></thead>\n<tbody>\n";
    for (size_t i = 0; i < r.rows.size(); ++i) {
      const Row& row = r.rows[i];
      o << "<tr class=\"run" << (Flagged(row) ? " flag" : "") << "\"><td>" << Esc(row.group)
        << "</td><td>" << Esc(row.label) << "</td><td class=\"status\">" << Esc(StatusText(row))
        << "</td>";
      for (size_t c = 0; c < r.columns.size(); ++c) {
        const auto& v = row.values[c];
        o << "<td class=\"num" << (best[i][c] ? " best" : "") << "\">"
          << (v ? Fmt(*v) : std::string("n/a")) << "</td>";
      }
      o << "</tr>\n";
    }
    o << "</tbody>\n</table></div>\n";
  }
  for (const Regression& g : r.regressions) {
    o << "<h2>Regression: " << Esc(g.scenario) << " " << AgainstText(g) << "</h2>\n<p>"
      << Esc(g.file) << ": " << (g.passed ? "every channel inside its tube" : "FAILED")
      << ".</p>\n";
    for (const RegressionEngine& e : g.engines)
      if (!e.external.empty() && r.kind != "regression")  // else under "What was compared"
        o << "<p class=\"external\">External reference of " << Esc(e.engine) << ": "
          << Esc(e.external) << "</p>\n";
    bool any_warning = false;
    for (const RegressionEngine& e : g.engines) any_warning |= !e.warnings.empty();
    if (any_warning) {
      o << "<ul class=\"warnings\">\n";
      for (const RegressionEngine& e : g.engines)
        for (const std::string& w : e.warnings)
          o << "<li>warning " << Esc(e.engine) << ": " << Esc(w) << "</li>\n";
      o << "</ul>\n";
    }
    o << "<table "
         "class=\"regression\">\n<thead><tr><th>Engine</th><th>Channel</th>"
         "<th>Verdict</th><th>Tube</th><th>Max excursion</th><th>at t "
         "(s)</th><th>Max "
         "|diff|</th><th>at t (s)</th></tr></thead>\n<tbody>\n";
    for (const RegressionEngine& e : g.engines)
      for (const RegressionChannel& c : e.channels) {
        const std::string u = c.unit.empty() ? "" : " " + c.unit;
        o << "<tr class=\"channel " << (c.passed ? "pass" : "fail") << "\"><td>" << Esc(e.engine)
          << "</td><td>" << Esc(c.channel) << "</td><td class=\"status\">"
          << (c.passed ? "pass" : "FAIL") << "</td><td>" << Esc(TubeText(c))
          << "</td><td class=\"num\">" << Esc(OptFmt(c.max_excursion) + u)
          << "</td><td class=\"num\">" << OptFmt(c.at_time) << "</td><td class=\"num\">"
          << Esc(OptFmt(c.max_abs_difference) + u) << "</td><td class=\"num\">"
          << OptFmt(c.difference_at) << "</td></tr>\n";
      }
    o << "</tbody>\n</table>\n";
  }
  if (!r.verdicts.empty()) {
    o << "<h2>Verdicts</h2>\n<ul class=\"verdicts\">\n";
    for (const std::string& v : r.verdicts) o << "<li>" << Esc(v) << "</li>\n";
    o << "</ul>\n";
  }
  if (!r.svgs.empty()) {
    o << "<h2>Responses</h2>\n";
    for (size_t k = 0; k < r.svgs.size(); ++k) {
      const std::string text = Slurp(folder / r.svgs[k].second);
      const std::string svg = InlineSvg(text, "p" + std::to_string(k) + "-");
      if (svg.empty()) continue;
      o << "<figure class=\"plot\">\n"
        << svg << "\n<figcaption>" << Esc(r.svgs[k].first) << " (<a href=\""
        << Esc(rel(r.svgs[k].second)) << "\">" << Esc(r.svgs[k].second)
        << "</a>)</figcaption>\n</figure>\n";
    }
  }
  if (r.mark_best && !r.rows.empty()) {
    std::vector<std::string> groups, labels;
    for (const Row& row : r.rows) {
      Unique(groups, row.group);
      Unique(labels, row.label);
    }
    o << "<h2>Metrics across conditions</h2>\n";
    for (size_t c = 0; c < r.columns.size(); ++c)
      o << "<figure class=\"bar\">\n" << BarChart(r, c, groups, labels) << "\n</figure>\n";
  }
  if (!r.videos.empty()) {
    o << "<h2>Videos</h2>\n";
    for (const auto& [caption, file] : r.videos)
      o << "<figure class=\"video\"><video controls preload=\"none\" src=\"" << Esc(rel(file))
        << "\"></video><figcaption>" << Esc(caption) << " (" << Esc(file)
        << ")</figcaption></figure>\n";
  }
  o << "</body>\n</html>\n";
  return o.str();
}

std::string Markdown(const Report& r, const fs::path& folder, const fs::path& out_dir) {
  const auto best = BestCells(r);
  const fs::path rel_base = fs::relative(folder, out_dir);
  auto rel = [&](const std::string& f) {
    return (rel_base / f).lexically_normal().generic_string();
  };
  std::ostringstream o;
  o << "# " << r.title << "\n\n";
  o << "**" << OutcomeLine(r) << "**\n\n";
  if (!r.description.empty()) o << r.description << "\n\n";
  o << "## What was compared and how\n\n- Folder kind: " << r.kind << "\n";
  for (const auto& [k, v] : r.facts) o << "- " << k << ": " << v << "\n";
  for (const std::string& e : r.engines) o << "- Engine: " << e << "\n";
  o << "- loopbench: " << r.loopbench_version << " (results written " << r.written << ")\n\n";
  if (!r.controllers.empty()) {
    o << "## Controllers\n\n| Controller | How it was obtained |\n|---|---|\n";
    for (const auto& [l, h] : r.controllers) o << "| " << MdEsc(l) << " | " << MdEsc(h) << " |\n";
    o << "\n";
  }
  if (!r.rows.empty()) {
    o << "## " << r.table_title << "\n\n";
    if (r.mark_best)
      o << "**Bold**: the best value of its column within its condition among "
           "the runs whose "
           "status is ok: the smallest magnitude, or the largest value in a "
           "column marked \u2191 "
           "(larger is better); a column marked \u2013 has no best.\n\n";
    o << "| Condition | Run | Status |";
    for (const Column& c : r.columns)
      o << ' ' << MdEsc(HeaderOf(c))
        << (r.mark_best && c.better == "larger" ? " \u2191"
            : r.mark_best && c.better == "none" ? " \u2013"
                                                : "")
        << " |";
    o << "\n|---|---|---|";
    for (size_t c = 0; c < r.columns.size(); ++c) o << "---:|";
    o << "\n";
    for (size_t i = 0; i < r.rows.size(); ++i) {
      const Row& row = r.rows[i];
      o << "| " << MdEsc(row.group) << " | " << MdEsc(row.label) << " | "
        << (Flagged(row) ? "*" + MdEsc(StatusText(row)) + "*" : "ok") << " |";
      for (size_t c = 0; c < r.columns.size(); ++c) {
        const auto& v = row.values[c];
        const std::string t = v ? Fmt(*v) : "n/a";
        o << ' ' << (best[i][c] ? "**" + t + "**" : t) << " |";
      }
      o << "\n";
    }
    o << "\n";
  }
  for (const Regression& g : r.regressions) {
    o << "## Regression: " << g.scenario << " " << AgainstText(g) << "\n\n"
      << g.file << ": " << (g.passed ? "every channel inside its tube" : "FAILED") << ".\n\n";
    for (const RegressionEngine& e : g.engines)
      if (!e.external.empty() && r.kind != "regression")
        o << "External reference of " << e.engine << ": " << e.external << "\n\n";
    for (const RegressionEngine& e : g.engines)
      for (const std::string& w : e.warnings)
        o << "- **warning** " << e.engine << ": " << w << "\n";
    o << "\n| Engine | Channel | Verdict | Tube | Max excursion | at t (s) "
         "| Max \\|diff\\| "
         "| at t (s) |\n|---|---|---|---|---:|---:|---:|---:|\n";
    for (const RegressionEngine& e : g.engines)
      for (const RegressionChannel& c : e.channels) {
        const std::string u = c.unit.empty() ? "" : " " + c.unit;
        o << "| " << e.engine << " | `" << c.channel << "` | " << (c.passed ? "pass" : "**FAIL**")
          << " | " << TubeText(c) << " | " << OptFmt(c.max_excursion) + u << " | "
          << OptFmt(c.at_time) << " | " << OptFmt(c.max_abs_difference) + u << " | "
          << OptFmt(c.difference_at) << " |\n";
      }
    o << "\n";
  }
  if (!r.verdicts.empty()) {
    o << "## Verdicts\n\n";
    for (const std::string& v : r.verdicts) o << "- " << v << "\n";
    o << "\n";
  }
  if (!r.svgs.empty()) {
    o << "## Responses\n\n";
    for (const auto& [caption, file] : r.svgs) o << "![" << caption << "](" << rel(file) << ")\n\n";
  }
  if (!r.videos.empty()) {
    o << "## Videos\n\n";
    for (const auto& [caption, file] : r.videos)
      o << "- [" << caption << "](" << rel(file) << ")\n";
  }
  return o.str();
}

/// Writes `text` to `path` through a temporary name in the same folder and a rename.
void WriteAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw ConfigError(path.string() + ": cannot be written");
    out << text;
    out.close();
    if (!out) {
      fs::remove(tmp);
      throw ConfigError(path.string() + ": cannot be written (disk full?)");
    }
  }
  fs::rename(tmp, path);
}

}  // namespace

int ReportCommand(const ReportArgs& args) {
  const fs::path folder = fs::path(args.folder);
  if (!fs::is_directory(folder))
    throw ConfigError(args.folder + ": not a folder; loopbench report takes " + kKinds);
  Report r;
  if (fs::exists(folder / "study.json") || fs::exists(folder / "study.toml") ||
      fs::exists(folder / "table.csv")) {
    ReadStudy(folder, r);  // A study folder without a readable study.json names that file.
  } else if (fs::exists(folder / "parity.json")) {
    ReadParity(folder, r);
  } else if (fs::exists(folder / "summary.json") || fs::exists(folder / "signals.csv")) {
    ReadRun(folder, r);
  } else if (fs::exists(folder / "regression.json")) {
    ReadRegressionFolder(folder, r);
  } else {
    throw ConfigError(args.folder +
                      ": not a folder loopbench report knows (none of study.json, "
                      "parity.json, summary.json, regression.json in it); it takes " +
                      kKinds);
  }
  // A regression verdict of the folder itself (a run folder checked into itself) or of a folder
  // below it: README "Reports".
  if (r.kind != "regression") ReadRegressions(folder, r);
  const fs::path out_dir = args.out_dir.empty() ? folder : fs::path(args.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir))
    throw ConfigError(out_dir.string() + ": cannot create the folder");
  WriteAtomically(out_dir / "report.md", Markdown(r, folder, out_dir));
  WriteAtomically(out_dir / "report.html", Html(r, folder, out_dir));
  std::printf("report: %s, %s (%zu rows, %zu plots, %zu videos)\n",
              (out_dir / "report.html").string().c_str(), (out_dir / "report.md").string().c_str(),
              r.rows.size(), r.svgs.size(), r.videos.size());
  return 0;
}

}  // namespace lb
