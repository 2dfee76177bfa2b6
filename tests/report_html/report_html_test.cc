// `loopbench report` (bench/app/report_command.cc, README "Reports"), tested as a person would
// look at it: a reduced metrics study on the mass-spring cart (two steps x two controllers, a
// video per step) is run and reported, and report.html is opened in headless Chromium: the DOM
// it builds has one table row per run, the best cells the study's own numbers say, one inline
// SVG per plot the study wrote plus one bar chart per metric, one <video> per MP4; the browser
// logs no console error (and a page with a script error shows that it would); a 1280x2000
// screenshot is not blank. Chromium is a package bench/quickstart installs: without it the
// test fails. Also: the step and sweep layouts, a run folder, a parity folder, and the exit-2
// errors (unknown folder kind, missing and corrupt study.json) that leave no report behind.

#include <png.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSource = LB_SOURCE_DIR;
const std::string kBinary = std::string(LB_BINARY_DIR) + "/loopbench";
const std::string kPidStep = kSource + "/bench/scenarios/mass_spring_pid_step.toml";

fs::path Fresh(const std::string& name) {
  const fs::path p = fs::path(LB_BINARY_DIR) / "tests_tmp" / "report_html" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

/// Runs `command` through the shell, stdout to `out`, stderr to `err`; the exit status.
int Shell(const std::string& command, const fs::path& out, const fs::path& err) {
  const std::string full = command + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int s = std::system(full.c_str());
  return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
}

struct Cli {
  int code;
  std::string out;  ///< stdout and stderr.
};

Cli Loopbench(const std::string& args, const fs::path& dir) {
  const int code = Shell(kBinary + " " + args, dir / "cli.out", dir / "cli.err");
  return {code, Slurp(dir / "cli.out") + Slurp(dir / "cli.err")};
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

bool HaveChromium() { return std::system("command -v chromium >/dev/null 2>&1") == 0; }

const std::string kChromium =
    "chromium --headless --no-sandbox --disable-gpu --enable-logging=stderr --v=0 ";

/// Chromium's console messages in its stderr log ("INFO:CONSOLE:...", "Uncaught ...").
std::vector<std::string> ConsoleLines(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line))
    if (line.find("CONSOLE") != std::string::npos || line.find("Uncaught") != std::string::npos)
      lines.push_back(line);
  return lines;
}

/// The fraction of pixels of an RGB(A) PNG that are not near white, and the number of distinct
/// colours (8 bits per channel).
std::pair<double, size_t> InkOf(const fs::path& png_path) {
  FILE* f = std::fopen(png_path.c_str(), "rb");
  REQUIRE(f != nullptr);
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  REQUIRE((png && info));
  if (setjmp(png_jmpbuf(png))) {
    std::fclose(f);
    FAIL("libpng could not decode " << png_path);
  }
  png_init_io(png, f);
  png_read_info(png, info);
  png_set_strip_16(png);
  png_set_palette_to_rgb(png);
  png_set_gray_to_rgb(png);
  png_set_strip_alpha(png);
  png_read_update_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const size_t stride = png_get_rowbytes(png, info);
  std::vector<png_byte> data(stride * h);
  std::vector<png_bytep> rows(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = data.data() + y * stride;
  png_read_image(png, rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(f);
  size_t ink = 0;
  std::map<unsigned, int> colours;
  for (png_uint_32 y = 0; y < h; ++y)
    for (png_uint_32 x = 0; x < w; ++x) {
      const png_byte* p = rows[y] + 3 * x;
      if (p[0] < 230 || p[1] < 230 || p[2] < 230) ++ink;
      colours[(p[0] << 16) | (p[1] << 8) | p[2]]++;
    }
  return {static_cast<double>(ink) / (static_cast<double>(w) * h), colours.size()};
}

const char kStiff[] =
    "[controller]\ntype = \"pid\"\nperiod = 1e-3\n[controller.params]\nk = 800.0\nti = 0.5\n"
    "td = 0.05\n";

/// The reduced metrics study: one case (1 s, small videos), two steps, two controllers.
fs::path RunMetricsStudy(const fs::path& dir) {
  Write(dir / "stiff.toml", kStiff);
  Write(dir / "ms.toml", R"(name = "ms"
description = "mass-spring cart: the scenario's PID against a stiffer one"
layout = "metrics"
metrics = ["cart.iae", "cart.u_peak", "cart.overshoot"]
metric_better = ["larger", "none", ""]
baseline = "own"
plot_channels = ["x/cart/position", "u/cart/force"]
render = true
[[cases]]
label = "short"
scenario = ")" + kPidStep + R"("
set = ["duration=1.0", "render.size=[320,240]", "render.fps=10"]
[[controllers]]
label = "own"
tune = "scenario"
[[controllers]]
label = "stiff"
tune = "given"
controller = "stiff.toml"
[[axes]]
key = 'references."r/cart/position".final'
values = [0.04, 0.02]
title = "Step"
)");
  const Cli study = Loopbench(
      "study '" + (dir / "ms.toml").string() + "' --jobs 2 --out '" + (dir / "out").string() + "'",
      dir);
  INFO(study.out);
  REQUIRE(study.code == 0);
  return dir / "out" / "ms";
}

TEST_CASE("report: a metrics study's page in headless Chromium", "[report_html]") {
  REQUIRE(HaveChromium());  // bench/quickstart installs the chromium package
  const fs::path dir = Fresh("metrics");
  const fs::path study = RunMetricsStudy(dir);
  const Cli report = Loopbench("report '" + study.string() + "'", dir);
  INFO(report.out);
  REQUIRE(report.code == 0);
  REQUIRE(fs::exists(study / "report.html"));
  REQUIRE(fs::exists(study / "report.md"));
  const json j = json::parse(Slurp(study / "study.json"));
  const size_t runs = j["runs"].size();
  REQUIRE(runs == 4);
  size_t svg_files = 0, videos = 0;
  for (const auto& e : fs::directory_iterator(study / "plots"))
    svg_files += e.path().extension() == ".svg";
  for (const auto& e : fs::directory_iterator(study / "videos"))
    videos += e.path().extension() == ".mp4";
  REQUIRE(svg_files == 4);  // 2 conditions x 2 plot channels
  REQUIRE(videos == 2);

  // Self-contained: no script, no external reference but the videos and the plots' links.
  const std::string html = Slurp(study / "report.html");
  CHECK(html.find("<script") == std::string::npos);
  CHECK(html.find("http://") == html.find("http://www.w3.org"));  // only SVG namespaces
  CHECK(html.find("https://") == std::string::npos);
  CHECK(html.find("<?xml") == std::string::npos);

  // The DOM as the browser built it.
  const fs::path url = fs::absolute(study / "report.html");
  REQUIRE(Shell(kChromium + "--dump-dom 'file://" + url.string() + "'", dir / "dom.html",
                dir / "dom.log") == 0);
  const std::string dom = Slurp(dir / "dom.html");
  const std::string log = Slurp(dir / "dom.log");
  REQUIRE(dom.find("Study ms") != std::string::npos);
  CHECK(Count(dom, "<tr class=\"run") == runs);
  CHECK(Count(dom, "<figure class=\"plot\">") == svg_files);
  CHECK(Count(dom, "<figure class=\"bar\">") == j["metrics"].size());
  CHECK(Count(dom, "<svg") == svg_files + j["metrics"].size());
  CHECK(Count(dom, "<video") == videos);
  for (const json& v : j["videos"])
    CHECK(dom.find("src=\"" + v["file"].get<std::string>() + "\"") != std::string::npos);
  // Inlined plots keep unique ids: no id is defined twice in the page.
  std::map<std::string, int> ids;
  const std::regex id_re("\\bid=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), id_re); it != std::sregex_iterator();
       ++it)
    ids[(*it)[1]]++;
  CHECK_FALSE(ids.empty());
  for (const auto& [id, n] : ids) {
    INFO(id);
    CHECK(n == 1);
  }
  // metric_better: IAE marked larger-is-better (to see the direction act), u_peak none, the
  // overshoot "" = from its name (smaller).
  REQUIRE(j["metrics"].size() == 3);
  CHECK(j["metrics"][0]["better"] == "larger");
  CHECK(j["metrics"][1]["better"] == "none");
  CHECK(j["metrics"][2]["better"] == "smaller");
  // The outcome line first: ok runs counted from study.json, and the study's verdicts.
  size_t ok_runs = 0;
  for (const json& run : j["runs"]) ok_runs += run["status"] == "ok";
  const std::string outcome =
      "verdicts: " + std::to_string(ok_runs) + " of " + std::to_string(runs) + " runs ok";
  INFO("outcome " << outcome);
  const size_t outcome_at = dom.find("<p class=\"outcome");
  REQUIRE(outcome_at != std::string::npos);
  CHECK(dom.find(outcome, outcome_at) == dom.find('>', outcome_at) + 1);
  CHECK(outcome_at < dom.find("<h2>"));  // above everything else
  CHECK(dom.find(j["passed"].get<bool>() ? "study verdicts passed" : "study verdicts FAILED",
                 outcome_at) < dom.find("</p>", outcome_at));
  // The best cells per condition, from study.json's numbers: each row's cells in order, "best"
  // where the row's value is its condition's largest (IAE), none (u_peak) or smallest
  // magnitude (overshoot).
  const std::regex row_re("<tr class=\"run[^\"]*\">(.*?)</tr>");
  const std::regex cell_re("<td class=\"num( best)?\">([^<]*)</td>");
  size_t k = 0;
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), row_re); it != std::sregex_iterator();
       ++it, ++k) {
    REQUIRE(k < runs);
    const json& run = j["runs"][k];
    const std::string row = (*it)[1];
    size_t m = 0;
    for (auto c = std::sregex_iterator(row.begin(), row.end(), cell_re);
         c != std::sregex_iterator(); ++c, ++m) {
      REQUIRE(m < j["metrics"].size());
      const std::string name = j["metrics"][m]["name"];
      double lowest = INFINITY, largest = -INFINITY;
      for (const json& other : j["runs"])
        if (other["condition"] == run["condition"]) {
          lowest = std::min(lowest, std::fabs(other["metrics"][name].get<double>()));
          largest = std::max(largest, other["metrics"][name].get<double>());
        }
      const double v = run["metrics"][name];
      INFO(run["condition"] << " " << run["controller"] << " " << name);
      CHECK(std::stod((*c)[2].str()) == Approx(v).epsilon(1e-3));
      const bool expected = m == 0 ? v == largest : m == 1 ? false : std::fabs(v) == lowest;
      CHECK((*c)[1].matched == expected);
    }
    CHECK(m == j["metrics"].size());
  }
  CHECK(k == runs);
  // No console error; the check finds one in a page that has one.
  CHECK(ConsoleLines(log).empty());
  Write(dir / "bad.html",
        "<!DOCTYPE html><html><body><p>x</p><script>no_such_function();"
        "</script></body></html>");
  Shell(kChromium + "--dump-dom 'file://" + fs::absolute(dir / "bad.html").string() + "'",
        dir / "bad.out", dir / "bad.log");
  CHECK_FALSE(ConsoleLines(Slurp(dir / "bad.log")).empty());

  // The screenshot shows a page: text, tables and plots, not a blank sheet.
  REQUIRE(Shell(kChromium + "--screenshot='" + (dir / "shot.png").string() +
                    "' --window-size=1280,2000 'file://" + url.string() + "'",
                dir / "shot.out", dir / "shot.log") == 0);
  const auto [ink, colours] = InkOf(dir / "shot.png");
  INFO("ink " << ink << ", colours " << colours);
  CHECK(ink > 0.02);
  CHECK(colours > 50);

  // The plots in the study's condition order (0.04 before 0.02, as the axis lists them, not by
  // name), per condition the response x before the command u.
  {
    std::vector<std::string> conditions;
    for (const json& run : j["runs"])
      if (std::find(conditions.begin(), conditions.end(), run["condition"]) == conditions.end())
        conditions.push_back(run["condition"]);
    REQUIRE(conditions.size() == 2);
    REQUIRE(conditions[0] > conditions[1]);  // the study's order is not the alphabetical one
    std::vector<std::string> expected, shown;
    for (const std::string& c : conditions)
      for (const std::string& ch : {"x_cart_position", "u_cart_force"})
        expected.push_back(c + "__" + ch);
    const std::regex caption_re("<figcaption>([^ <]+) \\(<a href=\"plots/");
    for (auto it = std::sregex_iterator(dom.begin(), dom.end(), caption_re);
         it != std::sregex_iterator(); ++it)
      shown.push_back((*it)[1]);
    CHECK(shown == expected);
  }
  // The bars in the colours of the response plots: each controller's legend colour in the bar
  // charts is its trace colour in the study's plots (the non-grey strokes of the plot SVG, in
  // the order drawn = the [[controllers]] order).
  {
    std::vector<std::string> plot_colours;
    const std::string plot = Slurp(
        study / "plots" / (j["runs"][0]["condition"].get<std::string>() + "__x_cart_position.svg"));
    const std::regex stroke_re("stroke:rgb\\(([0-9.]+)%,([0-9.]+)%,([0-9.]+)%\\)");
    for (auto it = std::sregex_iterator(plot.begin(), plot.end(), stroke_re);
         it != std::sregex_iterator(); ++it) {
      double c[3];
      for (int i = 0; i < 3; ++i) c[i] = std::stod((*it)[i + 1]);
      if (std::max({c[0], c[1], c[2]}) - std::min({c[0], c[1], c[2]}) < 5) continue;  // grey
      char hex[8];
      std::snprintf(hex, sizeof hex, "#%02x%02x%02x", static_cast<int>(std::lround(c[0] * 2.55)),
                    static_cast<int>(std::lround(c[1] * 2.55)),
                    static_cast<int>(std::lround(c[2] * 2.55)));
      if (std::find(plot_colours.begin(), plot_colours.end(), hex) == plot_colours.end())
        plot_colours.push_back(hex);
    }
    REQUIRE(plot_colours.size() == 2);  // own, stiff
    const std::regex legend_re(
        "width=\"12\" height=\"12\" "
        "fill=\"(#[0-9a-f]{6})\"(?:/>|></rect>)<text[^>]*>([^<]+)</text>");
    size_t legends = 0;
    for (auto it = std::sregex_iterator(dom.begin(), dom.end(), legend_re);
         it != std::sregex_iterator(); ++it, ++legends) {
      const std::string label = (*it)[2];
      INFO(label);
      CHECK((*it)[1] == plot_colours.at(label == "own" ? 0 : 1));
    }
    CHECK(legends == 2 * j["metrics"].size());
  }
  // Value labels: 3 significant digits; a negative bar's label below its end, inside the axes.
  {
    const std::regex value_re(
        "<text class=\"value\" x=\"[^\"]+\" y=\"([^\"]+)\"[^>]*>([^<]+)</text>");
    size_t values = 0;
    for (auto it = std::sregex_iterator(dom.begin(), dom.end(), value_re);
         it != std::sregex_iterator(); ++it, ++values) {
      const std::string v = (*it)[2];
      INFO(v);
      size_t digits = 0;
      for (char ch : v.substr(0, v.find('e')))
        digits += std::isdigit(static_cast<unsigned char>(ch)) != 0;
      const std::string lead = v.substr(0, v.find_first_of("123456789"));
      CHECK(digits - std::count(lead.begin(), lead.end(), '0') <= 3);
      const double y = std::stod((*it)[1]);
      CHECK(y > 30);   // below the title (baseline 18)
      CHECK(y < 250);  // above the group names (the axes end at 250)
    }
    CHECK(values == runs * j["metrics"].size());
  }
  // Controllers: one "given:", the scenario controller's type and parameters from the runs'
  // scenario.toml.
  {
    const std::regex ctrl_re("<tr><td>(own|stiff)</td><td>([^<]*)</td></tr>");
    std::map<std::string, std::string> how;
    for (auto it = std::sregex_iterator(dom.begin(), dom.end(), ctrl_re);
         it != std::sregex_iterator(); ++it)
      how[(*it)[1]] = (*it)[2];
    REQUIRE(how.size() == 2);
    CHECK(Count(how["stiff"], "given:") == 1);
    CHECK(how["stiff"].find("pid") != std::string::npos);
    // mass_spring_pid_step.toml: pid, period 1e-3 s, k = 400, ti = 0.5 s, td = 0.05 s.
    CHECK(how["own"].find("pid every 0.001 s: ") != std::string::npos);
    for (const std::string p : {"k = 400,", "ti = 0.5,", "td = 0.05,"})
      CHECK(how["own"].find(p) != std::string::npos);
  }

  // report.md: the same rows, the best value in bold, the videos linked.
  const std::string md = Slurp(study / "report.md");
  CHECK(Count(md, "\n| short__0.0") == runs);
  CHECK(Count(md, "**") >= 2 * 3);
  CHECK(Count(md, "](videos/") == videos);
}

TEST_CASE("report: step and sweep layouts, a run folder and a parity folder", "[report_html]") {
  const fs::path dir = Fresh("layouts");
  Write(dir / "stiff.toml", kStiff);
  Write(dir / "st.toml", "name = \"st\"\nscenario = \"" + kPidStep +
                             "\"\nreference = \"r/cart/position\"\n[[controllers]]\nlabel = "
                             "\"own\"\ntune = \"scenario\"\n[[controllers]]\nlabel = \"stiff\"\n"
                             "tune = \"given\"\ncontroller = \"stiff.toml\"\n[[axes]]\nkey = "
                             "'references.\"r/cart/position\".final'\nvalues = [0.02, 0.04]\n");
  Write(dir / "sw.toml", "name = \"sw\"\nlayout = \"sweep\"\nscenario = \"" + kPidStep +
                             "\"\nmetrics = [\"cart.iae\"]\n[sweep]\nkey = "
                             "\"controller.params.k\"\nvalues = [100, 400, 800]\n[[cases]]\n"
                             "label = \"enc\"\n[[cases]]\nlabel = \"exact\"\nset = "
                             "[\"model.params.encoder_counts=0\"]\n");
  const std::string out = (dir / "out").string();
  for (const std::string s : {"st", "sw"}) {
    const Cli c =
        Loopbench("study '" + (dir / (s + ".toml")).string() + "' --out '" + out + "'", dir);
    INFO(c.out);
    REQUIRE(c.code == 0);
    const Cli r =
        Loopbench("report '" + out + "/" + s + "' --out '" + out + "/rep_" + s + "'", dir);
    INFO(r.out);
    REQUIRE(r.code == 0);
    const std::string html = Slurp(dir / "out" / ("rep_" + s) / "report.html");
    const json j = json::parse(Slurp(dir / "out" / s / "study.json"));
    CHECK(Count(html, "<tr class=\"run") == j["runs"].size());
    // --out elsewhere: the links lead back into the study folder.
    CHECK(html.find("href=\"../" + s + "/plots/") != std::string::npos);
  }
  // The step layout marks a not-settled cell and never calls it best.
  const json st = json::parse(Slurp(dir / "out/st/study.json"));
  const std::string st_html = Slurp(dir / "out/rep_st/report.html");
  size_t flagged = 0;
  for (const json& r : st["runs"]) flagged += r["classification"] != "ok";
  CHECK(Count(st_html, "<tr class=\"run flag\">") == flagged);
  const std::regex flag_row("<tr class=\"run flag\">(.*?)</tr>");
  for (auto it = std::sregex_iterator(st_html.begin(), st_html.end(), flag_row);
       it != std::sregex_iterator(); ++it)
    CHECK((*it)[1].str().find("best") == std::string::npos);

  const Cli run = Loopbench("run '" + kPidStep +
                                "' --engine all --render --set duration=1.0 --set "
                                "'render.size=[320,240]' --set render.fps=10 --out '" +
                                out + "/run'",
                            dir);
  INFO(run.out);
  REQUIRE(run.code == 0);
  const fs::path parity = dir / "out/run/mass_spring_pid_step";
  // A regression check below the parity folder whose scenario differs from the blessed one (a
  // gain changed in the 7th digit): its warning shows in the parity report.
  const Cli nested = Loopbench("check '" + kPidStep +
                                   "' --engine ode --set controller.params.k=400.0000004 --out '" +
                                   (parity / "ode").string() + "'",
                               dir);
  INFO(nested.out);
  REQUIRE((nested.code == 0 || nested.code == 1));
  const json nj = json::parse(Slurp(parity / "ode/mass_spring_pid_step/regression.json"));
  const json& warnings = nj["engines"]["ode"]["warnings"];
  REQUIRE(warnings.size() >= 1);  // the scenario hash differs from the blessed one
  REQUIRE(Loopbench("report '" + parity.string() + "'", dir).code == 0);
  const std::string ph = Slurp(parity / "report.html");
  // Every engine run folder has a row, an engine entry and its video: the reference engine (the
  // parity baseline, not in parity.json's engines) as well as bullet and ode.
  std::vector<std::string> engine_runs;
  size_t run_videos = 0;
  for (const auto& e : fs::directory_iterator(parity))
    if (fs::exists(e.path() / "summary.json")) {
      engine_runs.push_back(e.path().filename().string());
      run_videos += fs::exists(e.path() / "video.mp4");
    }
  REQUIRE(engine_runs.size() == 3);
  REQUIRE(run_videos == 3);
  const json pj = json::parse(Slurp(parity / "parity.json"));
  CHECK(Count(ph, "<tr class=\"run") == engine_runs.size());
  for (const std::string& e : engine_runs) {
    INFO(e);
    const std::string label = pj["engines"].contains(e) ? e : e + " (parity baseline)";
    CHECK(ph.find("<tr class=\"run\"><td>run</td><td>" + label + "</td>") != std::string::npos);
    CHECK(ph.find("src=\"" + e + "/video.mp4\"") != std::string::npos);
  }
  const size_t engines_at = ph.find("<dt>Engines</dt><dd>");
  REQUIRE(engines_at != std::string::npos);
  CHECK(Count(ph.substr(engines_at, ph.find("</dd>", engines_at) - engines_at), "<br>") ==
        engine_runs.size());
  CHECK(Count(ph, "<video") == run_videos + fs::exists(parity / "parity.mp4"));
  CHECK(ph.find("parity bullet: passed") != std::string::npos);
  CHECK(ph.find("parity ode: passed") != std::string::npos);
  for (const json& w : warnings)
    CHECK(ph.find("<li>warning ode: " + w.get<std::string>() + "</li>") != std::string::npos);
  CHECK(ph.find(", " + std::to_string(warnings.size()) + " warning") <
        ph.find("</p>", ph.find("<p class=\"outcome")));
  REQUIRE(Loopbench("report '" + (parity / "bullet").string() + "'", dir).code == 0);
  const std::string rh = Slurp(parity / "bullet/report.html");
  CHECK(Count(rh, "<tr class=\"run") == 1);
  CHECK(rh.find("Bullet") != std::string::npos);
}

TEST_CASE("report: an unknown folder, a missing or corrupt study.json exit 2", "[report_html]") {
  const fs::path dir = Fresh("errors");
  fs::create_directories(dir / "empty");
  Cli c = Loopbench("report '" + (dir / "empty").string() + "'", dir);
  CHECK(c.code == 2);
  CHECK_THAT(c.out, Catch::Contains((dir / "empty").string()) && Catch::Contains("study folder") &&
                        Catch::Contains("run folder"));
  CHECK_FALSE(fs::exists(dir / "empty/report.html"));

  fs::create_directories(dir / "nojson");
  Write(dir / "nojson/table.csv", "condition\n");
  c = Loopbench("report '" + (dir / "nojson").string() + "'", dir);
  CHECK(c.code == 2);
  CHECK_THAT(c.out,
             Catch::Contains((dir / "nojson/study.json").string()) && Catch::Contains("missing"));
  CHECK_FALSE(fs::exists(dir / "nojson/report.html"));

  fs::create_directories(dir / "corrupt");
  Write(dir / "corrupt/study.json", "{\"study\": \"x\", \"runs\": [");
  c = Loopbench("report '" + (dir / "corrupt").string() + "'", dir);
  CHECK(c.code == 2);
  CHECK_THAT(c.out,
             Catch::Contains((dir / "corrupt/study.json").string()) && Catch::Contains("corrupt"));
  CHECK_FALSE(fs::exists(dir / "corrupt/report.html"));
  for (const auto& e : fs::directory_iterator(dir / "corrupt"))
    CHECK(e.path().filename() == "study.json");  // no temporary left behind
}

TEST_CASE("report: a regression folder with failing channels, a run's own regression verdict",
          "[report_html]") {
  REQUIRE(HaveChromium());  // bench/quickstart installs the chromium package
  const fs::path dir = Fresh("regression");
  // The stored ode reference, run with the proportional gain 400 -> 420: the command and the
  // states leave the tight tube, the reference channel does not.
  const Cli check =
      Loopbench("check '" + kPidStep + "' --engine ode --set controller.params.k=420 --out '" +
                    (dir / "chk").string() + "'",
                dir);
  INFO(check.out);
  REQUIRE(check.code == 1);
  const fs::path folder = dir / "chk/mass_spring_pid_step";
  const json g = json::parse(Slurp(folder / "regression.json"));
  REQUIRE(g["passed"] == false);
  std::vector<std::string> failing, passing;
  for (auto& [channel, c] : g["engines"]["ode"]["channels"].items())
    (c["passed"].get<bool>() ? passing : failing).push_back(channel);
  REQUIRE_FALSE(failing.empty());
  REQUIRE_FALSE(passing.empty());
  const Cli report = Loopbench("report '" + folder.string() + "'", dir);
  INFO(report.out);
  REQUIRE(report.code == 0);
  const fs::path url = fs::absolute(folder / "report.html");
  REQUIRE(Shell(kChromium + "--dump-dom 'file://" + url.string() + "'", dir / "dom.html",
                dir / "dom.log") == 0);
  const std::string dom = Slurp(dir / "dom.html");
  CHECK(ConsoleLines(Slurp(dir / "dom.log")).empty());
  REQUIRE(dom.find("Regression: mass_spring_pid_step") != std::string::npos);
  // One verdict row per engine and channel; each failing channel in a FAIL row with its
  // excursion and time as regression.json has them.
  CHECK(Count(dom, "<tr class=\"channel fail\">") == failing.size());
  CHECK(Count(dom, "<tr class=\"channel pass\">") == passing.size());
  for (const std::string& ch : failing) {
    INFO(ch);
    const json& c = g["engines"]["ode"]["channels"][ch];
    const std::regex row("<tr class=\"channel fail\"><td>ode</td><td>" + ch +
                         "</td><td class=\"status\">FAIL</td><td>tol 0\\.002: [^<]*</td><td "
                         "class=\"num\">([^ <]+)[^<]*</td><td class=\"num\">([^<]+)</td>");
    std::smatch m;
    REQUIRE(std::regex_search(dom, m, row));
    CHECK(std::stod(m[1].str()) == Approx(c["max_excursion"].get<double>()).epsilon(1e-3));
    CHECK(std::stod(m[2].str()) == Approx(c["at_time"].get<double>()).epsilon(1e-3));
  }
  // The failing channels' plots inlined: the run against the reference and its tube, and the
  // difference, as check wrote them.
  size_t svg_files = 0;
  for (const auto& e : fs::directory_iterator(folder / "plots"))
    svg_files += e.path().extension() == ".svg";
  CHECK(svg_files == 2 * failing.size());
  CHECK(Count(dom, "<figure class=\"plot\">") == svg_files);
  CHECK(Count(dom, "<svg") == svg_files);
  const size_t outcome_at = dom.find("<p class=\"outcome bad\">verdicts: ");
  REQUIRE(outcome_at != std::string::npos);
  // The outcome counts the warnings of regression.json (the scenario changed: --set).
  const size_t nw = g["engines"]["ode"]["warnings"].size();
  CHECK(nw >= 1);
  CHECK(dom.find("regression FAILED (mass_spring_pid_step ode, " + std::to_string(nw) + " warning",
                 outcome_at) < dom.find("</p>", outcome_at));
  for (const json& w : g["engines"]["ode"]["warnings"])
    CHECK(dom.find("<li>warning ode: " + w.get<std::string>() + "</li>") != std::string::npos);
  // A stored reference: the page says so.
  CHECK(dom.find("Regression: mass_spring_pid_step against its stored references") !=
        std::string::npos);
  CHECK(dom.find("regression mass_spring_pid_step ode: FAILED: " + std::to_string(failing.size()) +
                 " of " + std::to_string(failing.size() + passing.size()) + " channels outside") !=
        std::string::npos);
  // The screenshot of the page is not blank.
  REQUIRE(Shell(kChromium + "--screenshot='" + (dir / "shot.png").string() +
                    "' --window-size=1280,1600 'file://" + url.string() + "'",
                dir / "shot.out", dir / "shot.log") == 0);
  CHECK(InkOf(dir / "shot.png").first > 0.02);
  CHECK(Count(Slurp(folder / "report.md"), "| **FAIL** |") == failing.size());

  // A run folder checked into itself: its report shows the (passing) regression verdict.
  const Cli run =
      Loopbench("run '" + kPidStep + "' --engine ode --out '" + (dir / "run").string() + "'", dir);
  INFO(run.out);
  REQUIRE(run.code == 0);
  const fs::path run_dir = dir / "run/mass_spring_pid_step/ode";
  REQUIRE(fs::exists(run_dir / "summary.json"));
  const Cli self =
      Loopbench("check '" + run_dir.string() + "' --out '" + run_dir.string() + "'", dir);
  INFO(self.out);
  REQUIRE(self.code == 0);
  REQUIRE(fs::exists(run_dir / "mass_spring_pid_step/regression.json"));
  REQUIRE(Loopbench("report '" + run_dir.string() + "'", dir).code == 0);
  const std::string rh = Slurp(run_dir / "report.html");
  // Its warnings (regression.json's), counted in the outcome and listed.
  const json sj = json::parse(Slurp(run_dir / "mass_spring_pid_step/regression.json"));
  const size_t sw = sj["engines"]["ode"]["warnings"].size();
  CHECK(rh.find("<p class=\"outcome good\">verdicts: 1 of 1 runs ok; regression passed (1 engine "
                "check" +
                (sw == 0 ? std::string()
                         : ", " + std::to_string(sw) + " warning" + (sw == 1 ? "" : "s")) +
                ")</p>") != std::string::npos);
  for (const json& w : sj["engines"]["ode"]["warnings"])
    CHECK(rh.find("<li>warning ode: " + w.get<std::string>() + "</li>") != std::string::npos);

  // check --against an external CSV (the run's own position in mm, every 10th sample): the
  // report says external, never "stored reference", and describes the file, its hash, the map
  // with its scale and the compared range as regression.json has them.
  {
    std::ifstream sig(run_dir / "signals.csv");
    std::string line;
    REQUIRE(std::getline(sig, line));
    std::vector<std::string> header;
    std::stringstream hs(line);
    for (std::string h; std::getline(hs, h, ',');) header.push_back(h);
    const auto column = [&](const std::string& name) {
      for (size_t i = 0; i < header.size(); ++i)
        if (header[i] == name || header[i] == "\"" + name + "\"") return i;
      FAIL("no column " << name << " in signals.csv");
      return size_t{0};
    };
    const size_t tc = column("time"), xc = column("x/cart/position");
    std::ostringstream ext;
    ext << "t,pos_mm\n";
    for (size_t k = 0; std::getline(sig, line); ++k) {
      if (k % 10) continue;
      std::vector<std::string> cells;
      std::stringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%s,%.12g\n", cells.at(tc).c_str(),
                    std::stod(cells.at(xc)) * 1000);
      ext << buf;
    }
    Write(dir / "ext.csv", ext.str());
  }
  const Cli against =
      Loopbench("check '" + run_dir.string() + "' --against '" + (dir / "ext.csv").string() +
                    "' --map 'x/cart/position=pos_mm*0.001' --time-column t "
                    "--out '" +
                    (dir / "ext").string() + "'",
                dir);
  INFO(against.out);
  REQUIRE(against.code == 0);
  const fs::path ext_folder = dir / "ext/mass_spring_pid_step";
  const json xj = json::parse(Slurp(ext_folder / "regression.json"));
  REQUIRE(xj["reference_kind"] == "external");
  REQUIRE(Loopbench("report '" + ext_folder.string() + "'", dir).code == 0);
  const std::string xh = Slurp(ext_folder / "report.html");
  CHECK(xh.find("stored reference") == std::string::npos);
  CHECK(xh.find("Regression: mass_spring_pid_step against an external reference") !=
        std::string::npos);
  const json& xe = xj["engines"]["ode"]["external"];
  CHECK(xh.find((dir / "ext.csv").string() + " (FNV-1a " + xe["csv_hash"].get<std::string>()) !=
        std::string::npos);
  CHECK(xh.find("map x/cart/position = 0.001 \u00d7 pos_mm;") != std::string::npos);
  CHECK(xh.find("interpolation: " + xe["interpolation"].get<std::string>()) != std::string::npos);
  CHECK(rh.find("regression mass_spring_pid_step ode: passed") != std::string::npos);
  CHECK(Count(rh, "<tr class=\"channel pass\">") == passing.size() + failing.size());

  // A corrupt regression.json, of a regression folder or below a run folder: exit 2 naming it,
  // no report written.
  fs::remove(folder / "report.html");
  Write(folder / "regression.json", "{\"passed\": false, \"engines\": {\"ode\": ");
  Cli bad = Loopbench("report '" + folder.string() + "'", dir);
  CHECK(bad.code == 2);
  CHECK_THAT(bad.out,
             Catch::Contains((folder / "regression.json").string()) && Catch::Contains("corrupt"));
  CHECK_FALSE(fs::exists(folder / "report.html"));
  fs::remove(run_dir / "report.html");
  Write(run_dir / "mass_spring_pid_step/regression.json",
        "{\"passed\": true, \"engines\": {\"ode\": {\"passed\": true}}}");
  bad = Loopbench("report '" + run_dir.string() + "'", dir);
  CHECK(bad.code == 2);
  CHECK_THAT(bad.out,
             Catch::Contains((run_dir / "mass_spring_pid_step/regression.json").string()) &&
                 Catch::Contains("channels"));
  CHECK_FALSE(fs::exists(run_dir / "report.html"));
}

TEST_CASE("report: metric_better is checked strictly", "[report_html]") {
  const fs::path dir = Fresh("better");
  for (const auto& [value, expect] : std::vector<std::pair<std::string, std::string>>{
           {"[\"bigger\"]", "metric_better[0] = 'bigger'"},
           {"[\"larger\", \"smaller\"]", "metric_better has 2 entries but metrics has 1"}}) {
    Write(dir / "b.toml",
          "name = \"b\"\nlayout = \"metrics\"\nmetrics = [\"cart.iae\"]\n"
          "metric_better = " +
              value + "\n[[cases]]\nlabel = \"c\"\nscenario = \"" + kPidStep +
              "\"\n[[controllers]]\nlabel = \"own\"\ntune = "
              "\"scenario\"\n");
    const Cli c = Loopbench(
        "study '" + (dir / "b.toml").string() + "' --out '" + (dir / "out").string() + "'", dir);
    INFO(c.out);
    CHECK(c.code == 2);
    CHECK_THAT(c.out, Catch::Contains((dir / "b.toml").string()) && Catch::Contains(expect));
    CHECK_FALSE(fs::exists(dir / "out/b/study.json"));
  }
}

}  // namespace
