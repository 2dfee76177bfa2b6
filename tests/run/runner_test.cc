// The runner's time semantics (design rule 3, bench/docs/design.md): integer ticks, zero-order-held
// commands, computation delay in physics steps, divergence that keeps the record.

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>

#include "bench/run/evaluate.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"

namespace lb {
namespace {

// An integrator plant 1/s driven open loop by a sine reference, recorded every physics step.
std::string Integrator(int delay_steps, double period) {
  return fmt::format(R"(
duration = 0.2
[physics]
engine = "reference"
step = 0.001
[model]
type = "lti"
[model.params]
num = [1.0]
den = [1.0, 0.0]
[controller]
type = "open_loop"
period = {}
delay_steps = {}
[references."r/plant/input"]
type = "sine"
amplitude = 1.0
frequency = 5.0
[record]
period = 0.001
)",
                     period, delay_steps);
}

std::vector<double> Column(const RunResult& run, const std::string& name) {
  const int i = run.recording.Find(name);
  REQUIRE(i >= 0);
  return run.recording.columns[i];
}

TEST_CASE("time is k*h and commands are held over the controller period", "[runner]") {
  const Scenario s = ParseScenario(Integrator(0, 0.005), "zoh.toml");
  const RunResult run = RunScenario(s, "");
  const std::vector<double> u = Column(run, "u/plant/input");
  REQUIRE(run.recording.rows() == 201);
  for (size_t k = 0; k < run.recording.rows(); ++k) {
    CHECK(run.recording.time[k] == static_cast<double>(k) * 0.001);  // multiplied, exact
    // u_k = r(t_k) at controller ticks, held for the 5 physics steps that follow.
    const size_t sample = k - k % 5;
    CHECK(u[k] == u[sample]);  // held exactly
    CHECK(u[k] == Approx(std::sin(2 * M_PI * 5.0 * sample * 0.001)).margin(1e-14));
  }
  // The integrator integrates the held command exactly (ZOH): y(t_k) = sum of u h.
  const std::vector<double> y = Column(run, "x/plant/output");
  double integral = 0;
  for (size_t k = 1; k < y.size(); ++k) {
    integral += u[k - 1] * 0.001;
    CHECK(y[k] == Approx(integral).margin(1e-12));
  }
}

TEST_CASE("delay_steps applies each command that many physics steps later", "[runner]") {
  const RunResult base = RunScenario(ParseScenario(Integrator(0, 0.005), "d0.toml"), "");
  const RunResult late = RunScenario(ParseScenario(Integrator(3, 0.005), "d3.toml"), "");
  const std::vector<double> u0 = Column(base, "u/plant/input");
  const std::vector<double> u3 = Column(late, "u/plant/input");
  for (size_t k = 0; k < 3; ++k) CHECK(u3[k] == 0.0);  // nothing applied yet
  for (size_t k = 3; k < u0.size(); ++k) CHECK(u3[k] == u0[k - 3]);
}

TEST_CASE("a diverging run stops with time and channel and keeps its rows", "[runner]") {
  // An unstable pole at +50 1/s under a constant input reaches the 1e8 limit in ~0.4 s.
  const std::string text = R"(
duration = 2.0
[physics]
engine = "reference"
step = 0.001
divergence_limit = 1e8
[model]
type = "lti"
[model.params]
num = [1.0]
den = [1.0, -50.0]
[controller]
type = "open_loop"
[references."r/plant/input"]
type = "constant"
value = 1.0
[[report.checks]]
metric = "plant.iae"
max = 1e30
)";
  const Scenario s = ParseScenario(text, "unstable.toml");
  const RunResult run = RunScenario(s, "");
  REQUIRE(run.diverged);
  // y = (e^{50 t} - 1)/50 passes 1e8 at t = ln(5e9 + 1)/50 = 0.446 s.
  CHECK(run.diverged_at == Approx(std::log(5e9 + 1) / 50).margin(0.002));
  CHECK(run.diverged_channel.rfind("/plant/", 1) != std::string::npos);
  CHECK(run.recording.rows() > 400);
  CHECK(run.recording.rows() < 460);
  const Summary sum = Evaluate(s, run);
  CHECK(sum.status == "diverged");
  REQUIRE(sum.checks.size() == 1);
  CHECK_FALSE(sum.checks[0].passed);  // a diverged run fails every declared check
  Verdicts verdicts;
  JudgeRun(sum, "unstable/reference", &verdicts);
  CHECK(verdicts.exit_code() == kExitFailed);
  CHECK(verdicts.SummaryLine().find("unstable/reference: diverged at t = 0.44") !=
        std::string::npos);
}

TEST_CASE("a period that is not a whole multiple of the step names both values", "[runner]") {
  try {
    ParseScenario(Integrator(0, 0.0025), "bad.toml");
    FAIL("expected a ConfigError");
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    CHECK(m.find("bad.toml:") != std::string::npos);
    CHECK(m.find("controller.period") != std::string::npos);
    CHECK(m.find("0.0025") != std::string::npos);
    CHECK(m.find("0.001") != std::string::npos);
  }
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

TEST_CASE("overrides (--set): a key part may be quoted, references.\"r/plant/input\".amplitude", "[runner][set]") {
  const std::string text = Integrator(0, 0.005);
  const Scenario bare = ParseScenario(text, "bare.toml", {"references.r/plant/input.amplitude=2.5"});
  const Scenario dq =
      ParseScenario(text, "dq.toml", {"references.\"r/plant/input\".amplitude=2.5"});
  const Scenario sq = ParseScenario(text, "sq.toml", {"references.'r/plant/input'.amplitude=2.5"});
  CHECK(bare.references.at("r/plant/input").amplitude == 2.5);
  CHECK(dq.references.at("r/plant/input").amplitude == 2.5);
  CHECK(sq.references.at("r/plant/input").amplitude == 2.5);
  CHECK(dq.references.size() == 1);
  // A dot inside quotes stays in the key (an unknown reference channel then, named as such).
  CHECK_THROWS_WITH(ParseScenario(text, "dot.toml", {"references.\"r/plant.x\".amplitude=1"}),
                    Catch::Contains("r/plant.x"));
  CHECK_THROWS_WITH(ParseScenario(text, "open.toml", {"references.\"r/plant/input.amplitude=1"}),
                    Catch::Contains("unterminated quote"));
  CHECK_THROWS_WITH(ParseScenario(text, "after.toml", {"references.\"r/plant/input\"x.amplitude=1"}),
                    Catch::Contains("malformed key"));
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

/// A model that forwards everything to `inner` and keeps the disturbance rates it is stepped
/// with.
class RateRecorder final : public Model {
 public:
  explicit RateRecorder(std::unique_ptr<Model> inner) : inner_(std::move(inner)) {}
  std::string EngineDescription() const override { return inner_->EngineDescription(); }
  const SignalLayout& commands() const override { return inner_->commands(); }
  const SignalLayout& disturbances() const override { return inner_->disturbances(); }
  const SignalLayout& measurements() const override { return inner_->measurements(); }
  const SignalLayout& truth() const override { return inner_->truth(); }
  double step() const override { return inner_->step(); }
  void Reset() override { inner_->Reset(); }
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u,
            const Eigen::Ref<const Eigen::VectorXd>& w,
            const Eigen::Ref<const Eigen::VectorXd>& w_rate) override {
    values.push_back(w[0]);
    rates.push_back(w_rate[0]);
    inner_->Step(u, w, w_rate);
  }
  void Measure(Eigen::Ref<Eigen::VectorXd> y) override { inner_->Measure(y); }
  void GetTruth(Eigen::Ref<Eigen::VectorXd> x) const override { inner_->GetTruth(x); }
  std::vector<double> values, rates;

 private:
  std::unique_ptr<Model> inner_;
};

TEST_CASE("the model gets each disturbance with its source's exact derivative", "[runner]") {
  // A sine load torque on the two-mass stage: w = A sin(2 pi f t), dw/dt = 2 pi f A cos(...),
  // not a difference of samples.
  const Scenario s = ParseScenario(R"(
duration = 0.01
[physics]
engine = "reference"
step = 0.001
[model]
type = "two_mass"
[controller]
type = "open_loop"
[references."r/motor/voltage"]
type = "constant"
[disturbances."w/load/torque"]
type = "sine"
amplitude = 0.002
frequency = 7.0
)",
                                   "rates.toml");
  RunSetup setup = BuildRun(s, "");
  auto recorder = std::make_unique<RateRecorder>(std::move(setup.model));
  RateRecorder* rec = recorder.get();
  setup.model = std::move(recorder);
  RunScenario(s, setup);
  REQUIRE(rec->rates.size() == 10);
  for (size_t k = 0; k < rec->rates.size(); ++k) {
    const double t = static_cast<double>(k) * 0.001, wt = 2 * M_PI * 7.0;
    CHECK(rec->values[k] == Approx(0.002 * std::sin(wt * t)).margin(1e-15));
    CHECK(rec->rates[k] == Approx(0.002 * wt * std::cos(wt * t)).epsilon(1e-12));
  }
}

}  // namespace
}  // namespace lb

namespace lb {
namespace {

/// A controller with two internals: c/probe/count = samples so far, c/probe/echo = y[0]; from
/// sample `bad_at` on, count is NaN. Commands u = r (open loop).
class ProbeController : public Controller {
 public:
  explicit ProbeController(int bad_at) : bad_at_(bad_at) {
    layout_.Add({"c/probe/count", "-", -INFINITY, INFINITY, "samples so far"});
    layout_.Add({"c/probe/echo", "m", -INFINITY, INFINITY, "y[0]"});
  }
  void Configure(const ControllerSetup& setup) override { duration_ = setup.duration; }
  void Reset() override { count_ = 0; }
  void Step(double, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override {
    ++count_;
    echo_ = y[0];
    u[0] = r[0];
  }
  const SignalLayout& internals() const override { return layout_; }
  void ReadInternals(Eigen::Ref<Eigen::VectorXd> out) const override {
    out[0] = count_ >= bad_at_ ? NAN : count_;
    out[1] = echo_;
  }
  double duration_ = -1;

 private:
  SignalLayout layout_;
  int bad_at_;
  int count_ = 0;
  double echo_ = 0;
};

TEST_CASE("controller internals are recorded after x as role c", "[runner][internals]") {
  const Scenario s = ParseScenario(Integrator(0, 0.005), "c.toml");
  auto probe = std::make_unique<ProbeController>(1 << 30);
  ProbeController* seen = probe.get();
  RunSetup setup = BuildRun(s, "", std::move(probe));
  CHECK(seen->duration_ == s.duration);  // ControllerSetup::duration is the run length
  const RunResult run = RunScenario(s, setup);
  REQUIRE_FALSE(run.diverged);
  const std::vector<Channel>& ch = run.recording.channels;
  REQUIRE(ch.size() >= 2);
  CHECK(ch[ch.size() - 2].name == "c/probe/count");  // row order r, u, y, w, x, c
  CHECK(ch.back().name == "c/probe/echo");
  CHECK(ch.back().unit == "m");
  const std::vector<double> count = Column(run, "c/probe/count");
  const std::vector<double> echo = Column(run, "c/probe/echo");
  const std::vector<double> y = Column(run, "y/plant/output");
  for (size_t k = 0; k < count.size(); ++k) {
    // Read after every Step: the number of samples taken at ticks 0, 5, 10, ... up to k.
    CHECK(count[k] == static_cast<double>(k / 5 + 1));
    CHECK(echo[k] == y[k - k % 5]);  // the measurement of the last control sample
  }
}

TEST_CASE("record.channels patterns select the c/ channels", "[runner][internals]") {
  Scenario s = ParseScenario(Integrator(0, 0.005), "c.toml");
  s.record.channels = {"c/*"};
  RunSetup setup = BuildRun(s, "", std::make_unique<ProbeController>(1 << 30));
  const RunResult run = RunScenario(s, setup);
  REQUIRE(run.recording.channels.size() == 2);
  CHECK(run.recording.channels[0].name == "c/probe/count");
  CHECK(run.recording.channels[1].name == "c/probe/echo");
  s.record.channels = {"c/probe/echo"};
  RunSetup one = BuildRun(s, "", std::make_unique<ProbeController>(1 << 30));
  REQUIRE(RunScenario(s, one).recording.channels.size() == 1);
}

TEST_CASE("a non-finite internal stops the run as diverged naming the c/ channel",
          "[runner][internals]") {
  const Scenario s = ParseScenario(Integrator(0, 0.005), "c.toml");
  RunSetup setup = BuildRun(s, "", std::make_unique<ProbeController>(7));
  const RunResult run = RunScenario(s, setup);
  REQUIRE(run.diverged);
  CHECK(run.diverged_channel == "c/probe/count");
  // The 7th sample is taken at tick 30 (t = 0.03 s); the record keeps the rows up to it.
  CHECK(run.diverged_at == Approx(0.03).margin(1e-12));
  REQUIRE(run.recording.rows() == 31);
  CHECK(std::isnan(Column(run, "c/probe/count").back()));
  CHECK(Column(run, "c/probe/count")[29] == 6);
}

}  // namespace
}  // namespace lb
