// table.md and table.csv of a study (bench/study/study.h).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <cstdint>
#include <limits>

#include "bench/run/sweep.h"
#include "bench/study/study_steps.h"

namespace lb {
namespace {

/// A table.csv cell: the shortest text that reads back to the same double; empty if not finite.
std::string CsvNum(double v) { return std::isfinite(v) ? fmt::format("{}", v) : ""; }

/// Formats a metric for the table (NaN = "-").
std::string Cell(double v, const char* spec) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string("-");
}

}  // namespace

std::string StudyTableMd(const Study& study, const std::vector<Condition>& points,
                         const std::vector<StudyRow>& rows, const std::vector<StudyTuned>& tuned,
                         const std::string& unit, const std::string& base_name) {
  // The band as used: given, or the range of the automatic bands of the runs.
  std::string band_text;
  if (study.oscillation_band > 0) {
    band_text = fmt::format("{:.3g} {}", study.oscillation_band * study.display_scale, unit);
  } else {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    int quantised = 0, exact = 0;
    for (const StudyRow& r : rows) {
      if (!r.ran || !std::isfinite(r.metrics.band)) continue;
      lo = std::min(lo, r.metrics.band);
      hi = std::max(hi, r.metrics.band);
      ++(r.metrics.resolution > 0 ? quantised : exact);
    }
    const std::string rule = exact == 0 ? fmt::format("5 counts of `{}`", study.measurement)
                             : quantised == 0
                                 ? std::string("2 % of the step")
                                 : fmt::format(
                                       "5 counts of `{}`, or 2 % of the step where it is not "
                                       "quantised",
                                       study.measurement);
    band_text = !std::isfinite(lo)     ? std::string("automatic")
                : hi - lo <= 1e-9 * hi ? fmt::format("{:.3g} {}: {}", lo, unit, rule)
                                       : fmt::format("{:.3g} to {:.3g} {}: {}", lo, hi, unit, rule);
  }
  std::string md = fmt::format("# Study: {}\n\n", study.name);
  if (!study.description.empty()) md += study.description + "\n\n";
  md += fmt::format(
      "Base scenario `{}` ({}), {} conditions x {} controllers. Overshoot and {:g} % settling "
      "time{} (MATLAB stepinfo, from the step of `{}`, relative to {}) of `{}`; E_ss = |r - "
      "y(end)| of `{}` in {}. *unstable*: the run diverged or `{}` still oscillates over the "
      "last {:g} % of the run (peak-to-peak, largest rise and largest fall all above the band, "
      "{}); *not settled*: stable, but still drifting there, without a settling time, or "
      "stopped short of half the step.\n\n",
      base_name, study.scenario, points.size(), study.controllers.size(),
      100 * study.settling_threshold,
      study.settling_band_min > 0
          ? fmt::format(" (band at least {:.3g} {})",
                        study.settling_band_min * study.display_scale, unit)
          : std::string(),
      study.reference,
      study.final_value == "reference" ? "the reference's final value"
                                       : "the output's final value",
      study.output, study.measurement, unit,
      study.output, 100 * study.oscillation_window, band_text);
  md += "|";
  const std::vector<std::string> titles = ShownTitles(study);
  for (const std::string& t : titles) md += " " + t + " |";
  md += fmt::format(" Controller | Overshoot (%) | Settling time (s) | E_ss ({}) |\n|", unit);
  for (size_t i = 0; i < titles.size(); ++i) md += "---|";
  md += "---|---:|---:|---:|\n";
  size_t prev = SIZE_MAX;
  for (const StudyRow& r : rows) {
    md += "|";
    const std::vector<std::string> shown = ShownLabels(points[r.condition]);
    for (size_t a = 0; a < shown.size(); ++a) {
      // Chapter layout: a label only where its group starts.
      bool show = r.condition != prev;
      if (show && prev != SIZE_MAX) {
        show = false;
        const std::vector<std::string> before = ShownLabels(points[prev]);
        for (size_t b = 0; b <= a; ++b) show |= before[b] != shown[b];
      }
      md += " " + (show ? shown[a] : std::string()) + " |";
    }
    prev = r.condition;
    md += " " + r.controller + " |";
    const StudyMetrics& m = r.metrics;
    if (!r.ran) {
      md += " not run (tuning failed) |||\n";
    } else if (m.status == "error") {
      md += " " + m.classification + " |||\n";
    } else if (m.classification == "unstable") {
      md += " unstable |||\n";
    } else {
      md += fmt::format(" {} | {} | {} |\n", Cell(m.overshoot, "{:.2f}"),
                        m.classification == "not settled" ? std::string("not settled")
                                                          : Cell(m.settling_time, "{:.3g}"),
                        Cell(m.e_ss, "{:.3g}"));
    }
  }
  md += "\n## Controllers\n\n| Controller | Obtained by | Result |\n|---|---|---|\n";
  for (size_t k = 0; k < study.controllers.size(); ++k) {
    const StudyController& c = study.controllers[k];
    const std::string how = HowObtained(c);
    md += fmt::format("| {} | {} | {} |\n", c.label, how,
                      tuned[k].ok ? tuned[k].summary : "tuning failed: " + tuned[k].error);
  }
  return md;
}

std::string StudyTableCsv(const Study& study, const std::vector<StudyRow>& rows) {
  std::string csv = study.cases.empty() ? "condition" : "condition,case";
  for (const StudyAxis& a : study.axes) {
    const std::string key = NormalizeKeyPath(a.key);
    csv += fmt::format(",{},{}", CsvCell(key), CsvCell(key + " label"));
  }
  csv +=
      ",controller,status,classification,overshoot,settling_time,e_ss,iae,peak_to_peak,swing,"
      "band,run\n";
  for (const StudyRow& r : rows) {
    csv += CsvCell(r.condition_id);
    if (!study.cases.empty()) csv += "," + CsvCell(r.case_label);
    for (size_t a = 0; a < study.axes.size(); ++a) {
      csv += fmt::format(",{},{}", CsvNum(r.values[a]), CsvCell(r.labels[a]));
    }
    const StudyMetrics& m = r.metrics;
    csv += fmt::format(",{},{},{},{},{},{},{},{},{},{},{}\n", CsvCell(r.controller), m.status,
                       CsvCell(m.classification), CsvNum(m.overshoot), CsvNum(m.settling_time),
                       CsvNum(m.e_ss), CsvNum(m.iae), CsvNum(m.peak_to_peak), CsvNum(m.swing),
                       CsvNum(m.band), CsvCell(r.folder));
  }
  return csv;
}

namespace {

/// A metric cell of table.md: 4 significant digits; "n/a" when not finite.
std::string MetricCell(double v) {
  return std::isfinite(v) ? fmt::format("{:.4g}", v) : std::string("n/a");
}

/// The display unit of metric i: given, else the first unit summary.json gave it.
std::string DisplayUnit(const Study& study, size_t i, const std::vector<StudyRow>& rows) {
  const std::string given = study.MetricUnitGiven(i);
  if (!given.empty()) return given;
  for (const StudyRow& r : rows) {
    if (i < r.metric_units.size() && !r.metric_units[i].empty()) return r.metric_units[i];
  }
  return "";
}

/// The rows of condition `c` by controller index.
std::vector<const StudyRow*> RowsOfCondition(const std::vector<StudyRow>& rows, size_t c,
                                             size_t nc) {
  std::vector<const StudyRow*> out(nc, nullptr);
  size_t k = 0;
  for (const StudyRow& r : rows) {
    if (r.condition == c && k < nc) out[k++] = &r;
  }
  return out;
}

size_t BaselineIndex(const Study& study) {
  for (size_t k = 0; k < study.controllers.size(); ++k) {
    if (study.controllers[k].label == study.baseline) return k;
  }
  return SIZE_MAX;
}

}  // namespace

std::string StudyMetricsTableMd(const Study& study, const std::vector<Condition>& points,
                                const std::vector<StudyRow>& rows,
                                const std::vector<StudyTuned>& tuned) {
  const size_t nc = study.controllers.size();
  const size_t base = BaselineIndex(study);
  std::string md = fmt::format("# Study: {}\n\n", study.name);
  if (!study.description.empty()) md += study.description + "\n\n";
  md += fmt::format(
      "{} conditions x {} controllers. Rows: metrics of each run's summary.json (definitions: "
      "the model's README and the README's \"Metric definitions\"); columns: the controllers",
      points.size(), nc);
  md += base == SIZE_MAX
            ? std::string(".\n\n")
            : fmt::format(", each after the first with its % reduction against {} = 100 (|{}| - "
                          "|controller|) / |{}| (positive: smaller in magnitude than {}); where "
                          "|{}| is below {:g} % of |controller| the cell is \"Δ\" and the "
                          "difference controller - {} in the row's unit.\n\n",
                          study.baseline, study.baseline, study.baseline, study.baseline,
                          study.baseline, 100 * kReductionMinBaselineRatio, study.baseline);
  const std::vector<std::string> titles = ShownTitles(study);
  for (size_t c = 0; c < points.size(); ++c) {
    const std::vector<const StudyRow*> by = RowsOfCondition(rows, c, nc);
    // Heading: the case's title (else "Table n: <case label>"), then the axis values.
    std::string title;
    bool titled = false;
    if (points[c].case_index >= 0) {
      const StudyCase& sc = study.cases[points[c].case_index];
      titled = !sc.title.empty();
      title = titled ? sc.title : sc.label;
    }
    for (size_t a = 0; a < points[c].labels.size(); ++a) {
      title += fmt::format("{}{} = {}", title.empty() ? "" : ", ", titles[a + !study.cases.empty()],
                           points[c].labels[a]);
    }
    if (title.empty()) title = "base";
    md += titled ? fmt::format("## {}\n\n| Parameter |", title)
                 : fmt::format("## Table {}: {}\n\n| Parameter |", c + 1, title);
    // Column order: the baseline first, then every other controller with its reduction.
    std::vector<size_t> order;
    if (base != SIZE_MAX) order.push_back(base);
    for (size_t k = 0; k < nc; ++k) {
      if (k != base) order.push_back(k);
    }
    std::string rule = "|---|";
    for (size_t k : order) {
      md += " " + study.controllers[k].label + " |";
      rule += "---:|";
      if (base != SIZE_MAX && k != base) {
        md += " % reduction (" + study.controllers[k].label + ") |";
        rule += "---:|";
      }
    }
    md += "\n" + rule + "\n";
    for (size_t i = 0; i < study.metrics.size(); ++i) {
      // A pair's row is in the tables of its `on` case only.
      if (!study.MetricShownIn(study.metrics[i], points[c].case_label)) continue;
      const std::string unit = DisplayUnit(study, i, rows);
      md += "| " + study.MetricLabel(i) + (unit.empty() || unit == "-" ? "" : " (" + unit + ")") +
            " |";
      const double scale = study.MetricScale(i);
      const double b = base != SIZE_MAX && by[base] && i < by[base]->metric_values.size()
                           ? by[base]->metric_values[i]
                           : std::numeric_limits<double>::quiet_NaN();
      for (size_t k : order) {
        const StudyRow* r = by[k];
        const double v = r && i < r->metric_values.size()
                             ? r->metric_values[i]
                             : std::numeric_limits<double>::quiet_NaN();
        md += " " + MetricCell(v * scale) + " |";
        if (base != SIZE_MAX && k != base) {
          md += " " + ReductionCell(b, v, scale) + " |";
        }
      }
      md += "\n";
    }
    // Notes: runs not made, diverged, metrics summary.json does not have.
    std::string notes;
    for (size_t k = 0; k < nc; ++k) {
      const StudyRow* r = by[k];
      if (!r) continue;
      const std::string& label = study.controllers[k].label;
      if (!r->ran) {
        notes += fmt::format("- {}: not run (tuning failed).\n", label);
      } else if (r->metrics.status == "error") {
        notes += fmt::format("- {}: {}.\n", label, r->metrics.classification);
      } else {
        if (r->metrics.status == "diverged") {
          notes += fmt::format("- {}: the run diverged; its metrics are of the finite part "
                               "(`{}`).\n",
                               label, r->folder);
        }
        for (const std::string& note : r->notes) {
          notes += fmt::format("- {}: {}.\n", label, note);
        }
        if (!r->missing.empty()) {
          notes += fmt::format("- {}: n/a = not in its summary.json: {} (the model computes "
                               "them from channels this run does not have or record).\n",
                               label, fmt::join(r->missing, ", "));
        }
      }
    }
    md += notes.empty() ? "\n" : "\n" + notes + "\n";
  }
  md += "## Controllers\n\n| Controller | Obtained by | Result |\n|---|---|---|\n";
  for (size_t k = 0; k < nc; ++k) {
    const StudyController& c = study.controllers[k];
    md += fmt::format("| {} | {} | {} |\n", c.label, HowObtained(c),
                      tuned[k].ok ? tuned[k].summary : "tuning failed: " + tuned[k].error);
  }
  return md;
}

std::string StudyMetricsTableCsv(const Study& study, const std::vector<StudyRow>& rows) {
  const size_t base = BaselineIndex(study);
  const size_t nc = study.controllers.size();
  std::string csv = "condition,case";
  for (const StudyAxis& a : study.axes) {
    const std::string key = NormalizeKeyPath(a.key);
    csv += fmt::format(",{},{}", CsvCell(key), CsvCell(key + " label"));
  }
  csv += ",controller,status,metric,label,value,unit,reduction_percent,run\n";
  for (size_t j = 0; j < rows.size(); ++j) {
    const StudyRow& r = rows[j];
    const std::vector<const StudyRow*> by = RowsOfCondition(rows, r.condition, nc);
    for (size_t i = 0; i < study.metrics.size(); ++i) {
      if (!study.MetricShownIn(study.metrics[i], r.case_label)) continue;
      csv += CsvCell(r.condition_id) + "," + CsvCell(r.case_label);
      for (size_t a = 0; a < study.axes.size(); ++a) {
        csv += fmt::format(",{},{}", CsvNum(r.values[a]), CsvCell(r.labels[a]));
      }
      const double v = i < r.metric_values.size() ? r.metric_values[i]
                                                   : std::numeric_limits<double>::quiet_NaN();
      const double b = base != SIZE_MAX && by[base] && i < by[base]->metric_values.size()
                           ? by[base]->metric_values[i]
                           : std::numeric_limits<double>::quiet_NaN();
      const bool is_base = base != SIZE_MAX && by[base] == &r;
      const double pct = base == SIZE_MAX || is_base ? std::numeric_limits<double>::quiet_NaN()
                                                     : ReductionPercent(b, v);
      const std::string unit = i < r.metric_units.size() ? r.metric_units[i] : std::string();
      csv += fmt::format(",{},{},{},{},{},{},{},{}\n", CsvCell(r.controller), r.metrics.status,
                         CsvCell(study.metrics[i]), CsvCell(study.MetricLabel(i)), CsvNum(v),
                         CsvCell(unit), CsvNum(pct), CsvCell(r.folder));
    }
  }
  return csv;
}

}  // namespace lb
