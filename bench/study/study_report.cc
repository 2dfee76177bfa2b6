// The comparison plots and study.json of a study (bench/study/study.h).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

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
    const std::vector<std::string> shown = ShownLabels(points[c]);
    plot.title = fmt::format("{}: {}", study.name,
                             shown.empty() ? std::string("base")
                                           : fmt::format("{}", fmt::join(shown, ", ")));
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

namespace {

/// The grid axes of a study file as study.json lists them.
ordered_json AxesJson(const Study& study) {
  ordered_json axes = ordered_json::array();
  for (const StudyAxis& a : study.axes) {
    axes.push_back({{"key", NormalizeKeyPath(a.key)},
                    {"title", a.title.empty() ? LastPart(NormalizeKeyPath(a.key)) : a.title},
                    {"values", a.values},
                    {"labels", a.labels}});
  }
  return axes;
}

ordered_json CasesJson(const Study& study) {
  ordered_json cases = ordered_json::array();
  for (const StudyCase& c : study.cases) {
    cases.push_back(
        {{"label", c.label}, {"scenario", c.scenario}, {"title", c.title}, {"set", c.set}});
  }
  return cases;
}

}  // namespace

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
  j["axes"] = AxesJson(study);
  if (!study.cases.empty()) j["cases"] = CasesJson(study);
  ordered_json ctrls = ordered_json::array();
  for (size_t k = 0; k < nc; ++k) {
    const StudyController& c = study.controllers[k];
    ctrls.push_back({{"label", c.label},
                     {"tune", c.tune},
                     {"ok", tuned[k].ok},
                     {"summary", tuned[k].summary},
                     {"error", tuned[k].error},
                     {"folder", "tune/" + PathComponent(c.label)}});
    if (!c.set.empty()) ctrls.back()["set"] = c.set;
  }
  j["controllers"] = std::move(ctrls);
  ordered_json run_list = ordered_json::array();
  for (size_t i = 0; i < out.rows.size(); ++i) {
    const StudyRow& r = out.rows[i];
    const StudyMetrics& m = r.metrics;
    ordered_json x = {{"condition", r.condition_id},
                      {"labels", r.labels},
                      {"values", r.values}};
    if (!study.cases.empty()) x["case"] = r.case_label;
    x.update(ordered_json{{"controller", r.controller},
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
                      {"resolution", JsonNumber(m.resolution)}});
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

XyPlot StudyChannelPlot(const Study& study, const std::vector<Condition>& points,
                        const std::vector<StudyRun>& runs,
                        const std::vector<std::vector<int>>& job_of, size_t c,
                        const std::string& channel) {
  const size_t nc = study.controllers.size();
  const std::vector<std::string> shown = ShownLabels(points[c]);
  XyPlot plot;
  plot.title = fmt::format("{}: {}, {}", study.name,
                           shown.empty() ? std::string("base")
                                         : fmt::format("{}", fmt::join(shown, ", ")),
                           channel);
  plot.x_label = "time (s)";
  // With plot_off: the off conditions of the pairs whose on case this condition is.
  std::vector<int> offs;
  if (study.plot_off) {
    for (size_t i = 0; i < study.pairs.size(); ++i) {
      const int o = PairedCondition(study, points, i, c);
      if (o >= 0 && std::find(offs.begin(), offs.end(), o) == offs.end()) offs.push_back(o);
    }
  }
  std::string unit;
  const auto add = [&](int j, size_t k, const std::string& suffix, bool dashed) {
    if (j < 0 || !runs[j].error.empty()) return;
    const Recording& rec = runs[j].result.recording;
    const int col = rec.Find(channel);
    if (col < 0 || rec.rows() == 0) return;  // e.g. no actuator force without actuator
    if (unit.empty()) {
      const auto u = runs[j].units.find(channel);
      if (u != runs[j].units.end()) unit = u->second;
    }
    XySeries series;
    series.label = study.controllers[k].label + suffix +
                   (runs[j].result.diverged ? std::string(" (diverged)") : std::string());
    series.x = rec.time;
    series.y = rec.columns[col];
    series.dashed = dashed;
    series.colour = static_cast<int>(k);  // A controller's on and off traces in one colour.
    plot.series.push_back(std::move(series));
  };
  for (size_t k = 0; k < nc; ++k) {
    add(job_of[c][k], k, "", false);
    for (int o : offs) add(job_of[o][k], k, " (" + points[o].case_label + ")", true);
  }
  plot.y_label = unit.empty() ? channel : fmt::format("{} ({})", channel, unit);
  return plot;
}

std::string WriteStudyChannelPlots(const Study& study, const std::vector<Condition>& points,
                                   const std::vector<StudyRun>& runs,
                                   const std::vector<std::vector<int>>& job_of,
                                   const std::string& dir,
                                   const std::function<void(const std::string&)>& say) {
  std::string plot_error;
  for (size_t c = 0; c < points.size() && !runs.empty(); ++c) {
    for (const std::string& channel : study.plot_channels) {
      const XyPlot plot = StudyChannelPlot(study, points, runs, job_of, c, channel);
      if (plot.series.empty()) continue;
      try {
        WriteXyPlot(plot, dir + "/plots", points[c].id + "__" + PathComponent(channel));
      } catch (const std::exception& e) {
        plot_error = e.what();
        say(fmt::format("  plot {} {}: not written: {}", points[c].id, channel, plot_error));
      }
    }
  }
  return plot_error;
}

std::vector<std::string> RenderStudyVideos(const Study& study,
                                           const std::vector<Condition>& points,
                                           const std::vector<StudyRun>& runs,
                                           const std::vector<std::vector<int>>& job_of,
                                           const std::string& dir,
                                           const std::function<void(const std::string&)>& say) {
  const size_t nc = study.controllers.size();
  std::vector<std::string> errors(points.size());
  for (size_t c = 0; c < points.size(); ++c) {
    std::vector<ParityInput> inputs;
    const StudyRun* first = nullptr;
    for (size_t k = 0; k < nc; ++k) {
      const int j = job_of[c][k];
      if (j < 0 || !runs[j].error.empty() || !runs[j].captured) continue;
      if (!first) first = &runs[j];
      inputs.push_back({study.controllers[k].label, &runs[j].frames, &runs[j].result.recording});
    }
    if (!first) {
      say(fmt::format("  video {}: skipped (no run with bodies to show)", points[c].id));
      continue;
    }
    const std::string path = dir + "/videos/" + points[c].id + ".mp4";
    try {
      std::filesystem::create_directories(dir + "/videos");
      const Scenario& s = first->scenario;
      const RenderResult r =
          RenderParity(first->spec, s.render,
                       RunInfo{study.name + " " + points[c].id, s.model.type, "", s.duration},
                       inputs, path, first->units);
      if (r.video.state == VideoState::kFailed) errors[c] = r.video.message;
      say(fmt::format("  video {}: {}", points[c].id, r.Summary()));
    } catch (const std::exception& e) {
      errors[c] = e.what();
      say(fmt::format("  video {}: failed: {}", points[c].id, errors[c]));
    }
  }
  return errors;
}

ordered_json StudyMetricListJson(const Study& study, const std::vector<std::string>& units) {
  ordered_json metrics = ordered_json::array();
  for (size_t i = 0; i < study.metrics.size(); ++i) {
    const std::string given = study.MetricUnitGiven(i);
    metrics.push_back({{"name", study.metrics[i]},
                       {"label", study.MetricLabel(i)},
                       {"unit", units[i]},
                       {"display_scale", study.MetricScale(i)},
                       {"display_unit", given.empty() ? units[i] : given},
                       {"better", study.MetricBetter(i)}});
  }
  return metrics;
}

ordered_json StudyMetricsJson(const Study& study, const StudyOptions& opt,
                              const StudyResult& out, const std::vector<StudyRun>& runs,
                              const std::vector<std::vector<int>>& job_of,
                              const std::vector<StudyTuned>& tuned,
                              const std::vector<std::string>& video_errors,
                              const std::string& plot_error) {
  const size_t nc = study.controllers.size();
  ordered_json j = JsonVersionFields();
  j["study"] = study.name;
  j["description"] = study.description;
  j["layout"] = study.layout;
  j["file"] = study.source_file;
  j["scenario"] = NominalScenario(study);
  j["overrides"] = opt.overrides;
  j["baseline"] = study.baseline;
  std::vector<std::string> units;
  for (size_t i = 0; i < study.metrics.size(); ++i) units.push_back(FirstMetricUnit(runs, i));
  j["metrics"] = StudyMetricListJson(study, units);
  j["plot_channels"] = study.plot_channels;
  j["axes"] = AxesJson(study);
  j["cases"] = CasesJson(study);
  ordered_json ctrls = ordered_json::array();
  for (size_t k = 0; k < nc; ++k) {
    const StudyController& c = study.controllers[k];
    ctrls.push_back({{"label", c.label},
                     {"tune", c.tune},
                     {"set", c.set},
                     {"ok", tuned[k].ok},
                     {"summary", tuned[k].summary},
                     {"error", tuned[k].error},
                     {"folder", "tune/" + PathComponent(c.label)}});
  }
  j["controllers"] = std::move(ctrls);
  size_t base = SIZE_MAX;
  for (size_t k = 0; k < nc; ++k) {
    if (study.controllers[k].label == study.baseline) base = k;
  }
  ordered_json run_list = ordered_json::array();
  for (size_t i = 0; i < out.rows.size(); ++i) {
    const StudyRow& r = out.rows[i];
    const size_t k = i % nc;
    const StudyRow* b = base == SIZE_MAX ? nullptr : &out.rows[i - k + base];
    ordered_json values = ordered_json::object(), reductions = ordered_json::object();
    for (size_t m = 0; m < study.metrics.size(); ++m) {
      if (!study.MetricShownIn(study.metrics[m], r.case_label)) continue;  // A pair's row.
      const double v = m < r.metric_values.size() ? r.metric_values[m]
                                                  : std::numeric_limits<double>::quiet_NaN();
      values[study.metrics[m]] = JsonNumber(v);
      if (b && k != base) {
        reductions[study.metrics[m]] = JsonNumber(ReductionPercent(
            m < b->metric_values.size() ? b->metric_values[m]
                                        : std::numeric_limits<double>::quiet_NaN(),
            v));
      }
    }
    ordered_json x = {{"condition", r.condition_id},
                      {"case", r.case_label},
                      {"labels", r.labels},
                      {"values", r.values},
                      {"controller", r.controller},
                      {"folder", r.folder},
                      {"status", r.metrics.status},
                      {"error", r.metrics.status == "error" ? r.metrics.classification : ""},
                      {"metrics", std::move(values)},
                      {"reduction_percent", std::move(reductions)},
                      {"missing", r.missing},
                      {"notes", r.notes}};
    const int jj = job_of[r.condition][k];
    if (jj >= 0 && runs[jj].result.diverged) {
      x["diverged_at"] = runs[jj].result.diverged_at;
      x["diverged_channel"] = runs[jj].result.diverged_channel;
    }
    run_list.push_back(std::move(x));
  }
  j["runs"] = std::move(run_list);
  if (study.render) {
    ordered_json videos = ordered_json::array();
    for (size_t c = 0; c < video_errors.size(); ++c) {
      videos.push_back({{"condition", out.rows.empty() ? "" : out.rows[c * nc].condition_id},
                        {"file", "videos/" + (out.rows.empty() ? std::string()
                                                              : out.rows[c * nc].condition_id) +
                                     ".mp4"},
                        {"error", video_errors[c]}});
    }
    j["videos"] = std::move(videos);
  }
  j["plots_error"] = plot_error;
  j["exit_code"] = out.exit_code;
  j["passed"] = out.exit_code == 0;
  j["verdicts"] = out.verdicts;
  return j;
}

}  // namespace lb
