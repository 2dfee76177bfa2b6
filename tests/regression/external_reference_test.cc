// `loopbench check --against FILE.csv --map CHANNEL=COLUMN` (README "External references"): a
// run compared with a trajectory from outside loopbench. The external files here are the run's
// own signals.csv re-exported as another tool would write it (other column names, another time
// origin, units, separator), so the expected outcome is known: an exact re-export passes, a
// scaled column or a shifted time fails and names the channel, bad files and options exit 2
// naming the file and the line or column, and nothing is written on bad input.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "bench/run/external_reference.h"
#include "bench/run/golden.h"
#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// A signals.csv as numbers: the header names (unquoted) and the rows.
struct Signals {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  std::vector<double> Column(const std::string& name) const {
    std::size_t c = 0;
    while (c < names.size() && names[c] != name) ++c;
    REQUIRE(c < names.size());
    std::vector<double> out;
    for (const auto& r : rows) out.push_back(r[c]);
    return out;
  }
};

Signals ReadSignalsCsv(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  Signals s;
  REQUIRE(std::getline(in, line));
  std::stringstream header(line);
  std::string cell;
  while (std::getline(header, cell, ',')) s.names.push_back(cell.substr(1, cell.size() - 2));
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::vector<double> row;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    REQUIRE(row.size() == s.names.size());
    s.rows.push_back(row);
  }
  return s;
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// One exported column: its header name, the run channel it holds and a factor applied.
struct ExportColumn {
  std::string name, channel;
  double factor = 1;
};

/// The text of an external file: header `time_name` and the columns' names, then per run row
/// the time x time_factor + shift and each channel x its factor, separated by `sep`.
std::string Export(const Signals& s, const std::string& time_name,
                   const std::vector<ExportColumn>& columns, double shift = 0,
                   double time_factor = 1, char sep = ',') {
  std::string text = time_name;
  for (const ExportColumn& c : columns) text += sep + c.name;
  text += "\n";
  const std::vector<double> t = s.Column("time");
  std::vector<std::vector<double>> values;
  for (const ExportColumn& c : columns) values.push_back(s.Column(c.channel));
  for (std::size_t r = 0; r < t.size(); ++r) {
    text += Num((t[r] + shift) * time_factor);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      text += sep + Num(values[c][r] * columns[c].factor);
    }
    text += "\n";
  }
  return text;
}

const std::vector<ExportColumn> kColumns = {
    {"ref", "r/plant/output"}, {"out", "y/plant/output"}, {"cmd", "u/plant/input"}};

/// The maps of kColumns.
std::vector<std::string> Maps() {
  return {"--map", "r/plant/output=ref", "--map", "y/plant/output=out",
          "--map", "u/plant/input=cmd"};
}

/// A case folder with the CLI LTI base scenario (cli_lti: 0.05 s on the reference engine,
/// recorded every 2 ms, 26 rows) as s.toml and its run folder (from `loopbench run`).
struct AgainstCase {
  std::string dir, file, out, folder;
  Signals signals;
};

AgainstCase MakeCase(const std::string& name, const std::vector<std::string>& run_extra = {}) {
  AgainstCase c;
  c.dir = CaseDir("external_" + name);
  c.file = WriteText(c.dir + "/s.toml", LtiText());
  c.out = c.dir + "/out";
  std::vector<std::string> args = {"run", c.file, "--out", c.dir + "/runs"};
  args.insert(args.end(), run_extra.begin(), run_extra.end());
  const CliResult r = Cli(args);
  INFO(r.output);
  REQUIRE(r.code == 0);
  c.folder = c.dir + "/runs/cli_lti/reference";
  c.signals = ReadSignalsCsv(c.folder + "/signals.csv");
  REQUIRE(c.signals.rows.size() >= 26);
  return c;
}

CliResult Against(const AgainstCase& c, const std::string& target, const std::string& csv,
                  const std::vector<std::string>& extra) {
  std::vector<std::string> args = {"check", target, "--against", csv, "--out", c.out};
  args.insert(args.end(), extra.begin(), extra.end());
  return Cli(args);
}

std::vector<std::string> Join(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

json Engine(const AgainstCase& c) {
  return ReadJson(c.out + "/cli_lti/regression.json").at("engines").at("reference");
}

TEST_CASE(
    "check --against passes the run's own signals re-exported under other names and "
    "a time offset",
    "[regression][external]") {
  const AgainstCase c = MakeCase("own");
  // Another tool's time origin: its clock reads 0.5 s at the run's t = 0.
  const std::string text = Export(c.signals, "t_s", kColumns, 0.5);
  const std::string csv = WriteText(c.dir + "/ext.csv", text);
  const CliResult k =
      Against(c, c.folder, csv, Join(Maps(), {"--time-column", "t_s", "--time-offset", "-0.5"}));
  INFO(k.output);
  REQUIRE(k.code == 0);
  CHECK(Contains(k.output, "pass (3/3 channels"));
  const json r = ReadJson(c.out + "/cli_lti/regression.json");
  CHECK(r.at("passed") == true);
  CHECK(r.at("reference_kind") == "external");
  const json e = Engine(c);
  const json& x = e.at("external");
  CHECK(x.at("file") == csv);
  CHECK(x.at("csv_hash") == Fnv1a64Hex(text));
  CHECK(x.at("time_column") == "t_s");
  CHECK(x.at("time_offset") == -0.5);
  CHECK(x.at("rows") == 26);
  CHECK(x.at("compared_rows") == 26);
  CHECK(x.at("partial") == false);
  CHECK(Contains(x.at("interpolation").get<std::string>(), "linearly interpolated"));
  REQUIRE(x.at("map").size() == 3);
  CHECK(x.at("map")[1].at("channel") == "y/plant/output");
  CHECK(x.at("map")[1].at("column") == "out");
  CHECK(x.at("map")[1].at("scale") == 1.0);
  CHECK_FALSE(e.contains("reference_info"));
  // Only the mapped channels are compared, each inside its tube.
  REQUIRE(e.at("channels").size() == 3);
  for (const auto& [name, ch] : e.at("channels").items()) {
    INFO(name);
    CHECK(ch.at("passed") == true);
    CHECK(ch.at("max_excursion") == 0);
    CHECK(ch.at("max_abs_difference").get<double>() < 1e-9);
  }
  CHECK(Contains(ReadText(c.out + "/cli_lti/regression.md"), "External reference"));
  CHECK(PartialFiles(c.out).empty());

  // The scenario file: check runs it and compares the new run the same way.
  const CliResult f =
      Against(c, c.file, csv, Join(Maps(), {"--time-column", "t_s", "--time-offset=-0.5"}));
  INFO(f.output);
  CHECK(f.code == 0);
  CHECK(fs::exists(c.out + "/cli_lti/reference/signals.csv"));
}

TEST_CASE("check --against reads a semicolon file with quoted names and scaled units",
          "[regression][external]") {
  const AgainstCase c = MakeCase("units");
  // Time in milliseconds, the output in degrees, ';' separated, names quoted, a BOM and CR-LF.
  std::string text = Export(
      c.signals, "\"t_ms\"",
      {{"\"q_deg\"", "y/plant/output", 180 / M_PI}, {"\"u\"", "u/plant/input"}}, 0, 1000, ';');
  std::string crlf = "\xEF\xBB\xBF";
  for (char ch : text) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  const std::string csv = WriteText(c.dir + "/ext.csv", crlf);
  const CliResult k = Against(c, c.folder, csv,
                              {"--map", "y/plant/output=q_deg*0.017453292519943295", "--map",
                               "u/plant/input=u", "--time-column", "t_ms*0.001"});
  INFO(k.output);
  REQUIRE(k.code == 0);
  const json x = Engine(c).at("external");
  CHECK(x.at("separator") == ";");
  CHECK(x.at("time_scale") == 0.001);
  CHECK(x.at("map")[0].at("scale") == 0.017453292519943295);
  // Without the degree scale the output is 57 times too large: a failure, not a pass.
  const CliResult w =
      Against(c, c.folder, csv, {"--map", "y/plant/output=q_deg", "--time-column", "t_ms*0.001"});
  INFO(w.output);
  CHECK(w.code == 1);
  CHECK(Contains(w.output, "outside: y/plant/output at t = "));
}

TEST_CASE("check --against fails a column scaled by 1.01 and names that channel",
          "[regression][external]") {
  const AgainstCase c = MakeCase("scaled");
  const std::string csv = WriteText(c.dir + "/ext.csv", Export(c.signals, "time",
                                                               {{"ref", "r/plant/output"},
                                                                {"out", "y/plant/output", 1.01},
                                                                {"cmd", "u/plant/input"}}));
  const CliResult k = Against(c, c.folder, csv, Maps());
  INFO(k.output);
  CHECK(k.code == 1);
  CHECK(Contains(k.output, "FAIL (2/3 channels"));
  CHECK(Contains(k.output, "outside: y/plant/output at t = "));
  CHECK_FALSE(Contains(k.output, "outside: u/plant/input"));
  CHECK_FALSE(Contains(k.output, "outside: r/plant/output"));
  const json e = Engine(c);
  const json& y = e.at("channels").at("y/plant/output");
  CHECK(y.at("passed") == false);
  CHECK(y.at("max_excursion").get<double>() > 0);
  // The largest difference is 1 % of the output's largest value (about 0.93 at the end).
  const std::vector<double> out = c.signals.Column("y/plant/output");
  CHECK(y.at("max_abs_difference").get<double>() == Approx(0.01 * out.back()).epsilon(1e-6));
  CHECK(e.at("channels").at("u/plant/input").at("passed") == true);
  CHECK(e.at("channels").at("r/plant/output").at("passed") == true);
  CHECK(fs::exists(c.out + "/cli_lti/" + y.at("plot").get<std::string>()));
  CHECK(fs::exists(c.out + "/cli_lti/plots/reference__y_plant_output__difference.svg"));
  // A wider tube (a hardware log's tolerance) takes the 1 % in.
  const CliResult t = Against(c, c.folder, csv, Join(Maps(), {"--tolerance", "0.02"}));
  INFO(t.output);
  CHECK(t.code == 0);
  CHECK(Engine(c).at("channels").at("y/plant/output").at("tolerance") == 0.02);
}

TEST_CASE("check --against fails a time-shifted export without the matching offset",
          "[regression][external]") {
  // A longer log (0.06 s) whose clock runs 4 ms behind the run's: it covers the 0.05 s run,
  // and its samples at time t hold what the run had at t + 0.004 s.
  const AgainstCase longer = MakeCase("shift_long", {"--set", "duration=0.06"});
  const AgainstCase c = MakeCase("shift");
  const std::string csv =
      WriteText(c.dir + "/ext.csv", Export(longer.signals, "time", kColumns, -0.004));
  const CliResult k = Against(c, c.folder, csv, Maps());
  INFO(k.output);
  CHECK(k.code == 1);
  CHECK(Contains(k.output, "outside: y/plant/output at t = "));
  CHECK(Contains(k.output, "outside: r/plant/output at t = "));
  const CliResult a = Against(c, c.folder, csv, Join(Maps(), {"--time-offset", "0.004"}));
  INFO(a.output);
  CHECK(a.code == 0);
  const json x = Engine(c).at("external");
  CHECK(x.at("rows_outside_run_range").get<int>() > 0);  // the log's tail after the run's end
  CHECK(x.at("compared_range")[0].get<double>() == Approx(0).margin(1e-12));
  CHECK(x.at("compared_range")[1].get<double>() == Approx(0.05).margin(1e-12));

  // Shifted by 0.5 s with no offset, the ranges do not meet: an input error naming both.
  const std::string far = WriteText(c.dir + "/far.csv", Export(c.signals, "time", kColumns, 0.5));
  CheckExit2(Against(c, c.folder, far, Maps()),
             {far, "0.5 .. 0.55 s", "0 .. 0.05 s", "--time-offset"});
}

TEST_CASE("check --against interpolates the run linearly at the external sample times",
          "[regression][external]") {
  const AgainstCase c = MakeCase("midpoints");
  // External samples halfway between the run's rows, holding the mean of the two rows: what
  // linear interpolation of the run gives there (a nearest-row lookup would be off by half a
  // row's change, far outside the 0.002 tube on the rising output).
  const std::vector<double> t = c.signals.Column("time"), y = c.signals.Column("y/plant/output");
  std::string text = "time,out\n";
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    text += Num(0.5 * (t[k] + t[k + 1])) + "," + Num(0.5 * (y[k] + y[k + 1])) + "\n";
  }
  const std::string csv = WriteText(c.dir + "/mid.csv", text);
  // The midpoints start and end half a row inside the run's range: within one sample interval.
  const CliResult k = Against(c, c.folder, csv, {"--map", "y/plant/output=out"});
  INFO(k.output);
  REQUIRE(k.code == 0);
  const json y_result = Engine(c).at("channels").at("y/plant/output");
  CHECK(y_result.at("max_abs_difference").get<double>() < 1e-12);
  CHECK(Engine(c).at("external").at("compared_rows") == t.size() - 1);
}

TEST_CASE("check --against interpolates the run, so a finer run passes a coarser file and a "
          "coarser run is warned about",
          "[regression][external]") {
  const AgainstCase coarse = MakeCase("grid_coarse");  // recorded every 2 ms
  const AgainstCase fine = MakeCase("grid_fine", {"--set", "record.period=0.001"});
  const std::vector<std::string> same_names = {"--map", "y/plant/output=y/plant/output", "--map",
                                               "r/plant/output=r/plant/output"};
  // The 1 ms run at the 2 ms file's samples: its own rows (every other one), exact.
  const CliResult f = Against(fine, fine.folder, coarse.folder + "/signals.csv", same_names);
  INFO(f.output);
  CHECK(f.code == 0);
  CHECK_FALSE(Contains(f.output, "warning"));
  // The 2 ms run at the 1 ms file's samples: interpolated between its rows, also across the
  // reference step at 0.01 s (r = 0.5 at 0.009 s where the file holds 0): outside the tight
  // tube, with the warning that says why and what to change.
  const CliResult c = Against(coarse, coarse.folder, fine.folder + "/signals.csv", same_names);
  INFO(c.output);
  CHECK(c.code == 1);
  CHECK(Contains(c.output, "warning: the run is recorded every 0.002 s, the external file every "
                           "0.001 s"));
  CHECK(Contains(c.output, "record.period=0.001"));
  CHECK(Contains(c.output, "outside: r/plant/output at t = 0.009 s"));
}

TEST_CASE("check --against fails a run that diverged, also from its run folder",
          "[regression][external]") {
  // cli_unstable diverges near 0.45 s of its 1 s; the file is its own finite rows.
  const std::string dir = CaseDir("external_diverged");
  const std::string file = WriteText(dir + "/u.toml", UnstableText());
  REQUIRE(Cli({"run", file, "--out", dir + "/runs"}).code == 1);
  const std::string folder = dir + "/runs/cli_unstable/reference";
  std::istringstream in(ReadText(folder + "/signals.csv"));
  std::string text;
  for (std::string line; std::getline(in, line);) {
    if (!Contains(line, "nan") && !Contains(line, "inf")) text += line + "\n";
  }
  const std::string csv = WriteText(dir + "/ext.csv", text);
  for (const std::string& target : {folder, file}) {
    INFO(target);
    const CliResult k = Cli({"check", target, "--against", csv, "--map",
                             "y/plant/output=y/plant/output", "--out", dir + "/out"});
    INFO(k.output);
    CHECK(k.code == 1);
    CHECK(Contains(k.output, "the run diverged at t = 0.4"));
    const json r = ReadJson(dir + "/out/cli_unstable/regression.json");
    CHECK(r.at("engines").at("reference").at("diverged") == true);
  }
}

TEST_CASE("check --against compares a partial range only with --allow-partial",
          "[regression][external]") {
  const AgainstCase c = MakeCase("partial");
  // A log that starts 20 ms into the run.
  std::string text = Export(c.signals, "time", kColumns);
  std::istringstream in(text);
  std::string line, cut;
  while (std::getline(in, line)) {
    const std::size_t comma = line.find(',');
    if (line.rfind("time", 0) == 0 || std::stod(line.substr(0, comma)) >= 0.02 - 1e-12) {
      cut += line + "\n";
    }
  }
  const std::string csv = WriteText(c.dir + "/late.csv", cut);
  CheckExit2(Against(c, c.folder, csv, Maps()),
             {csv, "0.02 .. 0.05 s", "0 .. 0.05 s", "does not cover", "--allow-partial"});
  CHECK_FALSE(fs::exists(c.out + "/cli_lti"));
  const CliResult p = Against(c, c.folder, csv, Join(Maps(), {"--allow-partial"}));
  INFO(p.output);
  REQUIRE(p.code == 0);
  CHECK(Contains(p.output, "partial comparison"));
  const json e = Engine(c);
  CHECK(e.at("external").at("partial") == true);
  CHECK(e.at("external").at("compared_range")[0].get<double>() == Approx(0.02).margin(1e-12));
  CHECK(e.at("external").at("compared_rows") == 16);  // 0.02, 0.022, ..., 0.05
  CHECK(Contains(e.at("warnings")[0].get<std::string>(), "partial comparison"));
  // The overlap is compared for real: the output and command columns swapped fail.
  const std::string scaled =
      WriteText(c.dir + "/late_scaled.csv", Replace(cut, "time,ref,out,cmd", "time,ref,cmd,out"));
  const CliResult f = Against(c, c.folder, scaled, Join(Maps(), {"--allow-partial"}));
  INFO(f.output);
  CHECK(f.code == 1);
  CHECK(Contains(f.output, "outside: y/plant/output"));
}

TEST_CASE(
    "check --against exits 2 on bad files and options naming the file and the line or "
    "column",
    "[regression][external]") {
  const AgainstCase c = MakeCase("bad");
  const std::string good = Export(c.signals, "time", kColumns);
  const std::string good_csv = WriteText(c.dir + "/good.csv", good);
  // Line 5 of the file is the 4th sample (line 1 is the header); its cells.
  std::istringstream in(good);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  auto with_line5 = [&](const std::string& name, const std::string& replacement) {
    std::vector<std::string> copy = lines;
    copy[4] = replacement;
    std::string text;
    for (const std::string& l : copy) text += l + "\n";
    return WriteText(c.dir + "/" + name, text);
  };
  const std::string t4 = lines[4].substr(0, lines[4].find(','));
  const std::string rest4 = lines[4].substr(lines[4].find(','));

  bool writes = false;  // every section but one is bad input: nothing is written
  SECTION("a mapped column the file lacks") {
    CheckExit2(Against(c, c.folder, good_csv, {"--map", "y/plant/output=q1"}),
               {good_csv, "'q1'", "no column", "'time', 'ref', 'out', 'cmd'"});
  }
  SECTION("a mapped channel the run does not record") {
    CheckExit2(Against(c, c.folder, good_csv, {"--map", "y/joint1/angle=out"}),
               {good_csv, "y/joint1/angle", "does not record", "y/plant/output"});
    // From the scenario file: the run is made, then the map fails; its run folder is not kept.
    CheckExit2(Against(c, c.file, good_csv, {"--map", "y/joint1/angle=out"}),
               {good_csv, "y/joint1/angle", "does not record"});
  }
  SECTION("no time column") {
    const std::string csv =
        WriteText(c.dir + "/notime.csv", Replace(good, "time,ref", "clock,ref"));
    CheckExit2(Against(c, c.folder, csv, Maps()),
               {csv + ":1", "no time column", "'clock', 'ref', 'out', 'cmd'", "--time-column"});
  }
  SECTION("a --time-column the file lacks") {
    CheckExit2(Against(c, c.folder, good_csv, Join(Maps(), {"--time-column", "stamp"})),
               {good_csv + ":1", "'stamp'", "no such column"});
  }
  SECTION("time going back") {
    const std::string csv = with_line5("back.csv", "0.001" + rest4);
    CheckExit2(Against(c, c.folder, csv, Maps()),
               {csv + ":5", "column 'time'", "goes back", "line 4", "non-decreasing"});
  }
  SECTION("a NaN cell") {
    const std::string csv = with_line5("nan.csv", t4 + ",0,nan,0");
    CheckExit2(Against(c, c.folder, csv, Maps()), {csv + ":5", "column 'out'", "not finite"});
  }
  SECTION("an empty cell") {
    const std::string csv = with_line5("empty.csv", t4 + ",0,,0");
    CheckExit2(Against(c, c.folder, csv, Maps()), {csv + ":5", "column 'out'", "empty cell"});
  }
  SECTION("an empty cell in an unmapped column is not read") {
    const std::string csv = with_line5("unmapped.csv", t4 + ",,0,0");
    const CliResult k = Against(c, c.folder, csv, {"--map", "u/plant/input=cmd"});
    INFO(k.output);
    CHECK(k.code == 0);
    writes = true;
  }
  SECTION("a word in a number cell") {
    const std::string csv = with_line5("word.csv", t4 + ",0,abc,0");
    CheckExit2(Against(c, c.folder, csv, Maps()),
               {csv + ":5", "column 'out'", "'abc' is not a number"});
  }
  SECTION("a decimal comma in a semicolon file") {
    const std::string csv = WriteText(c.dir + "/comma.csv", "time;out\n0;0\n0,002;1\n");
    CheckExit2(Against(c, c.folder, csv, {"--map", "y/plant/output=out"}),
               {csv + ":3", "column 'time'", "'0,002' is not a number", "'.'"});
  }
  SECTION("a line with a missing cell") {
    const std::string csv = with_line5("short.csv", t4 + ",0,0");
    CheckExit2(Against(c, c.folder, csv, Maps()), {csv + ":5", "3 cells", "4 columns"});
  }
  SECTION("a missing file") {
    CheckExit2(Against(c, c.folder, c.dir + "/none.csv", Maps()),
               {c.dir + "/none.csv", "cannot be read"});
  }
  SECTION("a header and one sample") {
    const std::string csv = WriteText(c.dir + "/one.csv", "time,out\n0,0\n");
    CheckExit2(Against(c, c.folder, csv, {"--map", "y/plant/output=out"}), {csv, "at least 2"});
  }
  SECTION("a column named twice") {
    const std::string csv = WriteText(c.dir + "/twice.csv", "time,out,out\n0,0,0\n1,0,0\n");
    CheckExit2(Against(c, c.folder, csv, {"--map", "y/plant/output=out"}),
               {csv + ":1", "'out'", "occurs twice"});
  }
  SECTION("map syntax: no '=', a bad scale, a channel twice, none at all") {
    CheckExit2(Against(c, c.folder, good_csv, {"--map", "y/plant/output"}),
               {"--map 'y/plant/output'", "no '='", "CHANNEL=COLUMN*SCALE"});
    CheckExit2(Against(c, c.folder, good_csv, {"--map", "y/plant/output=out*deg"}),
               {"--map 'y/plant/output=out*deg'", "scale 'deg'"});
    CheckExit2(Against(c, c.folder, good_csv,
                       {"--map", "y/plant/output=out", "--map", "y/plant/output=ref"}),
               {"'y/plant/output' is mapped twice"});
    CheckExit2(Against(c, c.folder, good_csv, {}), {good_csv, "at least one --map"});
  }
  SECTION("options: unknown, misplaced, a bad tolerance") {
    CheckExit2(Against(c, c.folder, good_csv, Join(Maps(), {"--frobnicate", "1"})),
               {"--frobnicate"});
    CheckExit2(Cli({"check", c.folder, "--map", "y/plant/output=out", "--out", c.out}),
               {"--map", "--against"});
    CheckExit2(Cli({"check", c.folder, "--time-offset", "1", "--out", c.out}),
               {"--time-offset", "--against"});
    CheckExit2(Against(c, c.folder, good_csv, Join(Maps(), {"--references", c.dir})),
               {"--references", "--against"});
    CheckExit2(Against(c, c.folder, good_csv, Join(Maps(), {"--tolerance", "-1"})),
               {"--tolerance", "> 0"});
  }
  CHECK(fs::exists(c.out + "/cli_lti/regression.json") == writes);
  CHECK(fs::exists(c.out) == writes);
  CHECK(PartialFiles(c.dir).empty());
}

TEST_CASE("check --tolerance replaces the scenario's regression_tolerance for stored references "
          "too",
          "[regression][external]") {
  const AgainstCase c = MakeCase("tolerance");
  const std::string refs = c.dir + "/refs";
  REQUIRE(Cli({"bless", c.file, "--references", refs}).code == 0);
  const std::vector<std::string> base = {"check", c.file, "--references", refs, "--out", c.out,
                                         "--set", "controller.params.k=5.05"};
  // A 1 % gain change leaves the 0.002 tube and stays inside a 0.05 one.
  const CliResult tight = Cli(base);
  INFO(tight.output);
  CHECK(tight.code == 1);
  const CliResult wide = Cli(Join(base, {"--tolerance", "0.05"}));
  INFO(wide.output);
  CHECK(wide.code == 0);
  CHECK(Contains(wide.output, "tolerance 0.05 differs from the 0.002 recorded at the bless"));
  CheckExit2(Cli(Join(base, {"--tolerance", "0"})), {"--tolerance 0", "> 0"});
}

TEST_CASE("ReadExternalReference reads tab files with comments, quotes and scaled columns",
          "[regression][external]") {
  const std::string dir = CaseDir("external_reader");
  // Tab-separated; a quoted name holding the other separators; a '#' preamble, a blank line.
  const std::string file = WriteText(
      dir + "/log.tsv",
      "# logger v2, 1 kHz\n\n\"t\"\t\"q,1;a\"\tq*2\tnotes\n0\t1\t2\tstart\n0.001\t\"3\"\t4\t\n"
      "0.001\t5\t6\tsame time\n");
  ExternalOptions o;
  o.file = file;
  o.maps = {"y/a=q,1;a*0.5", "y/b=q*2"};
  const ExternalReference ext = ReadExternalReference(o);
  CHECK(ext.separator == '\t');
  CHECK(ext.columns == std::vector<std::string>{"t", "q,1;a", "q*2", "notes"});
  CHECK(ext.time_column == "t");
  CHECK(ext.time == std::vector<double>{0, 0.001, 0.001});
  CHECK(ext.lines == std::vector<std::size_t>{4, 5, 6});
  REQUIRE(ext.maps.size() == 2);
  CHECK(ext.maps[0].column == "q,1;a");
  CHECK(ext.maps[0].scale == 0.5);
  CHECK(ext.values[0] == std::vector<double>{0.5, 1.5, 2.5});
  CHECK(ext.maps[1].column == "q*2");  // a column's own name is taken whole
  CHECK(ext.maps[1].scale == 1);
  CHECK(ext.values[1] == std::vector<double>{2, 4, 6});
  CHECK(ext.csv_hash == Fnv1a64Hex(ReadText(file)));
  // loopbench channel names hold '/': a column may too.
  const ChannelMap m = ParseChannelMap("y/plant/output=y/plant/output*2", {"y/plant/output"});
  CHECK(m.column == "y/plant/output");
  CHECK(m.scale == 2);
  CHECK_THROWS_AS(ParseChannelMap("y/a=b*0", {"b"}), ConfigError);
}

TEST_CASE("ReadExternalReference points at a header that numpy savetxt wrote as a comment",
          "[regression][external]") {
  const std::string dir = CaseDir("external_numpy_header");
  ExternalOptions o;
  o.maps = {"y/plant/output=x"};
  // numpy.savetxt(f, a, delimiter=',', header='time,x') writes the header as '# time,x'.
  o.file = WriteText(dir + "/numpy.csv", "# time,x\n0.000000e+00,5.000000e-01\n1.0e-01,1.0e+00\n");
  std::string what;
  try {
    ReadExternalReference(o);
  } catch (const ConfigError& e) {
    what = e.what();
  }
  INFO(what);
  CHECK(Contains(what, o.file + ":2: no time column"));
  CHECK(Contains(what, "the comment line 1 ('# time,x')"));
  CHECK(Contains(what, "remove the '# '"));
  CHECK(Contains(what, "comments=''"));
  // The same with the time column named: the mapped column's error gets the hint too.
  o.time_column = "0.000000e+00";  // the first line's cells are taken as the header
  what.clear();
  try {
    ReadExternalReference(o);
  } catch (const ConfigError& e) {
    what = e.what();
  }
  INFO(what);
  CHECK(Contains(what, "no column 'x'"));
  CHECK(Contains(what, "comment line 1"));
  // A real header after a descriptive comment gets no hint: the comment is not column names.
  o.time_column.clear();
  o.file = WriteText(dir + "/described.csv", "# exported by the lab logger\nt,y\n0,0\n0.1,1\n");
  o.maps = {"y/plant/output=x"};
  what.clear();
  try {
    ReadExternalReference(o);
  } catch (const ConfigError& e) {
    what = e.what();
  }
  INFO(what);
  CHECK(Contains(what, "no column 'x'"));
  CHECK_FALSE(Contains(what, "comment line"));
}

}  // namespace
}  // namespace lb::cli_test
