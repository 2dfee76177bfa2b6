#include "bench/record/recorder.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "bench/core/error.h"

namespace lb {

int Recording::Find(const std::string& name) const {
  for (size_t i = 0; i < channels.size(); ++i) {
    if (channels[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Recorder::Recorder(std::vector<Channel> channels, size_t capacity) : capacity_(capacity) {
  rec_.channels = std::move(channels);
  rec_.time.reserve(capacity);
  rec_.columns.resize(rec_.channels.size());
  for (auto& c : rec_.columns) c.reserve(capacity);
}

void Recorder::Append(double t, const double* values) {
  if (rec_.time.size() >= capacity_) {
    overflowed_ = true;
    return;
  }
  rec_.time.push_back(t);
  for (size_t c = 0; c < rec_.columns.size(); ++c) rec_.columns[c].push_back(values[c]);
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".partial";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw ConfigError(fmt::format("{}: cannot write: {}", tmp, std::strerror(errno)));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw ConfigError(fmt::format("{}: write failed (disk full?)", path));
  }
  std::filesystem::rename(tmp, path);
}

void WriteCsv(const Recording& rec, const std::string& path) {
  std::string out;
  out.reserve((rec.channels.size() + 1) * 20 * (rec.rows() + 1));
  out += "\"time\"";
  for (const Channel& c : rec.channels) out += ",\"" + c.name + "\"";
  out += '\n';
  // fmt's "{}" of a double is the shortest text that strtod reads back to the same double
  // (Dragonbox), independent of the locale; NaN and infinities come out as "nan", "-nan",
  // "inf", "-inf", which strtod (ReadCsv) reads.
  auto it = std::back_inserter(out);
  for (size_t r = 0; r < rec.rows(); ++r) {
    fmt::format_to(it, "{}", rec.time[r]);
    for (const auto& col : rec.columns) fmt::format_to(it, ",{}", col[r]);
    out += '\n';
  }
  WriteFileAtomically(path, out);
}

Recording ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("{}: cannot open", path));
  Recording rec;
  std::string line;
  if (!std::getline(in, line)) throw ConfigError(fmt::format("{}:1: empty file", path));
  if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF line ends
  {
    std::stringstream ss(line);
    std::string cell;
    bool first = true;
    while (std::getline(ss, cell, ',')) {
      if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') {
        cell = cell.substr(1, cell.size() - 2);
      }
      if (first) {
        if (cell != "time") {
          throw ConfigError(fmt::format("{}:1: first column must be \"time\", got '{}'", path,
                                        cell));
        }
        first = false;
        continue;
      }
      rec.channels.push_back(Channel{cell, "", 0, 0, ""});
    }
  }
  rec.columns.resize(rec.channels.size());
  size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const char* p = line.c_str();
    char* end = nullptr;
    for (size_t c = 0; c <= rec.channels.size(); ++c) {
      errno = 0;
      const double v = std::strtod(p, &end);
      if (end == p) {
        throw ConfigError(fmt::format("{}:{}: column {}: expected a number", path, line_no,
                                      c + 1));
      }
      if (c == 0) {
        if (!rec.time.empty() && !(v > rec.time.back())) {
          throw ConfigError(fmt::format("{}:{}: time {} is not strictly increasing", path,
                                        line_no, v));
        }
        rec.time.push_back(v);
      } else {
        rec.columns[c - 1].push_back(v);
      }
      p = end;
      if (c < rec.channels.size()) {
        if (*p != ',') {
          throw ConfigError(fmt::format("{}:{}: expected {} columns", path, line_no,
                                        rec.channels.size() + 1));
        }
        ++p;
      }
    }
    if (*p != '\0') {
      throw ConfigError(fmt::format("{}:{}: column {}: expected a number, got '{}'", path,
                                    line_no, rec.channels.size() + 1, p));
    }
  }
  return rec;
}

}  // namespace lb
