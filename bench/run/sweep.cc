#include "bench/run/sweep.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "bench/record/recorder.h"
#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/run/staged_output.h"
#include "bench/scenario/scenario.h"

namespace lb {

int AvailableCores() {
  if (const char* slurm = std::getenv("SLURM_CPUS_PER_TASK")) {
    char* end = nullptr;
    const long n = std::strtol(slurm, &end, 10);
    if (end != slurm && *end == '\0' && n > 0 && n < (1 << 20)) return static_cast<int>(n);
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void ParallelFor(size_t count, int jobs, const std::function<void(size_t)>& fn) {
  if (count == 0) return;
  const int threads =
      std::max(1, std::min<int>(jobs > 0 ? jobs : AvailableCores(),
                                static_cast<int>(std::min<size_t>(count, 1u << 20))));
  std::vector<std::exception_ptr> errors(count);
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i; (i = next++) < count;) {
      try {
        fn(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

std::string PathComponent(const std::string& s) {
  // "L<T" and "L>T" stay apart: L_lt_T, L_gt_T.
  static const std::string kLess = "_lt_", kGreater = "_gt_";
  std::string out;
  for (char c : s) {
    if (c == '<') {
      out.append(kLess);
    } else if (c == '>') {
      out.append(kGreater);
    } else {
      out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' ||
              c == '=')
                 ? c
                 : '_';
    }
  }
  return out;
}

std::string CsvCell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

SweepAxis ParseVary(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw ConfigError("--vary '" + text + "': expected key.path=v1,v2,...");
  }
  SweepAxis axis;
  axis.key = text.substr(0, eq);
  int depth = 0;
  std::string cur;
  for (char c : text.substr(eq + 1)) {
    if (c == '[') ++depth;
    if (c == ']') --depth;
    if (c == ',' && depth == 0) {
      axis.values.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  axis.values.push_back(cur);
  for (const std::string& v : axis.values) {
    if (v.empty()) throw ConfigError("--vary '" + text + "': empty value in the list");
  }
  return axis;
}

namespace {

/// `s` as one Markdown table cell: '|' escaped, line breaks as spaces.
std::string MdCell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') {
      out += "\\|";
    } else {
      out += c == '\n' ? ' ' : c;
    }
  }
  return out;
}

}  // namespace

std::string SweepPlan::PointText(size_t item) const {
  std::vector<std::string> kv;
  for (size_t a = 0; a < axes.size(); ++a) kv.push_back(axes[a].key + "=" + items[item].values[a]);
  return kv.empty() ? std::string("base") : fmt::format("{}", fmt::join(kv, ", "));
}

std::string SweepPlan::PointLabel(size_t item) const {
  std::string l;
  for (size_t a = 0; a < axes.size(); ++a) {
    const std::string key = axes[a].key.substr(axes[a].key.rfind('.') + 1);
    l += (l.empty() ? "" : "_") + key + "=" + items[item].values[a];
  }
  return PathComponent(l.empty() ? "base" : l);
}

std::vector<std::string> SweepPlan::ItemOverrides(size_t item) const {
  std::vector<std::string> ov = overrides;
  for (size_t a = 0; a < axes.size(); ++a) ov.push_back(axes[a].key + "=" + items[item].values[a]);
  return ov;
}

SweepPlan PlanSweep(const SweepOptions& o) {
  SweepPlan plan;
  plan.scenario_path = o.scenario_path;
  plan.file_shown = o.scenario_path;
  plan.overrides = o.overrides;
  plan.axes = o.axes;
  // The grid, first axis slowest.
  std::vector<std::vector<std::string>> points{{}};
  for (const SweepAxis& a : o.axes) {
    std::vector<std::vector<std::string>> next;
    for (const auto& p : points) {
      for (const std::string& v : a.values) {
        auto q = p;
        q.push_back(v);
        next.push_back(q);
      }
    }
    points = next;
  }
  // Load every point first so a configuration error stops the sweep before it runs.
  for (size_t p = 0; p < points.size(); ++p) {
    SweepItem item{p, points[p], ""};
    plan.items.push_back(item);
    const size_t first = plan.items.size() - 1;
    Scenario s;
    try {
      s = LoadScenario(o.scenario_path, plan.ItemOverrides(first));
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("sweep point {}: {}", plan.PointText(first), e.what()));
    }
    plan.items.pop_back();
    const std::vector<std::string> engines =
        o.engines.empty() ? std::vector<std::string>{s.physics.engine} : o.engines;
    for (const std::string& e : engines) plan.items.push_back({p, points[p], e});
    plan.scenarios.push_back(std::move(s));
  }
  plan.name = plan.scenarios.front().name;
  return plan;
}

namespace {

/// The verdict texts JudgeRun gives `summary`: how many it judged and the `what` of each
/// failure, in order (read from its summary line, the item named by a marker no text holds).
void JudgedOf(const Summary& summary, int* judged, std::vector<std::string>* failures) {
  static constexpr const char* kMarker = "\x1f";
  Verdicts v;
  JudgeRun(summary, kMarker, &v);
  *judged = v.judged();
  if (v.failed() == 0) return;
  const std::string line = v.SummaryLine(std::numeric_limits<size_t>::max());
  const std::string tag = std::string(kMarker) + ": ";
  std::vector<size_t> at;
  for (size_t p = line.find(tag); p != std::string::npos; p = line.find(tag, p + 1)) {
    at.push_back(p);
  }
  for (size_t k = 0; k < at.size(); ++k) {
    const size_t from = at[k] + tag.size();
    const size_t to = k + 1 < at.size() ? at[k + 1] - 2 : line.size();  // "; " before the next
    failures->push_back(line.substr(from, to - from));
  }
}

/// A double as its shortest round-trip text ("nan", "inf" for the non-finite), and back.
std::string NumberText(double v) { return fmt::format("{}", v); }
double NumberOf(const std::string& text) { return std::strtod(text.c_str(), nullptr); }

/// One item's row, parsed back from RunSweepItem's text.
struct SweepRow {
  std::string status;  ///< Summary status (ok | diverged | failed_checks); "" on an error.
  std::string error;   ///< Why the item could not run; "" = it ran.
  bool internal = false;
  bool diverged = false;
  double diverged_at = 0;
  std::string diverged_channel;
  std::map<std::string, double> metrics;
  std::map<std::string, std::string> metric_units;
  int judged = 0;
  std::vector<std::string> failures;
};

SweepRow ParseRow(const std::string& text, size_t item) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    SweepRow r;
    r.status = j.at("status").get<std::string>();
    r.error = j.at("error").get<std::string>();
    r.internal = j.at("internal").get<bool>();
    r.diverged = j.at("diverged").get<bool>();
    r.diverged_at = NumberOf(j.at("diverged_at").get<std::string>());
    r.diverged_channel = j.at("diverged_channel").get<std::string>();
    for (const auto& [k, v] : j.at("metrics").items())
      r.metrics[k] = NumberOf(v.get<std::string>());
    r.metric_units = j.at("metric_units").get<std::map<std::string, std::string>>();
    r.judged = j.at("judged").get<int>();
    r.failures = j.at("failures").get<std::vector<std::string>>();
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("sweep row of item {}: not a sweep row ({}): {}", item, e.what(),
                                  text.substr(0, 200)));
  }
}

}  // namespace

std::string RunSweepItem(const SweepPlan& plan, size_t i, const std::string& sweep_dir,
                         std::string* line) {
  const SweepItem& item = plan.items.at(i);
  nlohmann::json row = {{"status", ""},
                        {"error", ""},
                        {"internal", false},
                        {"diverged", false},
                        {"diverged_at", "0"},
                        {"diverged_channel", ""},
                        {"metrics", nlohmann::json::object()},
                        {"metric_units", nlohmann::json::object()},
                        {"judged", 0},
                        {"failures", nlohmann::json::array()}};
  Summary summary;
  RunResult result;
  try {
    const Scenario scenario = item.point < plan.scenarios.size()
                                  ? plan.scenarios[item.point]
                                  : LoadScenario(plan.scenario_path, plan.ItemOverrides(i));
    result = RunScenario(scenario, item.engine);
    summary = Evaluate(scenario, result);
    summary.run = &result;
    WriteRunFolder(scenario, summary, sweep_dir + "/" + plan.PointLabel(i) + "/" + item.engine);
    row["status"] = summary.status;
    row["diverged"] = result.diverged;
    row["diverged_at"] = NumberText(result.diverged_at);
    row["diverged_channel"] = result.diverged_channel;
    for (const auto& [k, v] : summary.metrics) row["metrics"][k] = NumberText(v);
    for (const auto& [k, v] : summary.metric_units) row["metric_units"][k] = v;
    int judged = 0;
    std::vector<std::string> failures;
    JudgedOf(summary, &judged, &failures);
    row["judged"] = judged;
    row["failures"] = failures;
    if (line) *line = plan.PointLabel(i) + " " + OneLineResult(summary);
  } catch (...) {
    // As main() would judge it: an input or output error, or a bug (exit 3).
    const ErrorExit exit = ErrorExitOf(std::current_exception());
    std::string what = exit.message.substr(0, exit.message.find('\n'));
    for (const char* prefix : {"error: ", "internal error: "}) {
      if (what.rfind(prefix, 0) == 0) what = what.substr(std::strlen(prefix));
    }
    row["error"] = what.empty() ? "(no message)" : what;
    row["internal"] = exit.code == kExitInternal;
    if (line) {
      *line = plan.PointLabel(i) + " " +
              fmt::format("{:<10} error: {}", item.engine, row["error"].get<std::string>());
    }
  }
  return row.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Verdicts WriteSweepOutputs(const SweepPlan& plan, const std::vector<std::string>& row_texts,
                           const std::string& base) {
  if (row_texts.size() != plan.items.size()) {
    throw ConfigError(fmt::format("sweep {}: {} rows for {} items", plan.name, row_texts.size(),
                                  plan.items.size()));
  }
  std::vector<SweepRow> rows;
  for (size_t i = 0; i < row_texts.size(); ++i) rows.push_back(ParseRow(row_texts[i], i));
  const std::vector<SweepAxis>& axes = plan.axes;
  const std::string& name = plan.name;
  const auto where = [&](size_t i) {
    return fmt::format("{} point {} ({})", name, plan.PointText(i), plan.items[i].engine);
  };
  Verdicts verdicts;
  for (size_t i = 0; i < rows.size(); ++i) {
    const SweepRow& r = rows[i];
    if (!r.error.empty()) {
      if (r.internal) {
        verdicts.Internal(where(i), r.error);
      } else {
        verdicts.Fail(where(i), "could not run: " + r.error);
      }
      continue;
    }
    for (int k = 0; k < r.judged - static_cast<int>(r.failures.size()); ++k) verdicts.Pass();
    for (const std::string& f : r.failures) verdicts.Fail(where(i), f);
  }
  const auto status = [&](size_t i) {
    return rows[i].error.empty() ? rows[i].status : "error: " + rows[i].error;
  };

  // sweep.csv: varied keys, status, every metric (union, sorted), then the engine.
  std::set<std::string> metric_names;
  std::map<std::string, std::string> metric_units;
  for (const SweepRow& r : rows) {
    for (const auto& [k, v] : r.metrics) metric_names.insert(k);
    for (const auto& [k, v] : r.metric_units) metric_units[k] = v;
  }
  std::string csv, md;
  for (const SweepAxis& a : axes) csv += CsvCell(a.key) + ",";
  csv += "status";
  for (const std::string& m : metric_names) csv += "," + CsvCell(m);
  csv += ",engine\n";
  md = fmt::format("# Sweep: {}\n\n", name);
  size_t not_ok = 0;
  for (size_t i = 0; i < rows.size(); ++i) not_ok += status(i) != "ok";
  md += not_ok == 0 ? fmt::format("Every point ran and passed ({} runs).\n\n", rows.size())
                    : fmt::format(
                          "**{} of {} runs did not pass** (the status column; `error`: "
                          "the point could not run).\n\n",
                          not_ok, rows.size());
  md += "| ";
  for (const SweepAxis& a : axes) md += "`" + a.key + "` | ";
  md += "engine | status |";
  // The Markdown table keeps the step-response and effort metrics only (all are in the CSV).
  std::vector<std::string> md_metrics;
  for (const std::string& m : metric_names) {
    for (const char* k : {".overshoot", ".settling_time", ".iae", ".model_error", ".tv"}) {
      if (m.size() > std::strlen(k) &&
          m.compare(m.size() - std::strlen(k), std::string::npos, k) == 0) {
        md_metrics.push_back(m);
      }
    }
  }
  for (const std::string& m : md_metrics) md += " " + m + " |";
  md += "\n|";
  for (size_t i = 0; i < axes.size() + 2 + md_metrics.size(); ++i) md += "---|";
  md += "\n";
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (size_t i = 0; i < rows.size(); ++i) {
    const SweepRow& r = rows[i];
    const SweepItem& item = plan.items[i];
    md += "| ";
    nlohmann::ordered_json values = nlohmann::ordered_json::object();
    for (size_t a = 0; a < axes.size(); ++a) {
      csv += CsvCell(item.values[a]) + ",";
      md += MdCell(item.values[a]) + " | ";
      values[axes[a].key] = item.values[a];
    }
    csv += CsvCell(status(i));
    md += item.engine + " | " + MdCell(status(i)) + " |";
    nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
    for (const std::string& m : metric_names) {
      const auto it = r.metrics.find(m);
      csv += ",";
      if (it != r.metrics.end() && std::isfinite(it->second)) {
        csv += fmt::format("{}", it->second);  // shortest round trip
      }
      if (it != r.metrics.end()) metrics[m] = JsonNumber(it->second);
    }
    csv += "," + item.engine;
    for (const std::string& m : md_metrics) {
      const auto it = r.metrics.find(m);
      md += (it != r.metrics.end() && std::isfinite(it->second))
                ? fmt::format(" {:.4g} |", it->second)
                : std::string(" - |");
    }
    csv += "\n";
    md += "\n";
    nlohmann::ordered_json row = {{"values", std::move(values)},
                                  {"engine", item.engine},
                                  {"status", r.error.empty() ? r.status : "error"}};
    if (r.error.empty()) {
      row["folder"] = plan.PointLabel(i) + "/" + item.engine;
      if (r.diverged) {
        row["diverged_at"] = r.diverged_at;
        row["diverged_channel"] = r.diverged_channel;
      }
      row["metrics"] = std::move(metrics);
    } else {
      row["error"] = r.error;
      row["internal_error"] = r.internal;
    }
    points.push_back(std::move(row));
  }
  nlohmann::ordered_json j = JsonVersionFields();
  j["scenario"] = name;
  j["file"] = plan.file_shown;
  j["overrides"] = plan.overrides;
  nlohmann::ordered_json axes_json = nlohmann::ordered_json::array();
  for (const SweepAxis& a : axes) axes_json.push_back({{"key", a.key}, {"values", a.values}});
  j["axes"] = std::move(axes_json);
  j["passed"] = verdicts.exit_code() == kExitOk;
  j["metric_units"] = metric_units;
  j["points"] = std::move(points);
  WriteFileAtomically(base + "/sweep.csv", csv);
  WriteFileAtomically(base + "/sweep.md", md);
  WriteFileAtomically(base + "/sweep.json", j.dump(2) + "\n");
  return verdicts;
}

Verdicts RunSweep(const SweepOptions& o) {
  const SweepPlan plan = PlanSweep(o);
  StagedOutput stage(o.out_dir + "/" + plan.name + "/sweep");
  const std::string base = stage.dir().string();
  // Every point runs; one that cannot (an error while building or writing it) is kept as a
  // row with its error, and the others still run.
  std::vector<std::string> rows(plan.items.size());
  std::atomic<size_t> done{0};
  std::mutex print;
  ParallelFor(plan.items.size(), o.jobs, [&](size_t i) {
    std::string line;
    rows[i] = RunSweepItem(plan, i, base, &line);
    const size_t d = ++done;
    if (!o.quiet) {
      std::lock_guard<std::mutex> lock(print);
      fmt::print("[{}/{}] {}\n", d, plan.items.size(), line);
    }
  });
  const Verdicts verdicts = WriteSweepOutputs(plan, rows, base);
  stage.Commit();
  if (!o.quiet) {
    fmt::print("wrote {}/sweep.csv, sweep.md and sweep.json ({} runs)\n", stage.target().string(),
               plan.items.size());
  }
  return verdicts;
}

}  // namespace lb
