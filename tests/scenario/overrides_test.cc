// `--set key.path=value`: the value goes through the TOML parser (a plain word is a string,
// anything else that does not parse is an error naming the argument, the key and the parse
// error), and every error about a key an override set names the argument instead of the file.

#include <catch2/catch.hpp>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "bench/core/params.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

using Catch::Contains;

/// The message of the ConfigError `f` throws ("" and a failed check if it throws none).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  FAIL_CHECK("no ConfigError");
  return "";
}

toml::table Set(const std::string& arg, toml::table root = {}) {
  ApplyOverride(&root, arg);
  return root;
}

/// The parse error toml++ reports for `v = <text>` (what the message must carry).
std::string TomlError(const std::string& text) {
  try {
    (void)toml::parse(std::string_view("v = " + text));
  } catch (const toml::parse_error& e) {
    return std::string(e.description());
  }
  FAIL("'" << text << "' parsed");
  return "";
}

TEST_CASE("overrides: --set values are TOML values", "[scenario][set]") {
  const toml::table t = Set("a.x=0.5");
  CHECK(t.at_path("a.x").value_exact<double>() == 0.5);
  CHECK(Set("a.n=3").at_path("a.n").value_exact<int64_t>() == 3);
  CHECK(Set("a=1e-3").at_path("a").value_exact<double>() == 1e-3);
  CHECK(std::isinf(*Set("a=inf").at_path("a").value_exact<double>()));
  CHECK(Set("a=-inf").at_path("a").value_exact<double>() < 0);
  CHECK(Set("a=true").at_path("a").value_exact<bool>() == true);
  CHECK(Set("a=\"two words\"").at_path("a").value_exact<std::string>() == "two words");
  CHECK(Set("a='lit'").at_path("a").value_exact<std::string>() == "lit");
  const toml::table arr = Set("c.bhat=[0.5, 3]");
  REQUIRE(arr.at_path("c.bhat").is_array());
  CHECK(arr.at_path("c.bhat[0]").value_exact<double>() == 0.5);
  CHECK(arr.at_path("c.bhat[1]").value_exact<int64_t>() == 3);
  const toml::table inl = Set("p={ kp = 2.0, ti = 0.05 }");
  CHECK(inl.at_path("p.kp").value_exact<double>() == 2.0);
  CHECK(inl.at_path("p.ti").value_exact<double>() == 0.05);
  // A comment after the value is TOML too.
  CHECK(Set("a=1 # one").at_path("a").value_exact<int64_t>() == 1);
}

TEST_CASE("overrides: --set takes a plain word as a string, and nothing else that fails to parse",
          "[scenario][set]") {
  for (const char* word : {"ode", "open_loop", "two-mass", "_x1", "Bullet2", "a-"}) {
    INFO(word);
    CHECK(Set(std::string("e=") + word).at_path("e").value_exact<std::string>() == word);
  }
  // Words TOML reads as values stay values.
  CHECK(Set("e=false").at_path("e").value_exact<bool>() == false);
  CHECK(std::isnan(*Set("e=nan").at_path("e").value_exact<double>()));
  for (const char* text : {"[0.5,3", "1.0.0", "a b", "", "-x", "my-file.csv", "ode # c", "0.5,3",
                           "\"open", "{kp = }", "1e", "9x"}) {
    INFO(text);
    const std::string arg = std::string("controller.params.bhat=") + text;
    const std::string msg = ErrorOf([&] { Set(arg); });
    CHECK_THAT(msg, Contains("from --set " + arg + ": controller.params.bhat: '" + text +
                             "' is not a TOML value (" + TomlError(text) + ")"));
    CHECK_THAT(msg, Contains("[A-Za-z_][A-Za-z0-9_-]*"));
  }
}

TEST_CASE("overrides: --set refuses a value that sets more than one key", "[scenario][set]") {
  for (const char* text : {"1\nb = 2", "1\n[x]\ny = 2", "1\na.c = 2"}) {
    INFO(text);
    const std::string msg = ErrorOf([&] { Set(std::string("a.b=") + text); });
    CHECK_THAT(msg, Contains("from --set a.b=") && Contains("more than one TOML value"));
  }
}

TEST_CASE("overrides: --set keys: quoted parts, '=' inside quotes, and what is not a key",
          "[scenario][set]") {
  const toml::table q = Set("references.\"r/a=b\".x=1");
  CHECK(q.at_path("references")["r/a=b"]["x"].value_exact<int64_t>() == 1);
  const toml::table bare = Set("references.r/plant/input.amplitude=2.5");
  CHECK(bare.at_path("references")["r/plant/input"]["amplitude"].value_exact<double>() == 2.5);
  // A literal part may hold a double quote and a backslash; they stay in the key.
  const toml::table lit = Set("a.'q\"b\\'.c=1");
  CHECK(lit.at_path("a")["q\"b\\"]["c"].value_exact<int64_t>() == 1);
  CHECK_THAT(ErrorOf([] { Set("duration"); }),
             Contains("--set 'duration': expected key.path=value"));
  CHECK_THAT(ErrorOf([] { Set("=0.1"); }), Contains("--set '=0.1': expected key.path=value"));
  CHECK_THAT(ErrorOf([] { Set("physics..step=0.1"); }),
             Contains("--set 'physics..step=0.1': malformed key 'physics..step'"));
  toml::table root;
  CHECK_THAT(ErrorOf([&] { SetByPath(&root, "", "1"); }), Contains("empty key"));
}

TEST_CASE("overrides: --set merges into the table: other keys stay, a scalar is no table",
          "[scenario][set]") {
  toml::table root = toml::parse("duration = 1.0\n[physics]\nstep = 0.001\nengine = \"ode\"\n");
  ApplyOverride(&root, "physics.step=0.002");
  CHECK(root.at_path("physics.step").value_exact<double>() == 0.002);
  CHECK(root.at_path("physics.engine").value_exact<std::string>() == "ode");
  CHECK(root.at_path("physics.step").node()->source().path != nullptr);
  // The file's own key keeps its line.
  CHECK(root.at_path("physics.engine").node()->source().begin.line == 4);
  CHECK(root.at_path("duration").value_exact<double>() == 1.0);
  const std::string msg = ErrorOf([&] { ApplyOverride(&root, "duration.x=1"); });
  CHECK(msg == "from --set duration.x=1: 'duration' is a number, not a table, so it has no key "
               "'x'");
}

TEST_CASE("a node set by --set is located by the argument", "[scenario][set]") {
  const toml::table t = Set("model.params.m2=abc");
  const toml::node* value = t.at_path("model.params.m2").node();
  REQUIRE(value);
  CHECK(WhereIs("s.toml", value->source()) == "from --set model.params.m2=abc (applied to s.toml)");
  CHECK(WhereIs("", value->source()) == "from --set model.params.m2=abc");
  // The tables the dotted key created too (an unknown section names the argument).
  CHECK(WhereIs("s.toml", t.at_path("model").node()->source()) ==
        "from --set model.params.m2=abc (applied to s.toml)");
  // A plain word as well.
  const toml::table w = Set("physics.engine=ode");
  CHECK(WhereIs("s.toml", w.at_path("physics.engine").node()->source()) ==
        "from --set physics.engine=ode (applied to s.toml)");
}

// ---- Through LoadScenario ---------------------------------------------------------------------

const std::string kShipped = std::string(LB_SOURCE_DIR) + "/bench/scenarios/";

// A first-order plant 1/(s+1) in closed loop with a PI controller, 50 ms.
const char* kLti = R"(duration = 0.05
[physics]
engine = "reference"
step = 0.001
[model]
type = "lti"
[model.params]
num = [1.0]
den = [1.0, 1.0]
[controller]
type = "pid"
period = 0.002
[controller.params]
k = 1.0
ti = 0.05
[references."r/plant/output"]
type = "step"
final = 1.0
)";

TEST_CASE("LoadScenario: a wrong type from --set names the argument, not the file",
          "[scenario][set]") {
  const std::string file = kShipped + "scara_tdc_step.toml";
  const std::string msg =
      ErrorOf([&] { LoadScenario(file, {"model.params.m2=abc"}); });
  CHECK(msg == "from --set model.params.m2=abc (applied to " + file +
                   "): model.params.m2: expected a number, got a string");
  // Out of range through --set, same attribution.
  CHECK_THAT(ErrorOf([&] { LoadScenario(file, {"model.params.m2=-1"}); }),
             Contains("from --set model.params.m2=-1 (applied to " + file +
                      "): model.params.m2: value -1 is out of range"));
}

TEST_CASE("LoadScenario: a malformed --set value is an error naming argument, key and parse",
          "[scenario][set]") {
  const std::string file = kShipped + "lti_tdc_bhat_sweep.toml";
  const std::string msg = ErrorOf([&] { LoadScenario(file, {"controller.params.bhat=[0.5,3"}); });
  CHECK_THAT(msg, Contains("from --set controller.params.bhat=[0.5,3: controller.params.bhat: "
                           "'[0.5,3' is not a TOML value (" +
                           TomlError("[0.5,3") + ")"));
  // The documented well-formed forms load.
  const Scenario ten = LoadScenario(file, {"controller.params.bhat=10"});
  CHECK(ten.controller.params.at_path("bhat[0]").value_exact<double>() == 10.0);
}

TEST_CASE("LoadScenario: errors from the file keep file:line:col beside a --set",
          "[scenario][set]") {
  std::string text = kLti;
  text.replace(text.find("duration = 0.05"), 15, "duration = \"x\"");
  const std::string msg = ErrorOf([&] { ParseScenario(text, "s.toml", {"physics.step=0.001"}); });
  CHECK(msg == "s.toml:1:12: duration: expected a number, got a string");
  // --set of that very key replaces it: the file's value is gone, and so is its error.
  CHECK(ParseScenario(text, "s.toml", {"duration=0.01"}).duration == 0.01);
}

TEST_CASE("LoadScenario: unknown keys introduced by --set name the argument and list the keys",
          "[scenario][set]") {
  const std::string phys = ErrorOf([] { ParseScenario(kLti, "s.toml", {"physics.stepp=0.001"}); });
  CHECK_THAT(phys, Contains("from --set physics.stepp=0.001 (applied to s.toml): unknown key "
                            "'physics.stepp'; known keys here: "));
  for (const char* key : {"engine", "step", "divergence_limit", "bullet", "ode"}) {
    CHECK_THAT(phys, Contains(key));
  }
  // A whole section that does not exist.
  const std::string top = ErrorOf([] { ParseScenario(kLti, "s.toml", {"phisics.step=0.001"}); });
  CHECK_THAT(top, Contains("from --set phisics.step=0.001 (applied to s.toml): unknown key "
                           "'phisics'; known keys here: ") &&
                      Contains("physics"));
  // In a controller's parameters (read by the controller registry).
  const std::string pid =
      ErrorOf([] { ParseScenario(kLti, "s.toml", {"controller.params.kk=2"}); });
  CHECK_THAT(pid, Contains("from --set controller.params.kk=2 (applied to s.toml)") &&
                      Contains("controller.params.kk") && Contains("kp"));
}

TEST_CASE("LoadScenario: checks made after reading name the --set that caused them",
          "[scenario][set]") {
  // Period not a multiple of the step.
  CHECK_THAT(ErrorOf([] { ParseScenario(kLti, "s.toml", {"controller.period=0.0015"}); }),
             Contains("from --set controller.period=0.0015 (applied to s.toml): "
                      "controller.period = 0.0015 s is not a whole multiple"));
  // An engine the model does not have, given as a bare word.
  CHECK_THAT(ErrorOf([] { ParseScenario(kLti, "s.toml", {"physics.engine=ode"}); }),
             Contains("from --set physics.engine=ode (applied to s.toml): physics.engine: model "
                      "'lti' has no engine 'ode'"));
  // An unknown value of an enumerated key.
  CHECK_THAT(ErrorOf([] { ParseScenario(kLti, "s.toml", {"report.final_value=last"}); }),
             Contains("from --set report.final_value=last (applied to s.toml): "
                      "report.final_value: unknown value 'last'; allowed: output, reference"));
  // The file's own errors after a --set still point into the file.
  std::string text = kLti;
  text.replace(text.find("period = 0.002"), 14, "period = 0.0015");
  CHECK_THAT(ErrorOf([&] { ParseScenario(text, "s.toml", {"duration=0.06"}); }),
             Contains("s.toml:12:10: controller.period = 0.0015 s"));
}

TEST_CASE("LoadScenario: --set values apply in order, a later one wins", "[scenario][set]") {
  const Scenario s = ParseScenario(kLti, "s.toml", {"duration=0.02", "duration=0.03"});
  CHECK(s.duration == 0.03);
  const Scenario q = ParseScenario(kLti, "s.toml", {"references.\"r/plant/output\".final=2"});
  CHECK(q.references.at("r/plant/output").final == 2.0);
}

}  // namespace
}  // namespace lb
