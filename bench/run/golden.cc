#include "bench/run/golden.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <optional>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <fnmatch.h>
#include <unistd.h>

#include "bench/core/error.h"
#include "bench/core/params.h"
#include "bench/core/version.h"
#include "bench/report/tube.h"
#include "bench/run/evaluate.h"
#include "renders/plots.h"
#include "renders/render_error.h"

#ifndef LB_BUILD_TYPE
#define LB_BUILD_TYPE "unknown"
#endif

namespace lb {
namespace fs = std::filesystem;

namespace {

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot be read (missing reference; run `loopbench bless`)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// y(t) linearly interpolated at `x` (t non-decreasing, x within [t.front(), t.back()]).
double Interpolate(const std::vector<double>& t, const std::vector<double>& y, double x) {
  auto hi = std::upper_bound(t.begin(), t.end(), x);
  if (hi == t.begin()) return y.front();
  if (hi == t.end()) return y.back();
  const size_t i = static_cast<size_t>(hi - t.begin());
  const double t0 = t[i - 1], t1 = t[i];
  if (t1 <= t0) return y[i];
  const double a = (x - t0) / (t1 - t0);
  return y[i - 1] + a * (y[i] - y[i - 1]);
}

/// max |y_b(t) - y_a(t)| over the times of a that lie within b's range, and where.
std::pair<double, double> MaxInterpolatedDifference(const std::vector<double>& t_a,
                                                    const std::vector<double>& y_a,
                                                    const std::vector<double>& t_b,
                                                    const std::vector<double>& y_b) {
  double worst = 0, at = NAN;
  if (t_b.empty()) return {NAN, NAN};
  for (size_t k = 0; k < t_a.size(); ++k) {
    if (t_a[k] < t_b.front() || t_a[k] > t_b.back()) continue;
    const double d = std::fabs(Interpolate(t_b, y_b, t_a[k]) - y_a[k]);
    if (std::isnan(d)) return {INFINITY, t_a[k]};
    if (std::isnan(at) || d > worst) {
      worst = d;
      at = t_a[k];
    }
  }
  return {worst, at};
}

template <class T>
T Field(const nlohmann::json& j, const char* key, const std::string& path) {
  if (!j.contains(key)) throw ConfigError(fmt::format("{}: missing field \"{}\"", path, key));
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw ConfigError(fmt::format("{}: field \"{}\" has the wrong type ({})", path, key,
                                  j.at(key).type_name()));
  }
}

ReferenceInfo ParseInfo(const std::string& path) {
  const std::string text = ReadBytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: not valid JSON ({}); re-bless the reference", path,
                                  e.what()));
  }
  if (!j.is_object()) throw ConfigError(path + ": not a JSON object; re-bless the reference");
  ReferenceInfo r;
  r.loopbench_version = Field<std::string>(j, "loopbench_version", path);
  r.scenario = Field<std::string>(j, "scenario", path);
  r.engine = Field<std::string>(j, "engine", path);
  r.engine_description = Field<std::string>(j, "engine_description", path);
  r.build_type = Field<std::string>(j, "build_type", path);
  r.scenario_hash = Field<std::string>(j, "scenario_hash", path);
  r.date = Field<std::string>(j, "date", path);
  r.tolerance = Field<double>(j, "tolerance", path);
  r.recorded_rows = Field<std::size_t>(j, "recorded_rows", path);
  r.stored_rows = Field<std::size_t>(j, "stored_rows", path);
  r.decimation = Field<std::size_t>(j, "decimation", path);
  r.max_rows = Field<std::size_t>(j, "max_rows", path);
  r.csv_hash = Field<std::string>(j, "csv_hash", path);
  if (!(r.tolerance > 0) || r.decimation < 1) {
    throw ConfigError(fmt::format("{}: tolerance must be > 0 and decimation >= 1 (got {}, {})",
                                  path, r.tolerance, r.decimation));
  }
  return r;
}

nlohmann::ordered_json InfoJson(const ReferenceInfo& r) {
  nlohmann::ordered_json j = JsonVersionFields();
  j["loopbench_version"] = r.loopbench_version;
  j["scenario"] = r.scenario;
  j["engine"] = r.engine;
  j["engine_description"] = r.engine_description;
  j["build_type"] = r.build_type;
  j["scenario_hash"] = r.scenario_hash;
  j["date"] = r.date;
  j["tolerance"] = r.tolerance;
  j["recorded_rows"] = r.recorded_rows;
  j["stored_rows"] = r.stored_rows;
  j["decimation"] = r.decimation;
  j["max_rows"] = r.max_rows;
  j["csv_hash"] = r.csv_hash;
  return j;
}

/// File-name-safe form of a channel name: '/' and other non-alphanumerics become '_'.
std::string SafeName(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
  }
  return out;
}

std::string Number(double v) {
  return std::isfinite(v) ? fmt::format("{:.4g}", v) : std::string("-");
}

}  // namespace

std::string Fnv1a64Hex(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

std::string ScenarioHash(const Scenario& scenario, const std::string& engine) {
  Scenario s = scenario;
  s.physics.engine = engine;
  toml::table t = ScenarioToToml(s);
  t.erase("render");
  return Fnv1a64Hex(TomlToString(t));
}

std::string DefaultReferenceDir(const std::string& scenario_dir) {
  if (const char* env = std::getenv("LOOPBENCH_REFERENCES"); env != nullptr && *env != '\0') {
    return env;
  }
  return (fs::path(scenario_dir) / ".." / "references").lexically_normal().string();
}

std::string ReferenceCsvPath(const std::string& dir, const std::string& scenario,
                             const std::string& engine) {
  return dir + "/" + scenario + "/" + engine + ".csv";
}

std::string ReferenceJsonPath(const std::string& dir, const std::string& scenario,
                              const std::string& engine) {
  return dir + "/" + scenario + "/" + engine + ".json";
}

Recording DecimateRows(const Recording& rec, std::size_t max_rows, std::size_t* k_out) {
  const std::size_t rows = rec.rows();
  const std::size_t k = std::max<std::size_t>(1, (rows + max_rows - 1) / std::max<std::size_t>(1, max_rows));
  Recording out;
  out.channels = rec.channels;
  out.columns.resize(rec.columns.size());
  for (std::size_t r = 0; r < rows; r += k) {
    out.time.push_back(rec.time[r]);
    for (std::size_t c = 0; c < rec.columns.size(); ++c) out.columns[c].push_back(rec.columns[c][r]);
  }
  if (rows > 0 && (rows - 1) % k != 0) {  // keep the last row: the reference spans the run
    out.time.push_back(rec.time.back());
    for (std::size_t c = 0; c < rec.columns.size(); ++c) out.columns[c].push_back(rec.columns[c].back());
  }
  if (k_out) *k_out = k;
  return out;
}

StoredReference ReadReference(const std::string& dir, const std::string& scenario,
                              const std::string& engine) {
  StoredReference ref;
  ref.csv_path = ReferenceCsvPath(dir, scenario, engine);
  ref.json_path = ReferenceJsonPath(dir, scenario, engine);
  if (!fs::exists(ref.json_path)) {
    throw ConfigError(fmt::format("{}: missing (no reference of scenario '{}' on engine '{}'; "
                                  "run `loopbench bless` to create it)",
                                  ref.json_path, scenario, engine));
  }
  if (!fs::exists(ref.csv_path)) {
    throw ConfigError(fmt::format("{}: missing (its sidecar {} exists; re-bless the reference)",
                                  ref.csv_path, ref.json_path));
  }
  ref.info = ParseInfo(ref.json_path);
  const std::string bytes = ReadBytes(ref.csv_path);
  if (Fnv1a64Hex(bytes) != ref.info.csv_hash) {
    throw ConfigError(fmt::format(
        "{}: content hash {} is not the {} its sidecar {} records (the file was edited, "
        "truncated or replaced without its sidecar); re-bless the reference",
        ref.csv_path, Fnv1a64Hex(bytes), ref.info.csv_hash, ref.json_path));
  }
  ref.recording = ReadCsv(ref.csv_path);
  if (ref.recording.rows() != ref.info.stored_rows) {
    throw ConfigError(fmt::format("{}: {} rows, its sidecar {} says {}", ref.csv_path,
                                  ref.recording.rows(), ref.json_path, ref.info.stored_rows));
  }
  if (ref.recording.rows() < 2) {
    throw ConfigError(ref.csv_path + ": fewer than 2 rows; re-bless the reference");
  }
  for (std::size_t r = 0; r < ref.recording.rows(); ++r) {
    bool finite = std::isfinite(ref.recording.time[r]);
    for (const auto& col : ref.recording.columns) finite &= std::isfinite(col[r]);
    if (!finite || (r > 0 && ref.recording.time[r] < ref.recording.time[r - 1])) {
      throw ConfigError(fmt::format("{}: row {} (line {}) is not finite or goes back in time; "
                                    "a reference holds a complete run",
                                    ref.csv_path, r + 1, r + 2));
    }
  }
  return ref;
}

std::vector<std::string> StoredEngines(const std::string& dir, const std::string& scenario) {
  std::vector<std::string> out;
  std::error_code ec;
  const fs::path folder = fs::path(dir) / scenario;
  if (!fs::is_directory(folder, ec)) return out;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".json") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

PreparedReference PrepareReference(const std::string& dir, const Scenario& scenario,
                                   const RunResult& run) {
  if (run.diverged) {
    throw ConfigError(fmt::format("{} on {}: the run diverged at t = {:g} s ({}); a diverged "
                                  "run is not blessed",
                                  scenario.name, run.engine, run.diverged_at,
                                  run.diverged_channel));
  }
  PreparedReference p;
  p.csv_path = ReferenceCsvPath(dir, scenario.name, run.engine);
  p.json_path = ReferenceJsonPath(dir, scenario.name, run.engine);
  // The earlier reference, if any reads: for the change report.
  std::optional<StoredReference> old;
  p.had_previous = fs::exists(p.json_path);
  if (p.had_previous) {
    try {
      old = ReadReference(dir, scenario.name, run.engine);
      p.previous_scenario_hash = old->info.scenario_hash;
      p.previous_date = old->info.date;
    } catch (const ConfigError& e) {
      old.reset();
      p.previous_error = e.what();
    }
  }
  ReferenceInfo& info = p.info;
  info.loopbench_version = LoopbenchVersion();
  info.scenario = scenario.name;
  info.engine = run.engine;
  info.engine_description = run.engine_description;
  info.build_type = LB_BUILD_TYPE;
  info.scenario_hash = ScenarioHash(scenario, run.engine);
  info.date = UtcNow();
  info.tolerance = scenario.report.regression_tolerance;
  info.recorded_rows = run.recording.rows();
  info.max_rows = kMaxReferenceRows;
  p.stored = DecimateRows(run.recording, kMaxReferenceRows, &info.decimation);
  info.stored_rows = p.stored.rows();

  const Recording& stored = p.stored;
  for (std::size_t c = 0; c < stored.channels.size(); ++c) {
    ChannelChange ch;
    ch.channel = stored.channels[c].name;
    ch.unit = stored.channels[c].unit;
    ch.at_time = NAN;
    const int oi = old ? old->recording.Find(ch.channel) : -1;
    if (!old) {
      ch.status = "new";
    } else if (oi < 0) {
      ch.status = "added";
    } else {
      const auto [d, at] = MaxInterpolatedDifference(old->recording.time, old->recording.columns[oi],
                                                     stored.time, stored.columns[c]);
      ch.max_abs_difference = d;
      ch.at_time = at;
      ch.status = d == 0 && old->recording.rows() == stored.rows() ? "unchanged" : "changed";
    }
    p.changes.push_back(ch);
  }
  if (old) {
    for (const Channel& oc : old->recording.channels) {
      if (stored.Find(oc.name) < 0) p.changes.push_back({oc.name, oc.unit, "removed", NAN, NAN});
    }
  }
  return p;
}

void CommitReference(PreparedReference* p) {
  fs::create_directories(fs::path(p->csv_path).parent_path());
  // Both files beside their targets first, then renamed: the CSV, then its sidecar.
  const std::string pid = std::to_string(getpid());
  const std::string csv_new = p->csv_path + ".new-" + pid;
  const std::string json_new = p->json_path + ".new-" + pid;
  WriteCsv(p->stored, csv_new);
  p->info.csv_hash = Fnv1a64Hex(ReadBytes(csv_new));
  WriteFileAtomically(json_new, InfoJson(p->info).dump(2) + "\n");
  fs::rename(csv_new, p->csv_path);
  fs::rename(json_new, p->json_path);
}

std::vector<ChannelChange> WriteReference(const std::string& dir, const Scenario& scenario,
                                          const RunResult& run) {
  PreparedReference p = PrepareReference(dir, scenario, run);
  CommitReference(&p);
  return p.changes;
}

std::pair<double, int> RegressionTolerance::For(const std::string& channel) const {
  for (std::size_t i = 0; i < rules.size(); ++i) {
    for (const std::string& pattern : rules[i].channels) {
      if (fnmatch(pattern.c_str(), channel.c_str(), 0) == 0) {
        return {rules[i].tolerance, static_cast<int>(i)};
      }
    }
  }
  return {overall, -1};
}

std::string RegressionTolerance::Describe() const {
  std::string out = fmt::format("{:g}", overall);
  for (const RegressionChannelTolerance& r : rules) {
    out += fmt::format("; {}: {:g}", fmt::join(r.channels, ", "), r.tolerance);
  }
  return out;
}

EngineRegression CompareWithStored(const StoredReference& ref, const RunResult& run,
                                   const std::string& scenario_hash,
                                   const RegressionTolerance& tolerance) {
  EngineRegression er;
  er.engine = run.engine;
  er.reference = ref.info;
  er.reference_csv = ref.csv_path;
  er.diverged = run.diverged;
  er.diverged_at = run.diverged_at;
  const Recording& test = run.recording;
  const Recording& rr = ref.recording;
  std::vector<std::string> missing_in_run, missing_in_ref;
  for (const Channel& c : rr.channels) {
    if (test.Find(c.name) < 0) missing_in_run.push_back(c.name);
  }
  for (const Channel& c : test.channels) {
    if (rr.Find(c.name) < 0) missing_in_ref.push_back(c.name);
  }
  if (!missing_in_run.empty()) {
    throw ConfigError(fmt::format(
        "{}: reference channel(s) {} are not recorded by the {} run (the model or controller "
        "changed its channels; re-bless the reference if that is intended)",
        ref.csv_path, fmt::join(missing_in_run, ", "), run.engine));
  }
  if (!missing_in_ref.empty()) {
    throw ConfigError(fmt::format(
        "{}: the {} run records channel(s) {} that the reference lacks (re-bless the reference "
        "if the new channels are intended)",
        ref.csv_path, run.engine, fmt::join(missing_in_ref, ", ")));
  }
  if (test.rows() == 0) {
    throw ConfigError(fmt::format("{}: the {} run recorded no rows", ref.csv_path, run.engine));
  }
  const double range = rr.time.back() - rr.time.front();
  const double slack = 1e-9 * std::max(1.0, std::fabs(range));
  const bool start_differs = std::fabs(test.time.front() - rr.time.front()) > slack;
  const bool end_differs = !run.diverged && std::fabs(test.time.back() - rr.time.back()) > slack;
  if (start_differs || end_differs) {
    // The same grid has the reference's second stored row (recorded row k) at the run's row k;
    // another [record] period or [physics] step moves it (and usually the end with it).
    const std::size_t k = ref.info.decimation;
    const bool grid_differs =
        test.rows() < 2 || test.rows() <= k || std::fabs(test.time[k] - rr.time[1]) > slack;
    const std::string why =
        grid_differs
            ? fmt::format("the recording grid changed: the reference was recorded every {:.6g} s, "
                          "the run every {:.6g} s: [record] period or [physics] step changed?",
                          (rr.time[1] - rr.time[0]) / static_cast<double>(k),
                          test.rows() >= 2 ? test.time[1] - test.time[0] : NAN)
            : std::string("the same recording grid: duration changed?");
    throw ConfigError(fmt::format(
        "{}: time ranges differ: reference {:g} .. {:g} s, {} run {:g} .. {:g} s ({} re-bless "
        "the reference if intended)",
        ref.csv_path, rr.time.front(), rr.time.back(), run.engine, test.time.front(),
        test.time.back(), why));
  }
  if (scenario_hash != ref.info.scenario_hash) {
    er.warnings.push_back(fmt::format(
        "scenario hash {} differs from the blessed {} (the effective scenario changed since "
        "the bless of {}); compared anyway",
        scenario_hash, ref.info.scenario_hash, ref.info.date));
  }
  for (const RegressionChannelTolerance& rule : tolerance.rules) {
    for (const std::string& pattern : rule.channels) {
      bool any = false;
      for (const Channel& c : rr.channels) {
        any = any || fnmatch(pattern.c_str(), c.name.c_str(), 0) == 0;
      }
      if (!any) {
        throw ConfigError(fmt::format(
            "[report] regression_channel_tolerance: the pattern \"{}\" matches none of the "
            "channels of {} (a name or a glob with '*', e.g. \"u/*\" or \"y/*/rate\")",
            pattern, ref.csv_path));
      }
    }
  }
  if (tolerance.overall != ref.info.tolerance) {
    er.warnings.push_back(fmt::format("tolerance {:g} differs from the {:g} recorded at the bless",
                                      tolerance.overall, ref.info.tolerance));
  }
  // The run's rows at the stored rows' times (the recording grid is the scenario's, so they
  // exist): a decimated reference has no information between its rows, and a narrow feature
  // (the kick of a PI at a step) would leave its tube there on every run.
  Recording& sampled = er.compared;
  sampled.channels = test.channels;
  sampled.columns.resize(test.columns.size());
  for (std::size_t r = 0; r < rr.rows(); ++r) {
    const double t = rr.time[r];
    if (run.diverged && t > test.time.back() + slack) break;
    auto it = std::lower_bound(test.time.begin(), test.time.end(), t - slack);
    if (it == test.time.end() || std::fabs(*it - t) > slack) {
      throw ConfigError(fmt::format(
          "{}: the {} run has no row at the reference's t = {:.17g} s (row {}): the recording "
          "grid differs ([record] period or [physics] step changed? re-bless the reference if "
          "intended)",
          ref.csv_path, run.engine, t, r + 1));
    }
    // Repeated times (a discontinuity recorded twice) pair up in order.
    const std::size_t row = static_cast<std::size_t>(it - test.time.begin()) +
                            (r > 0 && rr.time[r - 1] == t ? 1 : 0);
    const std::size_t k = std::min(row, test.rows() - 1);
    sampled.time.push_back(test.time[k]);
    for (std::size_t c = 0; c < test.columns.size(); ++c) {
      sampled.columns[c].push_back(test.columns[c][k]);
    }
  }
  if (sampled.rows() == 0) {
    throw ConfigError(fmt::format("{}: the {} run has no row in the reference's time range",
                                  ref.csv_path, run.engine));
  }
  for (std::size_t c = 0; c < rr.channels.size(); ++c) {
    const int ti = sampled.Find(rr.channels[c].name);
    ChannelRegression cr;
    cr.channel = rr.channels[c].name;
    cr.unit = test.channels[ti].unit;
    const auto [channel_tolerance, rule] = tolerance.For(cr.channel);
    cr.tolerance = channel_tolerance;
    if (rule >= 0) cr.tolerance_reason = tolerance.rules[rule].reason;
    TubeOptions o;
    o.tolerance = channel_tolerance;
    const TubeResult r =
        CompareTube(rr.time, rr.columns[c], sampled.time, sampled.columns[ti], o);
    cr.passed = r.passed && !run.diverged;
    cr.max_excursion = r.max_excursion;
    cr.at_time = r.passed ? (run.diverged ? sampled.time.back() : NAN) : r.at_time;
    cr.delta_x = r.delta_x;
    cr.delta_y = r.delta_y;
    const auto [d, at] = MaxInterpolatedDifference(sampled.time, sampled.columns[ti], rr.time,
                                                   rr.columns[c]);
    cr.max_abs_difference = d;
    cr.max_difference_at = at;
    er.passed &= cr.passed;
    er.channels.push_back(cr);
  }
  er.passed &= !run.diverged;
  return er;
}

std::vector<std::string> WriteRegression(const std::vector<EngineRegression>& results,
                                         const std::vector<const RunResult*>& runs,
                                         const std::vector<const StoredReference*>& refs,
                                         const std::string& scenario_name,
                                         const std::string& dir) {
  fs::create_directories(dir);
  bool passed = true;
  for (const EngineRegression& er : results) passed &= er.passed;
  nlohmann::ordered_json j = JsonVersionFields();
  j["scenario"] = scenario_name;
  j["passed"] = passed;
  const bool external = !results.empty() && !results.front().external.is_null();
  j["reference_kind"] = external ? "external" : "stored";
  std::string md = fmt::format(
      "# Regression: {}\n\n{} by the csv-compare tube: a rectangle of "
      "half-width tol x max(time range, |t_min|) and half-height tol x max(value range, "
      "|y_min|, 1e-3) on every reference sample. `max excursion` is the largest distance of "
      "the run outside the tube in the channel's unit (0 = inside everywhere); `max |diff|` "
      "the largest difference from the reference, linearly interpolated.\n\n",
      scenario_name,
      external ? "Each mapped channel of each engine's run compared with an external reference "
                 "(README, 'External references'), the run linearly interpolated at the "
                 "external sample times,"
               : "Every channel of each engine's run compared with the stored reference of the "
                 "same engine (README, 'Regression')");
  std::vector<std::string> failed;
  for (const EngineRegression& er : results) {
    for (const ChannelRegression& c : er.channels) {
      if (!c.passed) failed.push_back(er.engine + " " + c.channel);
    }
    if (er.diverged) failed.push_back(er.engine + " (diverged)");
  }
  md += passed ? std::string("Verdict: **PASS**, every channel inside its tube.\n\n")
               : fmt::format("Verdict: **FAIL**: {}.\n\n", fmt::join(failed, ", "));
  std::vector<std::string> plots;
  nlohmann::ordered_json engines = nlohmann::ordered_json::object();
  for (std::size_t e = 0; e < results.size(); ++e) {
    const EngineRegression& er = results[e];
    const ReferenceInfo& ri = er.reference;
    md += fmt::format("## {}: {}\n\n", er.engine, er.passed ? "PASS" : "FAIL");
    if (!er.external.is_null()) {
      md += er.external_markdown + "\n\n";
    } else {
      md += fmt::format(
          "Reference `{}/{}.csv`: blessed {} by loopbench {} ({} build), engine {}; {} of {} "
          "rows stored (every {}th); scenario hash {}.\n\n",
          scenario_name, er.engine, ri.date, ri.loopbench_version, ri.build_type,
          ri.engine_description, ri.stored_rows, ri.recorded_rows, ri.decimation,
          ri.scenario_hash);
    }
    if (er.diverged) md += fmt::format("**The run diverged at t = {:g} s.**\n\n", er.diverged_at);
    for (const std::string& w : er.warnings) md += "Warning: " + w + ".\n\n";
    md += "| channel | unit | tolerance | max excursion | at time (s) | max \\|diff\\| | at (s) "
          "| passed |\n|---|---|---|---|---|---|---|---|\n";
    nlohmann::ordered_json channels = nlohmann::ordered_json::object();
    std::vector<std::string> reasons;  // of the per-channel tolerances used, in order
    for (const ChannelRegression& c : er.channels) {
      nlohmann::ordered_json cj = {{"unit", c.unit},
                                   {"tolerance", c.tolerance},
                                   {"max_excursion", JsonNumber(c.max_excursion)},
                                   {"at_time", JsonNumber(c.at_time)},
                                   {"max_abs_difference", JsonNumber(c.max_abs_difference)},
                                   {"max_difference_at", JsonNumber(c.max_difference_at)},
                                   {"delta_x", c.delta_x},
                                   {"delta_y", c.delta_y},
                                   {"passed", c.passed}};
      if (!c.tolerance_reason.empty()) {
        cj["tolerance_reason"] = c.tolerance_reason;
        if (std::find(reasons.begin(), reasons.end(), c.tolerance_reason) == reasons.end()) {
          reasons.push_back(c.tolerance_reason);
        }
      }
      md += fmt::format("| `{}` | {} | {:g} | {:.3g} | {} | {:.3g} | {} | {} |\n", c.channel,
                        c.unit, c.tolerance, c.max_excursion, Number(c.at_time),
                        c.max_abs_difference, Number(c.max_difference_at),
                        c.passed ? "yes" : "**no**");
      if (!c.passed && e < runs.size() && e < refs.size()) {
        const Recording& test = er.compared;
        const Recording& rr = refs[e]->recording;
        const int ti = test.Find(c.channel);
        const int ri_col = rr.Find(c.channel);
        TubeOptions o;
        o.tolerance = c.tolerance;
        try {
          const TubeBounds b = EvaluateTube(rr.time, rr.columns[ri_col], test.time, o);
          XyPlot p;
          p.title = fmt::format("{} on {}: {} vs reference (tube {:g})", scenario_name,
                                er.engine, c.channel, c.tolerance);
          p.x_label = "time (s)";
          p.y_label = c.unit.empty() ? c.channel : fmt::format("{} ({})", c.channel, c.unit);
          p.series.push_back({er.external.is_null() ? "reference" : "external reference",
                              rr.time, rr.columns[ri_col], true, false, 0});
          p.series.push_back({"tube", test.time, b.lower, true, false, 2});
          p.series.push_back({"", test.time, b.upper, true, false, 2});
          p.series.push_back({"this run", test.time, test.columns[ti], false, false, 1});
          const std::string id = SafeName(er.engine + "__" + c.channel);
          std::vector<std::string> files = WriteXyPlot(p, dir + "/plots", id);
          plots.insert(plots.end(), files.begin(), files.end());
          // The same about the reference (interpolated at the run's times): a tight tube is
          // invisible at the scale of the signal.
          XyPlot d;
          d.title = fmt::format("{} on {}: {} minus reference", scenario_name, er.engine,
                                c.channel);
          d.x_label = "time (s)";
          d.y_label = c.unit.empty() ? "difference" : fmt::format("difference ({})", c.unit);
          std::vector<double> ref_at(test.rows()), lo(test.rows()), hi(test.rows()),
              diff(test.rows());
          for (std::size_t k = 0; k < test.rows(); ++k) {
            ref_at[k] = Interpolate(rr.time, rr.columns[ri_col], test.time[k]);
            lo[k] = b.lower[k] - ref_at[k];
            hi[k] = b.upper[k] - ref_at[k];
            diff[k] = test.columns[ti][k] - ref_at[k];
          }
          d.series.push_back({"tube about the reference", test.time, lo, true, false, 2});
          d.series.push_back({"", test.time, hi, true, false, 2});
          d.series.push_back({"this run - reference", test.time, diff, false, false, 1});
          files = WriteXyPlot(d, dir + "/plots", id + "__difference");
          plots.insert(plots.end(), files.begin(), files.end());
          cj["plot"] = "plots/" + SafeName(er.engine + "__" + c.channel) + ".png";
        } catch (const std::exception& ex) {
          cj["plot_error"] = ex.what();
          md += fmt::format("\n(plot of `{}` failed: {})\n\n", c.channel, ex.what());
        }
      }
      channels[c.channel] = std::move(cj);
    }
    md += "\n";
    for (const std::string& r : reasons) md += "Wider tube, the scenario's reason: " + r + "\n\n";
    for (const ChannelRegression& c : er.channels) {
      if (!c.passed && channels[c.channel].contains("plot")) {
        const std::string png = channels[c.channel]["plot"].get<std::string>();
        md += fmt::format("![{} {}]({}) ![{} {} minus reference]({})\n\n", er.engine, c.channel,
                          png, er.engine, c.channel,
                          png.substr(0, png.size() - 4) + "__difference.png");
      }
    }
    nlohmann::ordered_json ej = {{"passed", er.passed},
                                 {"diverged", er.diverged},
                                 {"reference", er.reference_csv}};
    if (!er.external.is_null()) {
      ej["external"] = er.external;
    } else {
      ej["reference_info"] = InfoJson(ri);
    }
    ej["warnings"] = er.warnings;
    ej["channels"] = std::move(channels);
    engines[er.engine] = std::move(ej);
  }
  j["engines"] = std::move(engines);
  WriteFileAtomically(dir + "/regression.json", j.dump(2) + "\n");
  WriteFileAtomically(dir + "/regression.md", md);
  return plots;
}

}  // namespace lb
