#include "bench/tune/tune_nctf.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "bench/core/error.h"
#include "bench/core/params.h"
#include "bench/core/signal.h"
#include "bench/record/recorder.h"
#include "bench/report/metrics.h"
#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/tune/tune_common.h"
#include "renders/plots.h"
#include "renders/render_error.h"

namespace lb {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// The probe step starts here (s), after a short rest at the initial position.
constexpr double kStepStart = 0.05;

std::vector<std::pair<std::string, TuneFieldPtr>> OptionFields(NctfTuneOptions* o) {
  return {{"angle", &o->angle},
          {"rate", &o->rate},
          {"command", &o->command},
          {"resonance_hz", &o->resonance_hz},
          {"notch_zeta", &o->notch_zeta},
          {"notch_pole_hz", &o->notch_pole_hz},
          {"notch_pole_zeta", &o->notch_pole_zeta},
          {"margin", &o->margin},
          {"wn", &o->wn},
          {"wn_min", &o->wn_min},
          {"wn_max", &o->wn_max},
          {"wn_points", &o->wn_points},
          {"max_overshoot", &o->max_overshoot},
          {"probe", &o->probe},
          {"probe_steps", &o->probe_steps},
          {"probe_duration", &o->probe_duration},
          {"stable_band", &o->stable_band},
          {"zeta_start", &o->zeta_start},
          {"zeta_max", &o->zeta_max}};
}

std::string Where(const Scenario& s) { return s.source_file.empty() ? s.name : s.source_file; }

double SmallestStep(const NctfTuneOptions& o) {
  double m = std::numeric_limits<double>::infinity();
  for (double s : o.probe_steps) m = std::min(m, std::abs(s));
  return m;
}

/// Column `name` of `rec`, or ConfigError naming what was recorded.
const std::vector<double>& Column(const Recording& rec, const std::string& name,
                                  const std::string& where, const std::string& key) {
  const int i = rec.Find(name);
  if (i < 0) {
    std::vector<std::string> names;
    for (const Channel& c : rec.channels) names.push_back(c.name);
    throw ConfigError(fmt::format("tune nctf on {}: {} = '{}' is not recorded; recorded: {}",
                                  where, key, name, fmt::join(names, ", ")));
  }
  return rec.columns[i];
}

/// The experiment's channels: options, else the defaults of NctfTuneOptions.
void ResolveChannels(const Recording& rec, const NctfTuneOptions& o, const std::string& where,
                     NctfTuneResult* out) {
  out->angle = o.angle;
  if (out->angle.empty()) {
    for (const Channel& c : rec.channels) {
      const ChannelName n = SplitChannelName(c.name);
      if (n.role == "y" && n.quantity == "angle") {
        out->angle = c.name;
        break;
      }
    }
    if (out->angle.empty()) {
      throw ConfigError(fmt::format(
          "tune nctf on {}: no measured angle y/<element>/angle is recorded; record it or give "
          "tune.angle",
          where));
    }
  }
  const ChannelName an = SplitChannelName(out->angle);
  if (an.role != "y") {
    throw ConfigError(fmt::format(
        "tune nctf on {}: tune.angle = '{}' must be a measurement y/<element>/<quantity>", where,
        out->angle));
  }
  out->rate = o.rate;
  if (out->rate.empty() && rec.Find("y/" + an.element + "/rate") >= 0) {
    out->rate = "y/" + an.element + "/rate";
  }
  out->command = o.command;
  if (out->command.empty()) {
    std::vector<std::string> all, same;
    for (const Channel& c : rec.channels) {
      const ChannelName n = SplitChannelName(c.name);
      if (n.role != "u") continue;
      all.push_back(c.name);
      if (n.element == an.element) same.push_back(c.name);
    }
    if (same.size() == 1) {
      out->command = same.front();
    } else if (all.size() == 1) {
      out->command = all.front();
    } else {
      throw ConfigError(fmt::format(
          "tune nctf on {}: cannot choose the command among [{}] (record u/{}/* or give "
          "tune.command)",
          where, fmt::join(all, ", "), an.element));
    }
  }
}

std::string NumberArray(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) {
    s += (i ? ", " : "") + TomlNumber(v[i]);
    if (i % 6 == 5 && i + 1 < v.size()) s += "\n  ";
  }
  return s + "]";
}

/// The `[controller]` block of the design with gains (kp, ki).
std::string ControllerToml(const Scenario& exp, const NctfTuneResult& r, const NctfDesign& d,
                           double kp, double ki, const std::string& comment) {
  const ChannelName an = SplitChannelName(r.angle);
  std::string t = comment;
  t += "[controller]\ntype = \"nctf\"\n";
  t += fmt::format("period = {}\ndelay_steps = {}\n", TomlNumber(exp.controller.period),
                   exp.controller.delay_steps);
  t += "[controller.params]\n";
  t += "nct_error = " + NumberArray(d.nct.error) + "\n";
  t += "nct_rate = " + NumberArray(d.nct.rate) + "\n";
  t += fmt::format("kp = {}\nki = {}\n", TomlNumber(kp), TomlNumber(ki));
  if (d.has_notch) {
    t += fmt::format(
        "notch_frequency = {}\nnotch_zeta = {}\nnotch_pole_frequency = {}\nnotch_pole_zeta = {}\n",
        TomlNumber(d.notch.wf / (2 * std::numbers::pi)), TomlNumber(d.notch.zeta_f),
        TomlNumber(d.notch.wo / (2 * std::numbers::pi)), TomlNumber(d.notch.zeta_o));
  } else {
    t += "notch_frequency = 0.0\n";
  }
  t += fmt::format("rate_source = \"{}\"\n", r.rate.empty() ? "difference" : "measurement");
  t += "[[controller.params.loops]]\n";
  t += fmt::format("measurement = \"{}\"\nreference = \"r/{}/{}\"\ncommand = \"{}\"\n", r.angle,
                   an.element, an.quantity, r.command);
  if (!r.rate.empty()) t += fmt::format("rate = \"{}\"\n", r.rate);
  return t;
}

/// What one closed-loop run of the design showed.
NctfProbeRun RunClosedLoop(const Scenario& s, const NctfTuneResult& r, double step,
                       double stable_band) {
  NctfProbeRun p;
  p.run = RunScenario(s, "");
  p.diverged = p.run.diverged;
  const Recording& rec = p.run.recording;
  const ChannelName an = SplitChannelName(r.angle);
  const std::vector<double>& y = Column(rec, r.angle, Where(s), "tune.angle");
  const int ix = rec.Find("x/" + an.element + "/" + an.quantity);
  const std::vector<double>& truth = ix >= 0 ? rec.columns[ix] : y;
  const size_t n = rec.rows();
  if (p.diverged || n < 4) return p;
  const double t_end = rec.time.back();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t i = 0; i < n; ++i) {
    if (rec.time[i] >= t_end - (t_end - kStepStart) / 3) {
      lo = std::min(lo, y[i]);
      hi = std::max(hi, y[i]);
    }
  }
  p.band = hi - lo;
  p.stable = std::isfinite(p.band) && p.band <= stable_band;
  StepInfoOptions so;
  so.step_time = kStepStart;
  so.y_init = 0;  // y_final: the last sample (MATLAB stepinfo)
  const StepInfo info = ComputeStepInfo(rec.time, truth, so);
  p.settling_time = info.settling_time;
  p.overshoot = info.overshoot;
  p.final_error = std::abs(step - y.back());
  std::vector<double> e(n);
  for (size_t i = 0; i < n; ++i) e[i] = step - truth[i];
  p.iae = Iae(rec.time, e, {kStepStart, t_end});
  return p;
}

/// The runs of one probe (one per step) and their worst case.
struct ProbeSet {
  std::vector<NctfProbeRun> runs;
  bool stable = true;
  double band = 0;  ///< Largest band.
  double settling_time = 0, overshoot = 0, final_error = 0, iae = 0;
};

ProbeSet RunProbeSet(const Scenario& exp, const NctfTuneResult& r, const std::string& block,
                     const NctfTuneOptions& o) {
  ProbeSet set;
  set.runs.resize(o.probe_steps.size());
  // Largest step first: it is the one most likely to fail, and one unstable step decides.
  std::vector<size_t> order(o.probe_steps.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return std::abs(o.probe_steps[a]) > std::abs(o.probe_steps[b]);
  });
  // NaN (never settles) wins the max.
  const auto worst = [](double a, double b) {
    return std::isnan(a) || std::isnan(b) ? kNaN : std::max(a, b);
  };
  for (size_t k : order) {
    const double step = o.probe_steps[k];
    const Scenario s = NctfClosedLoopScenario(exp, r, block, step, o.probe_duration);
    NctfProbeRun& p = set.runs[k];
    p = RunClosedLoop(s, r, step, r.stable_band);
    set.stable = set.stable && p.stable;
    set.band = std::max(set.band, p.band);
    set.settling_time = worst(set.settling_time, p.settling_time);
    set.overshoot = worst(set.overshoot, p.overshoot);
    set.final_error = worst(set.final_error, p.final_error);
    set.iae += p.iae;
    if (!set.stable) break;
  }
  return set;
}

}  // namespace

nlohmann::ordered_json NctfTuneJson(const Scenario& exp, const NctfTuneOptions& options,
                                const NctfTuneResult& r) {
  const NctfDesign& d = r.design;
  using nlohmann::ordered_json;
  const auto num = JsonNumber;
  nlohmann::ordered_json j;
  j["scenario"] = exp.name;
  j["file"] = exp.source_file;
  j["channels"] = {{"angle", r.angle}, {"rate", r.rate}, {"command", r.command}};
  j["u_r"] = num(r.u_r);
  j["resolution"] = num(r.resolution);
  j["resonance_hz"] = num(d.resonance_hz);
  j["average_window"] = d.average_window;
  j["nct"] = {{"h", num(d.nct.h)},         {"m", num(d.nct.m)},
              {"alpha2", num(d.alpha2)},   {"e_max", num(d.nct.e_max)},
              {"k", num(d.k)},             {"t_peak", num(d.nct.t_peak)},
              {"t_rest", num(d.nct.t_rest)}, {"final_angle", num(d.nct.final_angle)},
              {"direction", d.nct.direction}};
  if (d.has_notch) {
    j["notch"] = {{"zero_hz", num(d.notch.wf / (2 * std::numbers::pi))},
                  {"zeta_f", num(d.notch.zeta_f)},
                  {"pole_hz", num(d.notch.wo / (2 * std::numbers::pi))},
                  {"zeta_o", num(d.notch.zeta_o)},
                  {"kdc", num(d.notch.Kdc())}};
  }
  j["probe"] = {{"type", options.probe},
                {"steps", options.probe_steps},
                {"duration", num(options.probe_duration)},
                {"stable_band", num(r.stable_band)},
                {"runs", r.probes}};
  ordered_json cands = ordered_json::array();
  for (const NctfWnCandidate& c : r.candidates) {
    cands.push_back({{"wn", num(c.wn)},
                     {"ok", c.ok},
                     {"message", c.message},
                     {"zeta_prac", num(c.zeta_prac)},
                     {"zeta_min", num(c.zeta_min)},
                     {"zeta", num(c.zeta)},
                     {"kp", num(c.kp)},
                     {"ki", num(c.ki)},
                     {"settling_time", num(c.settling_time)},
                     {"overshoot", num(c.overshoot)},
                     {"final_error", num(c.final_error)},
                     {"iae", num(c.iae)}});
  }
  j["candidates"] = std::move(cands);
  if (r.design.pi.wn > 0) {
    j["design"] = {{"wn", num(d.pi.wn)},         {"zeta_prac", num(d.pi.zeta_prac)},
                   {"margin", num(d.pi.margin)}, {"zeta", num(d.pi.zeta)},
                   {"kp", num(d.pi.gains.kp)},   {"ki", num(d.pi.gains.ki)}};
  }
  return j;
}

void SetNctfTuneOption(NctfTuneOptions* options, const std::string& assignment) {
  SetTuneField(OptionFields(options), assignment, "wn=20");
}

void ValidateNctfTuneOptions(const NctfTuneOptions& o) {
  const auto bad = [](const std::string& key, double v, const std::string& want) {
    throw ConfigError(fmt::format("tune.{} = {:g}: expected {}", key, v, want));
  };
  if (!(o.margin > 0 && o.margin <= 1)) bad("margin", o.margin, "0 < margin <= 1 (0.4 = 40 %)");
  if (!(o.notch_zeta > 0)) bad("notch_zeta", o.notch_zeta, "> 0");
  if (!(o.notch_pole_hz > 0)) bad("notch_pole_hz", o.notch_pole_hz, "> 0 Hz");
  if (!(o.notch_pole_zeta > 0)) bad("notch_pole_zeta", o.notch_pole_zeta, "> 0");
  if (!(o.wn >= 0) || !std::isfinite(o.wn)) bad("wn", o.wn, ">= 0 rad/s (0 = search)");
  if (o.wn == 0) {
    if (!(o.wn_min > 0)) bad("wn_min", o.wn_min, "> 0 rad/s");
    if (!(o.wn_max >= o.wn_min) || !std::isfinite(o.wn_max)) {
      bad("wn_max", o.wn_max, fmt::format(">= tune.wn_min = {:g}", o.wn_min));
    }
    if (o.wn_points < 1 || o.wn_points > 100) bad("wn_points", o.wn_points, "1 ... 100");
  }
  if (!(o.max_overshoot >= 0)) bad("max_overshoot", o.max_overshoot, ">= 0 %");
  if (o.probe != "closed_loop" && o.probe != "linear") {
    throw ConfigError("tune.probe = '" + o.probe + "': expected closed_loop or linear");
  }
  if (o.probe_steps.empty()) {
    throw ConfigError("tune.probe_steps is empty: give at least one target step (rad)");
  }
  for (double step : o.probe_steps) {
    if (!(step != 0) || !std::isfinite(step)) {
      bad("probe_steps", step, "non-zero finite target steps (rad)");
    }
  }
  if (!(o.probe_duration > 3 * kStepStart)) {
    bad("probe_duration", o.probe_duration, fmt::format("> {:g} s", 3 * kStepStart));
  }
  if (!(o.stable_band >= 0)) bad("stable_band", o.stable_band, ">= 0 rad (0 = automatic)");
  if (!(o.zeta_start > 0)) bad("zeta_start", o.zeta_start, "> 0");
  if (!(o.zeta_max > o.zeta_start)) {
    bad("zeta_max", o.zeta_max, fmt::format("> tune.zeta_start = {:g}", o.zeta_start));
  }
}

Scenario NctfClosedLoopScenario(const Scenario& exp, const NctfTuneResult& r,
                                const std::string& controller_toml, double step,
                                double duration) {
  toml::table root = ScenarioToToml(exp);
  const double h = exp.physics.step;
  root.insert_or_assign("duration", std::ceil(duration / h - 1e-6) * h);
  toml::table block;
  try {
    block = toml::parse(controller_toml);
  } catch (const toml::parse_error& e) {
    throw ConfigError(std::string("tune nctf: the controller block does not parse: ") +
                      e.what());
  }
  root.insert_or_assign("controller", *block["controller"].as_table());
  const ChannelName an = SplitChannelName(r.angle);
  toml::table src;
  src.insert("type", "step");
  src.insert("initial", 0.0);
  src.insert("final", step);
  src.insert("start", kStepStart);
  toml::table refs;
  refs.insert(fmt::format("r/{}/{}", an.element, an.quantity), std::move(src));
  root.insert_or_assign("references", std::move(refs));
  toml::table rec;
  rec.insert("period", exp.controller.period);
  toml::array channels;
  for (const char* role : {"r", "y", "x"}) channels.push_back(fmt::format("{}/{}/*", role, an.element));
  channels.push_back("u/*");
  rec.insert("channels", std::move(channels));
  root.insert_or_assign("record", std::move(rec));
  root.insert_or_assign("report", toml::table{});
  root.insert_or_assign("sweep", toml::table{});
  if (toml::table* render = root["render"].as_table()) render->insert_or_assign("enabled", false);
  root.insert_or_assign("name", exp.name + "_nctf_closed_loop");
  root.insert_or_assign("description",
                        fmt::format("NCTF design check: {:g} rad step on the plant of {}", step,
                                    exp.name));
  Scenario s;
  try {
    s = ParseScenario(TomlToString(root), Where(exp));
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("tune nctf closed-loop run on {}: {}", Where(exp), e.what()));
  }
  s.base_dir = exp.base_dir;
  s.source_file = exp.source_file;
  return s;
}

NctfTuneResult TuneNctf(const Scenario& exp, const NctfTuneOptions& o,
                        const NctfTuneProgress& progress, NctfTuneResult* partial) {
  ValidateNctfTuneOptions(o);
  const auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  const std::string where = Where(exp);
  if (exp.controller.type != "open_loop") {
    throw ConfigError(fmt::format(
        "tune nctf on {}: controller.type = '{}': the scenario must be the open-loop "
        "stepwise-input experiment (an open_loop controller driving the command with a pulse "
        "and recording until the object is at rest, e.g. bench/scenarios/"
        "two_mass_step_input.toml); the closed-loop scenario takes the block it writes",
        where, exp.controller.type));
  }
  NctfTuneResult r;
  // Step (i): the open-loop stepwise-input experiment.
  r.experiment_run = RunScenario(exp, "");
  const RunResult& run = r.experiment_run;
  if (run.diverged) {
    throw ConfigError(fmt::format(
        "tune nctf on {}: the open-loop experiment diverged at t = {:g} s on {}: lower the "
        "stepwise input",
        where, run.diverged_at, run.diverged_channel));
  }
  const Recording& rec = run.recording;
  ResolveChannels(rec, o, where, &r);
  const std::vector<double>& u = Column(rec, r.command, where, "tune.command");
  double peak = 0;
  for (double v : u) {
    if (std::abs(v) > std::abs(peak)) peak = v;
  }
  r.u_r = peak;
  if (!(r.u_r != 0)) {
    throw ConfigError(fmt::format(
        "tune nctf on {}: the command {} is 0 throughout (u_r = 0): the experiment needs a "
        "stepwise input (e.g. a square reference of the open_loop controller)",
        where, r.command));
  }
  r.experiment.t = rec.time;
  r.experiment.angle = Column(rec, r.angle, where, "tune.angle");
  if (!r.rate.empty()) r.experiment.rate = Column(rec, r.rate, where, "tune.rate");
  r.experiment.u_r = r.u_r;
  r.resolution = EstimateResolution(r.experiment.angle);
  r.stable_band = o.stable_band > 0 ? o.stable_band
                                    : std::max(5 * r.resolution, 0.02 * SmallestStep(o));
  say(fmt::format("experiment {}: {} samples, u_r = {:g} on {}, angle {}{}, rate {}", where,
                  rec.rows(), r.u_r, r.command, r.angle,
                  r.resolution > 0 ? fmt::format(" (resolution {:.4g} rad)", r.resolution) : "",
                  r.rate.empty() ? "backward difference" : r.rate));

  NctfDesignOptions d;
  d.resonance_hz = o.resonance_hz;
  d.notch_zeta = o.notch_zeta;
  d.notch_pole_hz = o.notch_pole_hz;
  d.notch_pole_zeta = o.notch_pole_zeta;
  d.margin = o.margin;
  d.period = exp.controller.period;
  d.delay_steps = exp.controller.delay_steps;
  d.rate_from_difference = r.rate.empty();
  d.stability.zeta_start = o.zeta_start;
  d.stability.zeta_max = o.zeta_max;
  NctfDesign design;
  try {
    design = DesignNctfObject(r.experiment, d);
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    throw ConfigError(fmt::format(
        "tune nctf on {}: {}{}", where, what,
        what.find("notch_pole") != std::string::npos
            ? " (the options are tune.notch_pole_hz and tune.notch_pole_zeta)"
            : ""));
  }
  say(fmt::format(
      "resonance {:.4g} Hz, M = {}, NCT: h = {:.5g} rad/s, m = {:.5g} 1/s (alpha2 = {:.5g}), "
      "e_max = {:.4g} rad, K = h/u_r = {:.5g}",
      design.resonance_hz, design.average_window, design.nct.h, design.nct.m, design.alpha2,
      design.nct.e_max, design.k));
  if (design.has_notch) {
    say(fmt::format("notch: zeros {:.4g} Hz (zeta_f {:g}), poles {:g} Hz (zeta_o {:g}); eq. 26: "
                    "2 zeta_o omega_o = {:.4g} >= alpha2 = {:.4g}",
                    design.notch.wf / (2 * std::numbers::pi), design.notch.zeta_f,
                    design.notch.wo / (2 * std::numbers::pi), design.notch.zeta_o,
                    2 * design.notch.zeta_o * design.notch.wo, design.alpha2));
  }

  // Step (5): the practical stability limit at each candidate omega_n.
  const StabilityProbe linear = DefaultLinearProbe(design, d);
  const auto closed_loop = [&](double zeta, double wn) {
    const PiGains g = PiFromDesign(design.alpha2, design.k, zeta, wn);
    ++r.probes;
    return RunProbeSet(exp, r, ControllerToml(exp, r, design, g.kp, g.ki, ""), o).stable;
  };
  const StabilityProbe probe = o.probe == "linear" ? linear : StabilityProbe(closed_loop);
  std::vector<double> wns;
  if (o.wn > 0) {
    wns.push_back(o.wn);
  } else {
    for (int i = 0; i < o.wn_points; ++i) {
      wns.push_back(o.wn_points == 1
                        ? o.wn_min
                        : o.wn_min * std::pow(o.wn_max / o.wn_min,
                                              static_cast<double>(i) / (o.wn_points - 1)));
    }
  }
  int best = -1;
  // Preference: settled at the target (within one and a half counts, or 2 % of the step) with
  // at most max_overshoot, then settled at the target, then settled elsewhere, then the rest;
  // within each, the fastest worst-case settling (else the least IAE).
  const double at_target = std::max(1.5 * r.resolution, 0.02 * SmallestStep(o));
  const auto score = [&](const NctfWnCandidate& c) {
    if (!std::isfinite(c.settling_time)) return 3e9 + c.iae;
    if (!(c.final_error <= at_target)) return 2e9 + c.settling_time;
    return (c.overshoot <= o.max_overshoot ? 0 : 1e9) + c.settling_time;
  };
  for (double wn : wns) {
    NctfWnCandidate c;
    c.wn = wn;
    ProbeSet p;
    try {
      std::string failure;
      const PiDesign pi = PracticalPiDesign(design.alpha2, design.k, wn, probe, o.margin,
                                            d.stability, &failure);
      c.zeta_prac = pi.zeta_prac;
      c.zeta_min = pi.zeta_min;
      c.zeta = pi.zeta;
      if (!failure.empty()) throw ConfigError(failure);
      c.ok = true;
      c.kp = pi.gains.kp;
      c.ki = pi.gains.ki;
      p = RunProbeSet(exp, r, ControllerToml(exp, r, design, c.kp, c.ki, ""), o);
      c.settling_time = p.settling_time;
      c.overshoot = p.overshoot;
      c.final_error = p.final_error;
      c.iae = p.iae;
      if (!p.stable) {
        c.ok = false;
        c.message = fmt::format("the design at zeta = {:.4g} is not stable on the probe steps "
                                "(angle band {:.3g} rad)",
                                c.zeta, p.band);
      }
    } catch (const ConfigError& e) {
      c.message = e.what();
    }
    say(c.ok ? fmt::format("omega_n = {:<8.4g} zeta_prac = {:<9.4g} (stable from {:.3g}) zeta = "
                           "{:<8.4g} kp = {:<9.4g} ki = {:<9.4g} worst of the steps: settling "
                           "{:.4g} s, overshoot {:.3g} %, |e_end| {:.3g} rad",
                           c.wn, c.zeta_prac, c.zeta_min, c.zeta, c.kp, c.ki, c.settling_time,
                           c.overshoot, c.final_error)
             : fmt::format("omega_n = {:<8.4g} no design: {}", c.wn, c.message));
    r.candidates.push_back(c);
    if (c.ok && (best < 0 || score(c) < score(r.candidates[best]))) {
      best = static_cast<int>(r.candidates.size()) - 1;
      r.verify = std::move(p.runs);
    }
  }
  if (best < 0) {
    if (partial) {
      r.design = design;
      *partial = r;
    }
    throw ConfigError(
        o.wn > 0
            ? fmt::format("tune nctf on {}: no stable design at tune.wn = {:g}: {}", where, o.wn,
                          r.candidates.front().message)
            : fmt::format("tune nctf on {}: no stable design for omega_n in [tune.wn_min = {:g}, "
                          "tune.wn_max = {:g}] rad/s ({} points); see the lines above",
                          where, o.wn_min, o.wn_max, o.wn_points));
  }
  const NctfWnCandidate& c = r.candidates[best];
  design.pi.wn = c.wn;
  design.pi.zeta_prac = c.zeta_prac;
  design.pi.zeta_min = c.zeta_min;
  design.pi.margin = o.margin;
  design.pi.zeta = c.zeta;
  design.pi.gains = {c.kp, c.ki};
  r.design = design;
  const std::string comment = fmt::format(
      "# NCTF designed by `loopbench tune nctf` on {} (seed 001 ch. 8 Sec. 3):\n"
      "# experiment u_r = {:g} on {}; resonance {:.4g} Hz; moving average M = {};\n"
      "# NCT h = {:.5g} rad/s, m = {:.5g} 1/s (alpha2 = {:.5g}), K = h/u_r = {:.5g};\n"
      "# practical stability limit zeta_prac({:.4g} rad/s) = {:.4g} ({} probe: steps {:g} rad);\n"
      "# zeta = {:g} x zeta_prac = {:.4g}; kp = 2 zeta wn/(alpha2 K), ki = wn^2/(alpha2 K) "
      "(eqs. 20-21).\n",
      where, r.u_r, r.command, design.resonance_hz, design.average_window, design.nct.h,
      design.nct.m, design.alpha2, design.k, c.wn, c.zeta_prac, o.probe, fmt::join(o.probe_steps, ", "), o.margin,
      c.zeta);
  r.controller_toml = ControllerToml(exp, r, design, c.kp, c.ki, comment);
  return r;
}

int RunTuneNctf(const std::string& scenario_path, const std::vector<std::string>& overrides,
                const NctfTuneOptions& options, const std::string& out_dir) {
  namespace fs = std::filesystem;
  ValidateNctfTuneOptions(options);
  const Scenario exp = LoadScenario(scenario_path, overrides);
  fmt::print("{}: {}\n", exp.name, exp.source_file);
  fmt::print("  tune nctf: {} probe, margin {:g}, {}\n", options.probe, options.margin,
             options.wn > 0 ? fmt::format("omega_n = {:g} rad/s", options.wn)
                            : fmt::format("omega_n search {:g} ... {:g} rad/s ({} points)",
                                          options.wn_min, options.wn_max, options.wn_points));
  const std::string dir = out_dir + "/" + exp.name + "/tune_nctf";
  NctfTuneResult r;
  NctfTuneResult partial;
  try {
    r = TuneNctf(exp, options, [](const std::string& line) { fmt::print("  {}\n", line); },
                 &partial);
  } catch (const ConfigError& e) {
    // No stable design: keep what the search measured (every candidate and why it failed).
    if (!partial.candidates.empty()) {
      fs::create_directories(dir);
      nlohmann::ordered_json j = NctfTuneJson(exp, options, partial);
      j["error"] = e.what();
      WriteFileAtomically(dir + "/tune.json", j.dump(2) + "\n");
      fmt::print("  the search is in {}/tune.json\n", dir);
    }
    throw;
  }
  const NctfDesign& d = r.design;
  fmt::print("  chosen omega_n = {:.4g} rad/s, zeta = {:.4g} ({:g} x zeta_prac {:.4g}): kp = "
             "{:.5g}, ki = {:.5g} ({} closed-loop probes)\n",
             d.pi.wn, d.pi.zeta, d.pi.margin, d.pi.zeta_prac, d.pi.gains.kp, d.pi.gains.ki,
             r.probes);

  fs::create_directories(dir);
  WriteFileAtomically(dir + "/controller.toml", r.controller_toml);
  std::string csv = "error_rad,rate_rad_per_s\n";
  for (size_t i = 0; i < d.nct.error.size(); ++i) {
    csv += fmt::format("{:.10g},{:.10g}\n", d.nct.error[i], d.nct.rate[i]);
  }
  WriteFileAtomically(dir + "/nct.csv", csv);

  // The experiment as a run folder (the run TuneNctf analysed).
  const Summary exp_sum = Evaluate(exp, r.experiment_run);
  WriteRunFolder(exp, exp_sum, dir + "/experiment");

  // Verification: the chosen design's probe runs (the search ran them with these gains).
  const std::vector<NctfProbeRun>& v = r.verify;
  bool stable = true;
  double band = 0;
  std::vector<Summary> vsums;
  std::vector<std::string> vdirs;
  for (size_t k = 0; k < v.size(); ++k) {
    stable = stable && v[k].stable;
    band = std::max(band, v[k].band);
    const double step = options.probe_steps[k];
    const Scenario verify =
        NctfClosedLoopScenario(exp, r, r.controller_toml, step, options.probe_duration);
    vsums.push_back(Evaluate(verify, v[k].run));
    vdirs.push_back(fmt::format("{}/verify/step_{}", dir, k + 1));
    WriteRunFolder(verify, vsums.back(), vdirs.back());
    const NctfProbeRun& p = v[k];
    fmt::print("  verify step {} ({:g} rad): {}; settling {:.4g} s, overshoot {:.3g} %, |e_end| "
               "{:.3g} rad, angle band {:.3g} rad (stable if <= {:.3g})\n",
               k + 1, step, vsums.back().status, p.settling_time, p.overshoot, p.final_error,
               p.band, r.stable_band);
  }

  // Plots: experiment, averaged response, NCT, practical stability limit.
  std::vector<std::string> plots;
  try {
    const NctfExperiment& x = r.experiment;
    std::vector<double> rate = x.rate;
    if (rate.empty()) {
      rate.assign(x.t.size(), 0.0);
      for (size_t i = 1; i < x.t.size(); ++i) {
        rate[i] = (x.angle[i] - x.angle[i - 1]) / (x.t[i] - x.t[i - 1]);
      }
    }
    const std::string title = exp.name;
    XyPlot pa{title + ": stepwise-input experiment, load angle", "time (s)", r.angle + " (rad)",
              {{"measured", x.t, x.angle},
               {fmt::format("moving average, M = {}", d.average_window), x.t, d.angle_avg}}};
    XyPlot pr{title + ": stepwise-input experiment, rate", "time (s)",
              (r.rate.empty() ? "backward difference" : r.rate) + " (rad/s)",
              {{"measured", x.t, rate},
               {fmt::format("moving average, M = {}", d.average_window), x.t, d.rate_avg}}};
    // The deceleration part in the phase plane, and the NCT built from it.
    XySeries decel{"averaged deceleration", {}, {}, false, true};
    for (size_t i = 0; i < x.t.size(); ++i) {
      if (x.t[i] < d.nct.t_peak) continue;
      decel.x.push_back(d.nct.direction * (d.nct.final_angle - d.angle_avg[i]));
      decel.y.push_back(-d.nct.direction * d.rate_avg[i]);
    }
    XySeries lin{fmt::format("linear: alpha2 = {:.4g}, h = {:.4g}", d.alpha2, d.nct.h), {}, {},
                 true};
    for (double e : d.nct.error) {
      lin.x.push_back(e);
      lin.y.push_back(-std::min(d.alpha2 * e, d.nct.h));
    }
    XyPlot pn{title + ": nominal characteristic trajectory", "error e (rad)",
              "error rate de/dt (rad/s)",
              {decel, {"NCT table", d.nct.error, d.nct.rate}, lin}};
    XyPlot ps{title + ": practical stability limit (Fig. 7)", "omega_n (rad/s)", "zeta",
              {{"zeta_prac (stable below)", {}, {}},
               {"zeta_min (stable above)", {}, {}, true},
               {fmt::format("{:g} zeta_prac, stable", options.margin), {}, {}, false, true},
               {fmt::format("chosen: omega_n = {:.4g}, zeta = {:.3g}", d.pi.wn, d.pi.zeta),
                {d.pi.wn}, {d.pi.zeta}, false, true}},
              true};
    ps.log_y = true;
    for (const NctfWnCandidate& c : r.candidates) {
      if (!(c.zeta_prac > 0)) continue;
      ps.series[0].x.push_back(c.wn);
      ps.series[0].y.push_back(c.zeta_prac);
      ps.series[1].x.push_back(c.wn);
      ps.series[1].y.push_back(c.zeta_min);
      if (!c.ok) continue;
      ps.series[2].x.push_back(c.wn);
      ps.series[2].y.push_back(c.zeta);
    }
    for (const auto& [p, id] : {std::pair{&pa, "experiment_angle"}, std::pair{&pr, "experiment_rate"},
                                std::pair{&pn, "nct"}, std::pair{&ps, "stability_limit"}}) {
      if (p == &ps && ps.series[0].x.empty()) continue;
      for (const std::string& f : WriteXyPlot(*p, dir + "/plots", id)) plots.push_back(f);
    }
    for (size_t k = 0; k < v.size(); ++k) {
      for (const std::string& f : WritePlots(v[k].run.recording, vsums[k].units,
                                             vdirs[k] + "/plots", exp.name + " NCTF")) {
        plots.push_back(f);
      }
    }
  } catch (const RenderError& e) {
    fmt::print("  plots: skipped: {}\n", e.what());
  }

  using nlohmann::ordered_json;
  const auto num = JsonNumber;
  ordered_json j = NctfTuneJson(exp, options, r);
  ordered_json ver = ordered_json::array();
  for (size_t k = 0; k < v.size(); ++k) {
    const NctfProbeRun& p = v[k];
    ver.push_back({{"step", num(options.probe_steps[k])},
                   {"status", vsums[k].status},
                   {"stable", p.stable},
                   {"band", num(p.band)},
                   {"settling_time", num(p.settling_time)},
                   {"overshoot", num(p.overshoot)},
                   {"final_error", num(p.final_error)}});
  }
  j["verify"] = std::move(ver);
  j["plots"] = plots;
  WriteFileAtomically(dir + "/tune.json", j.dump(2) + "\n");
  fmt::print("  -> {}/\n", dir);
  if (!stable) {
    fmt::print(stderr, "tune nctf: a verification run of the design is not stable (angle band "
                       "{:.3g} rad > {:.3g})\n",
               band, r.stable_band);
    return 1;
  }
  return ExitCodeOf(vsums);
}

}  // namespace lb
