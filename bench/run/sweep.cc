#include "bench/run/sweep.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstring>
#include <exception>
#include <filesystem>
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

void ParallelFor(size_t count, int jobs, const std::function<void(size_t)>& fn) {
  if (count == 0) return;
  const int threads = std::max(
      1, std::min<int>(jobs > 0 ? jobs : std::max(1u, std::thread::hardware_concurrency()),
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
  std::string out;
  for (char c : s) {
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' ||
            c == '=')
               ? c
               : '_';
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

Verdicts RunSweep(const SweepOptions& o) {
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
  // A point as the keys and values that make it: "controller.params.bhat=10, seed=2".
  auto point_text = [&](size_t p) {
    std::vector<std::string> kv;
    for (size_t a = 0; a < o.axes.size(); ++a) kv.push_back(o.axes[a].key + "=" + points[p][a]);
    return kv.empty() ? std::string("base") : fmt::format("{}", fmt::join(kv, ", "));
  };
  // Load every point first so a configuration error stops the sweep before it runs.
  struct Job {
    size_t point;
    std::string engine;
    Scenario scenario;
  };
  std::vector<Job> jobs;
  std::vector<Scenario> scenarios;
  for (size_t p = 0; p < points.size(); ++p) {
    std::vector<std::string> ov = o.overrides;
    for (size_t a = 0; a < o.axes.size(); ++a) ov.push_back(o.axes[a].key + "=" + points[p][a]);
    Scenario s;
    try {
      s = LoadScenario(o.scenario_path, ov);
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("sweep point {}: {}", point_text(p), e.what()));
    }
    const std::vector<std::string> engines =
        o.engines.empty() ? std::vector<std::string>{s.physics.engine} : o.engines;
    for (const std::string& e : engines) jobs.push_back({p, e, s});
    scenarios.push_back(std::move(s));
  }
  const std::string name = scenarios.front().name;
  StagedOutput stage(o.out_dir + "/" + name + "/sweep");
  const std::string base = stage.dir().string();
  auto label = [&](size_t p) {
    std::string l;
    for (size_t a = 0; a < o.axes.size(); ++a) {
      const std::string key = o.axes[a].key.substr(o.axes[a].key.rfind('.') + 1);
      l += (l.empty() ? "" : "_") + key + "=" + points[p][a];
    }
    return PathComponent(l.empty() ? "base" : l);
  };
  auto where = [&](size_t i) {
    return fmt::format("{} point {} ({})", name, point_text(jobs[i].point), jobs[i].engine);
  };

  // Every point runs; one that cannot (an error while building or writing it) is kept as a
  // row with its error, and the others still run.
  std::vector<Summary> summaries(jobs.size());
  std::vector<RunResult> results(jobs.size());
  std::vector<std::string> errors(jobs.size());
  std::vector<char> internal(jobs.size(), 0);
  std::atomic<size_t> done{0};
  std::mutex print;
  ParallelFor(jobs.size(), o.jobs, [&](size_t i) {
    const Job& job = jobs[i];
    try {
      results[i] = RunScenario(job.scenario, job.engine);
      summaries[i] = Evaluate(job.scenario, results[i]);
      summaries[i].run = &results[i];
      WriteRunFolder(job.scenario, summaries[i], base + "/" + label(job.point) + "/" + job.engine);
    } catch (...) {
      // As main() would judge it: an input or output error, or a bug (exit 3).
      const ErrorExit exit = ErrorExitOf(std::current_exception());
      std::string what = exit.message.substr(0, exit.message.find('\n'));
      for (const char* prefix : {"error: ", "internal error: "}) {
        if (what.rfind(prefix, 0) == 0) what = what.substr(std::strlen(prefix));
      }
      errors[i] = what.empty() ? "(no message)" : what;
      internal[i] = exit.code == kExitInternal;
    }
    const size_t d = ++done;
    if (!o.quiet) {
      std::lock_guard<std::mutex> lock(print);
      fmt::print("[{}/{}] {} {}\n", d, jobs.size(), label(job.point),
                 errors[i].empty() ? OneLineResult(summaries[i])
                                   : fmt::format("{:<10} error: {}", job.engine, errors[i]));
    }
  });
  Verdicts verdicts;
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (errors[i].empty()) {
      JudgeRun(summaries[i], where(i), &verdicts);
    } else if (internal[i]) {
      verdicts.Internal(where(i), errors[i]);
    } else {
      verdicts.Fail(where(i), "could not run: " + errors[i]);
    }
  }
  const auto status = [&](size_t i) {
    return errors[i].empty() ? summaries[i].status : "error: " + errors[i];
  };

  // sweep.csv: varied keys, status, every metric (union, sorted), then the engine.
  std::set<std::string> metric_names;
  std::map<std::string, std::string> metric_units;
  for (const Summary& s : summaries) {
    for (const auto& [k, v] : s.metrics) metric_names.insert(k);
    for (const auto& [k, v] : s.metric_units) metric_units[k] = v;
  }
  std::string csv, md;
  for (const SweepAxis& a : o.axes) csv += CsvCell(a.key) + ",";
  csv += "status";
  for (const std::string& m : metric_names) csv += "," + CsvCell(m);
  csv += ",engine\n";
  md = fmt::format("# Sweep: {}\n\n", name);
  size_t not_ok = 0;
  for (size_t i = 0; i < jobs.size(); ++i) not_ok += status(i) != "ok";
  md += not_ok == 0 ? fmt::format("Every point ran and passed ({} runs).\n\n", jobs.size())
                    : fmt::format("**{} of {} runs did not pass** (the status column; `error`: "
                                  "the point could not run).\n\n",
                                  not_ok, jobs.size());
  md += "| ";
  for (const SweepAxis& a : o.axes) md += "`" + a.key + "` | ";
  md += "engine | status |";
  // The Markdown table keeps the step-response and effort metrics only (all are in the CSV).
  std::vector<std::string> md_metrics;
  for (const std::string& m : metric_names) {
    for (const char* k : {".overshoot", ".settling_time", ".iae", ".model_error", ".tv"}) {
      if (m.size() > std::strlen(k) && m.compare(m.size() - std::strlen(k), std::string::npos, k) == 0) {
        md_metrics.push_back(m);
      }
    }
  }
  for (const std::string& m : md_metrics) md += " " + m + " |";
  md += "\n|";
  for (size_t i = 0; i < o.axes.size() + 2 + md_metrics.size(); ++i) md += "---|";
  md += "\n";
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (size_t i = 0; i < jobs.size(); ++i) {
    const Summary& s = summaries[i];
    md += "| ";
    nlohmann::ordered_json values = nlohmann::ordered_json::object();
    for (size_t a = 0; a < o.axes.size(); ++a) {
      csv += CsvCell(points[jobs[i].point][a]) + ",";
      md += MdCell(points[jobs[i].point][a]) + " | ";
      values[o.axes[a].key] = points[jobs[i].point][a];
    }
    csv += CsvCell(status(i));
    md += jobs[i].engine + " | " + MdCell(status(i)) + " |";
    nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
    for (const std::string& m : metric_names) {
      const auto it = s.metrics.find(m);
      csv += ",";
      if (it != s.metrics.end() && std::isfinite(it->second)) {
        csv += fmt::format("{}", it->second);  // shortest round trip
      }
      if (it != s.metrics.end()) metrics[m] = JsonNumber(it->second);
    }
    csv += "," + jobs[i].engine;
    for (const std::string& m : md_metrics) {
      const auto it = s.metrics.find(m);
      md += (it != s.metrics.end() && std::isfinite(it->second))
                ? fmt::format(" {:.4g} |", it->second)
                : std::string(" - |");
    }
    csv += "\n";
    md += "\n";
    nlohmann::ordered_json row = {{"values", std::move(values)},
                                  {"engine", jobs[i].engine},
                                  {"status", errors[i].empty() ? s.status : "error"}};
    if (errors[i].empty()) {
      row["folder"] = label(jobs[i].point) + "/" + jobs[i].engine;
      if (results[i].diverged) {
        row["diverged_at"] = results[i].diverged_at;
        row["diverged_channel"] = results[i].diverged_channel;
      }
      row["metrics"] = std::move(metrics);
    } else {
      row["error"] = errors[i];
      row["internal_error"] = internal[i] != 0;
    }
    rows.push_back(std::move(row));
  }
  nlohmann::ordered_json j = JsonVersionFields();
  j["scenario"] = name;
  j["file"] = o.scenario_path;
  j["overrides"] = o.overrides;
  nlohmann::ordered_json axes = nlohmann::ordered_json::array();
  for (const SweepAxis& a : o.axes) axes.push_back({{"key", a.key}, {"values", a.values}});
  j["axes"] = std::move(axes);
  j["passed"] = verdicts.exit_code() == kExitOk;
  j["metric_units"] = metric_units;
  j["points"] = std::move(rows);
  WriteFileAtomically(base + "/sweep.csv", csv);
  WriteFileAtomically(base + "/sweep.md", md);
  WriteFileAtomically(base + "/sweep.json", j.dump(2) + "\n");
  stage.Commit();
  if (!o.quiet) {
    fmt::print("wrote {}/sweep.csv, sweep.md and sweep.json ({} runs)\n",
               stage.target().string(), jobs.size());
  }
  return verdicts;
}

}  // namespace lb
