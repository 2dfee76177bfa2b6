#include "bench/run/evaluate.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "bench/core/version.h"
#include "bench/record/recorder.h"
#include "bench/report/metrics.h"
#include "bench/report/ride_metrics.h"
#include "models/registry.h"

namespace lb {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::span<const double> Col(const Recording& rec, int i) {
  return {rec.columns[i].data(), rec.columns[i].size()};
}

/// Step time of a reference: the sample before it first departs from its initial value;
/// a reference that never changes steps at the start of the record (from the initial state).
double FirstChange(const Recording& rec, int ri) {
  const auto& r = rec.columns[ri];
  for (size_t k = 1; k < r.size(); ++k) {
    if (std::abs(r[k] - r[0]) > 1e-12 * std::max(1.0, std::abs(r[0]))) return rec.time[k - 1];
  }
  return rec.time.front();
}

/// Metric values and units written together: m["iae"] = v sets "<element>.iae" and its unit.
class MetricMap {
 public:
  MetricMap(Summary* out, std::string prefix, std::string unit)
      : out_(out), prefix_(std::move(prefix)), unit_(std::move(unit)) {}
  double& operator[](const std::string& metric) {
    out_->metric_units[prefix_ + metric] = MetricUnit(metric, unit_);
    return out_->metrics[prefix_ + metric];
  }

 private:
  Summary* out_;
  std::string prefix_, unit_;
};

/// `prefix`: "<element>." names the metrics, or "<element>_<quantity>." when several tracked
/// references share the element (r/tip/x, r/tip/y, r/tip/z: tip_x.overshoot, ...).
void TrackingMetrics(const Scenario& s, const Recording& rec, const TrackingSpec& spec,
                     const std::string& prefix, Summary* out) {
  const int ri = rec.Find(spec.reference);
  const ChannelName parts = SplitChannelName(spec.reference);
  std::string output = spec.output;
  if (output.empty()) {
    output = "x/" + parts.element + "/" + parts.quantity;
    if (rec.Find(output) < 0) output = "y/" + parts.element + "/" + parts.quantity;
  }
  const int yi = rec.Find(output);
  if (ri < 0 || yi < 0 || rec.rows() < 2) return;
  const std::string& e = prefix;
  MetricMap m(out, e, rec.channels[yi].unit);
  const auto t = std::span<const double>(rec.time);
  std::vector<double> err(rec.rows());
  for (size_t k = 0; k < rec.rows(); ++k) err[k] = rec.columns[ri][k] - rec.columns[yi][k];
  m["iae"] = Iae(t, err);
  m["ise"] = Ise(t, err);
  m["itae"] = Itae(t, err);
  m["max_abs_error"] = PeakAbs(err);
  // sqrt(∫e² dt / T) over the evaluated span T (trapezoidal, as u_rms), and the signed error
  // of the last (finite) sample: the error a tracking run ends with.
  m["rms_error"] = Rms(t, err);
  m["final_error"] = err.back();
  m["steady_state_error"] =
      SteadyStateError(t, err, std::min(s.report.steady_state_window, rec.time.back()));

  double step_time = s.report.step_time >= 0 ? s.report.step_time : FirstChange(rec, ri);
  // A regulator (the reference never changes and the output starts on it, e.g. a desired
  // body acceleration of 0) has no step: its step-response figures are undefined and left out.
  const double r0 = rec.columns[ri].front(), y0 = rec.columns[yi].front();
  const double tiny = 1e-12 * std::max(1.0, std::abs(r0));
  const bool constant = std::all_of(rec.columns[ri].begin(), rec.columns[ri].end(),
                                    [&](double r) { return std::abs(r - r0) <= tiny; });
  const bool regulation = s.report.step_time < 0 && constant && std::abs(r0 - y0) <= tiny;
  if (regulation) step_time = kNaN;
  if (!std::isnan(step_time)) {
    StepInfoOptions o;
    o.step_time = step_time;
    o.settling_threshold = s.report.settling_threshold;
    o.python_control_compat = s.report.python_control_compat;
    if (s.report.final_value == "reference") o.y_final = rec.columns[ri].back();
    try {
      const StepInfo si = ComputeStepInfo(t, Col(rec, yi), o);
      m["rise_time"] = si.rise_time;
      m["settling_time"] = si.settling_time;
      m["overshoot"] = si.overshoot;
      m["undershoot"] = si.undershoot;
      m["peak"] = si.peak;
      m["peak_time"] = si.peak_time;
    } catch (const std::invalid_argument&) {
      // A record too short or non-finite (diverged): the step metrics stay undefined.
      for (const char* k : {"rise_time", "settling_time", "overshoot", "undershoot", "peak",
                            "peak_time"}) {
        m[k] = kNaN;
      }
    }
    if (spec.desired_wn > 0) {
      // y_m = y0 + (r_final - y0) (1 - (1 + wn tau) e^{-wn tau}), tau = t - step time.
      const double y0 = rec.columns[yi].front();
      const double rf = rec.columns[ri].back();
      std::vector<double> ym(rec.rows());
      for (size_t k = 0; k < rec.rows(); ++k) {
        const double tau = std::max(0.0, rec.time[k] - step_time);
        const double wt = spec.desired_wn * tau;
        ym[k] = y0 + (rf - y0) * (1 - (1 + wt) * std::exp(-wt));
      }
      m["model_error"] = ModelFollowingError(t, Col(rec, yi), ym);
      double worst = 0;
      for (size_t k = 0; k < rec.rows(); ++k) {
        worst = std::max(worst, std::abs(rec.columns[yi][k] - ym[k]));
      }
      m["model_max_error"] = worst;
    }
  }
}

void CommandMetrics(const Recording& rec, const Channel& c, Summary* out) {
  const int ui = rec.Find(c.name);
  if (ui < 0 || rec.rows() < 2) return;
  const ChannelName parts = SplitChannelName(c.name);
  const auto t = std::span<const double>(rec.time);
  MetricMap m(out, parts.element + ".", c.unit);
  m["tv"] = TotalVariation(Col(rec, ui));
  m["u_peak"] = PeakAbs(Col(rec, ui));
  m["u_rms"] = Rms(t, Col(rec, ui));
  const double limit = std::min(std::abs(c.min), std::abs(c.max));
  m["saturation_fraction"] =
      std::isfinite(limit) ? SaturationFraction(t, Col(rec, ui), limit) : 0.0;
}

bool AllFinite(const Recording& rec) {
  for (const auto& c : rec.columns) {
    for (double v : c) {
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

}  // namespace

nlohmann::ordered_json JsonVersionFields() {
  return {{"loopbench_version", LoopbenchVersion()}, {"schema_version", kJsonSchemaVersion}};
}

std::string MetricUnit(const std::string& metric, const std::string& unit) {
  const bool none = unit.empty() || unit == "-";
  const std::string u = unit.find_first_of("*/^") == std::string::npos ? unit : "(" + unit + ")";
  if (metric == "overshoot" || metric == "undershoot") return "%";
  if (metric == "rise_time" || metric == "settling_time" || metric == "peak_time") return "s";
  if (metric == "saturation_fraction") return "-";
  if (metric == "iae" || metric == "model_error") return none ? "s" : u + "*s";
  if (metric == "ise") return none ? "s" : u + "^2*s";
  if (metric == "itae") return none ? "s^2" : u + "*s^2";
  // peak, max_abs_error, rms_error, final_error, steady_state_error, model_max_error, tv,
  // u_peak, u_rms
  return unit;
}

nlohmann::ordered_json JsonNumber(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

void AddModelMetrics(const std::vector<ModelMetric>& metrics, const Recording& rec,
                     Summary* sum) {
  if (rec.rows() == 0) return;
  const std::span<const double> t(rec.time);
  for (const ModelMetric& m : metrics) {
    const int xi = rec.Find(m.channel);
    if (xi < 0) continue;
    std::span<const double> y, c;
    if (m.kind == "mean_abs_product" || (m.kind == "energy_per_cycle" && !m.channel2.empty())) {
      const int yi = rec.Find(m.channel2);
      if (yi < 0) continue;
      y = Col(rec, yi);
    }
    if (m.kind == "energy_per_cycle") {
      const int ci = rec.Find(m.cycle);
      if (ci < 0) continue;
      c = Col(rec, ci);
    }
    // + 0.0 turns a -0 (a scaled max of 0, e.g. a compression written as -max(x)) into 0.
    sum->metrics[m.name] = ComputeModelMetric(m, t, Col(rec, xi), y, c) + 0.0;
    sum->metric_units[m.name] = m.unit;
  }
}

Summary Evaluate(const Scenario& s, const RunResult& run) {
  Summary sum;
  sum.run = &run;
  sum.real_time_factor = run.wall_time_s > 0 ? run.simulated_s / run.wall_time_s : 0;
  const Recording& rec = run.recording;
  for (const Channel& c : rec.channels) sum.units[c.name] = c.unit;

  // Metrics are computed on the finite part of the record (a diverged run keeps its rows).
  // (Only a diverged run's record is copied: its last row holds the non-finite value.)
  Recording trimmed;
  const bool trim = run.diverged && rec.rows() > 0 && !AllFinite(rec);
  if (trim) {
    trimmed = rec;
    trimmed.time.pop_back();
    for (auto& c : trimmed.columns) c.pop_back();
  }
  const Recording& finite = trim ? trimmed : rec;
  std::vector<TrackingSpec> tracking = s.report.tracking;
  if (tracking.empty()) {
    for (const auto& [name, spec] : s.references) tracking.push_back({name, "", 0});
  }
  std::map<std::string, int> per_element;
  for (const TrackingSpec& t : tracking) ++per_element[SplitChannelName(t.reference).element];
  for (const TrackingSpec& t : tracking) {
    const ChannelName parts = SplitChannelName(t.reference);
    const std::string prefix = per_element[parts.element] > 1
                                   ? parts.element + "_" + parts.quantity + "."
                                   : parts.element + ".";
    TrackingMetrics(s, finite, t, prefix, &sum);
  }
  for (const Channel& c : rec.channels) {
    if (SplitChannelName(c.name).role == "u") CommandMetrics(finite, c, &sum);
  }
  // The model's own metrics (e.g. the quarter car's ride and road-holding figures).
  for (const ModelEntry& entry : ModelRegistry()) {
    if (entry.name != s.model.type || !entry.metrics) continue;
    AddModelMetrics(entry.metrics(s.model.params), finite, &sum);
  }

  bool all_passed = true;
  for (const CheckSpec& c : s.report.checks) {
    CheckResult r;
    r.metric = c.metric;
    r.min = c.min;
    r.max = c.max;
    r.name = fmt::format("{} in [{:g}, {:g}]", c.metric, c.min, c.max);
    const auto it = sum.metrics.find(c.metric);
    r.value = it == sum.metrics.end() ? kNaN : it->second;
    r.passed = !run.diverged && std::isfinite(r.value) && r.value >= c.min && r.value <= c.max;
    all_passed &= r.passed;
    sum.checks.push_back(r);
  }
  sum.status = run.diverged ? "diverged" : (all_passed ? "ok" : "failed_checks");
  return sum;
}

std::string SummaryJson(const Summary& sum) {
  using nlohmann::ordered_json;
  const auto num = JsonNumber;
  ordered_json j = JsonVersionFields();
  const RunResult& run = *sum.run;
  j["status"] = sum.status;
  j["engine"] = run.engine_description;
  j["engine_name"] = run.engine;
  if (run.diverged) {
    j["diverged_at"] = run.diverged_at;
    j["diverged_channel"] = run.diverged_channel;
  }
  j["wall_time_s"] = run.wall_time_s;
  j["real_time_factor"] = sum.real_time_factor;
  j["simulated_time_s"] = run.simulated_s;
  j["physics_steps"] = run.steps;
  ordered_json metrics = ordered_json::object();
  for (const auto& [k, v] : sum.metrics) metrics[k] = num(v);
  j["metrics"] = metrics;
  ordered_json metric_units = ordered_json::object();
  for (const auto& [k, v] : sum.metric_units) metric_units[k] = v;
  j["metric_units"] = metric_units;
  ordered_json checks = ordered_json::array();
  for (const CheckResult& c : sum.checks) {
    checks.push_back({{"name", c.name}, {"metric", c.metric}, {"value", num(c.value)},
                      {"limit", {{"min", num(c.min)}, {"max", num(c.max)}}},
                      {"passed", c.passed}});
  }
  j["checks"] = checks;
  ordered_json units = ordered_json::object();
  units["time"] = "s";
  for (const Channel& c : run.recording.channels) units[c.name] = c.unit;
  j["units"] = units;
  if (!sum.render.is_null()) j["render"] = sum.render;
  return j.dump(2) + "\n";
}

void WriteRunFolder(const Scenario& s, const Summary& sum, const std::string& dir) {
  std::filesystem::create_directories(dir);
  Scenario effective = s;
  effective.physics.engine = sum.run->engine;
  WriteFileAtomically(dir + "/scenario.toml",
                      "# Effective scenario of this run: every default written out.\n" +
                          TomlToString(ScenarioToToml(effective)) + "\n");
  WriteCsv(sum.run->recording, dir + "/signals.csv");
  WriteFileAtomically(dir + "/summary.json", SummaryJson(sum));
}

std::string OneLineResult(const Summary& sum) {
  const RunResult& run = *sum.run;
  std::string line = fmt::format("{:<10} {:<13}", run.engine, sum.status);
  if (run.diverged) {
    line += fmt::format(" at t = {:.6g} s on {}", run.diverged_at, run.diverged_channel);
  }
  int shown = 0;
  for (const char* key : {"overshoot", "settling_time", "iae"}) {
    for (const auto& [k, v] : sum.metrics) {
      if (shown >= 4) break;
      if (k.size() > std::strlen(key) && k.substr(k.size() - std::strlen(key)) == key &&
          k[k.size() - std::strlen(key) - 1] == '.') {
        line += fmt::format("  {}={:.4g}", k, v);
        ++shown;
      }
    }
  }
  int failed = 0;
  for (const CheckResult& c : sum.checks) failed += !c.passed;
  if (!sum.checks.empty()) {
    line += fmt::format("  checks {}/{}", sum.checks.size() - failed, sum.checks.size());
  }
  line += fmt::format("  wall {:.3f} s  RTF {:.3g}", run.wall_time_s, sum.real_time_factor);
  return line;
}

void JudgeRun(const Summary& sum, const std::string& where, Verdicts* v) {
  const RunResult& run = *sum.run;
  if (run.diverged) {
    v->Fail(where, fmt::format("diverged at t = {:.6g} s on {}", run.diverged_at,
                               run.diverged_channel));
  } else {
    std::vector<std::string> failed;
    for (const CheckResult& c : sum.checks) {
      if (!c.passed) failed.push_back(fmt::format("{} (value {:.6g})", c.name, c.value));
    }
    v->Judge(failed.empty(), where, fmt::format("failed checks: {}", fmt::join(failed, ", ")));
  }
  if (!sum.render.is_object()) return;
  const std::string video = sum.render.value("video", std::string());
  if (!video.empty() && video != "skipped") {
    v->Judge(video == "ok", where,
             "video failed: " + sum.render.value("video_message", std::string()));
  }
  if (sum.render.contains("plots_error")) {
    v->Fail(where, "plots failed: " + sum.render.value("plots_error", std::string()));
  }
}

}  // namespace lb
