// The comparison plots and study.json of a study (bench/study/study.h).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "bench/run/evaluate.h"
#include "bench/run/sweep.h"
#include "bench/study/study_steps.h"
#include "renders/plots.h"

namespace lb {

using nlohmann::ordered_json;

std::string WriteStudyPlots(const Study& study, const std::vector<Condition>& points,
                            const std::vector<StudyRun>& runs,
                            const std::vector<std::vector<int>>& job_of, const std::string& unit,
                            const std::string& dir,
                            const std::function<void(const std::string&)>& say) {
  const size_t nc = study.controllers.size();
  std::string plot_error;
  for (size_t c = 0; c < points.size() && !runs.empty(); ++c) {
    XyPlot plot;
    plot.title = fmt::format("{}: {}", study.name,
                             points[c].labels.empty()
                                 ? std::string("base")
                                 : fmt::format("{}", fmt::join(points[c].labels, ", ")));
    plot.x_label = "time (s)";
    plot.y_label = fmt::format("{} ({})", study.output, unit);
    const Recording* ref_rec = nullptr;
    for (size_t k = 0; k < nc; ++k) {
      const int j = job_of[c][k];
      if (j < 0) continue;
      const Recording& rec = runs[j].result.recording;
      const int col = rec.Find(study.output);
      if (col < 0 || rec.rows() == 0) continue;
      // An unstable response would set the scale and hide the others: the y axis is then
      // fixed to 150 % of the step beyond [initial, final], the lines clipped at the frame,
      // and the legend says so.
      const SourceSpec& step = runs[j].scenario.references.at(study.reference);
      const double span = 1.5 * std::abs(step.final - step.initial);
      const double lo = std::min(step.initial, step.final) - span;
      const double hi = std::max(step.initial, step.final) + span;
      XySeries s;
      const std::string& cls = runs[j].metrics.classification;
      s.label = study.controllers[k].label + (cls == "ok" ? std::string() : " (" + cls + ")");
      s.x = rec.time;
      bool leaves = false;
      for (double v : rec.columns[col]) {
        leaves |= !(v >= lo && v <= hi);
        s.y.push_back(v * study.display_scale);
      }
      if (leaves) {
        s.label += ", leaves the axes";
        plot.y_min = lo * study.display_scale;
        plot.y_max = hi * study.display_scale;
      }
      plot.series.push_back(std::move(s));
      if (!ref_rec || rec.rows() > ref_rec->rows()) ref_rec = &rec;
    }
    if (ref_rec) {
      XySeries s;
      s.label = "reference";
      s.dashed = true;
      s.x = ref_rec->time;
      for (double v : ref_rec->columns[ref_rec->Find(study.reference)]) {
        s.y.push_back(v * study.display_scale);
      }
      plot.series.push_back(std::move(s));
    }
    if (plot.series.empty()) continue;
    try {
      WriteXyPlot(plot, dir + "/plots", points[c].id);
    } catch (const std::exception& e) {
      plot_error = e.what();
      say(fmt::format("  plot {}: not written: {}", points[c].id, plot_error));
    }
  }
  return plot_error;
}

ordered_json StudyJson(const Study& study, const StudyOptions& opt, const StudyResult& out,
                       const std::vector<StudyRun>& runs,
                       const std::vector<std::vector<int>>& job_of,
                       const std::vector<StudyTuned>& tuned, const std::string& unit,
                       const std::string& plot_error) {
  const size_t nc = study.controllers.size();
  ordered_json j = JsonVersionFields();
  j["study"] = study.name;
  j["description"] = study.description;
  j["file"] = study.source_file;
  j["scenario"] = study.scenario;
  j["overrides"] = opt.overrides;
  j["channels"] = {
      {"reference", study.reference}, {"output", study.output}, {"measurement", study.measurement}};
  // The run metrics' units follow the one rule of summary.json (MetricUnit).
  j["units"] = {{"overshoot", MetricUnit("overshoot", unit)},
                {"settling_time", MetricUnit("settling_time", unit)},
                {"e_ss", unit},
                {"iae", MetricUnit("iae", unit)},
                {"peak_to_peak", unit},
                {"swing", unit},
                {"band", unit}};
  j["display_scale"] = study.display_scale;
  j["settling_threshold"] = study.settling_threshold;
  j["settling_band_min"] = study.settling_band_min;
  j["final_value"] = study.final_value;
  j["oscillation_band"] = study.oscillation_band;
  j["oscillation_window"] = study.oscillation_window;
  ordered_json axes = ordered_json::array();
  for (const StudyAxis& a : study.axes) {
    axes.push_back({{"key", NormalizeKeyPath(a.key)},
                    {"title", a.title.empty() ? LastPart(NormalizeKeyPath(a.key)) : a.title},
                    {"values", a.values},
                    {"labels", a.labels}});
  }
  j["axes"] = std::move(axes);
  ordered_json ctrls = ordered_json::array();
  for (size_t k = 0; k < nc; ++k) {
    const StudyController& c = study.controllers[k];
    ctrls.push_back({{"label", c.label},
                     {"tune", c.tune},
                     {"ok", tuned[k].ok},
                     {"summary", tuned[k].summary},
                     {"error", tuned[k].error},
                     {"folder", "tune/" + PathComponent(c.label)}});
  }
  j["controllers"] = std::move(ctrls);
  ordered_json run_list = ordered_json::array();
  for (size_t i = 0; i < out.rows.size(); ++i) {
    const StudyRow& r = out.rows[i];
    const StudyMetrics& m = r.metrics;
    ordered_json x = {{"condition", r.condition_id},
                      {"labels", r.labels},
                      {"values", r.values},
                      {"controller", r.controller},
                      {"folder", r.folder},
                      {"status", m.status},
                      {"classification", m.classification},
                      {"overshoot", JsonNumber(m.overshoot)},
                      {"settling_time", JsonNumber(m.settling_time)},
                      {"e_ss", JsonNumber(m.e_ss)},
                      {"iae", JsonNumber(m.iae)},
                      {"peak_to_peak", JsonNumber(m.peak_to_peak)},
                      {"swing", JsonNumber(m.swing)},
                      {"band", JsonNumber(m.band)},
                      {"resolution", JsonNumber(m.resolution)}};
    const int jj = job_of[r.condition][i % nc];
    if (jj >= 0 && runs[jj].result.diverged) {
      x["diverged_at"] = runs[jj].result.diverged_at;
      x["diverged_channel"] = runs[jj].result.diverged_channel;
    }
    run_list.push_back(std::move(x));
  }
  j["runs"] = std::move(run_list);
  j["plots_error"] = plot_error;
  j["exit_code"] = out.exit_code;
  j["passed"] = out.exit_code == 0;
  j["verdicts"] = out.verdicts;
  return j;
}

}  // namespace lb
