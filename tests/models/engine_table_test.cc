// The engine table (models/engines.h) and the registry's realisations: engines come from one
// table, every multibody model runs on each of them and on its reference, MakePlant refuses
// what an engine cannot model with a message naming the joint, the engine and the way out.

#include <catch2/catch.hpp>

#include "bench/core/error.h"
#include "models/engines.h"
#include "models/registry.h"
#include "tests/models/test_specs.h"

namespace lb {
namespace {

TEST_CASE("engine table: bullet and ode, each building a plant", "[engines][registry]") {
  std::vector<std::string> names;
  for (const EngineEntry& e : EngineRegistry()) {
    names.push_back(e.name);
    CHECK_FALSE(e.summary.empty());
    auto plant = MakePlant(e.name, testing::SliderArm(), EngineOptions{}, 1e-3);
    CHECK(plant->num_q() == 2);
  }
  CHECK(names == std::vector<std::string>{"bullet", "ode"});
  CHECK_THROWS_WITH(FindEngine("mujoco"), Catch::Contains("bullet, ode") &&
                                              Catch::Contains("reference"));
}

TEST_CASE("engine table: a joint armature the engine cannot fold exactly is refused, naming it",
          "[engines][registry]") {
  ModelSpec spec = testing::SliderArm();
  spec.joints[1].armature = 0.3;  // The hinge rides a prismatic joint: folded exactly.
  for (const EngineEntry& e : EngineRegistry()) {
    INFO(e.name);
    REQUIRE(e.joint_armature);
    CHECK_NOTHROW(MakePlant(e.name, spec, EngineOptions{}, 1e-3));
    ModelSpec prismatic = spec;
    prismatic.joints[0].armature = 0.3;
    CHECK_THROWS_WITH(MakePlant(e.name, prismatic, EngineOptions{}, 1e-3),
                      Catch::Contains("'slide'") && Catch::Contains("armature") &&
                          Catch::Contains(e.name) && Catch::Contains("reference"));
  }
  // The SCARA's reflected rotor inertia becomes that armature: joint1's folds exactly, joint2's
  // axis is parallel to joint1's, so the engines refuse it; the closed-form reference models
  // both.
  const ModelEntry scara = FindModel("scara");
  ModelBuild b;
  b.step = 1e-3;
  b.engine = "bullet";
  const toml::table given1 = toml::parse("rotor_inertia1 = 1e-4");
  CHECK_NOTHROW(MakeModel(scara, scara.expand(&given1, "model.params", "test"), b));
  const toml::table given2 = toml::parse("rotor_inertia2 = 1e-4");
  const toml::table params = scara.expand(&given2, "model.params", "test");
  CHECK_THROWS_WITH(MakeModel(scara, params, b), Catch::Contains("joint2") &&
                                                    Catch::Contains("armature") &&
                                                    Catch::Contains("reference"));
  b.engine = "reference";
  CHECK_NOTHROW(MakeModel(scara, params, b));
}

TEST_CASE("engine table: an engine that cannot close a loop refuses a closed chain, naming it",
          "[engines][registry]") {
  const ModelEntry arm = FindModel("haptic_arm");
  const ModelSpec spec = *ModelSpecOf(arm, arm.expand(nullptr, "model.params", "test"));
  REQUIRE(spec.closures.size() == 1);
  for (const EngineEntry& e : EngineRegistry()) {
    INFO(e.name);
    CHECK(e.loop_closures);
    CHECK_NOTHROW(RequireEngineFeatures(e, spec));
    EngineEntry open = e;  // the same engine without loop closures
    open.loop_closures = false;
    CHECK_THROWS_WITH(RequireEngineFeatures(open, spec),
                      Catch::Contains("'parallelogram'") && Catch::Contains(e.name) &&
                          Catch::Contains("physics.engine") && Catch::Contains("reference"));
    CHECK_NOTHROW(RequireEngineFeatures(open, testing::SliderArm()));  // a tree is fine
  }
}

TEST_CASE("registry: every multibody model runs on every engine and its reference, lti on its "
          "reference only",
          "[registry]") {
  for (const ModelEntry& m : ModelRegistry()) {
    INFO(m.name);
    const std::vector<std::string> engines = ModelEngines(m);
    if (m.spec) {
      std::vector<std::string> want;
      for (const EngineEntry& e : EngineRegistry()) want.push_back(e.name);
      if (m.reference) want.push_back(kReferenceEngine);
      CHECK(engines == want);
      CHECK(ModelSpecOf(m, m.expand(nullptr, "model.params", "test")).has_value());
    } else {
      CHECK(engines == std::vector<std::string>{kReferenceEngine});
      CHECK_FALSE(ModelSpecOf(m, m.expand(nullptr, "model.params", "test")).has_value());
    }
    ModelBuild b;
    b.engine = "no_such_engine";
    CHECK_THROWS_WITH(MakeModel(m, m.expand(nullptr, "model.params", "test"), b),
                      Catch::Contains("no engine 'no_such_engine'") &&
                          Catch::Contains(kReferenceEngine));
  }
}

}  // namespace
}  // namespace lb
