// The shipped SCARA controller comparison (bench/studies/scara_controllers.toml): the study file
// parses, its TDC-PID is the scenarios' (Lee 2008, Sec. 6: omega_n = 10 rad/s, zeta = 1, the
// well-tuned b-hat) in both cases, its given velocity-PID file installs on both bases and holds
// exactly the gains TdcToPid derives from that TDC, and — two 2 s runs — the difference the study
// reports between the two laws on the unloaded step: the velocity form's set-point kick.

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "bench/study/study.h"
#include "bench/study/study_steps.h"
#include "controllers/tdc/tdc.h"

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

  // The same TDC in both cases (the payload case changes the plant only), the paper's tuning.
  const Scenario unloaded = LoadScenario(study.cases[0].scenario);
  const Scenario payload = LoadScenario(study.cases[1].scenario);
  CHECK(unloaded.model.params["payload_mass"].value<double>().value() == 0.0);
  CHECK(payload.model.params["payload_mass"].value<double>().value() == 10.0);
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
      const PidGains g = TdcToPid(ParamAt(tdc, "wn", joint), ParamAt(tdc, "zeta", joint),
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
  const Scenario tdc = LoadScenario(study.cases[0].scenario);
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
    CHECK(m_tdc.at(p + ".overshoot") < 0.1);  // percent; measured 0.002-0.003 %
    CHECK(m_tdc.at(p + ".saturation_fraction") == 0.0);
    CHECK(std::abs(m_tdc.at(p + ".final_error")) < 1e-4);  // rad; a few resolver counts
    CHECK(std::abs(m_vel.at(p + ".final_error")) < 1e-4);
  }
  // ... the velocity form with the same gains kicks by K * 0.5 rad at the step sample: joint 1
  // (K = 9132 N*m/rad) into the torque limit, joint 2 (K = 1394 N*m/rad, 697 N*m, below the
  // limit) into an overshoot (measured 17.6 %) and a faster rise.
  CHECK(m_vel.at("joint1.saturation_fraction") > 0.0);
  CHECK(m_vel.at("joint2.overshoot") > 10.0);
  CHECK(m_vel.at("joint2.rise_time") < 0.5 * m_tdc.at("joint2.rise_time"));
  CHECK(m_vel.at("joint2.model_error") > 5.0 * m_tdc.at("joint2.model_error"));
}

}  // namespace
}  // namespace lb
