// The b-hat behaviour of Lee (2008), asserted as the bands the paper states:
// Sec. 5 on the LTI plant (simulation study) and Sec. 6 on the SCARA (shape of Figs. 7-9).

#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/scara/scara.h"

namespace lb {
namespace {

const std::string kDir = std::string(LB_SOURCE_DIR) + "/bench/scenarios/";

struct Outcome {
  bool diverged;
  std::map<std::string, double> metrics;
};

Outcome Run(const std::string& file, const std::vector<std::string>& overrides,
            const std::string& engine = "") {
  const Scenario s = LoadScenario(kDir + file, overrides);
  const RunResult run = RunScenario(s, engine);
  const Summary sum = Evaluate(s, run);
  return {run.diverged, sum.metrics};
}

TEST_CASE("Lee (2008) Sec. 5: b-hat bands of the TDC on the LTI plant", "[studies]") {
  const std::string f = "lti_tdc_bhat_sweep.toml";
  // Paper: b-hat < 30 unstable.
  for (const char* b : {"10", "20"}) {
    INFO("bhat = " << b);
    const Outcome o = Run(f, {std::string("controller.params.bhat=") + b});
    // Unstable: the run diverges, or the error against y_m grows without bound.
    CHECK((o.diverged || o.metrics.at("plant.model_error") > 100.0));
  }
  // Paper: 40 < b-hat < 300 follows the desired response without overshoot.
  for (const char* b : {"60", "100", "200", "300"}) {
    INFO("bhat = " << b);
    const Outcome o = Run(f, {std::string("controller.params.bhat=") + b});
    CHECK_FALSE(o.diverged);
    CHECK(o.metrics.at("plant.overshoot") < 0.1);         // percent
    // Follows y_m: the integral of |y - y_m| is under a quarter of the step's own IAE
    // (~0.4 s); measured 0.012 s at 60 rising to 0.080 s at 300.
    CHECK(o.metrics.at("plant.model_error") < 0.1);
  }
  // Paper: b-hat > 600 overshoots, more with larger b-hat.
  double previous = 0;
  for (const char* b : {"600", "1000", "2000"}) {
    INFO("bhat = " << b);
    const Outcome o = Run(f, {std::string("controller.params.bhat=") + b});
    CHECK_FALSE(o.diverged);
    CHECK(o.metrics.at("plant.overshoot") > 5.0);
    CHECK(o.metrics.at("plant.overshoot") > previous);
    CHECK(o.metrics.at("plant.model_error") > 0.15);  // leaves y_m
    previous = o.metrics.at("plant.overshoot");
  }
}

TEST_CASE("the SCARA b-hat bound of the sweep is max diag(M^-1) over q2", "[studies]") {
  const ScaraParams p;
  double b1 = 0, b2 = 0;
  for (int i = 0; i <= 3600; ++i) {
    const Eigen::Matrix2d inv = ScaraMassMatrix(p, i * M_PI / 1800).inverse();
    b1 = std::max(b1, inv(0, 0));
    b2 = std::max(b2, inv(1, 1));
  }
  // The values written in scara_tdc_step.toml and scara_bhat_sweep.toml.
  CHECK(b1 == Approx(0.438).margin(1e-3));
  CHECK(b2 == Approx(2.87).margin(1e-2));
  const Scenario s = LoadScenario(kDir + "scara_bhat_sweep.toml");
  const toml::array* bhat = s.controller.params["bhat"].as_array();
  REQUIRE(bhat != nullptr);
  CHECK((*bhat)[0].value<double>().value() == Approx(b1).margin(1e-3));
  CHECK((*bhat)[1].value<double>().value() == Approx(b2).margin(1e-2));
}

TEST_CASE("Lee (2008) Sec. 6: SCARA well-tuned band, overshoot growing with b-hat, payload worse",
          "[studies]") {
  const std::string f = "scara_bhat_sweep.toml";
  auto run = [&](const char* c, const char* payload) {
    return Run(f, {std::string("controller.params.bhat_scale=") + c,
                   std::string("model.params.payload_mass=") + payload});
  };
  // Well tuned near the smallest stable multiple: no overshoot, close to y_m.
  const Outcome tuned = run("1", "0");
  for (const char* j : {"joint1", "joint2"}) {
    INFO(j);
    CHECK(tuned.metrics.at(std::string(j) + ".overshoot") < 1.0);
    CHECK(tuned.metrics.at(std::string(j) + ".model_max_error") < 0.05);  // rad, of 0.5
  }
  // Too small a b-hat: the loop chatters (limit cycle at the resolver counts).
  const Outcome small = run("0.5", "0");
  CHECK(small.metrics.at("joint1.tv") > 100 * tuned.metrics.at("joint1.tv"));
  // Overshoot grows with b-hat and the payload aggravates it.
  for (const char* j : {"joint1", "joint2"}) {
    INFO(j);
    const std::string k = std::string(j) + ".overshoot";
    const Outcome c4 = run("4", "0"), c8 = run("8", "0");
    const Outcome p4 = run("4", "10"), p8 = run("8", "10");
    CHECK(c8.metrics.at(k) > c4.metrics.at(k));
    CHECK(c4.metrics.at(k) > tuned.metrics.at(k));
    CHECK(p4.metrics.at(k) > c4.metrics.at(k));
    CHECK(p8.metrics.at(k) > c8.metrics.at(k));
  }
}

}  // namespace
}  // namespace lb
