// Reading a study file (bench/study/study.h): strict TOML through Study's Serialize, key
// locations, default channels, paths relative to the study file, tuner settings and options
// checked against the tuner table.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "bench/core/error.h"
#include "bench/core/signal.h"
#include "bench/run/sweep.h"
#include "bench/study/montecarlo.h"
#include "bench/study/study_steps.h"

namespace lb {

namespace fs = std::filesystem;

std::string StudyNumber(double v) { return fmt::format("{}", v); }

std::string ResolveStudyPath(const std::string& base_dir, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute() || base_dir.empty()) return p;
  return (fs::path(base_dir) / p).lexically_normal().string();
}

/// An override syntax error of a study `set` entry without the command-line flag's name
/// (ApplyOverride words them for --set).
static std::string WithoutFlag(std::string message) {
  if (message.rfind("--set ", 0) == 0) message.erase(0, 6);
  return message;
}

std::string LastPart(const std::string& normalized) {
  const size_t dot = normalized.rfind('.');
  return dot == std::string::npos ? normalized : normalized.substr(dot + 1);
}

std::vector<Condition> GridOf(const Study& study) {
  std::vector<Condition> points;
  if (study.cases.empty()) {
    Condition c;
    c.scenario = study.scenario;
    points.push_back(std::move(c));
  } else {
    for (size_t i = 0; i < study.cases.size(); ++i) {
      Condition c;
      c.case_index = static_cast<int>(i);
      c.case_label = study.cases[i].label;
      c.scenario = study.cases[i].scenario;
      points.push_back(std::move(c));
    }
  }
  for (const StudyAxis& a : study.axes) {
    const std::string key = NormalizeKeyPath(a.key);
    std::vector<Condition> next;
    for (const Condition& p : points) {
      for (size_t i = 0; i < a.values.size(); ++i) {
        Condition q = p;
        q.labels.push_back(a.labels.empty() ? StudyNumber(a.values[i]) : a.labels[i]);
        q.values.push_back(a.values[i]);
        q.overrides.push_back(key + "=" + StudyNumber(a.values[i]));
        next.push_back(std::move(q));
      }
    }
    points = std::move(next);
  }
  for (Condition& p : points) {
    for (const std::string& l : ShownLabels(p)) {
      p.id += (p.id.empty() ? "" : "__") + PathComponent(l);
    }
    if (p.id.empty()) p.id = "base";
  }
  return points;
}

std::vector<std::string> ShownLabels(const Condition& point) {
  std::vector<std::string> out;
  if (point.case_index >= 0) out.push_back(point.case_label);
  out.insert(out.end(), point.labels.begin(), point.labels.end());
  return out;
}

std::vector<std::string> ShownTitles(const Study& study) {
  std::vector<std::string> out;
  if (!study.cases.empty()) out.push_back("Case");
  for (const StudyAxis& a : study.axes) {
    out.push_back(a.title.empty() ? LastPart(NormalizeKeyPath(a.key)) : a.title);
  }
  return out;
}

std::string NominalScenario(const Study& study) {
  if (!study.scenario.empty() || study.cases.empty()) return study.scenario;
  return study.cases.front().scenario;
}

double ReductionPercent(double baseline, double value) {
  if (!std::isfinite(baseline) || !std::isfinite(value) || baseline == 0 ||
      std::abs(baseline) < kReductionMinBaselineRatio * std::abs(value)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // Of the magnitudes: a signed metric (a final error of either sign) reads as how much
  // smaller it is; for a non-negative metric this is 100 (baseline - value) / baseline.
  return 100 * (std::abs(baseline) - std::abs(value)) / std::abs(baseline);
}

std::string ReductionCell(double baseline, double value, double scale) {
  const double pct = ReductionPercent(baseline, value);
  if (std::isfinite(pct)) return fmt::format("{:.1f}", pct);
  if (!std::isfinite(baseline) || !std::isfinite(value) || value == baseline) return "n/a";
  return fmt::format("Δ {:+.4g}", (value - baseline) * scale);
}

std::string Study::MetricLabel(size_t i) const {
  return i < metric_labels.size() && !metric_labels[i].empty() ? metric_labels[i] : metrics[i];
}
double Study::MetricScale(size_t i) const {
  return i < metric_scales.size() ? metric_scales[i] : 1.0;
}
std::string Study::MetricUnitGiven(size_t i) const {
  return i < metric_units.size() ? metric_units[i] : std::string();
}

std::string Study::MetricBetter(size_t i) const {
  if (i < metric_better.size() && !metric_better[i].empty()) return metric_better[i];
  return i < metrics.size() ? DefaultMetricBetter(metrics[i]) : "smaller";
}

std::string DefaultMetricBetter(const std::string& metric) {
  const std::string name = metric.substr(metric.find('.') + 1);
  const auto ends_with = [&](const std::string& tail) {
    return name.size() >= tail.size() &&
           name.compare(name.size() - tail.size(), tail.size(), tail) == 0;
  };
  if (ends_with("_margin") || name == "margin" || name.find("bandwidth") != std::string::npos ||
      name.find("reduction") != std::string::npos) {
    return "larger";
  }
  return "smaller";
}

int Study::PairIndex(const std::string& metric) const {
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (pairs[i].name == metric) return static_cast<int>(i);
  }
  return -1;
}

bool Study::MetricShownIn(const std::string& metric, const std::string& case_label) const {
  const int p = PairIndex(metric);
  return p < 0 || pairs[p].on == case_label;
}

Study WithPairRows(const Study& study) {
  if (study.layout != "metrics" || study.pairs.empty()) return study;
  Study out = study;
  for (const StudyPair& p : study.pairs) {
    if (std::find(out.metrics.begin(), out.metrics.end(), p.name) == out.metrics.end()) {
      out.metrics.push_back(p.name);
    }
  }
  out.metric_labels.clear();
  out.metric_scales.clear();
  out.metric_units.clear();
  out.metric_better.clear();
  for (size_t i = 0; i < out.metrics.size(); ++i) {
    const int p = out.PairIndex(out.metrics[i]);
    const bool given = i < study.metrics.size();
    if (p >= 0) {
      out.metric_labels.push_back(study.pairs[p].label);
      out.metric_scales.push_back(study.pairs[p].scale);
      out.metric_units.push_back(study.pairs[p].unit);
    } else {
      out.metric_labels.push_back(given && i < study.metric_labels.size() ? study.metric_labels[i]
                                                                          : "");
      out.metric_scales.push_back(given ? study.MetricScale(i) : 1.0);
      out.metric_units.push_back(given ? study.MetricUnitGiven(i) : "");
    }
    out.metric_better.push_back(given ? study.MetricBetter(i)
                                      : DefaultMetricBetter(out.metrics[i]));
  }
  return out;
}

std::vector<std::string> StudyTuneTypes() {
  std::vector<std::string> types = TunerNames();
  types.push_back("given");
  types.push_back("scenario");
  return types;
}

void StudyController::Validate() const {
  if (label.empty()) throw ConfigError("label: must not be empty");
  for (const auto& [key, list] :
       {std::pair<const char*, const std::vector<std::string>*>{"set", &set},
        {"tune_set", &tune_set}}) {
    for (size_t i = 0; i < list->size(); ++i) {
      toml::table scratch;  // the syntax of the override, before any scenario is read
      try {
        ApplyOverride(&scratch, (*list)[i]);
      } catch (const ConfigError& e) {
        throw KeyError(key, fmt::format("controller '{}': {}[{}]: {}", label, key, i, e.what()));
      }
    }
  }
  if (tune == "scenario") return;
  if (tune == "given") {
    if (controller.empty()) {
      throw ConfigError(
          fmt::format("controller '{}': tune = \"given\" needs `controller`, a TOML file with a "
                      "[controller] table (e.g. one written by `loopbench tune`)",
                      label));
    }
    return;
  }
  for (const TunerSetting& s : FindTuner(tune).settings) {
    const auto it = settings.find(s.key);
    if (it == settings.end() || it->second.empty()) {
      throw ConfigError(
          fmt::format("controller '{}': tune = \"{}\" needs `{}`, {}", label, tune, s.key, s.doc));
    }
    if (s.check) s.check(it->second);
  }
}

void StudyAxis::Validate() const {
  const std::string norm = NormalizeKeyPath(key);  // also checks the key's syntax first
  if (values.empty()) throw ConfigError(fmt::format("axis '{}': values must not be empty", key));
  if (!labels.empty() && labels.size() != values.size()) {
    throw ConfigError(fmt::format(
        "axis '{}': labels has {} entries but values has {}; give one label per value (or "
        "none: the values are used)",
        key, labels.size(), values.size()));
  }
  if (norm == "controller" || norm.rfind("controller.", 0) == 0) {
    throw ConfigError(fmt::format(
        "axis '{}': the [controller] block is replaced by each study controller, so a "
        "controller key cannot be an axis; vary the scenario (model, references, physics, ...)",
        key));
  }
  std::set<std::string> seen;
  for (size_t i = 0; i < values.size(); ++i) {
    const std::string l = labels.empty() ? StudyNumber(values[i]) : labels[i];
    if (!seen.insert(PathComponent(l)).second) {
      throw ConfigError(fmt::format("axis '{}': label '{}' is not unique (as a folder name: {})",
                                    key, l, PathComponent(l)));
    }
  }
}

namespace {

/// The metric list of the metrics and sweep layouts: non-empty, unique <element>.<metric>
/// names, labels/scales/units one per metric (or none), a scale other than 1 with its unit.
void ValidateMetricList(const Study& s) {
  const std::vector<std::string>& metrics = s.metrics;
  if (metrics.empty()) {
    throw KeyError("metrics",
                   "metrics: give at least one summary.json metric, e.g. "
                   "[\"body.peak_acceleration\"]");
  }
  std::set<std::string> seen;
  for (const std::string& m : metrics) {
    const size_t dot = m.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == m.size()) {
      throw KeyError("metrics", fmt::format("metrics: '{}' is not a summary.json metric name "
                                            "<element>.<metric> (e.g. body.peak_acceleration)",
                                            m));
    }
    if (!seen.insert(m).second) {
      throw KeyError("metrics", fmt::format("metrics: '{}' appears twice", m));
    }
  }
  const auto same_size = [&](const char* key, size_t n) {
    if (n != 0 && n != metrics.size()) {
      throw KeyError(key, fmt::format("{} has {} entries but metrics has {}; give one per "
                                      "metric (or none)",
                                      key, n, metrics.size()));
    }
  };
  same_size("metric_labels", s.metric_labels.size());
  same_size("metric_scales", s.metric_scales.size());
  same_size("metric_units", s.metric_units.size());
  same_size("metric_better", s.metric_better.size());
  for (size_t i = 0; i < s.metric_better.size(); ++i) {
    const std::string& b = s.metric_better[i];
    if (!b.empty() && b != "smaller" && b != "larger" && b != "none") {
      throw KeyError("metric_better",
                     fmt::format("metric_better[{}] = '{}' (metric '{}'): expected \"smaller\", "
                                 "\"larger\", \"none\" or \"\" (from the name)",
                                 i, b, metrics[i]));
    }
  }
  for (size_t i = 0; i < s.metric_scales.size(); ++i) {
    if (!(std::isfinite(s.metric_scales[i]) && s.metric_scales[i] > 0)) {
      throw KeyError("metric_scales",
                     fmt::format("metric_scales[{}] = {}: expected a finite number > 0", i,
                                 s.metric_scales[i]));
    }
    if (s.metric_scales[i] != 1 && s.MetricUnitGiven(i).empty()) {
      throw KeyError("metric_scales",
                     fmt::format("metric_scales[{}] = {:g} changes the unit of '{}': give "
                                 "its display unit in metric_units",
                                 i, s.metric_scales[i], metrics[i]));
    }
  }
}

/// The tracking and command metric names Evaluate writes (README "Metric definitions"): a
/// pair named <element>.<one of these> would collide with a run's own metric.
const std::set<std::string>& GenericMetricNames() {
  static const std::set<std::string> names = {"iae",
                                              "ise",
                                              "itae",
                                              "max_abs_error",
                                              "rms_error",
                                              "final_error",
                                              "steady_state_error",
                                              "rise_time",
                                              "settling_time",
                                              "overshoot",
                                              "undershoot",
                                              "peak",
                                              "peak_time",
                                              "model_error",
                                              "model_max_error",
                                              "tv",
                                              "u_peak",
                                              "u_rms",
                                              "saturation_fraction"};
  return names;
}

/// The [[pairs]] of the metrics layout: names <element>.<metric>, unique, not a generic
/// metric; channels <role>/<element>/<quantity>; on and off distinct case labels; a pair row
/// listed in `metrics` takes its label, scale and unit from [[pairs]] only.
void ValidatePairs(const Study& s) {
  if (s.plot_off && s.pairs.empty()) {
    throw KeyError("plot_off",
                   "plot_off = true draws the off runs of [[pairs]] on the plots of "
                   "their on case: give a [[pairs]] entry, or drop plot_off");
  }
  std::set<std::string> names;
  std::string case_labels;
  for (const StudyCase& c : s.cases) case_labels += (case_labels.empty() ? "" : ", ") + c.label;
  for (size_t i = 0; i < s.pairs.size(); ++i) {
    const StudyPair& p = s.pairs[i];
    const std::string at = fmt::format("pairs[{}]", i);
    const size_t dot = p.name.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == p.name.size()) {
      throw KeyError(at + ".name",
                     fmt::format("{}.name = '{}': expected a metric name <element>.<metric> "
                                 "(e.g. motor.noise_u_rms)",
                                 at, p.name));
    }
    if (GenericMetricNames().count(p.name.substr(dot + 1))) {
      throw KeyError(at + ".name",
                     fmt::format("{}.name = '{}' is the name of a run's own metric (README "
                                 "\"Metric definitions\"); name the difference, e.g. {}.noise_{}",
                                 at, p.name, p.name.substr(0, dot), p.name.substr(dot + 1)));
    }
    if (!names.insert(p.name).second) {
      throw KeyError(at + ".name",
                     fmt::format("{}.name = '{}' appears twice in [[pairs]]", at, p.name));
    }
    const ChannelName c = SplitChannelName(p.channel);
    if (c.element.empty() || c.quantity.empty() || c.role.size() != 1) {
      throw KeyError(at + ".channel",
                     fmt::format("{}.channel = '{}' is not a channel name "
                                 "<role>/<element>/<quantity> (e.g. u/motor/voltage)",
                                 at, p.channel));
    }
    for (const auto& [key, label] :
         {std::pair<const char*, const std::string*>{"on", &p.on}, {"off", &p.off}}) {
      bool found = false;
      for (const StudyCase& sc : s.cases) found |= sc.label == *label;
      if (!found) {
        throw KeyError(
            at + "." + key,
            fmt::format("{}.{} = '{}' is not the label of a [[cases]] entry; "
                        "labels: {}",
                        at, key, *label,
                        case_labels.empty() ? "(none: the study has no [[cases]])" : case_labels));
      }
    }
    if (p.on == p.off) {
      throw KeyError(at + ".off", fmt::format("{}: on and off are the same case '{}'; pair the "
                                              "case with the effect and the case without it",
                                              at, p.on));
    }
    // A pair's row listed in `metrics` is displayed with the pair's own label, scale, unit.
    const auto listed = std::find(s.metrics.begin(), s.metrics.end(), p.name);
    if (listed == s.metrics.end()) continue;
    const size_t m = listed - s.metrics.begin();
    const bool label_given = m < s.metric_labels.size() && !s.metric_labels[m].empty();
    const bool scale_given = m < s.metric_scales.size() && s.metric_scales[m] != 1;
    const bool unit_given = m < s.metric_units.size() && !s.metric_units[m].empty();
    if (label_given || scale_given || unit_given) {
      throw KeyError(label_given   ? "metric_labels"
                     : scale_given ? "metric_scales"
                                   : "metric_units",
                     fmt::format("metrics[{}] = '{}' is the row of {}: leave its metric_labels, "
                                 "metric_scales and metric_units entries \"\", 1, \"\" and give "
                                 "label, scale and unit in the [[pairs]] entry",
                                 m, p.name, at));
    }
  }
}

}  // namespace

void StudySweep::Validate() const {
  const std::string norm = NormalizeKeyPath(key);  // checks the key's syntax
  if (norm.empty()) throw KeyError("key", "key: must not be empty");
  if (values.empty()) throw KeyError("values", "values: give at least one value");
  std::set<std::string> seen;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw KeyError("values",
                     fmt::format("values[{}] = {}: expected a finite number", i, values[i]));
    }
    if (log_x && !(values[i] > 0)) {
      throw KeyError("values",
                     fmt::format("values[{}] = {}: log_x = true needs values > 0", i, values[i]));
    }
    if (!seen.insert(PathComponent(StudyNumber(values[i]))).second) {
      throw KeyError("values", fmt::format("values: {} appears twice", values[i]));
    }
  }
}

void Study::ValidateSweep() const {
  ValidateMetricList(*this);
  std::set<std::string> labels;
  for (size_t i = 0; i < sweep_cases.size(); ++i) {
    const StudySweepCase& c = sweep_cases[i];
    const std::string where = fmt::format("cases[{}].label", i);
    if (c.label.empty()) throw KeyError(where, "cases: label must not be empty");
    if (!labels.insert(PathComponent(c.label)).second) {
      throw KeyError(where, fmt::format("cases: label '{}' is not unique (as a folder name: {})",
                                        c.label, PathComponent(c.label)));
    }
    for (size_t k = 0; k < c.set.size(); ++k) {
      toml::table scratch;  // the syntax of the override, before any scenario is read
      try {
        ApplyOverride(&scratch, c.set[k]);
      } catch (const ConfigError& e) {
        throw KeyError(fmt::format("cases[{}].set", i),
                       fmt::format("case '{}': set[{}]: {}", c.label, k, WithoutFlag(e.what())));
      }
    }
  }
  for (size_t i = 0; i < lines.size(); ++i) {
    const StudyLine& l = lines[i];
    if (!std::isfinite(l.value)) {
      throw KeyError(fmt::format("lines[{}].value", i),
                     fmt::format("lines[{}]: value must be a finite number", i));
    }
    if (sweep.log_x && !(l.value > 0)) {
      throw KeyError(fmt::format("lines[{}].value", i),
                     fmt::format("lines[{}]: value = {} on a log_x axis must be > 0", i, l.value));
    }
    if (l.case_label.empty()) continue;
    bool found = false;
    std::string names;
    for (const StudySweepCase& c : sweep_cases) {
      found |= c.label == l.case_label;
      names += (names.empty() ? "" : ", ") + c.label;
    }
    if (!found) {
      throw KeyError(fmt::format("lines[{}].case", i),
                     fmt::format("lines[{}]: case = '{}' is not the label of a [[cases]] entry; "
                                 "labels: {} (\"\" = every case)",
                                 i, l.case_label, names.empty() ? "(none)" : names));
    }
  }
}

void Study::Validate() const {
  if (layout == "sweep") {
    ValidateSweep();
    return;
  }
  if (controllers.empty()) {
    throw ConfigError("controllers: give at least one [[controllers]] entry");
  }
  if (scenario.empty() && cases.empty()) {
    throw ConfigError(
        "missing required key 'scenario': give the base scenario, or [[cases]] entries {label, "
        "scenario} with a base scenario each");
  }
  const bool montecarlo_study = montecarlo.samples > 0;
  {
    std::set<std::string> seen;
    for (size_t i = 0; i < cases.size(); ++i) {
      if (cases[i].label.empty()) {
        throw KeyError(fmt::format("cases[{}].label", i), "cases: label must not be empty");
      }
      // Files and folders are named by PathComponent ("L<T" -> "L_lt_T").
      const std::string folder = PathComponent(cases[i].label);
      if (!seen.insert(folder).second) {
        throw KeyError(fmt::format("cases[{}].label", i),
                       fmt::format("cases: label '{}' is not unique (as a folder name: {})",
                                   cases[i].label, folder));
      }
      if (!montecarlo_study && !cases[i].montecarlo_parameters.empty()) {
        throw KeyError(fmt::format("cases[{}].montecarlo_parameters", i),
                       fmt::format("case '{}': montecarlo_parameters needs a [montecarlo] "
                                   "section (samples = N)",
                                   cases[i].label));
      }
      for (size_t k = 0; k < cases[i].set.size(); ++k) {
        toml::table scratch;  // the syntax of the override, before any scenario is read
        try {
          ApplyOverride(&scratch, cases[i].set[k]);
        } catch (const ConfigError& e) {
          throw KeyError(
              fmt::format("cases[{}].set", i),
              fmt::format("case '{}': set[{}]: {}", cases[i].label, k, WithoutFlag(e.what())));
        }
      }
    }
  }
  if (layout == "metrics") {
    ValidateMetricList(*this);
    ValidatePairs(*this);
    if (!baseline.empty()) {
      bool found = false;
      std::string labels_text;
      for (const StudyController& c : controllers) {
        found |= c.label == baseline;
        labels_text += (labels_text.empty() ? "" : ", ") + c.label;
      }
      if (!found) {
        throw KeyError("baseline",
                       fmt::format("baseline = '{}' is not the label of a [[controllers]] "
                                   "entry; labels: {}",
                                   baseline, labels_text));
      }
    }
    for (const std::string& ch : plot_channels) {
      const ChannelName c = SplitChannelName(ch);
      if (c.element.empty() || c.quantity.empty() || c.role.size() != 1) {
        throw KeyError("plot_channels",
                       fmt::format("plot_channels: '{}' is not a channel name "
                                   "<role>/<element>/<quantity> (e.g. x/body/acceleration)",
                                   ch));
      }
    }
  }
  std::set<std::string> labels;
  for (size_t i = 0; i < controllers.size(); ++i) {
    const StudyController& c = controllers[i];
    if (!labels.insert(PathComponent(c.label)).second) {
      throw KeyError(
          fmt::format("controllers[{}].label", i),
          fmt::format(
              "controllers: label '{}' is not unique (as a folder name: {}); labels name the rows "
              "and the folders",
              c.label, PathComponent(c.label)));
    }
  }
  if (montecarlo_study && !axes.empty()) {
    throw KeyError("axes",
                   "[[axes]] with [montecarlo]: the conditions of a Monte Carlo study "
                   "are its [[cases]] (each with its own set and "
                   "montecarlo_parameters); give one case per grid point instead");
  }
  std::set<std::string> keys;
  for (size_t i = 0; i < axes.size(); ++i) {
    const StudyAxis& a = axes[i];
    if (!keys.insert(NormalizeKeyPath(a.key)).second) {
      throw KeyError(fmt::format("axes[{}].key", i),
                     fmt::format("axes: key '{}' appears twice", a.key));
    }
  }
  const auto check_role = [](const char* key, const std::string& name, const char* roles) {
    if (name.empty()) return;
    const ChannelName c = SplitChannelName(name);
    if (c.element.empty() || c.quantity.empty() ||
        std::string(roles).find(c.role) == std::string::npos || c.role.size() != 1) {
      throw KeyError(key, fmt::format("{} = '{}': expected a channel name <role>/<element>/"
                                      "<quantity> with role {} (e.g. {}/load/angle)",
                                      key, name, roles, std::string(1, roles[0])));
    }
  };
  if (layout != "step") return;
  check_role("reference", reference, "r");
  check_role("output", output, "xy");
  check_role("measurement", measurement, "yx");
}

std::string Study::Where(const std::string& key) const {
  std::string k = key;
  while (true) {
    const auto it = locations.find(k);
    if (it != locations.end()) return it->second;
    size_t cut = std::string::npos;
    for (char c : {'.', '['}) {
      const size_t p = k.rfind(c);
      if (p != std::string::npos && (cut == std::string::npos || p > cut)) cut = p;
    }
    if (cut == std::string::npos || cut == 0) return source_file;
    k = k.substr(0, cut);
  }
}

std::string NormalizeKeyPath(const std::string& key) {
  std::string out;
  for (const std::string& part : SplitKeyPath(key)) {
    if (part.find('.') != std::string::npos) {
      throw ConfigError("key '" + key + "': the quoted part \"" + part +
                        "\" holds a dot, which a study axis cannot address");
    }
    out += (out.empty() ? "" : ".") + part;
  }
  return out;
}

Study ParseStudy(const std::string& text, const std::string& file) {
  toml::table root;
  try {
    root = toml::parse(std::string_view(text), std::string_view(file));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", file, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  Study s;
  s.name = fs::path(file).stem().string();
  TomlReader::ReadStruct(root, "", file, &s);
  s.source_file = file;
  s.base_dir = fs::path(file).parent_path().string();

  // Locations of keys and entries, for messages found after reading.
  const auto note = [&](const std::string& path, const toml::node* node) {
    if (node) s.locations[path] = WhereIs(file, node->source());
  };
  for (const auto& [k, node] : root) note(std::string(k.str()), &node);
  // Entries of an array of tables at `path` in `table` and their keys (one level deeper for
  // the distributions of a Monte Carlo case).
  const std::function<void(const toml::table&, const std::string&, const std::string&)> entries =
      [&](const toml::table& table, const std::string& key, const std::string& path) {
        const toml::array* arr = table.get(key) ? table.get(key)->as_array() : nullptr;
        if (!arr) return;
        for (size_t i = 0; i < arr->size(); ++i) {
          const std::string p = fmt::format("{}[{}]", path, i);
          note(p, &(*arr)[i]);
          if (const toml::table* t = (*arr)[i].as_table()) {
            for (const auto& [k, node] : *t) note(p + "." + std::string(k.str()), &node);
            if (key == "cases") entries(*t, "montecarlo_parameters", p + ".montecarlo_parameters");
          }
        }
      };
  for (const char* section : {"controllers", "axes", "cases", "lines", "pairs"}) {
    entries(root, section, section);
  }
  if (const toml::table* mc =
          root.get("montecarlo") ? root.get("montecarlo")->as_table() : nullptr) {
    for (const auto& [k, node] : *mc) note("montecarlo." + std::string(k.str()), &node);
    entries(*mc, "parameters", "montecarlo.parameters");
  }

  // Default channels from the reference r/E/Q.
  if (s.layout == "step") {
    const ChannelName ref = SplitChannelName(s.reference);
    if (s.output.empty()) s.output = "x/" + ref.element + "/" + ref.quantity;
    if (s.measurement.empty()) s.measurement = "y/" + ref.element + "/" + ref.quantity;
  }

  // Paths relative to the study file; they must exist.
  const auto need_file = [&](std::string* path, const std::string& key, const char* what) {
    *path = ResolveStudyPath(s.base_dir, *path);
    if (!fs::is_regular_file(*path)) {
      throw ConfigError(
          fmt::format("{}: {}: cannot open {} '{}' (paths are relative to the "
                      "study file)",
                      s.Where(key), key, what, *path));
    }
  };
  if (!s.scenario.empty()) need_file(&s.scenario, "scenario", "the base scenario");
  if (const toml::table* sweep = root.get("sweep") ? root.get("sweep")->as_table() : nullptr) {
    for (const auto& [k, node] : *sweep) note("sweep." + std::string(k.str()), &node);
  }
  for (size_t i = 0; i < s.sweep_cases.size(); ++i) {
    if (s.sweep_cases[i].scenario.empty()) continue;
    need_file(&s.sweep_cases[i].scenario, fmt::format("cases[{}].scenario", i),
              "the case's base scenario");
  }
  for (size_t i = 0; i < s.cases.size(); ++i) {
    need_file(&s.cases[i].scenario, fmt::format("cases[{}].scenario", i),
              "the case's base scenario");
  }
  for (size_t i = 0; i < s.controllers.size(); ++i) {
    StudyController& c = s.controllers[i];
    const std::string p = fmt::format("controllers[{}]", i);
    if (c.tune == "given") {
      need_file(&c.controller, p + ".controller", "the controller file");
      continue;
    }
    if (c.tune == "scenario") continue;
    const TunerEntry& tuner = FindTuner(c.tune);
    for (const TunerSetting& setting : tuner.settings) {
      if (!setting.scenario) continue;
      const std::string what = "the " + setting.key + " scenario";
      need_file(&c.settings[setting.key], p + "." + setting.key, what.c_str());
    }
    // Tuner options must parse now, not after other controllers have been tuned.
    try {
      tuner.check_options(c.options);
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("{}: {}.options: {}", s.Where(p + ".options"), p, e.what()));
    }
  }
  return s;
}

Study LoadStudy(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the study file", path));
  std::stringstream text;
  text << in.rdbuf();
  return ParseStudy(text.str(), path);
}

}  // namespace lb
