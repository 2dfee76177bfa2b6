// The shipped SCARA controller comparison (bench/studies/scara_controllers.toml): the study file
// parses, both cases add the same stated joint friction to the paper's frictionless arm, its
// TDC-PID is the scenarios' (Lee 2008, Sec. 6: omega_n = 10 rad/s, zeta = 1, the well-tuned b-hat)
// in both cases, its given velocity-PID file installs on both bases and holds exactly the gains
// TdcToPid derives from that TDC; on the unloaded step the velocity form's set-point kick; the
// decentralized ultimate-gain tuning finds a K_u on each joint with the friction (and none
// without it), and its Z-N PID overshoots far more than the TDC-PID.

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "bench/study/study.h"
#include "bench/study/study_steps.h"
#include "bench/tune/tune_options.h"
#include "bench/tune/ultimate_gain.h"
#include "controllers/tdc/tdc.h"
#include "tests/study/study_test_util.h"

namespace lb {
namespace {

const std::string kStudy = std::string(LB_SOURCE_DIR) + "/bench/studies/scara_controllers.toml";

/// Value i of a numeric controller parameter: a number, an array of one value (the same for every
/// loop) or an array with one value per loop.
double ParamAt(const toml::table& params, const std::string& key, size_t i) {
  const toml::node* node = params.get(key);
  REQUIRE(node != nullptr);
  if (const toml::array* a = node->as_array()) {
    REQUIRE((a->size() == 1 || i < a->size()));
    return a->get(a->size() == 1 ? 0 : i)->value<double>().value();
  }
  return node->value<double>().value();
}

const StudyController& ControllerLabelled(const Study& study, const std::string& label) {
  for (const StudyController& c : study.controllers) {
    if (c.label == label) return c;
  }
  FAIL("no controller labelled " << label);
  return study.controllers.front();
}

/// Case i's scenario with the case's `set` (the study's joint friction), as the study runs it.
Scenario CaseScenario(const Study& study, size_t i) {
  return LoadScenario(study.cases[i].scenario, study.cases[i].set);
}

TEST_CASE("scara_controllers: the study file, its TDC-PID and the velocity PID's gains",
          "[studies]") {
  const Study study = LoadStudy(kStudy);
  CHECK(study.layout == "metrics");
  REQUIRE(study.cases.size() == 2);
  CHECK(study.baseline == "TDC-PID");
  CHECK(ControllerLabelled(study, "TDC-PID").tune == "scenario");
  CHECK(ControllerLabelled(study, "Z-N").tune == "pid");
  CHECK(ControllerLabelled(study, "Z-N").settings.at("rule") == "zn");
  CHECK(ControllerLabelled(study, "T-L").tune == "pid");
  CHECK(ControllerLabelled(study, "T-L").settings.at("rule") == "tl");
  const StudyController& velocity = ControllerLabelled(study, "velocity PID");
  REQUIRE(velocity.tune == "given");

  // Both cases: the paper's arm (the shipped scenarios are frictionless) plus the same stated
  // viscous joint friction, 10 and 2 N*m*s/rad, and overshoot/settling against the target.
  for (size_t i = 0; i < 2; ++i) {
    INFO(study.cases[i].label);
    const Scenario shipped = LoadScenario(study.cases[i].scenario);
    CHECK(shipped.model.params["viscous1"].value<double>().value() == 0.0);
    CHECK(shipped.model.params["viscous2"].value<double>().value() == 0.0);
    CHECK(study.cases[i].set == std::vector<std::string>{"model.params.viscous1=10.0",
                                                         "model.params.viscous2=2.0",
                                                         "report.final_value=reference"});
  }
  // The ultimate-gain PIDs tune both joints.
  for (const char* label : {"Z-N", "T-L"}) {
    INFO(label);
    CHECK(ParseTuneOptions<UltimateGainOptions>(ControllerLabelled(study, label).options).loops ==
          "joint1,joint2");
  }

  // The same TDC in both cases (the payload case changes the plant only), the paper's tuning.
  const Scenario unloaded = CaseScenario(study, 0);
  const Scenario payload = CaseScenario(study, 1);
  CHECK(unloaded.model.params["payload_mass"].value<double>().value() == 0.0);
  CHECK(payload.model.params["payload_mass"].value<double>().value() == 10.0);
  CHECK(unloaded.model.params["viscous1"].value<double>().value() == 10.0);
  CHECK(payload.model.params["viscous2"].value<double>().value() == 2.0);
  for (const Scenario* s : {&unloaded, &payload}) {
    INFO(s->name);
    REQUIRE(s->controller.type == "tdc");
    CHECK(toml::table(ControllerToToml(s->controller)) ==
          toml::table(ControllerToToml(unloaded.controller)));
    CHECK(s->controller.period == 0.005);
    CHECK(ParamAt(s->controller.params, "wn", 0) == 10.0);
    CHECK(ParamAt(s->controller.params, "zeta", 0) == 1.0);
  }

  // The given file installs on both bases, and its gains are TdcToPid of the scenario's TDC.
  for (const Scenario* s : {&unloaded, &payload}) {
    const StudyTuned given = GivenController(velocity, *s, "test");
    REQUIRE(given.ok);
    const ControllerSection& v = given.tuned.controller;
    CHECK(v.type == "pid_velocity");
    CHECK(v.period == s->controller.period);
    const toml::table& tdc = s->controller.params;
    const double scale = ParamAt(tdc, "bhat_scale", 0);
    for (size_t joint = 0; joint < 2; ++joint) {
      INFO("joint " << joint + 1);
      const TdcPidGains g = TdcToPid(ParamAt(tdc, "wn", joint), ParamAt(tdc, "zeta", joint),
                                  scale * ParamAt(tdc, "bhat", joint), s->controller.period);
      CHECK(ParamAt(v.params, "k", joint) == Approx(g.k).epsilon(1e-12));
      CHECK(ParamAt(v.params, "ti", joint) == Approx(g.ti).epsilon(1e-12));
      CHECK(ParamAt(v.params, "td", joint) == Approx(g.td).epsilon(1e-12));
    }
  }
}

TEST_CASE("scara_controllers: TDC-PID vs the velocity PID with its gains on the unloaded step",
          "[studies]") {
  const Study study = LoadStudy(kStudy);
  const Scenario tdc = CaseScenario(study, 0);
  const StudyTuned given = GivenController(ControllerLabelled(study, "velocity PID"), tdc, "test");
  REQUIRE(given.ok);
  const Scenario velocity = WithController(tdc, given.tuned.controller, "test");
  const RunResult tdc_run = RunScenario(tdc, "");
  const RunResult velocity_run = RunScenario(velocity, "");
  REQUIRE_FALSE(tdc_run.diverged);
  REQUIRE_FALSE(velocity_run.diverged);
  const auto m_tdc = Evaluate(tdc, tdc_run).metrics;
  const auto m_vel = Evaluate(velocity, velocity_run).metrics;
  // The TDC (I-PD, eq. 7) follows y_m without overshoot and without saturating ...
  for (const char* j : {"joint1", "joint2"}) {
    INFO(j);
    const std::string p(j);
    CHECK(m_tdc.at(p + ".overshoot") < 0.1);  // percent; measured 0.003-0.006 %
    CHECK(m_tdc.at(p + ".saturation_fraction") == 0.0);
    CHECK(std::abs(m_tdc.at(p + ".final_error")) < 1e-4);  // rad; a few resolver counts
    CHECK(std::abs(m_vel.at(p + ".final_error")) < 1e-4);
  }
  // ... the velocity form with the same gains kicks by K * 0.5 rad at the step sample: joint 1
  // (K = 9132 N*m/rad) into the torque limit, joint 2 (K = 1394 N*m/rad, 697 N*m, below the
  // limit) into an overshoot (measured 17.8 %) and a faster rise.
  CHECK(m_vel.at("joint1.saturation_fraction") > 0.0);
  CHECK(m_vel.at("joint2.overshoot") > 10.0);
  CHECK(m_vel.at("joint2.rise_time") < 0.5 * m_tdc.at("joint2.rise_time"));
  CHECK(m_vel.at("joint2.model_error") > 5.0 * m_tdc.at("joint2.model_error"));
}

TEST_CASE("scara_controllers: decentralized ultimate-gain tuning needs the joint friction",
          "[studies]") {
  const Study study = LoadStudy(kStudy);
  const StudyController& zn = ControllerLabelled(study, "Z-N");
  const UltimateGainOptions options = ParseTuneOptions<UltimateGainOptions>(zn.options);
  const Scenario friction = CaseScenario(study, 0);

  // With the friction: one P-only gain search per joint (the other joint's command 0) finds a
  // finite K_u on each, within the search limits and with the experiment's command K_u * step
  // below the 1000 N*m limit (measured K_u = 7223 and 1198 N*m/rad, T_u = 0.113 and 0.108 s).
  // Tuned as the study tunes it: on the first case with its `set`.
  const StudyTuned t = TuneStudyController(zn, friction, {}, nullptr);
  INFO(t.error);
  REQUIRE(t.ok);
  REQUIRE(t.json.contains("loops"));
  REQUIRE(t.json["loops"].size() == 2);
  double ku[2] = {0, 0};
  for (size_t j = 0; j < 2; ++j) {
    const auto& r = t.json["loops"][j];
    const std::string joint = "joint" + std::to_string(j + 1);
    INFO(joint);
    CHECK(r["loop"]["reference"] == "r/" + joint + "/angle");
    CHECK(r["loop"]["command"] == "u/" + joint + "/torque");
    ku[j] = r["ku"].get<double>();
    const double tu = r["tu"].get<double>();
    CHECK(ku[j] > options.k_min);
    CHECK(ku[j] < options.k_max);
    CHECK(ku[j] * options.step < 1000.0);
    CHECK(r["bracket"][0].get<double>() <= ku[j]);
    CHECK(ku[j] <= r["bracket"][1].get<double>());
    CHECK(tu > 10 * friction.controller.period);  // a loop period, not the sample rate
    CHECK(r["gains"]["k"].get<double>() == Approx(ku[j] / 1.7));
    CHECK(r["gains"]["ti"].get<double>() == Approx(tu / 2));
    CHECK(r["gains"]["td"].get<double>() == Approx(tu / 8));
  }
  // Joint 1 moves the larger inertia, so it takes the larger gain.
  CHECK(ku[0] > 3 * ku[1]);
  // One pid with both loops.
  const ControllerSection& pid = t.tuned.controller;
  CHECK(pid.type == "pid");
  const toml::array* loops = pid.params["loops"].as_array();
  REQUIRE(loops != nullptr);
  REQUIRE(loops->size() == 2);
  CHECK((*loops)[0].as_table()->get("reference")->value<std::string>() == "r/joint1/angle");
  CHECK((*loops)[1].as_table()->get("command")->value<std::string>() == "u/joint2/torque");
  CHECK(ParamAt(pid.params, "k", 0) == Approx(ku[0] / 1.7));
  CHECK(ParamAt(pid.params, "k", 1) == Approx(ku[1] / 1.7));

  // Without the friction (the paper's arm as shipped) the same search has nothing to find: a
  // joint is an undamped inertia behind the hold, and the P loop grows at the first gain.
  const StudyTuned none =
      TuneStudyController(zn, LoadScenario(study.cases[0].scenario), {}, nullptr);
  CHECK_FALSE(none.ok);
  CHECK_THAT(none.error, Catch::Contains("tune.k_min"));

  // An unknown loop is a configuration error naming tune.loops and the loops there are.
  UltimateGainOptions bad = options;
  bad.loops = "joint1,joint3";
  try {
    PerLoopOptions(friction, bad);
    FAIL("no error for joint3");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    CHECK(what.find("tune.loops") != std::string::npos);
    CHECK(what.find("'joint3'") != std::string::npos);
    CHECK(what.find("joint1, joint2") != std::string::npos);
  }

  // On the unloaded step the Z-N PID (the study's column) overshoots far more than the
  // TDC-PID on both joints, the paper's "larger overshoot and smaller damping" (Sec. 5).
  const Scenario zn_run = WithController(friction, t.tuned.controller, "test");
  const RunResult zn_result = RunScenario(zn_run, "");
  const RunResult tdc_result = RunScenario(friction, "");
  const auto m_zn = Evaluate(zn_run, zn_result).metrics;
  const auto m_tdc = Evaluate(friction, tdc_result).metrics;
  for (const char* j : {"joint1", "joint2"}) {
    INFO(j);
    const std::string p(j);
    CHECK(m_tdc.at(p + ".overshoot") < 0.1);
    CHECK(m_zn.at(p + ".overshoot") > 20.0);  // percent of the 0.5 rad target; 109 %, 139 %
    CHECK(m_zn.at(p + ".u_rms") > 5 * m_tdc.at(p + ".u_rms"));
    // Still oscillating at 2 s: no settling time (the study's row is "not settled").
    CHECK(std::isfinite(m_tdc.at(p + ".settling_time")));
    CHECK_FALSE(std::isfinite(m_zn.count(p + ".settling_time") ? m_zn.at(p + ".settling_time")
                                                                 : NAN));
  }
}

TEST_CASE("scara_controllers: an unknown loop stops the study before anything runs", "[studies]") {
  // The shipped file with one loop misspelt, its relative paths made absolute.
  const std::string dir = std::string(LB_SOURCE_DIR) + "/bench/studies/";
  std::string text = Slurp(kStudy);
  for (const std::string from : {"\"../scenarios/", "\"scara_controllers/"}) {
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + 1)) {
      text.replace(at, from.size(), "\"" + dir + from.substr(1));
    }
  }
  const size_t at = text.find("loops=joint1,joint2");
  REQUIRE(at != std::string::npos);
  text.replace(at, 19, "loops=joint1,joint3");
  TempDir tmp("scara_bad_loop");
  const std::string file = tmp.Write("bad.toml", text);
  // The line of the Z-N entry's options.
  int line = 1;
  for (size_t i = 0; i < at; ++i) line += text[i] == '\n';
  StudyOptions o;
  o.study_path = file;
  o.out_dir = (tmp.path / "out").string();
  o.quiet = true;
  const std::string what = ErrorOf([&] { RunStudy(o); });
  CHECK_THAT(what, Catch::StartsWith(file + ":" + std::to_string(line) + ":"));
  CHECK_THAT(what, Catch::Contains("controllers[2].options"));
  CHECK_THAT(what, Catch::Contains("tune.loops"));
  CHECK_THAT(what, Catch::Contains("'joint3'"));
  CHECK_THAT(what, Catch::Contains("loops (elements with a reference"));
  CHECK_THAT(what, Catch::Contains("joint1, joint2"));
  CHECK_FALSE(std::filesystem::exists(tmp.path / "out" / "scara_controllers"));
}

}  // namespace
}  // namespace lb
