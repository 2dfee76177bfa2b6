// The paired-difference metrics of the metrics layout (bench/study/study.h, StudyPair): the
// checks before the runs, the values after them, and study.json's "pairs".

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "bench/core/error.h"
#include "bench/study/study_steps.h"

namespace lb {

using nlohmann::ordered_json;

namespace {

int CaseIndexOf(const Study& study, const std::string& label) {
  for (size_t i = 0; i < study.cases.size(); ++i) {
    if (study.cases[i].label == label) return static_cast<int>(i);
  }
  return -1;
}

/// The record grid of a scenario as text: what decides its record times.
std::string GridText(const Scenario& s) {
  const double record = s.record.period > 0 ? s.record.period : s.controller.period;
  return fmt::format("duration {} s, physics step {} s, controller period {} s, record period {} s",
                     s.duration, s.physics.step, s.controller.period, record);
}

}  // namespace

int PairedCondition(const Study& study, const std::vector<Condition>& points, size_t pair,
                    size_t c) {
  const StudyPair& p = study.pairs[pair];
  if (study.cases.empty() || points[c].case_label != p.on) return -1;
  const size_t per_case = points.size() / study.cases.size();  // Cases are the slowest.
  const int off = CaseIndexOf(study, p.off);
  if (off < 0) return -1;
  return static_cast<int>(off * per_case + c % per_case);
}

void CheckStudyPairs(const Study& study, const std::vector<Condition>& points,
                     const std::vector<StudyRun>& runs,
                     const std::vector<std::vector<int>>& job_of) {
  std::map<int, std::vector<std::string>> recorded;  // per run, built once
  const auto channels_of = [&](int j) -> const std::vector<std::string>& {
    auto it = recorded.find(j);
    if (it == recorded.end()) {
      std::vector<std::string> names;
      for (const Channel& ch : BuildRun(runs[j].scenario, "").recorded) names.push_back(ch.name);
      it = recorded.emplace(j, std::move(names)).first;
    }
    return it->second;
  };
  for (size_t i = 0; i < study.pairs.size(); ++i) {
    const StudyPair& p = study.pairs[i];
    for (size_t c = 0; c < points.size(); ++c) {
      const int o = PairedCondition(study, points, i, c);
      if (o < 0) continue;
      for (size_t k = 0; k < study.controllers.size(); ++k) {
        const int on = job_of[c][k], off = job_of[o][k];
        if (on < 0 || off < 0) continue;  // Not tuned: reported as such.
        for (const auto& [which, j] : {std::pair<const char*, int>{"on", on}, {"off", off}}) {
          const std::vector<std::string>& names = channels_of(j);
          if (std::find(names.begin(), names.end(), p.channel) == names.end()) {
            throw ConfigError(
                fmt::format("{}: pairs[{}].channel = '{}' is not recorded by the {} run {} "
                            "(record.channels of its scenario); recorded: {}",
                            study.Where(fmt::format("pairs[{}].channel", i)), i, p.channel, which,
                            runs[j].folder, fmt::join(names, ", ")));
          }
        }
        const std::string on_grid = GridText(runs[on].scenario);
        const std::string off_grid = GridText(runs[off].scenario);
        if (on_grid != off_grid) {
          throw ConfigError(fmt::format(
              "{}: pairs[{}] ('{}'): the on run {} and the off run {} record on different "
              "grids ({}; {}): a sample-by-sample difference needs the same duration, physics "
              "step, controller and record periods",
              study.Where(fmt::format("pairs[{}]", i)), i, p.name, runs[on].folder,
              runs[off].folder, on_grid, off_grid));
        }
      }
    }
  }
}

std::vector<std::pair<std::string, std::string>> ComputeStudyPairs(
    const Study& study, const std::vector<Condition>& points, std::vector<StudyRun>* runs,
    const std::vector<std::vector<int>>& job_of) {
  std::vector<std::pair<std::string, std::string>> failures;
  for (size_t i = 0; i < study.pairs.size(); ++i) {
    const StudyPair& p = study.pairs[i];
    const auto row = std::find(study.metrics.begin(), study.metrics.end(), p.name);
    if (row == study.metrics.end()) continue;  // WithPairRows lists every pair.
    const size_t m = row - study.metrics.begin();
    for (size_t c = 0; c < points.size(); ++c) {
      const int o = PairedCondition(study, points, i, c);
      if (o < 0) continue;
      for (size_t k = 0; k < study.controllers.size(); ++k) {
        const int on = job_of[c][k], off = job_of[o][k];
        if (on < 0) continue;
        StudyRun& r = (*runs)[on];
        const std::string where = fmt::format("{}/{}/pairs[{}]", study.name, r.folder, i);
        if (!r.error.empty()) continue;  // Its own failure is reported.
        if (off < 0 || !(*runs)[off].error.empty()) {
          r.notes.push_back(fmt::format("{}: n/a, the off run ({}) was not made", p.name, p.off));
          failures.emplace_back(where, fmt::format("{} needs the off run of case '{}', which "
                                                   "was not made",
                                                   p.name, p.off));
          continue;
        }
        if (std::find(r.summary_keys.begin(), r.summary_keys.end(), p.name) !=
            r.summary_keys.end()) {
          failures.emplace_back(where, fmt::format("pairs[{}].name = '{}' is a metric the run's "
                                                   "summary.json already has; rename the pair",
                                                   i, p.name));
          continue;
        }
        const StudyRun& partner = (*runs)[off];
        try {
          const PairValue v =
              ComputePairValue(r.result.recording, r.result.diverged, partner.result.recording,
                               partner.result.diverged, p.channel, p.statistic);
          r.metric_values[m] = v.value;
          const auto u = r.units.find(p.channel);
          r.metric_units[m] = u == r.units.end() ? std::string() : u->second;
          if (v.partial) {
            r.notes.push_back(fmt::format(
                "{}: of the common finite part ({} samples, to {:g} s): {} diverged", p.name,
                v.samples, v.samples ? r.result.recording.time[v.samples - 1] : 0.0,
                r.result.diverged && partner.result.diverged
                    ? "both runs"
                    : (r.result.diverged ? "this run" : "the off run (" + partner.folder + ")")));
          }
        } catch (const ConfigError& e) {
          failures.emplace_back(where, e.what());
        }
      }
    }
  }
  return failures;
}

ordered_json StudyPairsJson(const Study& study, const std::vector<Condition>& points,
                            const std::vector<StudyRun>& runs,
                            const std::vector<std::vector<int>>& job_of) {
  ordered_json out = ordered_json::array();
  for (size_t i = 0; i < study.pairs.size(); ++i) {
    const StudyPair& p = study.pairs[i];
    const auto row = std::find(study.metrics.begin(), study.metrics.end(), p.name);
    const size_t m = row - study.metrics.begin();
    std::string unit;
    ordered_json values = ordered_json::array();
    for (size_t c = 0; c < points.size(); ++c) {
      const int o = PairedCondition(study, points, i, c);
      if (o < 0) continue;
      for (size_t k = 0; k < study.controllers.size(); ++k) {
        const int on = job_of[c][k], off = job_of[o][k];
        if (on < 0) continue;
        const StudyRun& r = runs[on];
        const double v = m < r.metric_values.size() ? r.metric_values[m]
                                                    : std::numeric_limits<double>::quiet_NaN();
        if (unit.empty() && m < r.metric_units.size()) unit = r.metric_units[m];
        values.push_back({{"condition", points[c].id},
                          {"off_condition", points[o].id},
                          {"controller", study.controllers[k].label},
                          {"on_folder", r.folder},
                          {"off_folder", off < 0 ? std::string() : runs[off].folder},
                          {"value", JsonNumber(v)}});
      }
    }
    out.push_back({{"name", p.name},
                   {"label", p.label.empty() ? p.name : p.label},
                   {"channel", p.channel},
                   {"statistic", p.statistic},
                   {"on", p.on},
                   {"off", p.off},
                   {"unit", unit},
                   {"display_scale", p.scale},
                   {"display_unit", p.unit.empty() ? unit : p.unit},
                   {"values", std::move(values)}});
  }
  return out;
}

}  // namespace lb
