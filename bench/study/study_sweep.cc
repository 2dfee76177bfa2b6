// layout = "sweep" of `loopbench study` (bench/study/study.h): one scenario key swept over
// values, several cases (override sets) of the same base scenario, summary.json metrics
// tabulated and plotted against the parameter, one curve per case.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <set>

#include "bench/core/error.h"
#include "bench/record/recorder.h"
#include "bench/run/evaluate.h"
#include "bench/run/exit_codes.h"
#include "bench/run/runner.h"
#include "bench/run/staged_output.h"
#include "bench/run/sweep.h"
#include "bench/study/study_steps.h"
#include "renders/plots.h"

namespace lb {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One case x value run.
struct SweepRun {
  size_t case_index = 0, value_index = 0;
  Scenario scenario;
  std::string folder;  ///< Relative to the study's output folder.
  std::string error;   ///< Why it could not run; "" = it ran.
  bool internal = false;
  bool diverged = false;
  double diverged_at = 0;
  std::string diverged_channel;
  std::vector<double> metric_values;      ///< NaN where summary.json lacks the metric.
  std::vector<std::string> metric_units;  ///< summary.json's units ("" where missing).
  std::vector<std::string> missing;
  std::vector<std::string> summary_keys;
};

/// The parameter's name and unit as headers show them.
std::string ParameterLabel(const Study& study) {
  return study.sweep.label.empty() ? LastPart(NormalizeKeyPath(study.sweep.key))
                                   : study.sweep.label;
}
std::string WithUnit(const std::string& name, const std::string& unit) {
  return unit.empty() ? name : fmt::format("{} ({})", name, unit);
}

/// The display unit of metric i: given, else the first unit summary.json gave it.
std::string SweepDisplayUnit(const Study& study, size_t i, const std::vector<StudyRow>& rows) {
  const std::string given = study.MetricUnitGiven(i);
  if (!given.empty()) return given;
  for (const StudyRow& r : rows) {
    if (i < r.metric_units.size() && !r.metric_units[i].empty()) return r.metric_units[i];
  }
  return "";
}

/// The column header of case `c`, metric `i`.
std::string ColumnTitle(const Study& study, const std::string& case_label, size_t i,
                        const std::string& unit) {
  const std::string metric = WithUnit(study.MetricLabel(i), unit);
  return study.sweep_cases.empty() ? metric : case_label + ": " + metric;
}

/// Runs one case x value: the run folder and the metrics of summary.json.
std::string RunOneSweep(const Study& study, const std::string& dir, SweepRun* job) {
  const RunResult result = RunScenario(job->scenario, "");
  Summary sum = Evaluate(job->scenario, result);
  sum.run = &result;
  WriteRunFolder(job->scenario, sum, dir + "/" + job->folder);
  job->diverged = result.diverged;
  job->diverged_at = result.diverged_at;
  job->diverged_channel = result.diverged_channel;
  return ReadStudyMetrics(study, sum, result, study.metrics.size(), job);
}

/// The plot of metric `i`: one line with markers per case, the reference lines dashed
/// (vertical, over the plotted range), the zero line if asked.
XyPlot SweepPlot(const Study& study, const std::vector<StudyRow>& rows, size_t i,
                 const std::string& unit) {
  const std::vector<std::string> cases = SweepCaseLabels(study);
  const size_t nv = study.sweep.values.size(), nk = cases.size();
  const double scale = study.MetricScale(i);
  XyPlot plot;
  plot.title = fmt::format("{}: {} vs {}", study.name, study.MetricLabel(i), ParameterLabel(study));
  plot.x_label = WithUnit(ParameterLabel(study), study.sweep.unit);
  plot.y_label = WithUnit(study.MetricLabel(i), unit);
  plot.log_x = study.sweep.log_x;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t k = 0; k < nk; ++k) {
    XySeries line, dots;
    line.label = study.sweep_cases.empty() ? study.MetricLabel(i) : cases[k];
    line.colour = dots.colour = static_cast<int>(k);
    dots.markers = true;
    for (size_t v = 0; v < nv; ++v) {
      const double y = rows[v * nk + k].metric_values[i] * scale;
      line.x.push_back(study.sweep.values[v]);
      line.y.push_back(y);
      if (std::isfinite(y)) {
        lo = std::min(lo, y);
        hi = std::max(hi, y);
      }
    }
    dots.x = line.x;
    dots.y = line.y;
    plot.series.push_back(std::move(line));
    plot.series.push_back(std::move(dots));
  }
  if (!(lo <= hi)) return plot;  // nothing finite: WriteXyPlot reports it
  if (study.zero_line) {
    lo = std::min(lo, 0.0);
    hi = std::max(hi, 0.0);
  }
  // A fixed y range (the data, padded 5 %) so that the vertical lines span the axes.
  const double pad = hi > lo ? 0.05 * (hi - lo) : std::max(0.05 * std::abs(hi), 1e-12);
  plot.y_min = lo - pad;
  plot.y_max = hi + pad;
  double x_lo = *std::min_element(study.sweep.values.begin(), study.sweep.values.end());
  double x_hi = *std::max_element(study.sweep.values.begin(), study.sweep.values.end());
  for (size_t l = 0; l < study.lines.size(); ++l) {
    const StudyLine& ref = study.lines[l];
    XySeries s;
    s.label = ref.label;
    s.dashed = true;
    const auto it = std::find(cases.begin(), cases.end(), ref.case_label);
    s.colour = ref.case_label.empty() || it == cases.end() ? static_cast<int>(nk + l)
                                                           : static_cast<int>(it - cases.begin());
    s.x = {ref.value, ref.value};
    s.y = {plot.y_min, plot.y_max};
    x_lo = std::min(x_lo, ref.value);
    x_hi = std::max(x_hi, ref.value);
    plot.series.push_back(std::move(s));
  }
  if (study.zero_line) {
    XySeries s;
    s.dashed = true;
    s.colour = static_cast<int>(nk + study.lines.size());
    s.x = {x_lo, x_hi};
    s.y = {0, 0};
    plot.series.push_back(std::move(s));
  }
  return plot;
}

/// study.json of a sweep.
ordered_json SweepJson(const Study& study, const StudyOptions& opt, const StudyResult& out,
                       const std::vector<SweepRun>& runs, const std::vector<std::string>& plots,
                       const std::string& plot_error) {
  ordered_json j = JsonVersionFields();
  j["study"] = study.name;
  j["description"] = study.description;
  j["layout"] = study.layout;
  j["file"] = study.source_file;
  j["scenario"] = study.scenario;
  j["overrides"] = opt.overrides;
  j["sweep"] = {{"key", NormalizeKeyPath(study.sweep.key)},
                {"label", ParameterLabel(study)},
                {"unit", study.sweep.unit},
                {"log_x", study.sweep.log_x},
                {"values", study.sweep.values}};
  std::vector<std::string> units;
  for (size_t i = 0; i < study.metrics.size(); ++i) units.push_back(FirstMetricUnit(runs, i));
  j["metrics"] = StudyMetricListJson(study, units);
  ordered_json cases = ordered_json::array();
  for (const StudySweepCase& c : study.sweep_cases) {
    cases.push_back({{"label", c.label},
                     {"set", c.set},
                     {"scenario", c.scenario.empty() ? study.scenario : c.scenario}});
  }
  j["cases"] = std::move(cases);
  ordered_json lines = ordered_json::array();
  for (const StudyLine& l : study.lines) {
    lines.push_back({{"label", l.label}, {"case", l.case_label}, {"value", l.value}});
  }
  j["lines"] = std::move(lines);
  j["zero_line"] = study.zero_line;
  ordered_json list = ordered_json::array();
  for (size_t r = 0; r < out.rows.size(); ++r) {
    const StudyRow& row = out.rows[r];
    const SweepRun& run = runs[r];
    ordered_json x = {{"case", row.case_label},
                      {"value", row.values[0]},
                      {"folder", row.folder},
                      {"status", row.metrics.status},
                      {"error", run.error}};
    ordered_json m = ordered_json::object();
    for (size_t i = 0; i < study.metrics.size(); ++i) {
      m[study.metrics[i]] = JsonNumber(row.metric_values[i]);
    }
    x["metrics"] = std::move(m);
    x["missing"] = row.missing;
    if (run.diverged) {
      x["diverged_at"] = run.diverged_at;
      x["diverged_channel"] = run.diverged_channel;
    }
    list.push_back(std::move(x));
  }
  j["runs"] = std::move(list);
  j["plots"] = plots;
  j["plots_error"] = plot_error;
  j["exit_code"] = out.exit_code;
  j["passed"] = out.exit_code == 0;
  j["verdicts"] = out.verdicts;
  return j;
}

}  // namespace

std::vector<std::string> SweepCaseLabels(const Study& study) {
  std::vector<std::string> out;
  for (const StudySweepCase& c : study.sweep_cases) out.push_back(c.label);
  if (out.empty()) out.push_back("base");
  return out;
}

std::string SweepTableMd(const Study& study, const std::vector<StudyRow>& rows) {
  const std::vector<std::string> cases = SweepCaseLabels(study);
  const size_t nk = cases.size(), nm = study.metrics.size();
  std::vector<std::string> units(nm);
  for (size_t i = 0; i < nm; ++i) units[i] = SweepDisplayUnit(study, i, rows);
  std::string md = fmt::format("# {}\n\n", study.name);
  if (!study.description.empty()) md += study.description + "\n\n";
  md += "| " + WithUnit(ParameterLabel(study), study.sweep.unit) + " |";
  std::string rule = "| ---: |";
  for (size_t k = 0; k < nk; ++k) {
    for (size_t i = 0; i < nm; ++i) {
      md += fmt::format(" {} |", ColumnTitle(study, cases[k], i, units[i]));
      rule += " ---: |";
    }
  }
  md += "\n" + rule + "\n";
  std::vector<std::string> notes;
  for (size_t v = 0; v < study.sweep.values.size(); ++v) {
    md += "| " + StudyNumber(study.sweep.values[v]) + " |";
    for (size_t k = 0; k < nk; ++k) {
      const StudyRow& r = rows[v * nk + k];
      for (size_t i = 0; i < nm; ++i) {
        const double x = r.metric_values[i] * study.MetricScale(i);
        md += std::isfinite(x) ? fmt::format(" {:.4g} |", x) : std::string(" n/a |");
      }
      const std::string at = fmt::format("{} = {}, {}", ParameterLabel(study),
                                         StudyNumber(study.sweep.values[v]), cases[k]);
      if (r.metrics.status == "error") {
        notes.push_back(fmt::format("{}: not run: {}", at, r.metrics.classification));
      } else if (r.metrics.status == "diverged") {
        notes.push_back(fmt::format("{}: diverged; its metrics are of the finite part", at));
      }
      if (!r.missing.empty() && r.metrics.status != "error") {
        notes.push_back(fmt::format("{}: not in summary.json: {}", at, fmt::join(r.missing, ", ")));
      }
    }
    md += "\n";
  }
  md += fmt::format("\nParameter: `{}` (`[sweep] key`, applied like `--set`). ",
                    NormalizeKeyPath(study.sweep.key));
  md += fmt::format("Base scenario: `{}` with its own `[controller]`.\n",
                    fs::path(study.scenario).filename().string());
  if (!study.sweep_cases.empty()) {
    md += "\nCases:\n\n";
    for (const StudySweepCase& c : study.sweep_cases) {
      md += fmt::format("- {}: {}{}\n", c.label,
                        c.set.empty() ? std::string("the base scenario")
                                      : fmt::format("`{}`", fmt::join(c.set, "`, `")),
                        c.scenario.empty()
                            ? std::string()
                            : fmt::format(" (on `{}`)", fs::path(c.scenario).filename().string()));
    }
  }
  if (!study.lines.empty()) {
    md += "\nReference lines:\n\n";
    for (const StudyLine& l : study.lines) {
      md += fmt::format("- {}: {} = {}{}\n", l.label, ParameterLabel(study), StudyNumber(l.value),
                        l.case_label.empty() ? std::string() : " (" + l.case_label + ")");
    }
  }
  if (!notes.empty()) {
    md += "\nNotes:\n\n";
    for (const std::string& n : notes) md += "- " + n + "\n";
  }
  return md;
}

std::string SweepTableCsv(const Study& study, const std::vector<StudyRow>& rows) {
  const std::vector<std::string> cases = SweepCaseLabels(study);
  const size_t nk = cases.size(), nm = study.metrics.size();
  std::string csv = CsvCell(NormalizeKeyPath(study.sweep.key));
  for (size_t k = 0; k < nk; ++k) {
    for (size_t i = 0; i < nm; ++i) {
      csv += fmt::format(",{}", CsvCell(study.sweep_cases.empty()
                                            ? study.metrics[i]
                                            : fmt::format("{}:{}", cases[k], study.metrics[i])));
    }
  }
  csv += "\n";
  for (size_t v = 0; v < study.sweep.values.size(); ++v) {
    csv += StudyNumber(study.sweep.values[v]);
    for (size_t k = 0; k < nk; ++k) {
      for (size_t i = 0; i < nm; ++i) {
        const double x = rows[v * nk + k].metric_values[i];
        csv += std::isfinite(x) ? fmt::format(",{}", x) : std::string(",");
      }
    }
    csv += "\n";
  }
  return csv;
}

StudyResult RunSweepStudy(const Study& study, const StudyOptions& opt) {
  std::mutex print_mutex;
  const auto say = [&](const std::string& line) {
    if (opt.quiet) return;
    std::lock_guard<std::mutex> lock(print_mutex);
    fmt::print("{}\n", line);
    std::fflush(stdout);
  };
  const std::vector<std::string> cases = SweepCaseLabels(study);
  const size_t nk = cases.size(), nv = study.sweep.values.size();
  const std::string key = NormalizeKeyPath(study.sweep.key);

  // Every case x value loads before anything runs: case `set`, then --set, then the value.
  std::vector<SweepRun> jobs;
  for (size_t v = 0; v < nv; ++v) {
    for (size_t k = 0; k < nk; ++k) {
      SweepRun run;
      run.case_index = k;
      run.value_index = v;
      std::vector<std::string> ov;
      std::string file = study.scenario;
      if (!study.sweep_cases.empty()) {
        ov = study.sweep_cases[k].set;
        if (!study.sweep_cases[k].scenario.empty()) file = study.sweep_cases[k].scenario;
      }
      ov.insert(ov.end(), opt.overrides.begin(), opt.overrides.end());
      const std::string value = key + "=" + StudyNumber(study.sweep.values[v]);
      ov.push_back(value);
      try {
        run.scenario = LoadScenario(file, ov);
      } catch (const ConfigError& e) {
        throw ConfigError(fmt::format(
            "{}: case '{}', {}{}: {}",
            study.Where(study.sweep_cases.empty() ? "sweep" : fmt::format("cases[{}]", k)),
            cases[k], value,
            ov.size() > 1 ? fmt::format(" (after {})", fmt::join(ov.begin(), ov.end() - 1, ", "))
                          : std::string(),
            e.what()));
      }
      run.folder = fmt::format("runs/{}/{}", PathComponent(cases[k]),
                               PathComponent(StudyNumber(study.sweep.values[v])));
      jobs.push_back(std::move(run));
    }
  }
  StagedOutput stage(opt.out_dir + "/" + study.name);
  const std::string dir = stage.dir().string();
  say(fmt::format("study {}: {} ({} values of {} x {} cases, base {})", study.name,
                  study.source_file, nv, key, nk, study.scenario));
  std::atomic<size_t> done{0};
  ParallelFor(jobs.size(), opt.jobs, [&](size_t i) {
    SweepRun& job = jobs[i];
    std::string what;
    try {
      what = RunOneSweep(study, dir, &job);
    } catch (const ConfigError& e) {
      job.error = e.what();
      what = "error: " + job.error;
    } catch (const std::exception& e) {
      job.error = e.what();
      job.internal = true;
      what = "internal error: " + job.error;
    }
    say(fmt::format("[{}/{}] {} {} = {}: {}", ++done, jobs.size(), cases[job.case_index], key,
                    StudyNumber(study.sweep.values[job.value_index]), what));
  });

  StudyResult out;
  out.dir = stage.target().string();
  for (const SweepRun& job : jobs) {
    StudyRow row;
    row.condition = job.value_index;
    row.condition_id = job.folder.substr(5);  // without "runs/"
    row.labels = {StudyNumber(study.sweep.values[job.value_index])};
    row.values = {study.sweep.values[job.value_index]};
    row.case_label = cases[job.case_index];
    row.ran = job.error.empty();
    row.folder = job.folder;
    row.metric_values = job.metric_values;
    row.metric_units = job.metric_units;
    row.missing = job.missing;
    row.metrics.status = !job.error.empty() ? "error" : job.diverged ? "diverged" : "ok";
    row.metrics.classification = job.error.empty() ? row.metrics.status : job.error;
    if (!job.error.empty()) {
      row.metric_values.assign(study.metrics.size(), kNaN);
      row.metric_units.assign(study.metrics.size(), "");
    }
    out.rows.push_back(std::move(row));
  }
  Verdicts verdicts;
  for (const SweepRun& r : jobs) {
    const std::string where = study.name + "/" + r.folder;
    if (r.internal) {
      verdicts.Internal(where, r.error);
    } else {
      verdicts.Judge(r.error.empty(), where, "could not run: " + r.error);
    }
  }
  // A metric no run's summary.json has is a name the model does not produce.
  for (size_t i = 0; i < study.metrics.size(); ++i) {
    bool found = false, any_ran = false;
    std::set<std::string> keys;
    for (const SweepRun& r : jobs) {
      if (!r.error.empty()) continue;
      any_ran = true;
      keys.insert(r.summary_keys.begin(), r.summary_keys.end());
      found |= std::find(r.missing.begin(), r.missing.end(), study.metrics[i]) == r.missing.end();
    }
    if (!any_ran) continue;
    verdicts.Judge(found, fmt::format("{}/metrics[{}]", study.name, i),
                   fmt::format("metrics[{}] = '{}' is in no run's summary.json ({}); the runs' "
                               "metrics: {}",
                               i, study.metrics[i], study.Where("metrics"), fmt::join(keys, ", ")));
  }

  out.table_md = SweepTableMd(study, out.rows);
  WriteFileAtomically(dir + "/table.md", out.table_md);
  WriteFileAtomically(dir + "/table.csv", SweepTableCsv(study, out.rows));
  std::vector<std::string> plots;
  std::string plot_error;
  for (size_t i = 0; i < study.metrics.size(); ++i) {
    const std::string id = PathComponent(study.metrics[i]);
    try {
      const XyPlot plot = SweepPlot(study, out.rows, i, SweepDisplayUnit(study, i, out.rows));
      WriteXyPlot(plot, dir + "/plots", id);
      plots.push_back("plots/" + id + ".png");
      plots.push_back("plots/" + id + ".svg");
    } catch (const std::exception& e) {
      plot_error = stage.Final(e.what());
      say(fmt::format("  plot {}: not written: {}", id, plot_error));
    }
  }
  verdicts.Judge(plot_error.empty(), study.name + "/plots", "plots failed: " + plot_error);
  out.exit_code = verdicts.exit_code();
  out.verdicts = verdicts.SummaryLine();
  WriteFileAtomically(dir + "/study.json",
                      SweepJson(study, opt, out, jobs, plots, plot_error).dump(2) + "\n");
  WriteFileAtomically(dir + "/study.toml",
                      "# The effective study (defaults written out, paths resolved).\n" +
                          TomlToString(TomlWriter::ToTable(study)));
  stage.Commit();
  if (!opt.quiet) {
    fmt::print("\n{}\n", out.table_md);
    size_t diverged = 0;
    for (const SweepRun& r : jobs) diverged += r.error.empty() && r.diverged;
    fmt::print("-> {}/\n", out.dir);
    fmt::print(
        "results: {} of {} runs diverged (their metrics are of the finite part; a result "
        "of the sweep, not a failed verdict)\n",
        diverged, jobs.size());
    fmt::print("{}\n", out.verdicts);
  }
  return out;
}

}  // namespace lb
