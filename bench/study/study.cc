#include "bench/study/study.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include "bench/core/signal.h"
#include "bench/report/metrics.h"
#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/run/sweep.h"
#include "bench/scenario/scenario.h"
#include "bench/tune/tune_nctf.h"
#include "bench/tune/tune_pid.h"
#include "renders/plots.h"

namespace lb {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string CsvNum(double v) { return std::isfinite(v) ? fmt::format("{:.17g}", v) : ""; }

/// The shortest text that reads back as `v` (a TOML number).
std::string TomlValue(double v) { return fmt::format("{}", v); }

std::string ReadFile(const std::string& path, const std::string& where, const char* what) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("{}: cannot open {} '{}'", where, what, path));
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute() || base_dir.empty()) return p;
  return (fs::path(base_dir) / p).lexically_normal().string();
}

/// Last part of a normalised key path ("model.params.load_inertia_scale" -> its last part).
std::string LastPart(const std::string& normalized) {
  const size_t dot = normalized.rfind('.');
  return dot == std::string::npos ? normalized : normalized.substr(dot + 1);
}

/// A parsed `tune = "given"` file: its [controller] table as TOML text. Strict: the file holds
/// a [controller] table and nothing else.
std::string ReadGivenController(const std::string& path, const std::string& where) {
  const std::string text = ReadFile(path, where, "the controller file");
  toml::table root;
  try {
    root = toml::parse(std::string_view(text), std::string_view(path));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  const toml::node* ctrl = root.get("controller");
  if (!ctrl || !ctrl->is_table()) {
    throw ConfigError(
        fmt::format("{}: {}: expected a [controller] table (type, period, "
                    "params), as `loopbench tune` writes it",
                    where, path));
  }
  for (const auto& [k, node] : root) {
    if (k.str() != "controller") {
      throw ConfigError(
          fmt::format("{}: unknown key '{}'; a controller file holds only "
                      "[controller]",
                      WhereIs(path, node.source()), std::string(k.str())));
    }
  }
  return text;
}

/// One grid point.
struct Condition {
  std::string id;
  std::vector<std::string> labels;
  std::vector<double> values;
  std::vector<std::string> overrides;  ///< normalized key=value, one per axis.
};

std::vector<Condition> GridOf(const Study& study) {
  std::vector<Condition> points{{}};
  for (const StudyAxis& a : study.axes) {
    const std::string key = NormalizeKeyPath(a.key);
    std::vector<Condition> next;
    for (const Condition& p : points) {
      for (size_t i = 0; i < a.values.size(); ++i) {
        Condition q = p;
        q.labels.push_back(a.labels.empty() ? TomlValue(a.values[i]) : a.labels[i]);
        q.values.push_back(a.values[i]);
        q.overrides.push_back(key + "=" + TomlValue(a.values[i]));
        next.push_back(std::move(q));
      }
    }
    points = std::move(next);
  }
  for (Condition& p : points) {
    for (const std::string& l : p.labels) {
      p.id += (p.id.empty() ? "" : "__") + PathComponent(l);
    }
    if (p.id.empty()) p.id = "base";
  }
  return points;
}

/// What tuning one controller produced.
struct Tuned {
  bool ok = false;
  std::string error;    ///< Why tuning failed.
  std::string block;    ///< controller.toml text.
  std::string summary;  ///< One line for the terminal and table.md.
  ordered_json json;    ///< tune.json
};

Tuned TunePid(const StudyController& c, const Scenario& base,
              const std::function<void(const std::string&)>& say) {
  UltimateGainOptions o;
  for (const std::string& a : c.options) SetUltimateGainOption(&o, a);
  const PidRule& rule = FindPidRule(c.rule);
  int n = 0;
  const UltimateGainResult res = FindUltimateGain(base, o, [&](const UltimateGainExperiment& x) {
    say(fmt::format("experiment {:>2}: k = {:<11.6g} {:<9} decay ratio {:.4g}", ++n, x.k,
                    x.classification, x.decay_ratio));
  });
  const PidGains g = PidGainsFromRule(rule, res.ku, res.tu);
  Tuned t;
  t.block = PidControllerToml(base, res, rule, g);
  t.summary = fmt::format(
      "pid rule {}: K_u = {:.5g}, T_u = {:.5g} s -> k = {:.5g}, ti = {:.5g} s, "
      "td = {:.5g} s",
      rule.name, res.ku, res.tu, g.k, g.ti, g.td);
  t.json = PidTuneJson(base, res, rule, g);
  t.json["tune"] = "pid";
  t.json["options"] = c.options;
  return t;
}

/// The `--set` overrides of the model (model.*) also apply to the experiment: a variant of
/// the plant (e.g. model.params.shaft_stiffness=0.634, the 40 Hz stage) is identified as it
/// is controlled.
std::vector<std::string> ModelOverrides(const std::vector<std::string>& overrides) {
  std::vector<std::string> out;
  for (const std::string& o : overrides) {
    if (o.rfind("model.", 0) == 0) out.push_back(o);
  }
  return out;
}

Tuned TuneNctfController(const StudyController& c, const std::vector<std::string>& overrides,
                         const std::function<void(const std::string&)>& say) {
  NctfTuneOptions o;
  for (const std::string& a : c.options) SetNctfTuneOption(&o, a);
  ValidateNctfTuneOptions(o);
  const Scenario experiment = LoadScenario(c.experiment, ModelOverrides(overrides));
  const NctfTuneResult r = TuneNctf(experiment, o, say);
  const NctfDesign& d = r.design;
  Tuned t;
  t.block = r.controller_toml;
  t.summary = fmt::format(
      "nctf: h = {:.4g} rad/s, alpha2 = {:.4g} 1/s, K = {:.4g}, wn = {:.4g} rad/s, zeta = {:.4g} "
      "-> kp = {:.4g}, ki = {:.4g}{}",
      d.nct.h, d.alpha2, d.k, d.pi.wn, d.pi.zeta, d.pi.gains.kp, d.pi.gains.ki,
      d.has_notch
          ? fmt::format(", notch {:.4g} Hz / {:.4g} Hz", d.notch.wf / (2 * std::numbers::pi),
                        d.notch.wo / (2 * std::numbers::pi))
          : std::string());
  t.json = NctfTuneJson(experiment, o, r);
  t.json["tune"] = "nctf";
  t.json["experiment"] = c.experiment;
  t.json["options"] = c.options;
  return t;
}

/// Formats a metric for the table (NaN = "-").
std::string Cell(double v, const char* spec) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string("-");
}

std::string TableMd(const Study& study, const std::vector<Condition>& points,
                    const std::vector<StudyRow>& rows, const std::vector<Tuned>& tuned,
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
      "y(end)| of `{}` in {}. *unstable*: the run diverged or `{}` still oscillates over the last {:g} % of the "
      "run (peak-to-peak, largest rise and largest fall all above the band, {}); *not "
      "settled*: stable, but still drifting there, without a settling time, or stopped short "
      "of half the step.\n\n",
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
    std::string how = c.tune == "pid"    ? fmt::format("`tune pid`, rule {}, on the base", c.rule)
                      : c.tune == "nctf" ? fmt::format("`tune nctf` on `{}`", c.experiment)
                                         : fmt::format("given: `{}`", c.controller);
    if (!c.options.empty()) how += fmt::format(" ({})", fmt::join(c.options, ", "));
    md += fmt::format("| {} | {} | {} |\n", c.label, how,
                      tuned[k].ok ? tuned[k].summary : "tuning failed: " + tuned[k].error);
  }
  return md;
}

}  // namespace

std::vector<std::string> StudyTuneTypes() { return {"pid", "nctf", "given"}; }

void StudyController::Validate() const {
  if (label.empty()) throw ConfigError("label: must not be empty");
  if (tune == "pid") {
    FindPidRule(rule);
  } else if (tune == "nctf") {
    if (experiment.empty()) {
      throw ConfigError(fmt::format(
          "controller '{}': tune = \"nctf\" needs `experiment`, the open-loop stepwise-input "
          "experiment scenario TuneNctf runs (e.g. \"../scenarios/two_mass_step_input.toml\")",
          label));
    }
  } else if (controller.empty()) {
    throw ConfigError(fmt::format(
        "controller '{}': tune = \"given\" needs `controller`, a TOML file with a [controller] "
        "table (e.g. one written by `loopbench tune`)",
        label));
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
    const std::string l = labels.empty() ? TomlValue(values[i]) : labels[i];
    if (!seen.insert(PathComponent(l)).second) {
      throw ConfigError(fmt::format("axis '{}': label '{}' is not unique (as a folder name: {})",
                                    key, l, PathComponent(l)));
    }
  }
}

void Study::Validate() const {
  if (controllers.empty()) {
    throw ConfigError("controllers: give at least one [[controllers]] entry");
  }
  std::set<std::string> labels;
  for (size_t i = 0; i < controllers.size(); ++i) {
    const StudyController& c = controllers[i];
    if (!labels.insert(PathComponent(c.label)).second) {
      throw KeyError(fmt::format("controllers[{}].label", i), fmt::format(
          "controllers: label '{}' is not unique (as a folder name: {}); labels name the rows "
          "and the folders",
          c.label, PathComponent(c.label)));
    }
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
      throw KeyError(
          key, fmt::format("{} = '{}': expected a channel name <role>/<element>/"
                      "<quantity> with role {} (e.g. {}/load/angle)",
                      key, name, roles, std::string(1, roles[0])));
    }
  };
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


StudyMetrics ComputeStudyMetrics(const Recording& rec, bool diverged, const StudyMetricOptions& o) {
  const auto column = [&](const std::string& name, const char* what) -> const std::vector<double>& {
    const int c = rec.Find(name);
    if (c < 0) {
      std::string names;
      for (const Channel& ch : rec.channels) names += (names.empty() ? "" : ", ") + ch.name;
      throw ConfigError(
          fmt::format("study: {} channel '{}' is not recorded; recorded: {}", what, name, names));
    }
    return rec.columns[c];
  };
  const std::vector<double>& r = column(o.reference, "reference");
  const std::vector<double>& x = column(o.output, "output");
  const std::vector<double>& y = column(o.measurement, "measurement");
  const std::vector<double>& t = rec.time;
  StudyMetrics m;
  m.status = diverged ? "diverged" : "ok";
  m.resolution = EstimateResolution(y);
  const double band_si = o.oscillation_band > 0 ? o.oscillation_band
                         : m.resolution > 0     ? 5 * m.resolution
                                                : 0.02 * std::abs(o.step);
  m.band = band_si * o.display_scale;
  const size_t n = t.size();
  if (n >= 2 && !diverged) {
    m.e_ss = std::abs(r.back() - y.back()) * o.display_scale;
    std::vector<double> e(n);
    for (size_t i = 0; i < n; ++i) e[i] = r[i] - x[i];
    m.iae = Iae(t, e, {o.step_time, t.back()}) * o.display_scale;
    // Sustained oscillation: peak-to-peak, largest rise and largest fall of the output over
    // the last window.
    const double t0 = t.back() - o.oscillation_window * (t.back() - t.front());
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    double rise = 0, fall = 0;
    for (size_t i = 0; i < n; ++i) {
      if (t[i] + 1e-12 < t0) continue;
      if (std::isfinite(lo)) {
        rise = std::max(rise, x[i] - lo);
        fall = std::max(fall, hi - x[i]);
      }
      lo = std::min(lo, x[i]);
      hi = std::max(hi, x[i]);
    }
    m.peak_to_peak = (hi - lo) * o.display_scale;
    m.swing = std::min(rise, fall) * o.display_scale;
    if (o.step_time < t.back()) {
      StepInfoOptions so;
      so.step_time = o.step_time;
      so.settling_threshold =
          std::abs(o.step) > 0
              ? std::min(1.0, std::max(o.settling_threshold, o.settling_band_min / std::abs(o.step)))
              : o.settling_threshold;
      if (o.final_from_reference) so.y_final = r.back();
      try {
        const StepInfo info = ComputeStepInfo(t, x, so);
        m.overshoot = info.overshoot;
        m.settling_time = info.settling_time;
      } catch (const std::invalid_argument&) {
        // Undefined step info stays NaN.
      }
    }
  }
  if (diverged || n < 2 || !(m.swing <= m.band)) {
    m.classification = "unstable";
  } else if (!(m.peak_to_peak <= m.band) || !std::isfinite(m.settling_time) ||
             !(std::abs(x.back() - x.front()) >= 0.5 * std::abs(o.step))) {
    // Still drifting, never inside the band, or stopped short of half the step (stuck by
    // friction: MATLAB's settling time about such a final value says nothing).
    m.classification = "not settled";
  }
  return m;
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
  for (const char* section : {"controllers", "axes"}) {
    const toml::array* arr = root.get(section) ? root.get(section)->as_array() : nullptr;
    if (!arr) continue;
    for (size_t i = 0; i < arr->size(); ++i) {
      const std::string p = fmt::format("{}[{}]", section, i);
      note(p, &(*arr)[i]);
      if (const toml::table* t = (*arr)[i].as_table()) {
        for (const auto& [k, node] : *t) note(p + "." + std::string(k.str()), &node);
      }
    }
  }

  // Default channels from the reference r/E/Q.
  const ChannelName ref = SplitChannelName(s.reference);
  if (s.output.empty()) s.output = "x/" + ref.element + "/" + ref.quantity;
  if (s.measurement.empty()) s.measurement = "y/" + ref.element + "/" + ref.quantity;

  // Paths relative to the study file; they must exist.
  const auto need_file = [&](std::string* path, const std::string& key, const char* what) {
    *path = Resolve(s.base_dir, *path);
    if (!fs::is_regular_file(*path)) {
      throw ConfigError(
          fmt::format("{}: {}: cannot open {} '{}' (paths are relative to the "
                      "study file)",
                      s.Where(key), key, what, *path));
    }
  };
  need_file(&s.scenario, "scenario", "the base scenario");
  for (size_t i = 0; i < s.controllers.size(); ++i) {
    StudyController& c = s.controllers[i];
    const std::string p = fmt::format("controllers[{}]", i);
    if (c.tune == "nctf") need_file(&c.experiment, p + ".experiment", "the experiment scenario");
    if (c.tune == "given") need_file(&c.controller, p + ".controller", "the controller file");
    // Tuner options must parse now, not after other controllers have been tuned.
    try {
      if (c.tune == "pid") {
        UltimateGainOptions o;
        for (const std::string& a : c.options) SetUltimateGainOption(&o, a);
        ValidateUltimateGainOptions(o);
      } else if (c.tune == "nctf") {
        NctfTuneOptions o;
        for (const std::string& a : c.options) SetNctfTuneOption(&o, a);
        ValidateNctfTuneOptions(o);
      }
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

StudyResult RunStudy(const StudyOptions& opt) {
  const Study study = LoadStudy(opt.study_path);
  std::mutex print_mutex;
  const auto say = [&](const std::string& line) {
    if (opt.quiet) return;
    std::lock_guard<std::mutex> lock(print_mutex);
    fmt::print("{}\n", line);
    std::fflush(stdout);
  };

  // The base and every grid point load before anything runs.
  const Scenario base = LoadScenario(study.scenario, opt.overrides);
  const auto step_of = [&](const Scenario& s, const std::string& what) -> const SourceSpec& {
    const auto it = s.references.find(study.reference);
    if (it == s.references.end()) {
      std::string names;
      for (const auto& [k, v] : s.references) names += (names.empty() ? "" : ", ") + k;
      throw ConfigError(fmt::format(
          "{}: reference = '{}': {} has no such reference; its "
          "references: {}",
          study.Where("reference"), study.reference, what, names.empty() ? "(none)" : names));
    }
    if (it->second.type != "step") {
      throw ConfigError(
          fmt::format("{}: reference = '{}': must be a step (type = \"step\") in "
                      "{}, got type \"{}\"",
                      study.Where("reference"), study.reference, what, it->second.type));
    }
    if (it->second.final == it->second.initial) {
      throw ConfigError(
          fmt::format("{}: reference = '{}': the step in {} has final = initial "
                      "= {:g}; a zero step has no step response",
                      study.Where("reference"), study.reference, what, it->second.final));
    }
    return it->second;
  };
  step_of(base, "the base scenario " + study.scenario);
  const std::vector<Condition> points = GridOf(study);
  std::vector<Scenario> point_scenarios;
  for (const Condition& p : points) {
    std::vector<std::string> ov = opt.overrides;
    ov.insert(ov.end(), p.overrides.begin(), p.overrides.end());
    try {
      point_scenarios.push_back(LoadScenario(study.scenario, ov));
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("{}: axes: condition {} ({}): {}", study.Where("axes"), p.id,
                                    fmt::join(p.overrides, ", "), e.what()));
    }
    step_of(point_scenarios.back(), "condition " + p.id);
  }
  const std::string dir = opt.out_dir + "/" + study.name;
  say(fmt::format("study {}: {} ({} conditions x {} controllers, base {})", study.name,
                  study.source_file, points.size(), study.controllers.size(), study.scenario));

  // Controllers: given blocks first (a bad file is a configuration error), then the tuners,
  // each once on the nominal base, in parallel.
  const size_t nc = study.controllers.size();
  std::vector<Tuned> tuned(nc);
  std::vector<size_t> to_tune;
  for (size_t k = 0; k < nc; ++k) {
    const StudyController& c = study.controllers[k];
    if (c.tune != "given") {
      to_tune.push_back(k);
      continue;
    }
    const std::string where = study.Where(fmt::format("controllers[{}].controller", k));
    Tuned& t = tuned[k];
    t.block = ReadGivenController(c.controller, where);
    try {
      WithController(base, t.block);
    } catch (const ConfigError& e) {
      throw ConfigError(
          fmt::format("{}: controller '{}' ({}): {}", where, c.label, c.controller, e.what()));
    }
    t.ok = true;
    t.summary = "given: " + c.controller;
    t.json = {{"tune", "given"}, {"file", c.controller}};
  }
  ParallelFor(to_tune.size(), opt.jobs, [&](size_t i) {
    const size_t k = to_tune[i];
    const StudyController& c = study.controllers[k];
    const auto sayk = [&](const std::string& l) { say(fmt::format("  tune {}: {}", c.label, l)); };
    Tuned t;
    try {
      t = c.tune == "pid" ? TunePid(c, base, sayk) : TuneNctfController(c, opt.overrides, sayk);
      WithController(base, t.block);  // the block installs on the base
      t.ok = true;
    } catch (const ConfigError& e) {
      t = Tuned{};
      t.error = e.what();
      t.json = {{"tune", c.tune}, {"error", t.error}};
    }
    sayk(t.ok ? t.summary : "FAILED: " + t.error);
    tuned[k] = std::move(t);
  });
  for (size_t k = 0; k < nc; ++k) {
    const std::string td = dir + "/tune/" + PathComponent(study.controllers[k].label);
    fs::create_directories(td);
    if (tuned[k].ok) WriteFileAtomically(td + "/controller.toml", tuned[k].block);
    ordered_json j = {{"label", study.controllers[k].label}, {"ok", tuned[k].ok}};
    j.update(tuned[k].json);
    WriteFileAtomically(td + "/tune.json", j.dump(2) + "\n");
  }

  // Every grid point x tuned controller.
  struct Job {
    size_t condition, controller;
    Scenario scenario;
    std::string folder;
  };
  std::vector<Job> jobs;
  std::vector<std::vector<int>> job_of(points.size(), std::vector<int>(nc, -1));
  for (size_t c = 0; c < points.size(); ++c) {
    for (size_t k = 0; k < nc; ++k) {
      if (!tuned[k].ok) continue;
      job_of[c][k] = static_cast<int>(jobs.size());
      jobs.push_back({c, k, WithController(point_scenarios[c], tuned[k].block),
                      "runs/" + points[c].id + "/" + PathComponent(study.controllers[k].label)});
    }
  }
  // The channels the table needs must be recorded; the output's unit heads the table.
  std::string unit = study.display_unit;
  {
    const RunSetup setup = BuildRun(jobs.empty() ? base : jobs.front().scenario, "");
    std::set<std::string> recorded;
    for (const Channel& ch : setup.recorded) {
      recorded.insert(ch.name);
      if (unit.empty() && ch.name == study.output) unit = ch.unit;
    }
    for (const auto& [key, name] :
         {std::pair<const char*, std::string>{"reference", study.reference},
          {"output", study.output},
          {"measurement", study.measurement}}) {
      if (!recorded.count(name)) {
        throw ConfigError(
            fmt::format("{}: {} = '{}' is not recorded by {} (record.channels); "
                        "recorded: {}",
                        study.Where(key), key, name, study.scenario, fmt::join(recorded, ", ")));
      }
    }
  }
  std::vector<RunResult> results(jobs.size());
  std::vector<StudyMetrics> metrics(jobs.size());
  std::atomic<size_t> done{0};
  ParallelFor(jobs.size(), opt.jobs, [&](size_t i) {
    const Job& job = jobs[i];
    results[i] = RunScenario(job.scenario, "");
    Summary sum = Evaluate(job.scenario, results[i]);
    sum.run = &results[i];
    WriteRunFolder(job.scenario, sum, dir + "/" + job.folder);
    const SourceSpec& step = job.scenario.references.at(study.reference);
    StudyMetricOptions mo;
    mo.reference = study.reference;
    mo.output = study.output;
    mo.measurement = study.measurement;
    mo.step_time = step.start;
    mo.step = step.final - step.initial;
    mo.settling_threshold = study.settling_threshold;
    mo.settling_band_min = study.settling_band_min;
    mo.final_from_reference = study.final_value == "reference";
    mo.oscillation_band = study.oscillation_band;
    mo.oscillation_window = study.oscillation_window;
    mo.display_scale = study.display_scale;
    metrics[i] = ComputeStudyMetrics(results[i].recording, results[i].diverged, mo);
    const StudyMetrics& m = metrics[i];
    const std::string what =
        m.classification == "unstable"
            ? (results[i].diverged
                   ? fmt::format("unstable (diverged at {:g} s on {})", results[i].diverged_at,
                                 results[i].diverged_channel)
                   : fmt::format("unstable (peak-to-peak {:.3g} > band {:.3g} {})", m.peak_to_peak,
                                 m.band, unit))
            : fmt::format("{}overshoot {:.3g} %, settling {:.3g} s, E_ss {:.3g} {}",
                          m.classification == "not settled" ? "not settled: " : "", m.overshoot,
                          m.settling_time, m.e_ss, unit);
    say(fmt::format("[{}/{}] {} {}: {}", ++done, jobs.size(), points[job.condition].id,
                    study.controllers[job.controller].label, what));
  });

  StudyResult out;
  out.dir = dir;
  for (size_t c = 0; c < points.size(); ++c) {
    for (size_t k = 0; k < nc; ++k) {
      StudyRow row;
      row.condition = c;
      row.condition_id = points[c].id;
      row.labels = points[c].labels;
      row.values = points[c].values;
      row.controller = study.controllers[k].label;
      const int j = job_of[c][k];
      row.ran = j >= 0;
      if (row.ran) {
        row.folder = jobs[j].folder;
        row.metrics = metrics[j];
      } else {
        row.metrics.status = "not run";
        row.metrics.classification = "not run";
      }
      out.rows.push_back(std::move(row));
    }
  }
  for (size_t k = 0; k < nc; ++k) {
    if (!tuned[k].ok) out.tune_errors[study.controllers[k].label] = tuned[k].error;
  }
  out.exit_code = out.tune_errors.empty() ? 0 : 1;
  fs::create_directories(dir);

  // table.md, table.csv
  out.table_md = TableMd(study, points, out.rows, tuned, unit, base.name);
  WriteFileAtomically(dir + "/table.md", out.table_md);
  std::string csv = "condition";
  for (const StudyAxis& a : study.axes) {
    const std::string key = NormalizeKeyPath(a.key);
    csv += "," + CsvCell(key) + "," + CsvCell(key + " label");
  }
  csv +=
      ",controller,status,classification,overshoot,settling_time,e_ss,iae,peak_to_peak,swing,"
      "band,run\n";
  for (const StudyRow& r : out.rows) {
    csv += CsvCell(r.condition_id);
    for (size_t a = 0; a < study.axes.size(); ++a) {
      csv += "," + CsvNum(r.values[a]) + "," + CsvCell(r.labels[a]);
    }
    const StudyMetrics& m = r.metrics;
    csv += fmt::format(",{},{},{},{},{},{},{},{},{},{},{}\n", CsvCell(r.controller), m.status,
                       CsvCell(m.classification), CsvNum(m.overshoot), CsvNum(m.settling_time),
                       CsvNum(m.e_ss), CsvNum(m.iae), CsvNum(m.peak_to_peak), CsvNum(m.swing),
                       CsvNum(m.band), CsvCell(r.folder));
  }
  WriteFileAtomically(dir + "/table.csv", csv);

  // One comparison plot per condition: each controller's output and the reference.
  std::string plot_error;
  for (size_t c = 0; c < points.size() && !jobs.empty(); ++c) {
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
      const Recording& rec = results[j].recording;
      const int col = rec.Find(study.output);
      if (col < 0 || rec.rows() == 0) continue;
      // An unstable response would set the scale and hide the others: the y axis is then
      // fixed to 150 % of the step beyond [initial, final], the lines clipped at the frame,
      // and the legend says so.
      const SourceSpec& step = jobs[j].scenario.references.at(study.reference);
      const double span = 1.5 * std::abs(step.final - step.initial);
      const double lo = std::min(step.initial, step.final) - span;
      const double hi = std::max(step.initial, step.final) + span;
      XySeries s;
      const std::string& cls = metrics[j].classification;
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

  // study.json: the study, its controllers and every run's numbers.
  ordered_json j;
  j["study"] = study.name;
  j["description"] = study.description;
  j["file"] = study.source_file;
  j["scenario"] = study.scenario;
  j["overrides"] = opt.overrides;
  j["channels"] = {
      {"reference", study.reference}, {"output", study.output}, {"measurement", study.measurement}};
  j["units"] = {{"overshoot", "%"},   {"settling_time", "s"}, {"e_ss", unit},
                {"iae", unit + "*s"}, {"peak_to_peak", unit}, {"swing", unit},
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
  ordered_json runs = ordered_json::array();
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
    if (jj >= 0 && results[jj].diverged) {
      x["diverged_at"] = results[jj].diverged_at;
      x["diverged_channel"] = results[jj].diverged_channel;
    }
    runs.push_back(std::move(x));
  }
  j["runs"] = std::move(runs);
  j["plots_error"] = plot_error;
  j["exit_code"] = out.exit_code;
  WriteFileAtomically(dir + "/study.json", j.dump(2) + "\n");
  WriteFileAtomically(dir + "/study.toml",
                      "# The effective study (defaults written out, paths resolved).\n" +
                          TomlToString(TomlWriter::ToTable(study)));

  if (!opt.quiet) {
    fmt::print("\n{}\n", out.table_md);
    for (const auto& [label, error] : out.tune_errors) {
      fmt::print("controller {} could not be tuned: {}\n", label, error);
    }
    fmt::print("-> {}/\n", dir);
  }
  return out;
}

}  // namespace lb
