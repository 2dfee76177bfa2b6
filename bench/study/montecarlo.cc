// Monte Carlo robustness studies (bench/study/montecarlo.h): keys and draws, the plan, one item,
// and the outputs derived from the rows' text.

#include "bench/study/montecarlo.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <mutex>
#include <set>
#include <stdexcept>

#include "bench/core/error.h"
#include "bench/core/version.h"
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

/// The metric columns of samples.csv and the metric rows of stats.csv, in order.
const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = {"overshoot", "settling_time", "e_ss",
                                                 "iae",       "gain_margin",   "phase_margin"};
  return names;
}

/// A number as samples.csv and stats.csv write it: the shortest text that reads back exactly;
/// "" when undefined.
std::string Cell(double v) { return std::isfinite(v) ? StudyNumber(v) : std::string(); }

/// A cell read back: NaN when empty or not a number.
double ParseCell(const std::string& s) {
  if (s.empty()) return kNaN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' ? v : kNaN;
}

std::string CsvLine(const std::vector<std::string>& cells) {
  std::string line;
  for (size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + CsvCell(cells[i]);
  return line + "\n";
}

/// The node at `path` (dot-separated, as NormalizeKeyPath gives) of `root`, or null.
const toml::node* NodeAt(const toml::table& root, const std::string& path) {
  const toml::table* t = &root;
  const toml::node* node = nullptr;
  size_t from = 0;
  while (true) {
    const size_t dot = path.find('.', from);
    const std::string part =
        path.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (!t) return nullptr;
    node = t->get(part);
    if (!node) return nullptr;
    if (dot == std::string::npos) return node;
    t = node->as_table();
    from = dot + 1;
  }
}

/// A TOML number (integer or float) as a double, or NaN.
double NumberOf(const toml::node& node) {
  if (const auto* f = node.as_floating_point()) return f->get();
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  return kNaN;
}

/// The step reference of `s`, or ConfigError naming `what`.
const SourceSpec& StepOf(const Study& study, const Scenario& s, const std::string& what) {
  const auto it = s.references.find(study.reference);
  if (it == s.references.end() || it->second.type != "step" ||
      it->second.final == it->second.initial) {
    std::string names;
    for (const auto& [k, v] : s.references) names += (names.empty() ? "" : ", ") + k;
    throw ConfigError(fmt::format(
        "{}: reference = '{}': {} needs it as a non-zero step (type = \"step\", final != "
        "initial); its references: {}",
        study.Where("reference"), study.reference, what, names.empty() ? "(none)" : names));
  }
  return it->second;
}

}  // namespace

std::string MonteCarloKey::Column() const {
  return index < 0 ? path : fmt::format("{}[{}]", path, index);
}

MonteCarloKey ParseMonteCarloKey(const std::string& key) {
  MonteCarloKey out;
  std::string base = key;
  while (!base.empty() && base.back() == ' ') base.pop_back();
  if (!base.empty() && base.back() == ']') {
    const size_t open = base.rfind('[');
    const std::string digits =
        open == std::string::npos ? std::string() : base.substr(open + 1, base.size() - open - 2);
    if (digits.empty() || digits.size() > 9 ||
        digits.find_first_not_of("0123456789") != std::string::npos) {
      throw ConfigError(
          fmt::format("key '{}': an element index is [i] with a whole number "
                      "i >= 0 at the end of the key, e.g. model.params.den[0]",
                      key));
    }
    out.index = std::atoi(digits.c_str());
    base = base.substr(0, open);
  }
  out.path = NormalizeKeyPath(base);
  if (out.path.empty()) throw ConfigError(fmt::format("key '{}': empty key path", key));
  if (out.path == "controller" || out.path.rfind("controller.", 0) == 0) {
    throw ConfigError(fmt::format(
        "key '{}': the [controller] block is tuned (or given) per condition, so a controller "
        "key cannot be drawn; draw the plant (model, references, physics, ...)",
        key));
  }
  return out;
}

double MonteCarloNominal(const MonteCarloParameter& p, double scenario_value) {
  if (p.distribution == "uniform") return 0.5 * (p.lo + p.hi);
  if (p.distribution == "normal" && std::isfinite(p.mean)) return p.mean;
  return scenario_value;
}

double DrawMonteCarloValue(const MonteCarloParameter& p, double scenario_value,
                           NoiseStream* stream) {
  if (p.distribution == "uniform") return p.lo + (p.hi - p.lo) * stream->Uniform();
  if (p.distribution == "percent") {
    return scenario_value * (1.0 + p.percent / 100.0 * (2.0 * stream->Uniform() - 1.0));
  }
  if (p.distribution == "normal") {
    const double mean = std::isfinite(p.mean) ? p.mean : scenario_value;
    return mean + p.std_dev * stream->Normal();
  }
  const size_t n = p.values.size();
  const size_t i = static_cast<size_t>(std::floor(stream->Uniform() * static_cast<double>(n)));
  return p.values[std::min(i, n - 1)];
}

std::string MonteCarloStreamName(const std::string& condition, size_t sample) {
  return fmt::format("montecarlo/{}/{}", condition, sample);
}

std::vector<double> DrawMonteCarloSample(const std::vector<MonteCarloParameter>& parameters,
                                         const std::vector<double>& scenario_values, uint64_t seed,
                                         const std::string& condition, size_t sample) {
  NoiseStream stream(DeriveSeed(seed, MonteCarloStreamName(condition, sample)));
  std::vector<double> out;
  out.reserve(parameters.size());
  for (size_t j = 0; j < parameters.size(); ++j) {
    out.push_back(DrawMonteCarloValue(parameters[j], scenario_values[j], &stream));
  }
  return out;
}

std::vector<std::string> MonteCarloSampleHeader(const MonteCarloPlan& plan) {
  std::vector<std::string> h = {"condition", "sample"};
  h.insert(h.end(), plan.columns.begin(), plan.columns.end());
  h.push_back("controller");
  h.push_back("status");
  h.insert(h.end(), MetricNames().begin(), MetricNames().end());
  h.push_back("error");
  return h;
}

std::vector<std::string> MonteCarloSampleOverrides(const MonteCarloCondition& c,
                                                   const std::vector<double>& values) {
  std::vector<std::string> out;
  std::vector<std::pair<std::string, std::vector<double>>> arrays = c.arrays;
  for (size_t j = 0; j < c.keys.size(); ++j) {
    const MonteCarloKey& k = c.keys[j];
    if (k.index < 0) {
      out.push_back(k.path + "=" + StudyNumber(values[j]));
      continue;
    }
    for (auto& [path, array] : arrays) {
      if (path == k.path) array[k.index] = values[j];
    }
  }
  for (const auto& [path, array] : arrays) {
    std::string text;
    for (double v : array) text += (text.empty() ? "" : ", ") + StudyNumber(v);
    out.push_back(path + "=[" + text + "]");
  }
  return out;
}

std::vector<MonteCarloItem> MonteCarloItems(const MonteCarloPlan& plan) {
  std::vector<MonteCarloItem> items;
  for (size_t c = 0; c < plan.conditions.size(); ++c) {
    const MonteCarloCondition& cond = plan.conditions[c];
    for (size_t i = 0; i < plan.samples; ++i) {
      MonteCarloItem item;
      item.condition = c;
      item.sample = i;
      item.seed = DeriveSeed(plan.seed, MonteCarloStreamName(cond.label, i));
      item.values =
          DrawMonteCarloSample(cond.parameters, cond.scenario_values, plan.seed, cond.label, i);
      for (size_t k = 0; k < plan.controllers.size(); ++k) {
        item.controller = k;
        items.push_back(item);
      }
    }
  }
  return items;
}

std::vector<std::string> RunMonteCarloItem(const MonteCarloPlan& plan, size_t index) {
  const MonteCarloItem& item = plan.items.at(index);
  const MonteCarloCondition& cond = plan.conditions.at(item.condition);
  const MonteCarloTuned& tuned = plan.tuned.at(item.condition).at(item.controller);
  std::vector<std::string> cells = {cond.label, std::to_string(item.sample)};
  for (const std::string& column : plan.columns) {
    std::string cell;
    for (size_t j = 0; j < cond.keys.size(); ++j) {
      if (cond.keys[j].Column() == column) cell = Cell(item.values[j]);
    }
    cells.push_back(cell);
  }
  cells.push_back(plan.controllers.at(item.controller));
  std::string status = "not run", error;
  StudyMetrics m;
  LoopMargins margins;
  if (!tuned.ok) {
    error = "the controller could not be obtained on this condition: " + tuned.error;
  } else {
    try {
      std::vector<std::string> ov = cond.case_set;
      const std::vector<std::string>& cs = plan.controller_sets.at(item.controller);
      ov.insert(ov.end(), cs.begin(), cs.end());
      ov.insert(ov.end(), plan.overrides.begin(), plan.overrides.end());
      const std::vector<std::string> drawn = MonteCarloSampleOverrides(cond, item.values);
      ov.insert(ov.end(), drawn.begin(), drawn.end());
      Scenario s = LoadScenario(cond.scenario, ov);
      if (!tuned.keep_scenario) s = WithController(s, tuned.controller);
      const auto ref = s.references.find(plan.metric_options.reference);
      if (ref == s.references.end()) {
        throw ConfigError(
            fmt::format("the sample has no reference '{}'", plan.metric_options.reference));
      }
      margins = ScenarioLoopMargins(s);
      const RunResult run = RunScenario(s, "");
      StudyMetricOptions mo = plan.metric_options;
      mo.step_time = ref->second.start;
      mo.step = ref->second.final - ref->second.initial;
      m = ComputeStudyMetrics(run.recording, run.diverged, mo);
      status = run.diverged ? "diverged" : m.classification;
    } catch (const ConfigError& e) {
      status = "error";
      error = e.what();
      m = StudyMetrics{};
    } catch (const std::exception& e) {
      status = "error";
      error = std::string("internal error: ") + e.what();
      m = StudyMetrics{};
    }
  }
  cells.push_back(status);
  for (double v :
       {m.overshoot, m.settling_time, m.e_ss, m.iae, margins.gain_margin, margins.phase_margin}) {
    cells.push_back(Cell(v));
  }
  cells.push_back(error);
  return cells;
}

namespace {

/// The rows' cells by column name.
struct RowReader {
  std::vector<std::string> header;
  size_t Col(const std::string& name) const {
    return std::find(header.begin(), header.end(), name) - header.begin();
  }
};

/// Statistics of one condition x controller x metric.
struct MetricStats {
  double min = kNaN, max = kNaN, mean = kNaN, variance = kNaN;
  size_t n = 0;
};

MetricStats StatsOf(const std::vector<double>& v) {
  MetricStats s;
  s.n = v.size();
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.variance = v.size() > 1 ? ss / static_cast<double>(v.size() - 1) : 0.0;
  return s;
}

/// Per condition x controller: the row indices.
std::vector<std::vector<std::vector<size_t>>> RowsByPair(
    const MonteCarloPlan& plan, const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::vector<std::vector<size_t>>> out(
      plan.conditions.size(), std::vector<std::vector<size_t>>(plan.controllers.size()));
  for (size_t i = 0; i < rows.size() && i < plan.items.size(); ++i) {
    out[plan.items[i].condition][plan.items[i].controller].push_back(i);
  }
  return out;
}

bool Stable(const std::string& status) { return status == "ok" || status == "not settled"; }
bool Unstable(const std::string& status) { return status == "unstable" || status == "diverged"; }

/// "2.08~4.08 (3.10)" with 3 significant digits, or "–" when n = 0.
std::string RangeCell(const MetricStats& s) {
  if (s.n == 0) return "–";
  return fmt::format("{:.3g}~{:.3g} ({:.3g})", s.min, s.max, s.mean);
}

}  // namespace

std::string MonteCarloStatsCsv(const MonteCarloPlan& plan,
                               const std::vector<std::vector<std::string>>& rows) {
  RowReader r{MonteCarloSampleHeader(plan)};
  const size_t status_col = r.Col("status");
  const auto by_pair = RowsByPair(plan, rows);
  std::string csv =
      "condition,controller,metric,min,max,mean,variance,n,samples,unstable,"
      "not_settled\n";
  for (size_t c = 0; c < plan.conditions.size(); ++c) {
    for (size_t k = 0; k < plan.controllers.size(); ++k) {
      size_t unstable = 0, not_settled = 0;
      for (size_t i : by_pair[c][k]) {
        unstable += Unstable(rows[i][status_col]);
        not_settled += rows[i][status_col] == "not settled";
      }
      for (const std::string& metric : MetricNames()) {
        const size_t col = r.Col(metric);
        std::vector<double> v;
        for (size_t i : by_pair[c][k]) {
          if (!Stable(rows[i][status_col])) continue;
          const double x = ParseCell(rows[i][col]);
          if (std::isfinite(x)) v.push_back(x);
        }
        const MetricStats s = StatsOf(v);
        csv += CsvLine({plan.conditions[c].label, plan.controllers[k], metric, Cell(s.min),
                        Cell(s.max), Cell(s.mean), Cell(s.variance), std::to_string(s.n),
                        std::to_string(by_pair[c][k].size()), std::to_string(unstable),
                        std::to_string(not_settled)});
      }
    }
  }
  return csv;
}

MonteCarloOutputs WriteMonteCarloOutputs(const MonteCarloPlan& plan,
                                         const std::vector<std::vector<std::string>>& rows,
                                         const std::string& dir,
                                         const std::function<void(const std::string&)>& say) {
  MonteCarloOutputs out;
  const std::vector<std::string> header = MonteCarloSampleHeader(plan);
  RowReader r{header};
  const size_t status_col = r.Col("status"), error_col = r.Col("error");
  const size_t os_col = r.Col("overshoot"), ts_col = r.Col("settling_time");
  if (rows.size() != plan.items.size()) {
    throw std::runtime_error(fmt::format("montecarlo: {} rows for the {} items of the plan",
                                         rows.size(), plan.items.size()));
  }
  std::string samples = CsvLine(header);
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() != header.size()) {
      throw std::runtime_error(fmt::format("montecarlo row {} has {} cells, the header {}", i,
                                           rows[i].size(), header.size()));
    }
    samples += CsvLine(rows[i]);
    const std::string& status = rows[i][status_col];
    out.unstable += Unstable(status);
    out.not_settled += status == "not settled";
    out.ran += status != "error" && status != "not run";
    if (status == "error" || status == "not run") {
      const MonteCarloItem& item = plan.items[i];
      const std::string where =
          fmt::format("{}/{}/{}/{}", plan.study_name, plan.conditions[item.condition].id,
                      item.sample, PathComponent(plan.controllers[item.controller]));
      if (status == "error") ++out.errors;
      const std::string& e = rows[i][error_col];
      if (e.rfind("internal error: ", 0) == 0) {
        out.internal.push_back({where, e});
      } else if (status == "error") {
        out.failures.push_back({where, e});
      }
    }
  }
  WriteFileAtomically(dir + "/samples.csv", samples);
  const std::string stats = MonteCarloStatsCsv(plan, rows);
  WriteFileAtomically(dir + "/stats.csv", stats);

  // The scatter plots: a stable sample with both numbers is a point; the others are counted in
  // the legend.
  const auto by_pair = RowsByPair(plan, rows);
  std::vector<std::string> unplotted;
  for (size_t c = 0; c < plan.conditions.size(); ++c) {
    XyPlot plot;
    plot.title =
        fmt::format("{}: {} ({} samples)", plan.study_name, plan.conditions[c].label, plan.samples);
    plot.x_label = "overshoot (%)";
    plot.y_label = "settling time (s)";
    bool any = false;
    for (size_t k = 0; k < plan.controllers.size(); ++k) {
      XySeries s;
      s.markers = true;
      s.colour = static_cast<int>(k);
      size_t unstable = 0, not_settled = 0, other = 0;
      for (size_t i : by_pair[c][k]) {
        const std::string& status = rows[i][status_col];
        unstable += Unstable(status);
        not_settled += status == "not settled";
        const double x = ParseCell(rows[i][os_col]), y = ParseCell(rows[i][ts_col]);
        if (status == "ok" && std::isfinite(x) && std::isfinite(y)) {
          s.x.push_back(x);
          s.y.push_back(y);
        } else if (!Unstable(status) && status != "not settled") {
          ++other;
        }
      }
      any |= !s.x.empty();
      s.label = plan.controllers[k];
      std::vector<std::string> counts;
      if (unstable) counts.push_back(fmt::format("{} unstable", unstable));
      if (not_settled) counts.push_back(fmt::format("{} not settled", not_settled));
      if (other) counts.push_back(fmt::format("{} not run", other));
      if (!counts.empty()) s.label += fmt::format(" ({})", fmt::join(counts, ", "));
      if (s.x.empty()) {  // No point: a NaN point keeps the legend entry and its colour.
        s.x.push_back(kNaN);
        s.y.push_back(kNaN);
      }
      plot.series.push_back(std::move(s));
    }
    if (!any) {
      unplotted.push_back(plan.conditions[c].label);
      say(fmt::format("  plot {}: no stable sample settled, no plot", plan.conditions[c].id));
      continue;
    }
    try {
      WriteXyPlot(plot, dir + "/plots", plan.conditions[c].id);
    } catch (const std::exception& e) {
      out.plot_error = e.what();
      say(fmt::format("  plot {}: not written: {}", plan.conditions[c].id, out.plot_error));
    }
  }

  // The margin scatter (lti plants under pid): every sample with both margins, unstable ones
  // too (a gain margin below 1 is why they are unstable).
  const size_t gm_col = r.Col("gain_margin"), pm_col = r.Col("phase_margin");
  for (size_t c = 0; c < plan.conditions.size(); ++c) {
    XyPlot plot;
    plot.title = fmt::format("{}: {} stability margins ({} samples)", plan.study_name,
                             plan.conditions[c].label, plan.samples);
    plot.x_label = "gain margin (-)";
    plot.y_label = "phase margin (deg)";
    bool any = false;
    for (size_t k = 0; k < plan.controllers.size(); ++k) {
      XySeries s;
      s.markers = true;
      s.colour = static_cast<int>(k);
      s.label = plan.controllers[k];
      for (size_t i : by_pair[c][k]) {
        const double x = ParseCell(rows[i][gm_col]), y = ParseCell(rows[i][pm_col]);
        if (std::isfinite(x) && std::isfinite(y)) {
          s.x.push_back(x);
          s.y.push_back(y);
        }
      }
      any |= !s.x.empty();
      if (s.x.empty()) {
        s.x.push_back(kNaN);
        s.y.push_back(kNaN);
      }
      plot.series.push_back(std::move(s));
    }
    if (!any) continue;  // not an lti plant under pid
    try {
      WriteXyPlot(plot, dir + "/plots", plan.conditions[c].id + "__margins");
    } catch (const std::exception& e) {
      out.plot_error = e.what();
      say(fmt::format("  plot {}__margins: not written: {}", plan.conditions[c].id,
                      out.plot_error));
    }
  }

  // summary.md: the chapter's table layout, min~max (mean) per condition and controller.
  std::string md =
      fmt::format("# {}: Monte Carlo, {} samples per condition\n\n", plan.study_name, plan.samples);
  md += fmt::format(
      "Draws: seed = {}; every controller tuned once per condition on its nominal plant and run "
      "unchanged on the same {} sampled plants (common random numbers). Statistics over the "
      "samples that are ok or not settled; unstable and diverged samples are counted, not "
      "dropped. Files: samples.csv, stats.csv, plots/.\n\n",
      plan.seed, plan.samples);
  md += "## Conditions\n\n| condition | parameter | distribution | nominal |\n|---|---|---|---|\n";
  for (const MonteCarloCondition& c : plan.conditions) {
    for (size_t j = 0; j < c.parameters.size(); ++j) {
      const MonteCarloParameter& p = c.parameters[j];
      std::string dist;
      if (p.distribution == "uniform") {
        dist = fmt::format("uniform [{}, {}]", StudyNumber(p.lo), StudyNumber(p.hi));
      } else if (p.distribution == "percent") {
        dist = fmt::format("uniform ±{} %", StudyNumber(p.percent));
      } else if (p.distribution == "normal") {
        dist = fmt::format("normal (mean {}, std {}), not truncated",
                           StudyNumber(MonteCarloNominal(p, c.scenario_values[j])),
                           StudyNumber(p.std_dev));
      } else {
        std::vector<std::string> vs;
        for (double v : p.values) vs.push_back(StudyNumber(v));
        dist = fmt::format("one of {}", fmt::join(vs, ", "));
      }
      md += fmt::format("| {} | `{}` | {} | {} |\n", j == 0 ? c.label : "", c.keys[j].Column(),
                        dist, StudyNumber(c.nominal[j]));
    }
    if (c.parameters.empty()) md += fmt::format("| {} | (none) | | |\n", c.label);
  }
  const auto stat_rows = [&](size_t c, size_t k, const std::string& metric) {
    std::vector<double> v;
    for (size_t i : by_pair[c][k]) {
      if (!Stable(rows[i][status_col])) continue;
      const double x = ParseCell(rows[i][r.Col(metric)]);
      if (std::isfinite(x)) v.push_back(x);
    }
    return StatsOf(v);
  };
  md +=
      "\n## Overshoot (%) and settling time (s): min~max (mean)\n\n"
      "| condition | controller | overshoot (%) | settling time (s) | unstable | not settled "
      "| not run or error |\n|---|---|---|---|---|---|---|\n";
  for (size_t c = 0; c < plan.conditions.size(); ++c) {
    for (size_t k = 0; k < plan.controllers.size(); ++k) {
      size_t unstable = 0, not_settled = 0, other = 0;
      for (size_t i : by_pair[c][k]) {
        unstable += Unstable(rows[i][status_col]);
        not_settled += rows[i][status_col] == "not settled";
        other += rows[i][status_col] == "not run" || rows[i][status_col] == "error";
      }
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n",
                        k == 0 ? plan.conditions[c].label : "", plan.controllers[k],
                        RangeCell(stat_rows(c, k, "overshoot")),
                        RangeCell(stat_rows(c, k, "settling_time")), unstable, not_settled, other);
    }
  }
  if (!unplotted.empty()) {
    md += fmt::format("\nNo plot for {}: no stable sample settled.\n", fmt::join(unplotted, ", "));
  }
  if (!out.failures.empty() || !out.internal.empty()) {
    md += fmt::format("\n{} samples could not run (status error in samples.csv).\n",
                      out.failures.size() + out.internal.size());
  }
  out.summary_md = md;
  WriteFileAtomically(dir + "/summary.md", md);
  return out;
}

MonteCarloPlan BuildMonteCarloPlan(const Study& study, const StudyOptions& opt,
                                   const std::function<void(const std::string&)>& say,
                                   std::vector<std::vector<StudyTuned>>* tuned_out) {
  MonteCarloPlan plan;
  plan.study_name = study.name;
  plan.samples = static_cast<size_t>(study.montecarlo.samples);
  plan.overrides = opt.overrides;
  StudyMetricOptions& mo = plan.metric_options;
  mo.reference = study.reference;
  mo.output = study.output;
  mo.measurement = study.measurement;
  mo.settling_threshold = study.settling_threshold;
  mo.settling_band_min = study.settling_band_min;
  mo.final_from_reference = study.final_value == "reference";
  mo.oscillation_band = study.oscillation_band;
  mo.oscillation_window = study.oscillation_window;
  mo.display_scale = study.display_scale;
  for (const StudyController& c : study.controllers) {
    plan.controllers.push_back(c.label);
    plan.controller_sets.push_back(c.set);
  }

  // The conditions: every case (or the base), its scenario with its `set` and --set, the
  // value of every drawn key there.
  struct Source {
    const MonteCarloParameter* p;
    std::string where;  ///< Study key path of the entry.
  };
  std::vector<std::vector<Source>> sources;
  const auto add_condition = [&](const std::string& label, const std::string& scenario,
                                 const std::vector<std::string>& set, int case_index) {
    MonteCarloCondition c;
    c.label = label;
    c.id = PathComponent(label);  // the folder rule of every study
    c.scenario = scenario;
    c.case_set = set;
    std::vector<Source> src;
    for (size_t j = 0; j < study.montecarlo.parameters.size(); ++j) {
      src.push_back({&study.montecarlo.parameters[j], fmt::format("montecarlo.parameters[{}]", j)});
    }
    if (case_index >= 0) {
      const StudyCase& sc = study.cases[case_index];
      for (size_t j = 0; j < sc.montecarlo_parameters.size(); ++j) {
        src.push_back({&sc.montecarlo_parameters[j],
                       fmt::format("cases[{}].montecarlo_parameters[{}]", case_index, j)});
      }
    }
    plan.conditions.push_back(std::move(c));
    sources.push_back(std::move(src));
  };
  if (study.cases.empty()) {
    add_condition("base", study.scenario, {}, -1);
  } else {
    for (size_t i = 0; i < study.cases.size(); ++i) {
      add_condition(study.cases[i].label, study.cases[i].scenario, study.cases[i].set,
                    static_cast<int>(i));
    }
  }
  for (size_t ci = 0; ci < plan.conditions.size(); ++ci) {
    MonteCarloCondition& c = plan.conditions[ci];
    std::vector<std::string> ov = c.case_set;
    ov.insert(ov.end(), opt.overrides.begin(), opt.overrides.end());
    Scenario s;
    try {
      s = LoadScenario(c.scenario, ov);
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format(
          "{}: condition '{}': {}",
          study.Where(study.cases.empty() ? std::string("scenario") : fmt::format("cases[{}]", ci)),
          c.label, e.what()));
    }
    const toml::table effective = ScenarioToToml(s);
    std::set<std::string> seen;
    for (const Source& src : sources[ci]) {
      const MonteCarloParameter& p = *src.p;
      const std::string at = study.Where(src.where + ".key");
      MonteCarloKey key;
      try {
        key = ParseMonteCarloKey(p.key);
      } catch (const ConfigError& e) {
        throw ConfigError(fmt::format("{}: {}.key: {}", at, src.where, e.what()));
      }
      if (!seen.insert(key.Column()).second) {
        throw ConfigError(
            fmt::format("{}: {}.key = '{}': condition '{}' draws this key twice "
                        "([montecarlo.parameters] and the case's own)",
                        at, src.where, p.key, c.label));
      }
      const toml::node* node = NodeAt(effective, key.path);
      double value = kNaN;
      if (node && key.index < 0) {
        value = NumberOf(*node);
      } else if (node && node->as_array()) {
        const toml::array& arr = *node->as_array();
        std::vector<double> array;
        for (const toml::node& e : arr) array.push_back(NumberOf(e));
        const bool numeric =
            std::all_of(array.begin(), array.end(), [](double v) { return !std::isnan(v); });
        if (!numeric || key.index >= static_cast<int>(array.size())) {
          throw ConfigError(fmt::format(
              "{}: {}.key = '{}': condition '{}' ({}): '{}' is an array of {} {}; the index "
              "must name one of its numbers (0 to {})",
              at, src.where, p.key, c.label, c.scenario, key.path, array.size(),
              numeric ? "numbers" : "values, not all numbers",
              array.empty() ? 0 : array.size() - 1));
        }
        value = array[key.index];
        bool known = false;
        for (const auto& [path, a] : c.arrays) known |= path == key.path;
        if (!known) c.arrays.push_back({key.path, array});
      }
      if (!node || std::isnan(value)) {
        throw ConfigError(fmt::format(
            "{}: {}.key = '{}': condition '{}' ({}) has no {} '{}'{}; give a scenario key "
            "path of a number (as a study axis), e.g. model.params.delay",
            at, src.where, p.key, c.label, c.scenario,
            key.index >= 0 ? "numeric array" : "number at", key.path,
            node ? fmt::format(" (it is {})", TomlTypeName(*node)) : std::string()));
      }
      if (p.distribution == "percent" && value == 0) {
        throw ConfigError(fmt::format(
            "{}: {}.key = '{}': distribution \"percent\" of the nominal value 0 (condition "
            "'{}') is always 0; give a \"uniform\" interval",
            at, src.where, p.key, c.label));
      }
      c.parameters.push_back(p);
      c.keys.push_back(key);
      c.scenario_values.push_back(value);
      c.nominal.push_back(MonteCarloNominal(p, value));
      if (std::find(plan.columns.begin(), plan.columns.end(), key.Column()) == plan.columns.end()) {
        plan.columns.push_back(key.Column());
      }
    }
  }

  // The seed: [montecarlo] seed, else the nominal base's (NominalScenario with the first case's
  // `set` and --set).
  {
    std::vector<std::string> ov;
    if (study.scenario.empty() && !study.cases.empty()) ov = study.cases.front().set;
    ov.insert(ov.end(), opt.overrides.begin(), opt.overrides.end());
    plan.seed = study.montecarlo.seed >= 0 ? static_cast<uint64_t>(study.montecarlo.seed)
                                           : LoadScenario(NominalScenario(study), ov).seed;
  }

  // The nominal plant of every condition x controller: the case's `set`, the controller's
  // `set` (and, to tune on, its `tune_set`), --set, then every distribution's centre. Each
  // loads, has the study's step and records the study's channels; a sample at the centre
  // must load too, so a key a scenario rejects is found before anything runs.
  const size_t nc = study.controllers.size(), nk = plan.conditions.size();
  std::vector<std::vector<Scenario>> nominal(nk), tune_on(nk);
  std::vector<std::vector<std::vector<std::string>>> tune_overrides(nk);
  for (size_t ci = 0; ci < nk; ++ci) {
    const MonteCarloCondition& c = plan.conditions[ci];
    const std::vector<std::string> centre = MonteCarloSampleOverrides(c, c.nominal);
    for (size_t k = 0; k < nc; ++k) {
      const StudyController& sc = study.controllers[k];
      std::vector<std::string> run_ov = c.case_set;
      run_ov.insert(run_ov.end(), sc.set.begin(), sc.set.end());
      run_ov.insert(run_ov.end(), opt.overrides.begin(), opt.overrides.end());
      std::vector<std::string> tune_ov = c.case_set;
      tune_ov.insert(tune_ov.end(), sc.set.begin(), sc.set.end());
      tune_ov.insert(tune_ov.end(), sc.tune_set.begin(), sc.tune_set.end());
      tune_ov.insert(tune_ov.end(), opt.overrides.begin(), opt.overrides.end());
      run_ov.insert(run_ov.end(), centre.begin(), centre.end());
      tune_ov.insert(tune_ov.end(), centre.begin(), centre.end());
      const std::string what = fmt::format("condition '{}' (nominal{})", c.label,
                                           sc.set.empty() ? "" : ", controller '" + sc.label + "'");
      try {
        nominal[ci].push_back(LoadScenario(c.scenario, run_ov));
        tune_on[ci].push_back(LoadScenario(c.scenario, tune_ov));
      } catch (const ConfigError& e) {
        throw ConfigError(fmt::format("{}: {}: {}", study.Where("montecarlo"), what, e.what()));
      }
      tune_overrides[ci].push_back(tune_ov);
      StepOf(study, nominal[ci].back(), what);
      if (k == 0) CheckStudyChannels(study, nominal[ci].back(), what);
    }
  }
  // Plant-dependent tuner options (pid `loops`) are configuration, checked before tuning.
  for (size_t k = 0; k < nc; ++k) {
    const StudyController& c = study.controllers[k];
    const TunerEntry* tuner = FindTunerEntry(c.tune);
    if (!tuner || !tuner->check_on_scenario) continue;
    try {
      tuner->check_on_scenario(c.options, tune_on[0][k]);
    } catch (const ConfigError& e) {
      const std::string key = fmt::format("controllers[{}].options", k);
      throw ConfigError(
          fmt::format("{}: {} (controller '{}'): {}", study.Where(key), key, c.label, e.what()));
    }
  }

  // Every controller once per condition, on its nominal plant.
  std::vector<std::vector<StudyTuned>> tuned(nk, std::vector<StudyTuned>(nc));
  std::vector<std::pair<size_t, size_t>> to_tune;
  for (size_t ci = 0; ci < nk; ++ci) {
    for (size_t k = 0; k < nc; ++k) {
      const StudyController& c = study.controllers[k];
      StudyTuned& t = tuned[ci][k];
      if (c.tune == "scenario") {
        t.ok = true;
        t.summary = fmt::format("`{}` every {:g} s (the scenario's own)",
                                nominal[ci][k].controller.type, nominal[ci][k].controller.period);
        t.json = {{"tune", "scenario"}, {"set", c.set}};
      } else if (c.tune == "given") {
        t = GivenController(c, nominal[ci][k],
                            study.Where(fmt::format("controllers[{}].controller", k)));
        if (!c.set.empty()) t.json["set"] = c.set;
      } else {
        to_tune.push_back({ci, k});
      }
    }
  }
  ParallelFor(to_tune.size(), opt.jobs, [&](size_t i) {
    const size_t ci = to_tune[i].first, k = to_tune[i].second;
    const StudyController& c = study.controllers[k];
    const std::string prefix =
        fmt::format("  tune {} on {} (nominal): ", c.label, plan.conditions[ci].label);
    const auto sayk = [&](const std::string& l) { say(prefix + l); };
    StudyTuned t = TuneStudyController(c, tune_on[ci][k], tune_overrides[ci][k], sayk);
    if (t.ok) {
      try {
        WithController(nominal[ci][k], t.tuned.controller);  // installs on the run's plant
      } catch (const ConfigError& e) {
        t.ok = false;
        t.error = e.what();
      }
    }
    if (!c.set.empty()) t.json["set"] = c.set;
    if (!c.tune_set.empty()) t.json["tune_set"] = c.tune_set;
    t.json["condition"] = plan.conditions[ci].label;
    sayk(t.ok ? t.summary : "FAILED: " + t.error);
    tuned[ci][k] = std::move(t);
  });
  plan.tuned.assign(nk, std::vector<MonteCarloTuned>(nc));
  for (size_t ci = 0; ci < nk; ++ci) {
    for (size_t k = 0; k < nc; ++k) {
      MonteCarloTuned& m = plan.tuned[ci][k];
      m.ok = tuned[ci][k].ok;
      m.error = tuned[ci][k].error;
      m.keep_scenario = study.controllers[k].tune == "scenario";
      if (m.ok && !m.keep_scenario) m.controller = tuned[ci][k].tuned.controller;
    }
  }
  plan.items = MonteCarloItems(plan);
  if (tuned_out) *tuned_out = std::move(tuned);
  return plan;
}

StudyResult RunMonteCarloStudy(const Study& study, const StudyOptions& opt) {
  std::mutex print_mutex;
  const auto say = [&](const std::string& line) {
    if (opt.quiet) return;
    std::lock_guard<std::mutex> lock(print_mutex);
    fmt::print("{}\n", line);
    std::fflush(stdout);
  };
  std::vector<std::vector<StudyTuned>> tuned;
  // The plan loads and checks everything (a configuration error leaves no output folder) and
  // obtains the controllers before the output folder is staged.
  const MonteCarloPlan plan = BuildMonteCarloPlan(study, opt, say, &tuned);
  StagedOutput stage(opt.out_dir + "/" + study.name);
  const std::string dir = stage.dir().string();
  say(
      fmt::format("study {}: {} (Monte Carlo: {} conditions x {} samples x {} controllers, "
                  "seed = {})",
                  study.name, study.source_file, plan.conditions.size(), plan.samples,
                  plan.controllers.size(), plan.seed));
  Verdicts verdicts;
  for (size_t ci = 0; ci < plan.conditions.size(); ++ci) {
    for (size_t k = 0; k < plan.controllers.size(); ++k) {
      const StudyTuned& t = tuned[ci][k];
      const std::string td =
          dir + "/tune/" + plan.conditions[ci].id + "/" + PathComponent(plan.controllers[k]);
      fs::create_directories(td);
      if (t.ok && study.controllers[k].tune != "scenario") WriteControllerFile(t.tuned, td);
      ordered_json j = JsonVersionFields();
      j["label"] = plan.controllers[k];
      j["condition"] = plan.conditions[ci].label;
      j["ok"] = t.ok;
      j.update(t.json);
      WriteFileAtomically(td + "/tune.json", j.dump(2) + "\n");
      verdicts.Judge(
          t.ok,
          fmt::format("{}/tune/{}/{}", study.name, plan.conditions[ci].id, plan.controllers[k]),
          "could not be obtained (its samples not run): " + t.error);
    }
  }

  std::vector<std::vector<std::string>> rows(plan.items.size());
  std::atomic<size_t> done{0};
  const size_t every = std::max<size_t>(1, plan.items.size() / 20);
  ParallelFor(plan.items.size(), opt.jobs, [&](size_t i) {
    rows[i] = RunMonteCarloItem(plan, i);
    const size_t n = ++done;
    if (n % every == 0 || n == plan.items.size()) {
      say(fmt::format("[{}/{}] samples run", n, plan.items.size()));
    }
  });

  const MonteCarloOutputs o = WriteMonteCarloOutputs(plan, rows, dir, say);
  for (size_t i = 0; i < o.ran; ++i) verdicts.Pass();
  for (const auto& [where, what] : o.internal) verdicts.Internal(where, what);
  for (const auto& [where, what] : o.failures) verdicts.Fail(where, "could not run: " + what);
  verdicts.Judge(o.plot_error.empty(), study.name + "/plots",
                 "plots failed: " + stage.Final(o.plot_error));
  WriteFileAtomically(dir + "/study.toml",
                      "# The effective study (defaults written out, paths resolved).\n" +
                          TomlToString(TomlWriter::ToTable(study)));
  stage.Commit();

  StudyResult out;
  out.dir = stage.target().string();
  out.exit_code = verdicts.exit_code();
  out.verdicts = verdicts.SummaryLine();
  out.table_md = o.summary_md;
  for (size_t k = 0; k < plan.controllers.size(); ++k) {
    for (size_t ci = 0; ci < plan.conditions.size(); ++ci) {
      if (!tuned[ci][k].ok) {
        out.tune_errors[plan.controllers[k] + " on " + plan.conditions[ci].label] =
            tuned[ci][k].error;
      }
    }
  }
  if (!opt.quiet) {
    fmt::print("\n{}\n", o.summary_md);
    fmt::print("-> {}/\n", out.dir);
    fmt::print(
        "results: {} of {} samples unstable or diverged, {} not settled (results of the "
        "comparison, not failed verdicts)\n",
        o.unstable, plan.items.size(), o.not_settled);
    fmt::print("{}\n", out.verdicts);
  }
  return out;
}

}  // namespace lb

// ---- The plan as JSON ------------------------------------------------------------------------

namespace lb {

namespace {

constexpr const char* kPlanFormat = "loopbench montecarlo plan";
constexpr int kPlanVersion = 1;

std::string TomlText(const toml::table& t) { return TomlToString(t); }

toml::table ParseTomlText(const std::string& text, const std::string& what) {
  try {
    return toml::parse(std::string_view(text), std::string_view(what));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}: not TOML: {}", what, e.description()));
  }
}

}  // namespace

ordered_json MonteCarloPlanJson(const MonteCarloPlan& plan) {
  ordered_json j;
  j["format"] = kPlanFormat;
  j["plan_version"] = kPlanVersion;
  j.update(JsonVersionFields());
  j["study_name"] = plan.study_name;
  j["seed"] = plan.seed;
  j["samples"] = plan.samples;
  j["overrides"] = plan.overrides;
  const StudyMetricOptions& mo = plan.metric_options;
  j["metric_options"] = {{"reference", mo.reference},
                         {"output", mo.output},
                         {"measurement", mo.measurement},
                         {"settling_threshold", mo.settling_threshold},
                         {"settling_band_min", mo.settling_band_min},
                         {"final_from_reference", mo.final_from_reference},
                         {"oscillation_band", mo.oscillation_band},
                         {"oscillation_window", mo.oscillation_window},
                         {"display_scale", mo.display_scale}};
  j["controllers"] = plan.controllers;
  j["controller_sets"] = plan.controller_sets;
  j["columns"] = plan.columns;
  ordered_json conditions = ordered_json::array();
  for (const MonteCarloCondition& c : plan.conditions) {
    ordered_json params = ordered_json::array();
    for (const MonteCarloParameter& p : c.parameters) {
      params.push_back(TomlText(TomlWriter::ToTable(p)));
    }
    ordered_json arrays = ordered_json::array();
    for (const auto& [path, values] : c.arrays) {
      arrays.push_back({{"path", path}, {"values", values}});
    }
    conditions.push_back({{"label", c.label},
                          {"id", c.id},
                          {"scenario", c.scenario},
                          {"case_set", c.case_set},
                          {"parameters", params},
                          {"scenario_values", c.scenario_values},
                          {"nominal", c.nominal},
                          {"arrays", arrays}});
  }
  j["conditions"] = conditions;
  ordered_json tuned = ordered_json::array();
  for (const std::vector<MonteCarloTuned>& row : plan.tuned) {
    ordered_json r = ordered_json::array();
    for (const MonteCarloTuned& t : row) {
      toml::table ctrl;
      ctrl.insert("controller", ControllerToToml(t.controller));
      r.push_back({{"ok", t.ok},
                   {"error", t.error},
                   {"keep_scenario", t.keep_scenario},
                   {"controller", t.ok && !t.keep_scenario ? TomlText(ctrl) : std::string()}});
    }
    tuned.push_back(r);
  }
  j["tuned"] = tuned;
  ordered_json items = ordered_json::array();
  for (const MonteCarloItem& it : plan.items) {
    items.push_back({{"condition", it.condition},
                     {"sample", it.sample},
                     {"controller", it.controller},
                     {"seed", it.seed},
                     {"values", it.values}});
  }
  j["items"] = items;
  return j;
}

MonteCarloPlan MonteCarloPlanFromJson(const nlohmann::json& j, const std::string& file) {
  if (!j.is_object() || j.value("format", std::string()) != kPlanFormat) {
    throw ConfigError(
        fmt::format("{}: not a Monte Carlo plan (expected \"format\": \"{}\")", file, kPlanFormat));
  }
  const int version = j.value("plan_version", -1);
  const std::string written_by = j.value("loopbench_version", std::string());
  if (version != kPlanVersion || written_by != LoopbenchVersion()) {
    throw ConfigError(fmt::format(
        "{}: a plan of plan_version {} written by loopbench {}; this is plan_version {} of "
        "loopbench {}: its items could give other numbers, rebuild the plan with this version",
        file, version, written_by.empty() ? "(unknown)" : written_by, kPlanVersion,
        LoopbenchVersion()));
  }
  MonteCarloPlan plan;
  try {
    plan.study_name = j.at("study_name").get<std::string>();
    plan.seed = j.at("seed").get<uint64_t>();
    plan.samples = j.at("samples").get<size_t>();
    plan.overrides = j.at("overrides").get<std::vector<std::string>>();
    const nlohmann::json& mo = j.at("metric_options");
    StudyMetricOptions& o = plan.metric_options;
    o.reference = mo.at("reference").get<std::string>();
    o.output = mo.at("output").get<std::string>();
    o.measurement = mo.at("measurement").get<std::string>();
    o.settling_threshold = mo.at("settling_threshold").get<double>();
    o.settling_band_min = mo.at("settling_band_min").get<double>();
    o.final_from_reference = mo.at("final_from_reference").get<bool>();
    o.oscillation_band = mo.at("oscillation_band").get<double>();
    o.oscillation_window = mo.at("oscillation_window").get<double>();
    o.display_scale = mo.at("display_scale").get<double>();
    plan.controllers = j.at("controllers").get<std::vector<std::string>>();
    plan.controller_sets = j.at("controller_sets").get<std::vector<std::vector<std::string>>>();
    plan.columns = j.at("columns").get<std::vector<std::string>>();
    for (const nlohmann::json& cj : j.at("conditions")) {
      MonteCarloCondition c;
      c.label = cj.at("label").get<std::string>();
      c.id = cj.at("id").get<std::string>();
      c.scenario = cj.at("scenario").get<std::string>();
      c.case_set = cj.at("case_set").get<std::vector<std::string>>();
      for (const nlohmann::json& pj : cj.at("parameters")) {
        const std::string what = file + " (parameter of condition " + c.label + ")";
        const toml::table t = ParseTomlText(pj.get<std::string>(), what);
        MonteCarloParameter p;
        TomlReader::ReadStruct(t, "", what, &p);
        c.keys.push_back(ParseMonteCarloKey(p.key));
        c.parameters.push_back(std::move(p));
      }
      c.scenario_values = cj.at("scenario_values").get<std::vector<double>>();
      c.nominal = cj.at("nominal").get<std::vector<double>>();
      for (const nlohmann::json& aj : cj.at("arrays")) {
        c.arrays.push_back(
            {aj.at("path").get<std::string>(), aj.at("values").get<std::vector<double>>()});
      }
      if (c.scenario_values.size() != c.parameters.size() ||
          c.nominal.size() != c.parameters.size()) {
        throw ConfigError(fmt::format("{}: condition '{}': {} parameters but {} scenario values",
                                      file, c.label, c.parameters.size(),
                                      c.scenario_values.size()));
      }
      plan.conditions.push_back(std::move(c));
    }
    for (const nlohmann::json& rj : j.at("tuned")) {
      std::vector<MonteCarloTuned> row;
      for (const nlohmann::json& tj : rj) {
        MonteCarloTuned t;
        t.ok = tj.at("ok").get<bool>();
        t.error = tj.at("error").get<std::string>();
        t.keep_scenario = tj.at("keep_scenario").get<bool>();
        const std::string text = tj.at("controller").get<std::string>();
        if (!text.empty()) {
          const toml::table root = ParseTomlText(text, file + " (controller)");
          const toml::node* ctrl = root.get("controller");
          if (!ctrl || !ctrl->as_table()) {
            throw ConfigError(fmt::format("{}: tuned: a controller without [controller]", file));
          }
          std::map<std::string, std::string> locations;
          t.controller = ReadControllerSection(ctrl->as_table(), root.source(), file, &locations);
        }
        row.push_back(std::move(t));
      }
      if (row.size() != plan.controllers.size()) {
        throw ConfigError(fmt::format("{}: tuned: {} controllers per condition, expected {}", file,
                                      row.size(), plan.controllers.size()));
      }
      plan.tuned.push_back(std::move(row));
    }
    for (const nlohmann::json& ij : j.at("items")) {
      MonteCarloItem it;
      it.condition = ij.at("condition").get<size_t>();
      it.sample = ij.at("sample").get<size_t>();
      it.controller = ij.at("controller").get<size_t>();
      it.seed = ij.at("seed").get<uint64_t>();
      it.values = ij.at("values").get<std::vector<double>>();
      if (it.condition >= plan.conditions.size() || it.controller >= plan.controllers.size() ||
          it.values.size() != plan.conditions[it.condition].parameters.size()) {
        throw ConfigError(
            fmt::format("{}: items: an item outside the plan's conditions, "
                        "controllers or parameters",
                        file));
      }
      plan.items.push_back(std::move(it));
    }
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: not a readable Monte Carlo plan: {}", file, e.what()));
  }
  if (plan.tuned.size() != plan.conditions.size()) {
    throw ConfigError(fmt::format("{}: tuned: {} conditions, expected {}", file, plan.tuned.size(),
                                  plan.conditions.size()));
  }
  return plan;
}

}  // namespace lb
