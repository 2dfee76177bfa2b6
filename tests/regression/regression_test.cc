// `loopbench bless` and `loopbench check` (README "Regression"): the stored reference pair
// <scenario>/<engine>.{csv,json}, a check that passes on the blessed behaviour and fails,
// naming channel, time and excursion, on a changed one; bad references (missing, corrupt,
// edited, another channel set, another time range) exit 2 naming the file; writes leave no
// half-written file.

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench/run/golden.h"
#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// A case folder with the CLI LTI base scenario (cli_lti, reference engine, 26 rows) as s.toml
/// and an empty references folder.
struct GoldenCase {
  std::string dir, file, refs, out;
  std::string csv() const { return refs + "/cli_lti/reference.csv"; }
  std::string sidecar() const { return refs + "/cli_lti/reference.json"; }
};

GoldenCase MakeCase(const std::string& name) {
  GoldenCase c;
  c.dir = CaseDir("regression_" + name);
  c.file = WriteText(c.dir + "/s.toml", LtiText());
  c.refs = c.dir + "/refs";
  c.out = c.dir + "/out";
  return c;
}

CliResult Bless(const GoldenCase& c, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"bless", c.file, "--references", c.refs};
  args.insert(args.end(), extra.begin(), extra.end());
  return Cli(args);
}

CliResult Check(const GoldenCase& c, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"check", c.file, "--references", c.refs, "--out", c.out};
  args.insert(args.end(), extra.begin(), extra.end());
  return Cli(args);
}

/// Rewrites the stored CSV as `text` and makes the sidecar agree (hash, rows), as a bless of
/// that trajectory would have: the tests of channel sets and time ranges need a consistent
/// pair that differs from the run.
void ReplaceReferenceCsv(const GoldenCase& c, const std::string& text) {
  WriteText(c.csv(), text);
  json j = ReadJson(c.sidecar());
  j["csv_hash"] = Fnv1a64Hex(text);
  std::size_t lines = 0;
  for (char ch : text) lines += ch == '\n';
  j["stored_rows"] = lines - 1;
  WriteText(c.sidecar(), j.dump(2));
}

/// Every line of `text` with its `column`-th comma-separated cell removed.
std::string DropColumn(const std::string& text, std::size_t column) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    cells.erase(cells.begin() + static_cast<long>(column));
    for (std::size_t k = 0; k < cells.size(); ++k) out += (k ? "," : "") + cells[k];
    out += "\n";
  }
  return out;
}

TEST_CASE("bless writes the reference pair and check passes on the same behaviour",
          "[regression]") {
  const GoldenCase c = MakeCase("bless_check");
  const CliResult b = Bless(c);
  INFO(b.output);
  REQUIRE(b.code == 0);
  CHECK(Contains(b.output, "y/plant/output"));
  CHECK(Contains(b.output, "new"));
  REQUIRE(fs::exists(c.csv()));
  const json j = ReadJson(c.sidecar());
  for (const char* k : {"loopbench_version", "engine_description", "build_type",
                        "scenario_hash", "date", "csv_hash"}) {
    INFO(k);
    CHECK_FALSE(j.at(k).get<std::string>().empty());
  }
  CHECK(j.at("scenario") == "cli_lti");
  CHECK(j.at("engine") == "reference");
  CHECK(j.at("tolerance") == 0.002);
  CHECK(j.at("recorded_rows") == 26);
  CHECK(j.at("stored_rows") == 26);
  CHECK(j.at("decimation") == 1);
  CHECK(j.at("max_rows") == kMaxReferenceRows);
  CHECK(ReadSignals(c.csv()).time.size() == 26);
  CHECK(PartialFiles(c.refs).empty());

  const CliResult k = Check(c);
  INFO(k.output);
  CHECK(k.code == 0);
  CHECK(Contains(k.output, "pass"));
  const json r = ReadJson(c.out + "/cli_lti/regression.json");
  CHECK(r.at("passed") == true);
  const json& channels = r.at("engines").at("reference").at("channels");
  CHECK(channels.contains("y/plant/output"));
  CHECK(channels.contains("u/plant/input"));
  for (const auto& [name, ch] : channels.items()) {
    INFO(name);
    CHECK(ch.at("passed") == true);
    CHECK(ch.at("max_excursion") == 0);
  }
  CHECK(r.at("engines").at("reference").at("warnings").empty());
  CHECK(fs::exists(c.out + "/cli_lti/regression.md"));
  CHECK_FALSE(fs::exists(c.out + "/cli_lti/plots"));
  CHECK(fs::exists(c.out + "/cli_lti/reference/signals.csv"));
  CHECK(PartialFiles(c.out).empty());

  // A run folder is checked from its signals.csv and scenario.toml.
  const CliResult run = Cli({"run", c.file, "--out", c.dir + "/runs"});
  REQUIRE(run.code == 0);
  const CliResult f = Cli({"check", c.dir + "/runs/cli_lti/reference", "--references", c.refs,
                           "--out", c.dir + "/out_folder"});
  INFO(f.output);
  CHECK(f.code == 0);
}

TEST_CASE("bless keeps every k-th row, k = ceil(rows / kMaxReferenceRows), and the last one",
          "[regression]") {
  const GoldenCase c = MakeCase("decimation");
  // 10 s at a 2 ms recording period: 5001 rows, every 17th kept (k = ceil(5001/300)) + the last.
  const CliResult b = Bless(c, {"--set", "duration=10"});
  INFO(b.output);
  REQUIRE(b.code == 0);
  const json j = ReadJson(c.sidecar());
  CHECK(j.at("recorded_rows") == 5001);
  CHECK(j.at("decimation") == 17);
  const Csv csv = ReadSignals(c.csv());
  CHECK(csv.time.size() == 296);  // rows 0, 17, ..., 4998 (295) and row 5000
  CHECK(j.at("stored_rows") == csv.time.size());
  CHECK(csv.time.size() <= kMaxReferenceRows);
  CHECK(csv.time.back() == Approx(10.0).margin(1e-12));
  CHECK(csv.time[1] == Approx(0.034).margin(1e-12));
  // The full-rate run stays inside the tube of its own decimated trajectory.
  const CliResult k = Check(c, {"--set", "duration=10"});
  INFO(k.output);
  CHECK(k.code == 0);
}

TEST_CASE("check fails a changed gain naming channel, time and excursion and bless shows the change",
          "[regression]") {
  const GoldenCase c = MakeCase("perturbed");
  REQUIRE(Bless(c).code == 0);
  const CliResult k = Check(c, {"--set", "controller.params.k=5.5"});
  INFO(k.output);
  CHECK(k.code == 1);
  CHECK(Contains(k.output, "FAIL"));
  CHECK(Contains(k.output, "y/plant/output at t = "));
  CHECK(Contains(k.output, "u/plant/input at t = "));
  // The changed scenario is still compared, with the hash difference said.
  CHECK(Contains(k.output, "scenario hash"));
  const json r = ReadJson(c.out + "/cli_lti/regression.json");
  CHECK(r.at("passed") == false);
  const json& y = r.at("engines").at("reference").at("channels").at("y/plant/output");
  CHECK(y.at("passed") == false);
  CHECK(y.at("max_excursion").get<double>() > 0);
  CHECK(y.at("at_time").is_number());
  // The reference channel r/plant/output does not depend on the gain.
  CHECK(r.at("engines").at("reference").at("channels").at("r/plant/output").at("passed") ==
        true);
  const std::string plot = c.out + "/cli_lti/" + y.at("plot").get<std::string>();
  CHECK(fs::exists(plot));
  CHECK(fs::exists(c.out + "/cli_lti/plots/reference__y_plant_output.svg"));
  CHECK(fs::exists(c.out + "/cli_lti/plots/reference__y_plant_output__difference.png"));
  CHECK(Contains(ReadText(c.out + "/cli_lti/regression.md"), "**no**"));

  // A tiny change inside the tube passes.
  CHECK(Check(c, {"--set", "controller.params.k=5.0000001"}).code == 0);

  // Re-blessing with the new gain says which channels changed and by how much.
  const CliResult b = Bless(c, {"--set", "controller.params.k=5.5"});
  INFO(b.output);
  REQUIRE(b.code == 0);
  CHECK(Contains(b.output, "y/plant/output"));
  CHECK(Contains(b.output, "changed: max |diff|"));
  CHECK(Contains(b.output, "unchanged"));
  CHECK_FALSE(Contains(b.output, "r/plant/output "));  // unchanged channels are not listed
  CHECK(Check(c, {"--set", "controller.params.k=5.5"}).code == 0);
  CHECK(Check(c).code == 1);
}

TEST_CASE("check fails a run that diverges before the reference ends", "[regression]") {
  const GoldenCase c = MakeCase("diverged");
  REQUIRE(Bless(c).code == 0);
  const CliResult k = Check(c, {"--set", "controller.params.k=-10"});
  INFO(k.output);
  CHECK(k.code == 1);
  CHECK(Contains(k.output, "diverged at t = "));
  const json r = ReadJson(c.out + "/cli_lti/regression.json");
  CHECK(r.at("engines").at("reference").at("diverged") == true);
  CHECK(r.at("passed") == false);
}

TEST_CASE("check exits 2 naming the file for a missing or corrupt reference", "[regression]") {
  const GoldenCase c = MakeCase("corrupt");
  SECTION("no reference at all") {
    CheckExit2(Check(c), {"cli_lti", "bless"});
    CheckExit2(Check(c, {"--engine", "reference"}), {c.sidecar(), "missing"});
  }
  REQUIRE(Bless(c).code == 0);
  SECTION("one byte of the CSV changed") {
    std::string text = ReadText(c.csv());
    const std::size_t at = text.find_last_of("123456789");
    REQUIRE(at != std::string::npos);
    text[at] = text[at] == '9' ? '8' : '9';
    WriteText(c.csv(), text);
    CheckExit2(Check(c), {c.csv(), "hash", "re-bless"});
  }
  SECTION("the CSV is missing") {
    fs::remove(c.csv());
    CheckExit2(Check(c), {c.csv(), "missing"});
  }
  SECTION("the sidecar is not JSON") {
    WriteText(c.sidecar(), "{ \"scenario\": ");
    CheckExit2(Check(c), {c.sidecar(), "not valid JSON"});
  }
  SECTION("the sidecar lacks a field") {
    json j = ReadJson(c.sidecar());
    j.erase("tolerance");
    WriteText(c.sidecar(), j.dump());
    CheckExit2(Check(c), {c.sidecar(), "tolerance"});
  }
  SECTION("a consistent pair whose CSV does not parse") {
    ReplaceReferenceCsv(c, "\"time\",\"y/plant/output\"\n0,abc\n0.1,1\n");
    CheckExit2(Check(c), {c.csv()});
  }
  CHECK_FALSE(fs::exists(c.out + "/cli_lti"));  // nothing written for bad input
}

TEST_CASE("check exits 2 when the channel sets or the time ranges differ", "[regression]") {
  const GoldenCase c = MakeCase("channels");
  REQUIRE(Bless(c).code == 0);
  const std::string text = ReadText(c.csv());
  const std::string header = text.substr(0, text.find('\n'));
  REQUIRE(Contains(header, "\"y/plant/output\""));
  SECTION("the reference lacks a channel the run records") {
    // Columns: time, then the channels; drop the last one.
    std::size_t columns = 1;
    for (char ch : header) columns += ch == ',';
    const std::string last = header.substr(header.rfind(',') + 1);
    ReplaceReferenceCsv(c, DropColumn(text, columns - 1));
    CheckExit2(Check(c), {c.csv(), "lacks", last.substr(1, last.size() - 2)});
  }
  SECTION("the reference has a channel the run does not record") {
    ReplaceReferenceCsv(
        c, Replace(text, "\"y/plant/output\"", "\"y/plant/elsewhere\""));
    CheckExit2(Check(c), {c.csv(), "y/plant/elsewhere", "not recorded"});
  }
  SECTION("another recording grid") {
    CheckExit2(Check(c, {"--set", "record.period=0.005"}), {c.csv(), "recording grid"});
  }
  SECTION("another duration") {
    CheckExit2(Check(c, {"--set", "duration=0.04"}), {c.csv(), "time ranges differ"});
  }
}

TEST_CASE("bless writes atomically and never blesses a diverged run", "[regression]") {
  const GoldenCase c = MakeCase("atomic");
  REQUIRE(Bless(c).code == 0);
  const std::string csv = ReadText(c.csv()), sidecar = ReadText(c.sidecar());
  // A negative gain makes the loop unstable: the run diverges and nothing is written.
  const CliResult b = Bless(c, {"--set", "controller.params.k=-10"});
  INFO(b.output);
  CheckExit2(b, {"diverged", "not blessed"});
  CHECK(ReadText(c.csv()) == csv);
  CHECK(ReadText(c.sidecar()) == sidecar);
  CHECK(PartialFiles(c.refs).empty());
  for (const auto& e : fs::recursive_directory_iterator(c.refs)) {
    INFO(e.path());
    CHECK_FALSE(Contains(e.path().filename().string(), ".new-"));
  }
  // A CSV replaced without its sidecar (a bless interrupted between its two renames) is
  // detected, not compared.
  REQUIRE(Bless(c, {"--set", "controller.params.k=6"}).code == 0);
  const std::string csv6 = ReadText(c.csv());
  WriteText(c.sidecar(), sidecar);
  CheckExit2(Check(c), {c.csv(), "hash"});
  CHECK(csv6 != csv);
}

TEST_CASE("check of a run folder reads summary.json: a shorter run is a range error, not a "
          "divergence", "[regression]") {
  const GoldenCase c = MakeCase("folder_summary");
  REQUIRE(Bless(c).code == 0);
  REQUIRE(Cli({"run", c.file, "--set", "duration=0.02", "--out", c.dir + "/short"}).code == 0);
  const std::string short_run = c.dir + "/short/cli_lti/reference";
  const CliResult k = Cli({"check", short_run, "--references", c.refs, "--out", c.out});
  INFO(k.output);
  CheckExit2(k, {c.csv(), "time ranges differ", "duration changed"});
  CHECK_FALSE(Contains(k.output, "diverged"));  // was "the run diverged at t = 0.02 s", exit 1
  // Without summary.json the folder's own scenario (duration 0.02 s) says the run is complete.
  fs::remove(short_run + "/summary.json");
  const CliResult n = Cli({"check", short_run, "--references", c.refs, "--out", c.out});
  INFO(n.output);
  CheckExit2(n, {"time ranges differ"});
  CHECK(Contains(n.output, "no summary.json"));
  CHECK(Contains(n.output, "taken as not diverged"));
  CHECK_FALSE(Contains(n.output, "the run diverged"));

  // A run that diverged: its summary.json says so (exit 1), and without it the early end does.
  Cli({"run", c.file, "--set", "controller.params.k=-10", "--out", c.dir + "/div"});
  const std::string div_run = c.dir + "/div/cli_lti/reference";
  REQUIRE(ReadJson(div_run + "/summary.json").at("status") == "diverged");
  const double at = ReadJson(div_run + "/summary.json").at("diverged_at").get<double>();
  const CliResult d = Cli({"check", div_run, "--references", c.refs, "--out", c.out});
  INFO(d.output);
  CHECK(d.code == 1);
  CHECK(Contains(d.output, fmt::format("diverged at t = {:g} s", at)));
  fs::remove(div_run + "/summary.json");
  const CliResult d2 = Cli({"check", div_run, "--references", c.refs, "--out", c.out});
  INFO(d2.output);
  CHECK(d2.code == 1);
  CHECK(Contains(d2.output, "taken as diverged"));
  // A summary.json that is not one is bad input.
  WriteText(div_run + "/summary.json", "{ \"status\": ");
  CheckExit2(Cli({"check", div_run, "--references", c.refs, "--out", c.out}),
             {div_run + "/summary.json", "not valid JSON"});
  WriteText(div_run + "/summary.json", "{ \"status\": \"fine\" }");
  CheckExit2(Cli({"check", div_run, "--references", c.refs, "--out", c.out}),
             {div_run + "/summary.json", "\"fine\"", "allowed: ok, failed_checks, diverged"});
}

TEST_CASE("check refuses --set with a run folder", "[regression]") {
  const GoldenCase c = MakeCase("folder_set");
  REQUIRE(Bless(c).code == 0);
  REQUIRE(Cli({"run", c.file, "--out", c.dir + "/runs"}).code == 0);
  const std::string folder = c.dir + "/runs/cli_lti/reference";
  const CliResult k = Cli({"check", folder, "--references", c.refs, "--out", c.out, "--set",
                           "controller.params.k=5.5"});
  INFO(k.output);
  CheckExit2(k, {folder, "--set controller.params.k=5.5", "scenario file"});
  CHECK_FALSE(fs::exists(c.out + "/cli_lti"));
  // Without --set the same folder passes (the refusal is about the option, not the folder).
  CHECK(Cli({"check", folder, "--references", c.refs, "--out", c.out}).code == 0);
}

TEST_CASE("check of a run folder reports the channel units of a scenario-file check",
          "[regression]") {
  const std::string dir = CaseDir("regression_folder_units");
  const std::string file = ShippedScenario("mass_spring_open_loop");
  const std::string refs = dir + "/refs";
  const std::vector<std::string> shorter = {"--set", "duration=0.2"};
  std::vector<std::string> bless = {"bless", file, "--engine", "reference", "--references", refs};
  bless.insert(bless.end(), shorter.begin(), shorter.end());
  REQUIRE(Cli(bless).code == 0);
  const std::vector<std::string> changed = {"--set", "duration=0.2", "--set",
                                            "model.params.stiffness=150"};
  std::vector<std::string> run = {"run", file, "--engine", "reference", "--out", dir + "/runs"};
  run.insert(run.end(), changed.begin(), changed.end());
  Cli(run);
  const CliResult f = Cli({"check", dir + "/runs/mass_spring_open_loop/reference",
                           "--references", refs, "--out", dir + "/out_folder"});
  std::vector<std::string> check = {"check", file, "--engine", "reference", "--references", refs,
                                    "--out", dir + "/out_file"};
  check.insert(check.end(), changed.begin(), changed.end());
  const CliResult s = Cli(check);
  INFO(f.output);
  INFO(s.output);
  REQUIRE(f.code == 1);
  REQUIRE(s.code == 1);
  CHECK(Contains(f.output, " m\n"));  // "outside: y/cart/position at t = ... s by ... m"
  const json jf = ReadJson(dir + "/out_folder/mass_spring_open_loop/regression.json");
  const json js = ReadJson(dir + "/out_file/mass_spring_open_loop/regression.json");
  const json& cf = jf.at("engines").at("reference").at("channels");
  const json& cs = js.at("engines").at("reference").at("channels");
  CHECK(cf.at("y/cart/position").at("unit") == "m");
  CHECK(cf.at("u/cart/force").at("unit") == "N");
  for (const auto& [name, ch] : cs.items()) {
    INFO(name);
    CHECK(cf.at(name).at("unit") == ch.at("unit"));
  }
  // The terminal lines name the same units.
  for (const std::string& line : {std::string("y/cart/position at t = "),
                                  std::string("y/cart/velocity at t = ")}) {
    INFO(line);
    const std::size_t a = f.output.find(line), b = s.output.find(line);
    REQUIRE(a != std::string::npos);
    REQUIRE(b != std::string::npos);
    CHECK(f.output.substr(a, f.output.find('\n', a) - a) ==
          s.output.substr(b, s.output.find('\n', b) - b));
  }
}

TEST_CASE("bless prints its overrides, a changed scenario hash, units and an unreadable "
          "previous reference", "[regression]") {
  const GoldenCase c = MakeCase("bless_messages");
  const CliResult first = Bless(c);
  INFO(first.output);
  REQUIRE(first.code == 0);
  CHECK_FALSE(Contains(first.output, "overrides"));
  CHECK_FALSE(Contains(first.output, "scenario hash"));
  const std::string old_hash = ReadJson(c.sidecar()).at("scenario_hash");
  // The same scenario again: no hash note.
  const CliResult same = Bless(c);
  INFO(same.output);
  CHECK_FALSE(Contains(same.output, "scenario hash"));
  const CliResult b = Bless(c, {"--set", "controller.params.k=5.5"});
  INFO(b.output);
  REQUIRE(b.code == 0);
  CHECK(Contains(b.output, "overrides: --set controller.params.k=5.5"));
  const std::string new_hash = ReadJson(c.sidecar()).at("scenario_hash");
  REQUIRE(new_hash != old_hash);
  CHECK(Contains(b.output, "scenario hash " + new_hash + " differs from the previous bless's " +
                               old_hash));
  // The run folder's summary.json gives the channels' units; bless prints them after |diff|.
  REQUIRE(Cli({"run", c.file, "--out", c.dir + "/runs"}).code == 0);
  const std::string unit =
      ReadJson(c.dir + "/runs/cli_lti/reference/summary.json").at("units").at("y/plant/output");
  const std::string line = b.output.substr(b.output.find("y/plant/output"));
  INFO(line);
  CHECK(Contains(line.substr(0, line.find('\n')),
                 unit.empty() ? std::string(" at t = ") : " " + unit + " at t = "));
  // A corrupt previous reference is said to be unreadable, not "new".
  WriteText(c.sidecar(), "{ \"scenario\": ");
  const CliResult r = Bless(c);
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(Contains(r.output, "previous reference unreadable: " + c.sidecar()));
  CHECK(Contains(r.output, "not valid JSON"));
  CHECK_FALSE(Contains(r.output, " new"));
  CHECK(Check(c).code == 0);
}

TEST_CASE("bless --engine all replaces no reference when a later engine diverges",
          "[regression]") {
  const std::string dir = CaseDir("regression_bless_all");
  const std::string file = ShippedScenario("mass_spring_open_loop");
  const std::string refs = dir + "/refs";
  // A coarse step: bullet (stable here) runs first, ODE diverges on the stiff spring, the
  // reference engine (exact zero-order hold) never does.
  const std::vector<std::string> coarse = {"--set", "physics.step=0.1", "--set",
                                           "controller.period=0.1", "--set", "record.period=0.1",
                                           "--engine", "all", "--references", refs};
  std::vector<std::string> ok = {"bless", file};
  ok.insert(ok.end(), coarse.begin(), coarse.end());
  REQUIRE(Cli(ok).code == 0);
  std::map<std::string, std::string> before;
  for (const char* e : {"bullet", "ode", "reference"}) {
    before[e] = ReadText(ReferenceCsvPath(refs, "mass_spring_open_loop", e)) +
                ReadText(ReferenceJsonPath(refs, "mass_spring_open_loop", e));
  }
  std::vector<std::string> stiff = ok;
  stiff.insert(stiff.end(), {"--set", "model.params.stiffness=1000"});
  const CliResult b = Cli(stiff);
  INFO(b.output);
  CheckExit2(b, {"ode", "diverged", "not blessed"});
  for (const char* e : {"bullet", "ode", "reference"}) {
    INFO(e);
    CHECK(ReadText(ReferenceCsvPath(refs, "mass_spring_open_loop", e)) +
              ReadText(ReferenceJsonPath(refs, "mass_spring_open_loop", e)) ==
          before[e]);
  }
  CHECK(PartialFiles(refs).empty());
  for (const auto& e : fs::recursive_directory_iterator(refs)) {
    INFO(e.path());
    CHECK_FALSE(Contains(e.path().filename().string(), ".new-"));
  }
}

TEST_CASE("check says the recording grid changed, not the duration, for another record period",
          "[regression]") {
  const GoldenCase c = MakeCase("grid_message");
  REQUIRE(Bless(c).code == 0);
  // 0.006 s does not divide 0.05 s: the run ends at 0.048 s, so the range differs too.
  const CliResult k = Check(c, {"--set", "record.period=0.006"});
  INFO(k.output);
  CheckExit2(k, {c.csv(), "time ranges differ", "recording grid changed", "every 0.002 s",
                 "every 0.006 s"});
  CHECK_FALSE(Contains(k.output, "duration changed"));
}

TEST_CASE("DecimateRows keeps every k-th row and the last: at most max_rows + 1 rows",
          "[regression]") {
  for (const std::size_t rows : {1, 2, 299, 300, 301, 599, 600, 601, 4000, 5001, 9000}) {
    Recording rec;
    rec.channels = {Channel{"y/a", "m"}};
    rec.columns.resize(1);
    for (std::size_t r = 0; r < rows; ++r) {
      rec.time.push_back(0.001 * static_cast<double>(r));
      rec.columns[0].push_back(static_cast<double>(r));
    }
    std::size_t k = 0;
    const Recording out = DecimateRows(rec, 300, &k);
    INFO(rows);
    CHECK(k == (rows + 299) / 300);
    CHECK(out.rows() <= 301);
    CHECK(out.time.back() == rec.time.back());
    CHECK(out.channels[0].unit == "m");
    for (std::size_t r = 0; r + 1 < out.rows(); ++r) {
      CHECK(out.columns[0][r] == static_cast<double>(r * k));
    }
  }
  // The bound is reached: 600 rows, k = 2, rows 0, 2, ..., 598 and the last, 599.
  std::size_t k = 0;
  Recording rec;
  rec.channels = {Channel{"y/a", ""}};
  rec.columns.resize(1);
  for (std::size_t r = 0; r < 600; ++r) {
    rec.time.push_back(static_cast<double>(r));
    rec.columns[0].push_back(static_cast<double>(r));
  }
  CHECK(DecimateRows(rec, 300, &k).rows() == 301);
  CHECK(k == 2);
}

TEST_CASE("LOOPBENCH_REFERENCES replaces the default references folder and is named",
          "[regression]") {
  const GoldenCase c = MakeCase("environment");
  REQUIRE(setenv("LOOPBENCH_REFERENCES", c.refs.c_str(), 1) == 0);
  const CliResult b = Cli({"bless", c.file});
  const CliResult k = Cli({"check", c.file, "--out", c.out});
  unsetenv("LOOPBENCH_REFERENCES");
  INFO(b.output);
  INFO(k.output);
  CHECK(b.code == 0);
  CHECK(fs::exists(c.csv()));
  CHECK(Contains(b.output, "into " + c.refs + "/cli_lti/"));
  CHECK(k.code == 0);
  CHECK(Contains(k.output, "against " + c.refs + "/cli_lti/"));
  // --references wins over the variable.
  const GoldenCase other = MakeCase("environment_other");
  REQUIRE(setenv("LOOPBENCH_REFERENCES", c.refs.c_str(), 1) == 0);
  const CliResult o = Bless(other);
  unsetenv("LOOPBENCH_REFERENCES");
  CHECK(o.code == 0);
  CHECK(fs::exists(other.csv()));
  const CliResult help = Cli({"check", "--help"});
  CHECK(Contains(help.output, "LOOPBENCH_REFERENCES"));
}

TEST_CASE("regression_channel_tolerance widens the tube of the channels it names, only those",
          "[regression]") {
  GoldenCase c = MakeCase("channel_tolerance");
  REQUIRE(Bless(c).code == 0);
  // Without a rule the changed gain fails the output and the command.
  REQUIRE(Check(c, {"--set", "controller.params.k=5.5"}).code == 1);
  const std::string rule = std::string("\n[[report.regression_channel_tolerance]]\n") +
                           "channels = [\"u/*\", \"y/plant/outp*\", \"x/*\"]\ntolerance = 0.5\n" +
                           "reason = \"a test: wide on purpose\"\n";
  WriteText(c.file, LtiText() + rule);
  const CliResult k = Check(c, {"--set", "controller.params.k=5.5"});
  INFO(k.output);
  CHECK(k.code == 0);
  CHECK(Contains(k.output, "u/*, y/plant/outp*, x/*: 0.5"));
  const json r = ReadJson(c.out + "/cli_lti/regression.json");
  const json& ch = r.at("engines").at("reference").at("channels");
  CHECK(ch.at("y/plant/output").at("tolerance").get<double>() == 0.5);
  CHECK(ch.at("y/plant/output").at("tolerance_reason") == "a test: wide on purpose");
  CHECK(ch.at("u/plant/input").at("tolerance").get<double>() == 0.5);
  // A channel no rule names keeps the scenario's regression_tolerance.
  CHECK(ch.at("r/plant/output").at("tolerance").get<double>() == 0.002);
  CHECK_FALSE(ch.at("r/plant/output").contains("tolerance_reason"));
  CHECK(Contains(ReadText(c.out + "/cli_lti/regression.md"), "a test: wide on purpose"));
  // --tolerance is one tube for every channel: the rule no longer applies.
  CHECK(Check(c, {"--set", "controller.params.k=5.5", "--tolerance", "0.002"}).code == 1);
  // A pattern that matches no stored channel is bad input (a typo would leave the channel it
  // meant on the tight tube unnoticed).
  WriteText(c.file, LtiText() + rule + "\n[[report.regression_channel_tolerance]]\n" +
                        "channels = [\"y/plant/ouptut\"]\ntolerance = 0.1\n");
  const CliResult typo = Check(c);
  INFO(typo.output);
  CHECK(typo.code == 2);
  CHECK(Contains(typo.output, "y/plant/ouptut"));
  CHECK(Contains(typo.output, "matches none of the channels"));
}

}  // namespace
}  // namespace lb::cli_test
