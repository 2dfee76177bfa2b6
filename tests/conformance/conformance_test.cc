// Conformance over every multibody model x realisation (design rule 8, bench/docs/design.md),
// engines and the analytic reference alike (every realisation is a Dynamics behind the same
// MultibodyModel): the same channel layouts everywhere; body poses that follow the spec's
// kinematics; engines that follow the reference on the model's open-loop scenario inside a tube
// scaled to h, converging at first order; and energy conserved (kinetic + gravity + springs)
// when the model's `conservative` overrides switch every dissipative element off.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "models/engines.h"
#include "models/forces.h"
#include "models/kinematics.h"
#include "models/model.h"
#include "models/registry.h"

namespace lb {
namespace {

const std::string kScenarios = std::string(LB_SOURCE_DIR) + "/bench/scenarios/";

/// Multibody models: those with Bullet and ODE realisations.
std::vector<ModelEntry> MultibodyModels() {
  std::vector<ModelEntry> out;
  for (const ModelEntry& m : ModelRegistry()) {
    const std::vector<std::string> engines = ModelEngines(m);
    if (std::find(engines.begin(), engines.end(), "bullet") != engines.end()) {
      out.push_back(m);
    }
  }
  return out;
}

/// The model's open-loop scenarios: `<model>_open_loop.toml` and every
/// `<model>_<variant>_open_loop.toml` of the same model type (a parameter variant, e.g. the
/// vertical SCARA), so each variant is held to the same contract.
std::vector<std::string> OpenLoopScenarios(const ModelEntry& m) {
  std::vector<std::string> out{kScenarios + m.name + "_open_loop.toml"};
  const std::string prefix = m.name + "_", suffix = "_open_loop.toml";
  for (const auto& entry : std::filesystem::directory_iterator(kScenarios)) {
    const std::string file = entry.path().filename().string();
    if (file.size() <= prefix.size() + suffix.size() || file.rfind(prefix, 0) != 0 ||
        file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    const toml::table t = toml::parse_file(entry.path().string());
    if (t["model"]["type"].value_or(std::string()) == m.name) out.push_back(entry.path().string());
  }
  std::sort(out.begin() + 1, out.end());
  return out;
}

/// The [model.params] of an open-loop scenario (empty if it has none).
toml::table ScenarioParams(const std::string& path) {
  const toml::table t = toml::parse_file(path);
  const toml::table* params = t["model"]["params"].as_table();
  return params ? *params : toml::table{};
}

/// The model's expanded parameters: `base` with `overrides` ("key = value" TOML lines) applied.
toml::table Params(const ModelEntry& m, const std::vector<std::string>& overrides = {},
                   const toml::table& base = {}) {
  std::string text;
  for (const std::string& o : overrides) text += o + "\n";
  toml::table given = base;
  for (auto&& [key, value] : toml::parse(text)) given.insert_or_assign(key, value);
  return m.expand(&given, "model.params", "test");
}

std::unique_ptr<MultibodyModel> Build(const ModelEntry& m, const std::string& engine, double h,
                                      const std::vector<std::string>& overrides = {},
                                      const toml::table& base = {}) {
  ModelBuild b;
  b.engine = engine;
  b.step = h;
  std::unique_ptr<Model> model = MakeModel(m, Params(m, overrides, base), b);
  auto* mb = dynamic_cast<MultibodyModel*>(model.get());
  REQUIRE(mb != nullptr);
  model.release();
  return std::unique_ptr<MultibodyModel>(mb);
}

/// Largest |angle_engine - angle_reference| over every x/<joint>/angle channel.
/// Largest |q_engine - q_reference| over every joint's true position channel
/// (x/<joint>/angle on a revolute joint, x/<joint>/position on a prismatic one), in the joint's
/// unit; every joint must be recorded.
double MaxPositionError(const ModelSpec& spec, const Recording& a, const Recording& ref) {
  double worst = 0;
  REQUIRE(a.rows() == ref.rows());
  for (const JointSpec& j : spec.joints) {
    const std::string name = "x/" + j.name + "/" + PositionQuantity(j.type);
    INFO(name);
    const int ai = a.Find(name), ri = ref.Find(name);
    REQUIRE(ai >= 0);
    REQUIRE(ri >= 0);
    for (size_t k = 0; k < ref.rows(); ++k) {
      worst = std::max(worst, std::abs(a.columns[ai][k] - ref.columns[ri][k]));
    }
  }
  return worst;
}

/// (q, v) moved onto the spec's loop closures: the independent joints keep their values and the
/// dependent ones are solved from them (AssembleClosures), continued from the spec's assembled
/// initial state in small steps so the solve stays on the spec's branch (a parallelogram also
/// closes crossed). Unchanged for a tree.
void Assemble(const ModelSpec& spec, Eigen::VectorXd* q, Eigen::VectorXd* v) {
  if (spec.closures.empty()) return;
  ModelSpec copy = spec;
  const Eigen::VectorXd start = InitialPositions(spec);
  constexpr int kSteps = 50;
  for (int k = 1; k <= kSteps; ++k) {
    for (int i = 0; i < copy.num_joints(); ++i) {
      if (copy.joints[i].dependent) continue;  // seeded with the last solution
      copy.joints[i].initial = start[i] + (double(k) / kSteps) * ((*q)[i] - start[i]);
      copy.joints[i].initial_rate = (*v)[i];
    }
    AssembleClosures(&copy);
  }
  *q = InitialPositions(copy);
  *v = InitialRates(copy);
}

TEST_CASE("conformance: every multibody model has an open-loop scenario", "[conformance]") {
  REQUIRE_FALSE(MultibodyModels().empty());
  for (const ModelEntry& m : MultibodyModels()) {
    INFO(m.name);
    CHECK(std::filesystem::exists(kScenarios + m.name + "_open_loop.toml"));
  }
}

TEST_CASE("conformance: every realisation of a model has the same channels", "[conformance]") {
  for (const ModelEntry& m : MultibodyModels()) {
    const std::vector<std::string> engines = ModelEngines(m);
    auto first = Build(m, engines.front(), 1e-3);
    for (const std::string& engine : engines) {
      INFO(m.name << " on " << engine);
      auto model = Build(m, engine, 1e-3);
      for (auto layout : {&Model::commands, &Model::disturbances, &Model::measurements,
                          &Model::truth}) {
        const SignalLayout& a = ((*model).*layout)();
        const SignalLayout& b = ((*first).*layout)();
        REQUIRE(a.size() == b.size());
        for (int i = 0; i < a.size(); ++i) {
          CHECK(a[i].name == b[i].name);
          CHECK(a[i].unit == b[i].unit);
        }
      }
    }
  }
}

TEST_CASE("conformance: body poses follow the spec's forward kinematics on every realisation",
          "[conformance]") {
  for (const ModelEntry& m : MultibodyModels()) {
    for (const std::string& engine : ModelEngines(m)) {
      INFO(m.name << " on " << engine);
      auto model = Build(m, engine, 1e-3);
      const ModelSpec& spec = *model->spec();
      const int n = spec.num_joints();
      for (int trial = 0; trial < 5; ++trial) {
        Eigen::VectorXd q(n), v = Eigen::VectorXd::Zero(n);
        for (int i = 0; i < n; ++i) q[i] = 0.7 * trial - 1.3 + 0.45 * i;
        Assemble(spec, &q, &v);
        model->dynamics().SetJointState(q, v);
        Eigen::VectorXd q_read(n), v_read(n);
        model->dynamics().GetJointState(q_read, v_read);
        CHECK((q_read - q).norm() < 1e-12);
        std::vector<Pose> poses(spec.bodies.size());
        model->GetBodyPoses(&poses);
        const std::vector<Pose> fk = ForwardKinematics(spec, q);
        for (size_t b = 0; b < poses.size(); ++b) {
          CHECK((poses[b].position - fk[b].position).norm() < 1e-9);
          CHECK(poses[b].orientation.angularDistance(fk[b].orientation) < 1e-9);
        }
      }
    }
  }
}

TEST_CASE("conformance: engines follow the reference on the open-loop scenario, first order in h",
          "[conformance]") {
  for (const ModelEntry& m : MultibodyModels()) {
    REQUIRE(m.reference);
    for (const std::string& path : OpenLoopScenarios(m)) {
      for (const std::string& engine : ModelEngines(m)) {
        if (engine == kReferenceEngine) continue;
        INFO(path << " on " << engine);
        std::vector<double> errors;
        for (const char* h : {"2e-4", "1e-4", "5e-5"}) {
          const Scenario s = LoadScenario(path, {std::string("physics.step=") + h});
          const RunResult ref = RunScenario(s, kReferenceEngine);
          const RunResult run = RunScenario(s, engine);
          REQUIRE_FALSE(run.diverged);
          errors.push_back(
              MaxPositionError(*ModelSpecOf(m, s.model.params), run.recording, ref.recording));
        }
        // A tube scaled to h: the SCARA's error is ~1.7e-3 rad at h = 1 ms (semi-implicit
        // Euler), so 4 (rad or m)/s * h bounds it with margin.
        CHECK(errors[2] < 4.0 * 5e-5);
        CHECK(errors[2] > 0);  // a different integrator, not a copy of the reference
        // First order: halving h halves the error, within 20 %.
        for (int i = 0; i + 1 < 3; ++i) {
          const double ratio = errors[i] / errors[i + 1];
          INFO("errors " << errors[0] << " " << errors[1] << " " << errors[2]);
          CHECK(ratio > 2.0 * 0.8);
          CHECK(ratio < 2.0 * 1.2);
        }
      }
    }
  }
}

TEST_CASE("conformance: energy is conserved on every realisation with dissipation off", "[conformance]") {
  for (const ModelEntry& m : MultibodyModels()) {
    // The model's defaults, then each variant's parameters (the vertical SCARA has its own
    // gravity potential), with the dissipation switched off.
    const std::vector<std::string> scenarios = OpenLoopScenarios(m);
    for (const std::string& path : scenarios) {
      const toml::table base = path == scenarios.front() ? toml::table{} : ScenarioParams(path);
      for (const std::string& engine : ModelEngines(m)) {
        INFO(path << " on " << engine << " with " << m.conservative.size() << " overrides");
        std::vector<double> drift;
        for (double h : {2e-4, 1e-4}) {
          auto model = Build(m, engine, h, m.conservative, base);
          const ModelSpec& spec = *model->spec();
          const int n = spec.num_joints();
          const SignalLayout disturbances = ForceDisturbanceLayout(spec);
          const ForceElements springs(spec, disturbances, h);
          const Eigen::VectorXd u = Eigen::VectorXd::Zero(model->commands().size());
          const Eigen::VectorXd w = Eigen::VectorXd::Zero(disturbances.size());
          Eigen::VectorXd q(n), v(n);
          for (int i = 0; i < n; ++i) {
            q[i] = 0.3 + 0.4 * i;
            v[i] = (i % 2 ? -2.0 : 1.5);
          }
          Assemble(spec, &q, &v);
          Dynamics& dynamics = model->dynamics();
          dynamics.Reset(q, v);
          const auto energy = [&] {
            return KineticEnergy(spec, q, v) + GravityPotential(spec, q) +
                   springs.PotentialEnergy(q, w);
          };
          const double e0 = energy();
          double worst = 0;
          const int steps = static_cast<int>(std::round(2.0 / h));
          for (int k = 0; k < steps; ++k) {
            dynamics.Step(u, w, w);
            dynamics.GetJointState(q, v);
            worst = std::max(worst, std::abs(energy() - e0));
          }
          drift.push_back(worst / std::abs(e0));
        }
        INFO("relative energy drift " << drift[0] << " at 2e-4, " << drift[1] << " at 1e-4");
        if (engine == kReferenceEngine) {
          CHECK(drift[1] < 1e-9);  // RK4 or exact
        } else {
          // Semi-implicit Euler keeps an oscillator's energy within a band of relative width
          // about omega h, omega its fastest mode: no secular drift, and the band halves with h
          // (first order). The absolute level depends on the model (SCARA 2.4e-6, two-mass 4e-5
          // at h = 1e-4 s); 1 % would be a bug at any frequency a model here has.
          CHECK(drift[1] < 1e-2);
          CHECK(drift[0] / drift[1] > 2.0 * 0.8);
          CHECK(drift[0] / drift[1] < 2.0 * 1.2);
        }
      }
    }
  }
}

}  // namespace
}  // namespace lb
