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
  for (const StudyAxis& a : study.axes) {
    md += " " + (a.title.empty() ? LastPart(NormalizeKeyPath(a.key)) : a.title) + " |";
  }
  md += fmt::format(" Controller | Overshoot (%) | Settling time (s) | E_ss ({}) |\n|", unit);
  for (size_t i = 0; i < study.axes.size(); ++i) md += "---|";
  md += "---|---:|---:|---:|\n";
  size_t prev = SIZE_MAX;
  for (const StudyRow& r : rows) {
    md += "|";
    for (size_t a = 0; a < study.axes.size(); ++a) {
      // Chapter layout: a label only where its group starts.
      bool show = r.condition != prev;
      if (show && prev != SIZE_MAX) {
        show = false;
        for (size_t b = 0; b <= a; ++b) show |= points[prev].labels[b] != r.labels[b];
      }
      md += " " + (show ? r.labels[a] : std::string()) + " |";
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
  std::string csv = "condition";
  for (const StudyAxis& a : study.axes) {
    const std::string key = NormalizeKeyPath(a.key);
    csv += fmt::format(",{},{}", CsvCell(key), CsvCell(key + " label"));
  }
  csv +=
      ",controller,status,classification,overshoot,settling_time,e_ss,iae,peak_to_peak,swing,"
      "band,run\n";
  for (const StudyRow& r : rows) {
    csv += CsvCell(r.condition_id);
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

}  // namespace lb
