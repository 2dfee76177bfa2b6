#include "bench/run/external_reference.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "bench/core/error.h"
#include "bench/report/tube.h"

namespace lb {
namespace {

constexpr char kInterpolation[] =
    "the run's trace, linearly interpolated between its recorded rows, at the external sample "
    "times (time cell x time scale + time offset) that lie in the run's recorded range; no "
    "extrapolation; the external samples are not interpolated (the tube is built on them)";

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const std::size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

/// The cells of `line` split at `sep` outside double quotes; each trimmed of blanks and of one
/// pair of enclosing quotes ("" inside quotes is one quote).
std::vector<std::string> SplitCells(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"') {
      if (quoted && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else {
        quoted = !quoted;
      }
    } else if (c == sep && !quoted) {
      cells.push_back(Trim(cell));
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(Trim(cell));
  return cells;
}

/// The separator of a header line: the first of , ; TAB outside quotes; ',' if none (a file
/// of one column).
char DetectSeparator(const std::string& header) {
  bool quoted = false;
  for (char c : header) {
    if (c == '"') quoted = !quoted;
    if (!quoted && (c == ',' || c == ';' || c == '\t')) return c;
  }
  return ',';
}

std::string SeparatorName(char sep) { return sep == '\t' ? "tab" : fmt::format("'{}'", sep); }

/// A number that is the whole of `text` (strtod), or false.
bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return false;
  *value = v;
  return true;
}

std::string ColumnList(const std::vector<std::string>& columns) {
  std::vector<std::string> quoted;
  for (const std::string& c : columns) quoted.push_back("'" + c + "'");
  return fmt::format("{}", fmt::join(quoted, ", "));
}

/// Index of `name` in `columns`, -1 if absent; throws if it occurs twice.
int ColumnIndex(const std::vector<std::string>& columns, const std::string& name,
                const std::string& file, std::size_t header_line) {
  int found = -1;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] != name) continue;
    if (found >= 0) {
      throw ConfigError(fmt::format(
          "{}:{}: column '{}' occurs twice in the header (columns {} and {}); a mapped or time "
          "column must have a unique name",
          file, header_line, name, found + 1, i + 1));
    }
    found = static_cast<int>(i);
  }
  return found;
}

/// NAME or NAME*SCALE against `columns`: the name taken whole when it is a column, else split
/// at its last '*'. `what` names the option (and file) for messages. Returns false if no '*' split
/// applies (the caller reports the missing column).
bool SplitScaled(const std::string& text, const std::vector<std::string>& columns,
                 const std::string& what, std::string* name, double* scale) {
  *name = text;
  *scale = 1;
  if (std::find(columns.begin(), columns.end(), text) != columns.end()) return true;
  const std::size_t star = text.rfind('*');
  if (star == std::string::npos) return false;
  double v = 0;
  const std::string number = Trim(text.substr(star + 1));
  if (!ParseNumber(number, &v) || !std::isfinite(v) || v == 0) {
    throw ConfigError(fmt::format(
        "{}: '{}' is neither a column of the file nor COLUMN*SCALE with SCALE a finite, "
        "non-zero number (got scale '{}')",
        what, text, number));
  }
  *name = Trim(text.substr(0, star));
  *scale = v;
  return true;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// Median of the positive spacings of `t` (0 if none).
double MedianSpacing(const std::vector<double>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] > t[i - 1]) d.push_back(t[i] - t[i - 1]);
  }
  return Median(std::move(d));
}

/// y(t) linearly interpolated at x, t strictly increasing and x within [t.front(), t.back()].
double InterpolateAt(const std::vector<double>& t, const std::vector<double>& y, double x) {
  auto hi = std::upper_bound(t.begin(), t.end(), x);
  if (hi == t.begin()) return y.front();
  if (hi == t.end()) return y.back();
  const std::size_t i = static_cast<std::size_t>(hi - t.begin());
  const double a = (x - t[i - 1]) / (t[i] - t[i - 1]);
  // At a row exactly, the row itself (a NaN neighbour must not leak into it).
  if (a == 0) return y[i - 1];
  return y[i - 1] + a * (y[i] - y[i - 1]);
}

}  // namespace

ChannelMap ParseChannelMap(const std::string& text, const std::vector<std::string>& columns) {
  const std::size_t eq = text.find('=');
  const std::string form =
      "expected CHANNEL=COLUMN or CHANNEL=COLUMN*SCALE, e.g. y/joint1/angle=q1 or "
      "y/joint1/angle=q1_deg*0.017453292519943295";
  if (eq == std::string::npos) {
    throw ConfigError(fmt::format("--map '{}': no '='; {}", text, form));
  }
  ChannelMap m;
  m.text = text;
  m.channel = Trim(text.substr(0, eq));
  const std::string rhs = Trim(text.substr(eq + 1));
  if (m.channel.empty() || rhs.empty()) {
    throw ConfigError(fmt::format("--map '{}': empty channel or column; {}", text, form));
  }
  if (!SplitScaled(rhs, columns, fmt::format("--map '{}'", text), &m.column, &m.scale)) {
    m.column = rhs;
  }
  return m;
}

namespace {

/// Whether `cell` is a whole number (strtod reads all of it).
bool IsNumber(const std::string& cell) {
  if (cell.empty()) return false;
  char* end = nullptr;
  std::strtod(cell.c_str(), &end);
  return end == cell.c_str() + cell.size();
}

/// A hint when the header line is numeric and the comment line before it (`number`, `comment`)
/// reads as a header of as many names: numpy's savetxt(..., header='time,x') writes
/// '# time,x', which is skipped as a comment. "" otherwise.
std::string CommentedHeaderHint(std::size_t number, const std::string& comment,
                                const std::vector<std::string>& header_cells) {
  if (number == 0) return "";
  for (const std::string& c : header_cells) {
    if (!IsNumber(c)) return "";
  }
  std::string names = Trim(comment);
  const std::size_t after_hashes = names.find_first_not_of('#');
  if (after_hashes == std::string::npos) return "";
  names = Trim(names.substr(after_hashes));
  const std::vector<std::string> cells = SplitCells(names, DetectSeparator(names));
  bool any_name = false;
  for (const std::string& c : cells) any_name = any_name || (!c.empty() && !IsNumber(c));
  if (cells.size() != header_cells.size() || !any_name) return "";
  return fmt::format(
      ". The first line read is numbers; the header seems to be the comment line {} ('{}'): "
      "remove the '# ' (numpy savetxt: comments='')",
      number, Trim(comment));
}

}  // namespace

ExternalReference ReadExternalReference(const ExternalOptions& options) {
  ExternalReference ext;
  ext.options = options;
  const std::string& file = options.file;
  if (!std::isfinite(options.time_offset)) {
    throw ConfigError(
        fmt::format("--time-offset {}: must be a finite number of seconds", options.time_offset));
  }
  if (options.maps.empty()) {
    throw ConfigError(fmt::format(
        "{}: --against needs at least one --map CHANNEL=COLUMN[*SCALE] (which run channel is "
        "compared with which column of the file)",
        file));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file + ": cannot be read (missing file or no permission)");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  ext.csv_hash = Fnv1a64Hex(bytes);

  // Lines, with their 1-based numbers; blank and '#' lines skipped.
  std::vector<std::pair<std::size_t, std::string>> lines;
  std::pair<std::size_t, std::string> last_comment{0, ""};  // the last '#' line before the header
  {
    std::size_t start = 0, number = 0;
    if (bytes.compare(0, 3, "\xEF\xBB\xBF") == 0) start = 3;
    while (start <= bytes.size()) {
      std::size_t end = bytes.find('\n', start);
      if (end == std::string::npos) end = bytes.size();
      std::string line = bytes.substr(start, end - start);
      ++number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!Trim(line).empty() && Trim(line)[0] != '#') {
        lines.emplace_back(number, line);
      } else if (lines.empty() && !Trim(line).empty()) {
        last_comment = {number, line};
      }
      if (end == bytes.size()) break;
      start = end + 1;
    }
  }
  if (lines.empty()) {
    throw ConfigError(file +
                      ": empty; expected a header line of column names (a time column "
                      "and the mapped ones), then one line per sample");
  }
  const std::size_t header_line = lines.front().first;
  ext.separator = DetectSeparator(lines.front().second);
  ext.columns = SplitCells(lines.front().second, ext.separator);
  const std::string header_hint = CommentedHeaderHint(last_comment.first, last_comment.second,
                                                      ext.columns);

  // The time column.
  std::string time_name;
  if (options.time_column.empty()) {
    for (const char* candidate : {"time", "Time", "t"}) {
      if (std::find(ext.columns.begin(), ext.columns.end(), candidate) != ext.columns.end()) {
        time_name = candidate;
        break;
      }
    }
    if (time_name.empty()) {
      throw ConfigError(fmt::format(
          "{}:{}: no time column: none of 'time', 'Time', 't' among the columns found ({}, "
          "separator {}); name it with --time-column NAME[*SCALE]{}",
          file, header_line, ColumnList(ext.columns), SeparatorName(ext.separator),
          header_hint));
    }
  } else if (!SplitScaled(options.time_column, ext.columns,
                          fmt::format("{}:{}: --time-column", file, header_line), &time_name,
                          &ext.time_scale)) {
    time_name = options.time_column;
  }
  if (!(ext.time_scale > 0)) {
    throw ConfigError(
        fmt::format("--time-column '{}': the scale must be > 0 (seconds per unit "
                    "of the column), got {}",
                    options.time_column, ext.time_scale));
  }
  ext.time_column = time_name;
  const int time_index = ColumnIndex(ext.columns, time_name, file, header_line);
  if (time_index < 0) {
    throw ConfigError(fmt::format(
        "{}:{}: --time-column '{}': no such column; the columns found "
        "are {} (separator {}){}",
        file, header_line, time_name, ColumnList(ext.columns), SeparatorName(ext.separator),
        header_hint));
  }

  // The maps.
  std::vector<int> map_index;
  std::set<std::string> mapped_channels;
  for (const std::string& text : options.maps) {
    ChannelMap m = ParseChannelMap(text, ext.columns);
    if (!mapped_channels.insert(m.channel).second) {
      throw ConfigError(
          fmt::format("--map '{}': channel '{}' is mapped twice; map each "
                      "channel once",
                      text, m.channel));
    }
    const int index = ColumnIndex(ext.columns, m.column, file, header_line);
    if (index < 0) {
      throw ConfigError(
          fmt::format("{}:{}: --map '{}': no column '{}'; the columns found are "
                      "{} (separator {}){}",
                      file, header_line, text, m.column, ColumnList(ext.columns),
                      SeparatorName(ext.separator), header_hint));
    }
    if (index == time_index) {
      throw ConfigError(fmt::format("{}:{}: --map '{}': '{}' is the time column", file, header_line,
                                    text, m.column));
    }
    map_index.push_back(index);
    ext.maps.push_back(std::move(m));
  }

  // The rows: only the time and the mapped columns are read as numbers.
  ext.values.resize(ext.maps.size());
  for (std::size_t r = 1; r < lines.size(); ++r) {
    const auto& [number, line] = lines[r];
    const std::vector<std::string> cells = SplitCells(line, ext.separator);
    if (cells.size() != ext.columns.size()) {
      throw ConfigError(
          fmt::format("{}:{}: {} cells, the header (line {}) has {} columns "
                      "(separator {}); every line needs one cell per column",
                      file, number, cells.size(), header_line, ext.columns.size(),
                      SeparatorName(ext.separator)));
    }
    auto number_at = [&](int column) {
      const std::string& cell = cells[static_cast<std::size_t>(column)];
      const std::string& name = ext.columns[static_cast<std::size_t>(column)];
      double v = 0;
      if (cell.empty()) {
        throw ConfigError(
            fmt::format("{}:{}: column '{}' (column {}): empty cell; expected a "
                        "finite number (a gap in a log has to be filled or the "
                        "rows cut before the comparison)",
                        file, number, name, column + 1));
      }
      if (!ParseNumber(cell, &v)) {
        throw ConfigError(fmt::format(
            "{}:{}: column '{}' (column {}): '{}' is not a number; expected a finite number with "
            "'.' as the decimal point, e.g. 0.25 or -1.5e-3",
            file, number, name, column + 1, cell));
      }
      if (!std::isfinite(v)) {
        throw ConfigError(
            fmt::format("{}:{}: column '{}' (column {}): '{}' is not finite; "
                        "expected a finite number (NaN and Inf are not compared)",
                        file, number, name, column + 1, cell));
      }
      return v;
    };
    const double t = number_at(time_index) * ext.time_scale;
    if (!ext.time.empty() && t < ext.time.back()) {
      throw ConfigError(
          fmt::format("{}:{}: column '{}': time {} s goes back from {} s on line {}; expected "
                      "non-decreasing times (sort the file; a repeated time is allowed)",
                      file, number, time_name, t, ext.time.back(), ext.lines.back()));
    }
    ext.time.push_back(t);
    ext.lines.push_back(number);
    for (std::size_t m = 0; m < ext.maps.size(); ++m) {
      ext.values[m].push_back(number_at(map_index[m]) * ext.maps[m].scale);
    }
  }
  if (ext.time.size() < 2) {
    throw ConfigError(fmt::format("{}: {} sample line(s) after the header; expected at least 2",
                                  file, ext.time.size()));
  }
  return ext;
}

ExternalComparison CompareWithExternal(const ExternalReference& ext, const RunResult& run,
                                       double tolerance) {
  const std::string& file = ext.options.file;
  const double offset = ext.options.time_offset;
  const Recording& rec = run.recording;
  ExternalComparison out;
  EngineRegression& er = out.regression;
  er.engine = run.engine;
  er.reference_csv = file;
  er.diverged = run.diverged;
  er.diverged_at = run.diverged_at;

  // Every mapped channel must be recorded.
  std::vector<int> run_index;
  for (const ChannelMap& m : ext.maps) {
    const int i = rec.Find(m.channel);
    if (i < 0) {
      std::vector<std::string> names;
      for (const Channel& c : rec.channels) names.push_back(c.name);
      throw ConfigError(
          fmt::format("{}: --map '{}': the {} run does not record channel '{}'; it records {}",
                      file, m.text, run.engine, m.channel, fmt::join(names, ", ")));
    }
    run_index.push_back(i);
  }
  if (rec.rows() < 2) {
    throw ConfigError(fmt::format("{}: the {} run recorded {} row(s); nothing to compare", file,
                                  run.engine, rec.rows()));
  }
  for (std::size_t r = 1; r < rec.rows(); ++r) {
    if (!(rec.time[r] > rec.time[r - 1])) {
      throw ConfigError(
          fmt::format("{}: the {} run's time is not increasing at row {} ({} s "
                      "after {} s)",
                      file, run.engine, r + 1, rec.time[r], rec.time[r - 1]));
    }
  }

  // Ranges, in run time.
  const double run_begin = rec.time.front(), run_end = rec.time.back();
  const double ext_begin = ext.time.front() + offset, ext_end = ext.time.back() + offset;
  const double spacing = MedianSpacing(ext.time);
  const double slack = spacing + 1e-9 * std::max({1.0, std::fabs(run_end), std::fabs(ext_end)});
  const bool covers = ext_begin <= run_begin + slack && ext_end >= run_end - slack;
  const double window_begin = std::max(run_begin, ext_begin);
  const double window_end = std::min(run_end, ext_end);
  const std::string ranges = fmt::format(
      "the external range {:.9g} .. {:.9g} s (column '{}' x {:g} + offset {:g} s) and the {} "
      "run's recorded range {:.9g} .. {:.9g} s",
      ext_begin, ext_end, ext.time_column, ext.time_scale, offset, run.engine, run_begin, run_end);
  if (!covers && !ext.options.allow_partial) {
    throw ConfigError(fmt::format(
        "{}: {}: the external range does not cover the run's (to within the external sample "
        "interval {:g} s); give --time-offset SECONDS to align them (run time = external time "
        "+ offset), or --allow-partial to compare over the overlap{}",
        file, ranges, spacing,
        window_end > window_begin ? fmt::format(" {:.9g} .. {:.9g} s", window_begin, window_end)
                                  : std::string(" (there is none)")));
  }

  // The external samples in the run's range: the reference; the run interpolated there.
  const double edge = 1e-9 * std::max(1.0, std::fabs(run_end));
  StoredReference& ref = out.reference;
  ref.csv_path = file;
  Recording& rr = ref.recording;
  Recording& cmp = er.compared;
  std::size_t outside = 0;
  for (const ChannelMap& m : ext.maps) {
    const Channel& c = rec.channels[static_cast<std::size_t>(rec.Find(m.channel))];
    rr.channels.push_back(c);
    cmp.channels.push_back(c);
  }
  rr.columns.resize(ext.maps.size());
  cmp.columns.resize(ext.maps.size());
  for (std::size_t k = 0; k < ext.time.size(); ++k) {
    double t = ext.time[k] + offset;
    if (t < run_begin - edge || t > run_end + edge) {
      ++outside;
      continue;
    }
    t = std::clamp(t, run_begin, run_end);
    rr.time.push_back(t);
    cmp.time.push_back(t);
    for (std::size_t m = 0; m < ext.maps.size(); ++m) {
      rr.columns[m].push_back(ext.values[m][k]);
      const std::size_t ri = static_cast<std::size_t>(run_index[m]);
      cmp.columns[m].push_back(InterpolateAt(rec.time, rec.columns[ri], t));
    }
  }
  if (rr.rows() < 2) {
    throw ConfigError(
        fmt::format("{}: {}: {} external sample(s) in the run's range; at least 2 "
                    "are needed to compare (check --time-offset and the time "
                    "column's scale)",
                    file, ranges, rr.rows()));
  }

  // A run recorded more coarsely than the file is interpolated between its rows: say so.
  const double run_spacing = MedianSpacing(rec.time);
  if (run_spacing > 1.5 * spacing) {
    er.warnings.push_back(fmt::format(
        "the run is recorded every {:g} s, the external file every {:g} s: the run's trace is "
        "interpolated linearly between its rows (a finer [record] period, e.g. --set "
        "record.period={:g}, makes that error smaller)",
        run_spacing, spacing, spacing));
  }
  if (!covers) {
    er.warnings.push_back(
        fmt::format("partial comparison (--allow-partial): {} do not cover "
                    "each other; compared over {:.9g} .. {:.9g} s only",
                    ranges, rr.time.front(), rr.time.back()));
  }

  TubeOptions o;
  o.tolerance = tolerance;
  for (std::size_t m = 0; m < ext.maps.size(); ++m) {
    ChannelRegression cr;
    cr.channel = ext.maps[m].channel;
    cr.unit = rr.channels[m].unit;
    cr.tolerance = tolerance;
    const TubeResult r = CompareTube(rr.time, rr.columns[m], cmp.time, cmp.columns[m], o);
    cr.passed = r.passed && !run.diverged;
    cr.max_excursion = r.max_excursion;
    cr.at_time = r.passed ? (run.diverged ? cmp.time.back() : NAN) : r.at_time;
    cr.delta_x = r.delta_x;
    cr.delta_y = r.delta_y;
    cr.max_abs_difference = 0;
    cr.max_difference_at = NAN;
    for (std::size_t k = 0; k < rr.rows(); ++k) {
      const double d = std::fabs(cmp.columns[m][k] - rr.columns[m][k]);
      if (std::isnan(d)) {
        cr.max_abs_difference = INFINITY;
        cr.max_difference_at = rr.time[k];
        break;
      }
      if (std::isnan(cr.max_difference_at) || d > cr.max_abs_difference) {
        cr.max_abs_difference = d;
        cr.max_difference_at = rr.time[k];
      }
    }
    er.passed &= cr.passed;
    er.channels.push_back(cr);
  }
  er.passed &= !run.diverged;

  // The description the report writes.
  nlohmann::ordered_json maps = nlohmann::ordered_json::array();
  std::vector<std::string> map_text;
  for (const ChannelMap& m : ext.maps) {
    maps.push_back({{"channel", m.channel}, {"column", m.column}, {"scale", m.scale}});
    map_text.push_back(m.scale == 1
                           ? fmt::format("`{}` = `{}`", m.channel, m.column)
                           : fmt::format("`{}` = {:.17g} x `{}`", m.channel, m.scale, m.column));
  }
  const std::string sep = ext.separator == '\t' ? std::string("\t") : std::string(1, ext.separator);
  er.external = {{"file", file},
                 {"csv_hash", ext.csv_hash},
                 {"separator", sep},
                 {"rows", ext.time.size()},
                 {"time_column", ext.time_column},
                 {"time_scale", ext.time_scale},
                 {"time_offset", offset},
                 {"map", std::move(maps)},
                 {"interpolation", kInterpolation},
                 {"external_range", {ext_begin, ext_end}},
                 {"run_range", {run_begin, run_end}},
                 {"compared_range", {rr.time.front(), rr.time.back()}},
                 {"compared_rows", rr.rows()},
                 {"rows_outside_run_range", outside},
                 {"allow_partial", ext.options.allow_partial},
                 {"partial", !covers}};
  er.external_markdown = fmt::format(
      "External reference `{}` (FNV-1a {}, {} rows, separator {}): run time = `{}` x {:g} s "
      "+ offset ({:g} s); map {}. Interpolation: {}. External range {:.9g} .. {:.9g} s, run {:.9g} "
      ".. "
      "{:.9g} s; compared {} samples over {:.9g} .. {:.9g} s{}{}.",
      file, ext.csv_hash, ext.time.size(), SeparatorName(ext.separator), ext.time_column,
      ext.time_scale, offset, fmt::join(map_text, ", "), kInterpolation, ext_begin, ext_end,
      run_begin, run_end, rr.rows(), rr.time.front(), rr.time.back(),
      outside > 0
          ? fmt::format(" ({} external samples outside the run's range not compared)", outside)
          : std::string(),
      covers ? std::string() : std::string(" (partial: --allow-partial)"));
  return out;
}

}  // namespace lb
