// The CSV of a run (WriteCsv / ReadCsv): every number is the shortest text that reads back to
// the same double, non-finite values survive, the earlier %.17g files still read, and
// malformed input is an error naming the file and line.

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/record/recorder.h"

namespace lb {
namespace {

namespace fs = std::filesystem;

uint64_t Bits(double v) {
  uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// A folder of its own under the temp directory, removed at the end.
struct TempDir {
  explicit TempDir(const std::string& name)
      : path((fs::temp_directory_path() / fmt::format("lb_record_{}_{}", name, ::getpid()))
                 .string()) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string path;
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// The cells of data row `row` (0 = first row after the header).
std::vector<std::string> Cells(const std::string& text, size_t row) {
  std::stringstream ss(text);
  std::string line;
  std::getline(ss, line);
  for (size_t r = 0; r <= row; ++r) REQUIRE(static_cast<bool>(std::getline(ss, line)));
  std::vector<std::string> cells;
  std::stringstream ls(line);
  std::string cell;
  while (std::getline(ls, cell, ',')) cells.push_back(cell);
  return cells;
}

// The fewest significant digits %.*g needs to read back to `v`, by trying 1 to 17.
int FewestDigits(double v) {
  for (int p = 1; p <= 17; ++p) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*e", p - 1, v);
    if (Bits(std::strtod(buf, nullptr)) == Bits(v)) return p;
  }
  return 17;
}

// Significant digits of a decimal text: the mantissa's digits without leading and trailing
// zeros ("0.00125" -> 3, "100000" -> 1, "1.5e+300" -> 2).
int SignificantDigits(const std::string& text) {
  std::string digits;
  for (char c : text) {
    if (c == 'e' || c == 'E') break;
    if (c >= '0' && c <= '9') digits += c;
  }
  const size_t first = digits.find_first_not_of('0');
  if (first == std::string::npos) return 1;
  const size_t last = digits.find_last_not_of('0');
  return static_cast<int>(last - first + 1);
}

// One channel x/plant/output holding `values`, at times 0, 1, 2, ...
Recording OneColumn(const std::vector<double>& values) {
  Recording rec;
  rec.channels.push_back(Channel{"x/plant/output", "m", 0, 0, ""});
  rec.columns.resize(1);
  for (size_t i = 0; i < values.size(); ++i) {
    rec.time.push_back(static_cast<double>(i));
    rec.columns[0].push_back(values[i]);
  }
  return rec;
}

// Hand-picked edge cases: the FMI-typical steps and times, exact binary fractions, values
// whose 17-digit form is longer than needed, the ends of the double range, signed zero.
std::vector<double> EdgeValues() {
  return {0.0,
          -0.0,
          0.1,
          0.1 + 0.2,
          1.0 / 3.0,
          2.5e-4,
          2.5e-4 * 3,
          0.005 * 7,
          -1.25,
          100000.0,
          1e15,
          1e16,
          123456789012345678.0,
          1e-5,
          -7.0e-7,
          3.141592653589793,
          std::numeric_limits<double>::denorm_min(),
          std::numeric_limits<double>::min(),
          std::numeric_limits<double>::max(),
          -std::numeric_limits<double>::max(),
          std::numeric_limits<double>::epsilon(),
          1e300 * 1.5,
          4.9406564584124654e-320};
}

// Random finite doubles of every exponent (bit patterns from a fixed seed).
std::vector<double> RandomValues(size_t n) {
  std::mt19937_64 gen(20261217);
  std::vector<double> out;
  while (out.size() < n) {
    const uint64_t b = gen();
    double v;
    std::memcpy(&v, &b, sizeof v);
    if (std::isfinite(v)) out.push_back(v);
  }
  return out;
}

TEST_CASE("record WriteCsv writes the shortest text that reads back to the same double",
          "[record][csv]") {
  TempDir dir("shortest");
  std::vector<double> values = EdgeValues();
  const std::vector<double> random = RandomValues(20000);
  values.insert(values.end(), random.begin(), random.end());
  const Recording rec = OneColumn(values);
  const std::string path = dir.path + "/signals.csv";
  WriteCsv(rec, path);
  const std::string text = ReadText(path);
  CHECK(text.substr(0, text.find('\n')) == "\"time\",\"x/plant/output\"");

  // Every cell: strtod reads it back to the same bits, with the fewest digits that do.
  std::stringstream ss(text);
  std::string line;
  std::getline(ss, line);
  size_t row = 0, shorter = 0, old_bytes = 0, new_bytes = 0;
  while (std::getline(ss, line)) {
    REQUIRE(row < values.size());
    const std::string cell = line.substr(line.find(',') + 1);
    INFO("row " << row << " cell '" << cell << "'");
    char* end = nullptr;
    const double back = std::strtod(cell.c_str(), &end);
    CHECK(*end == '\0');
    CHECK(Bits(back) == Bits(values[row]));
    CHECK(SignificantDigits(cell) == FewestDigits(values[row]));
    // Never longer than %.17g, except by the exponent of 17-digit values in [1e16, 1e17),
    // which fmt writes as 1.2345678901234567e+16 where %.17g writes 12345678901234567.
    char old[40];
    std::snprintf(old, sizeof old, "%.17g", values[row]);
    const double magnitude = std::fabs(values[row]);
    if (!(magnitude >= 1e16 && magnitude < 1e17)) CHECK(cell.size() <= std::strlen(old));
    if (cell.size() < std::strlen(old)) ++shorter;
    old_bytes += std::strlen(old);
    new_bytes += cell.size();
    ++row;
  }
  CHECK(row == values.size());
  // Random 64-bit patterns mostly need 16 or 17 digits; the edge cases mostly far fewer.
  CHECK(shorter > values.size() / 4);
  CHECK(new_bytes < old_bytes);

  // The texts a reader sees for the familiar values.
  const std::vector<std::pair<size_t, std::string>> expected = {
      {0, "0"},      {1, "-0"},       {2, "0.1"},   {3, "0.30000000000000004"},
      {5, "0.00025"}, {9, "100000"},  {11, "1e+16"}, {13, "1e-05"},
      {16, "5e-324"}, {18, "1.7976931348623157e+308"}};
  for (const auto& [r, want] : expected) {
    INFO("row " << r);
    CHECK(Cells(text, r).at(1) == want);
  }
  // The time column too: integers without a decimal point.
  CHECK(Cells(text, 7).at(0) == "7");

  // ReadCsv reads every value back bit for bit.
  const Recording back = ReadCsv(path);
  REQUIRE(back.channels.size() == 1);
  CHECK(back.channels[0].name == "x/plant/output");
  REQUIRE(back.rows() == values.size());
  size_t differ = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    if (Bits(back.columns[0][i]) != Bits(values[i]) || back.time[i] != rec.time[i]) ++differ;
  }
  CHECK(differ == 0);
}

TEST_CASE("record WriteCsv writes nan and infinities as ReadCsv reads them", "[record][csv]") {
  TempDir dir("nonfinite");
  const double inf = std::numeric_limits<double>::infinity();
  const Recording rec = OneColumn({std::numeric_limits<double>::quiet_NaN(), inf, -inf,
                                   -std::numeric_limits<double>::quiet_NaN(), 1.5});
  const std::string path = dir.path + "/signals.csv";
  WriteCsv(rec, path);
  const std::string text = ReadText(path);
  INFO(text);
  CHECK(Cells(text, 0).at(1) == "nan");
  CHECK(Cells(text, 1).at(1) == "inf");
  CHECK(Cells(text, 2).at(1) == "-inf");
  CHECK(Cells(text, 3).at(1) == "-nan");
  const Recording back = ReadCsv(path);
  REQUIRE(back.rows() == 5);
  const std::vector<double>& c = back.columns[0];
  CHECK(std::isnan(c[0]));
  CHECK(!std::signbit(c[0]));
  CHECK(c[1] == inf);
  CHECK(c[2] == -inf);
  CHECK(std::isnan(c[3]));
  CHECK(std::signbit(c[3]));
  CHECK(c[4] == 1.5);
}

TEST_CASE("record ReadCsv reads the earlier %.17g files to the same doubles", "[record][csv]") {
  TempDir dir("old_format");
  std::vector<double> values = EdgeValues();
  const std::vector<double> random = RandomValues(2000);
  values.insert(values.end(), random.begin(), random.end());
  std::string text = "\"time\",\"x/plant/output\"\n";
  char buf[64];
  for (size_t i = 0; i < values.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", 0.005 * static_cast<double>(i), values[i]);
    text += buf;
  }
  const std::string old_path = dir.path + "/old.csv";
  WriteText(old_path, text);
  const Recording old = ReadCsv(old_path);
  REQUIRE(old.rows() == values.size());
  // Written again in the new form: fewer bytes, the same doubles.
  const std::string new_path = dir.path + "/new.csv";
  WriteCsv(old, new_path);
  CHECK(fs::file_size(new_path) < fs::file_size(old_path));
  const Recording now = ReadCsv(new_path);
  REQUIRE(now.rows() == values.size());
  size_t differ = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    if (Bits(old.columns[0][i]) != Bits(values[i])) ++differ;
    if (Bits(now.columns[0][i]) != Bits(values[i])) ++differ;
    if (Bits(now.time[i]) != Bits(0.005 * static_cast<double>(i))) ++differ;
    if (Bits(old.time[i]) != Bits(now.time[i])) ++differ;
  }
  CHECK(differ == 0);
}

TEST_CASE("record WriteCsv is byte-identical for the same recording", "[record][csv]") {
  TempDir dir("deterministic");
  const Recording rec = OneColumn(RandomValues(500));
  WriteCsv(rec, dir.path + "/a.csv");
  WriteCsv(rec, dir.path + "/b.csv");
  CHECK(ReadText(dir.path + "/a.csv") == ReadText(dir.path + "/b.csv"));
  CHECK(!fs::exists(dir.path + "/a.csv.partial"));
}

TEST_CASE("record ReadCsv names the file, line and column of a malformed cell",
          "[record][csv]") {
  TempDir dir("malformed");
  const std::string path = dir.path + "/bad.csv";
  const auto message = [&](const std::string& text) {
    WriteText(path, text);
    try {
      ReadCsv(path);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string header = "\"time\",\"a\",\"b\"\n";
  CHECK_THAT(message(header + "0,1,2\n0.1,1,abc\n"),
             Catch::Contains(path + ":3: column 3: expected a number"));
  CHECK_THAT(message(header + "0,1,2\n0.1,1,2x\n"),
             Catch::Contains(path + ":3: column 3: expected a number, got 'x'"));
  CHECK_THAT(message(header + "0,1,2\n0.1,1\n"), Catch::Contains(path + ":3: expected 3 columns"));
  CHECK_THAT(message(header + "0.1,1,2\n0.1,1,2\n"),
             Catch::Contains(path + ":3: time 0.1 is not strictly increasing"));
  CHECK_THAT(message("\"t\",\"a\"\n0,1\n"), Catch::Contains(path + ":1: first column"));
  // CRLF line ends (a file saved by a spreadsheet) still read.
  WriteText(path, "\"time\",\"a\"\r\n0,1.5\r\n0.5,-2\r\n");
  const Recording rec = ReadCsv(path);
  REQUIRE(rec.rows() == 2);
  REQUIRE(rec.channels.size() == 1);
  CHECK(rec.channels[0].name == "a");
  CHECK(rec.columns[0][1] == -2);
}

}  // namespace
}  // namespace lb
