#include "bench/run/sweep.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "bench/record/recorder.h"
#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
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

int RunSweep(const SweepOptions& o) {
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
    Scenario s = LoadScenario(o.scenario_path, ov);
    const std::vector<std::string> engines =
        o.engines.empty() ? std::vector<std::string>{s.physics.engine} : o.engines;
    for (const std::string& e : engines) jobs.push_back({p, e, s});
    scenarios.push_back(std::move(s));
  }
  const std::string base = o.out_dir + "/" + scenarios.front().name;
  auto label = [&](size_t p) {
    std::string l;
    for (size_t a = 0; a < o.axes.size(); ++a) {
      const std::string key = o.axes[a].key.substr(o.axes[a].key.rfind('.') + 1);
      l += (l.empty() ? "" : "_") + key + "=" + points[p][a];
    }
    return PathComponent(l.empty() ? "base" : l);
  };

  std::vector<Summary> summaries(jobs.size());
  std::vector<RunResult> results(jobs.size());
  std::vector<std::string> errors(jobs.size());
  std::atomic<size_t> done{0};
  std::mutex print;
  ParallelFor(jobs.size(), o.jobs, [&](size_t i) {
    const Job& job = jobs[i];
    try {
      results[i] = RunScenario(job.scenario, job.engine);
      summaries[i] = Evaluate(job.scenario, results[i]);
      summaries[i].run = &results[i];
      WriteRunFolder(job.scenario, summaries[i], base + "/" + label(job.point) + "/" + job.engine);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
    const size_t d = ++done;
    if (!o.quiet) {
      std::lock_guard<std::mutex> lock(print);
      fmt::print("[{}/{}] {} {}\n", d, jobs.size(), label(job.point),
                 errors[i].empty() ? OneLineResult(summaries[i]) : "error: " + errors[i]);
    }
  });
  for (const std::string& e : errors) {
    if (!e.empty()) throw ConfigError(e);
  }

  // sweep.csv: varied keys, status, every metric (union, sorted), then the engine.
  std::set<std::string> metric_names;
  for (const Summary& s : summaries) {
    for (const auto& [k, v] : s.metrics) metric_names.insert(k);
  }
  std::string csv, md;
  for (const SweepAxis& a : o.axes) csv += CsvCell(a.key) + ",";
  csv += "status";
  for (const std::string& m : metric_names) csv += "," + CsvCell(m);
  csv += ",engine\n";
  md = fmt::format("# Sweep: {}\n\n", scenarios.front().name);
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
  for (size_t i = 0; i < jobs.size(); ++i) {
    const Summary& s = summaries[i];
    md += "| ";
    for (size_t a = 0; a < o.axes.size(); ++a) {
      csv += CsvCell(points[jobs[i].point][a]) + ",";
      md += points[jobs[i].point][a] + " | ";
    }
    csv += s.status;
    md += jobs[i].engine + " | " + s.status + " |";
    for (const std::string& m : metric_names) {
      const auto it = s.metrics.find(m);
      csv += ",";
      if (it != s.metrics.end() && std::isfinite(it->second)) {
        csv += fmt::format("{:.17g}", it->second);
      }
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
  }
  std::filesystem::create_directories(base);
  WriteFileAtomically(base + "/sweep.csv", csv);
  WriteFileAtomically(base + "/sweep.md", md);
  if (!o.quiet) fmt::print("wrote {}/sweep.csv and sweep.md ({} runs)\n", base, jobs.size());
  return ExitCodeOf(summaries);
}

}  // namespace lb
