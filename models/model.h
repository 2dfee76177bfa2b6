#pragma once
/// The runner-facing model interface, and the multibody model built from a spec and a plant.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "bench/core/rng.h"
#include "bench/core/signal.h"
#include "models/dynamics.h"
#include "models/forces.h"
#include "models/model_spec.h"
#include "models/sensors.h"

namespace lb {

/// What the runner steps. A multibody model (spec + plant + shared force elements, actuators
/// and sensors) is one kind; a transfer-function plant (models/lti) is another.
/// Step, Measure and GetTruth never allocate or throw.
class Model {
 public:
  virtual ~Model() = default;
  /// Engine (or discretisation) description with version and precision.
  virtual std::string EngineDescription() const = 0;
  virtual const SignalLayout& commands() const = 0;      ///< u/...: held inputs.
  virtual const SignalLayout& disturbances() const = 0;  ///< w/...: from scenario sources.
  virtual const SignalLayout& measurements() const = 0;  ///< y/...: what a controller sees.
  virtual const SignalLayout& truth() const = 0;         ///< x/...: true state, for reports.
  /// Physics step h (s).
  virtual double step() const = 0;
  /// Back to the initial state; noise streams restart from their seeds.
  virtual void Reset() = 0;
  /// Advances one physics step with commands u held over it and disturbances w with their
  /// time derivatives w_rate (unit/s) at the start of the step, as the sources give them
  /// (a driven element, e.g. a tyre on the road, uses the exact rate, not a difference).
  virtual void Step(const Eigen::Ref<const Eigen::VectorXd>& u,
                    const Eigen::Ref<const Eigen::VectorXd>& w,
                    const Eigen::Ref<const Eigen::VectorXd>& w_rate) = 0;
  /// The disturbances w (disturbances() order) and their rates at the current time, before
  /// Measure and GetTruth read them (a sensor or truth channel of a disturbance: a tyre's
  /// deflection z_us - z_r and load); the runner calls it every tick. Until the first call
  /// (and after Reset) they are 0. Step does not change them.
  virtual void SetDisturbances(const Eigen::Ref<const Eigen::VectorXd>& w,
                               const Eigen::Ref<const Eigen::VectorXd>& w_rate) {}
  /// Sensor readings at the current state (quantised, noisy).
  virtual void Measure(Eigen::Ref<Eigen::VectorXd> y) = 0;
  /// True state channels.
  virtual void GetTruth(Eigen::Ref<Eigen::VectorXd> x) const = 0;
  /// How many leading truth channels are the model's state (joint positions and rates,
  /// actuator states); the others are computed from them (body points, closure gaps, the
  /// derived sensors' noise-free readings, driven springs' loads) and are finite whenever the
  /// state is. The runner checks the state every tick and
  /// computes the derived channels only on the ticks it records.
  virtual int state_truth_size() const { return truth().size(); }
  /// The first state_truth_size() truth values only (no kinematics); x has that size.
  virtual void GetStateTruth(Eigen::Ref<Eigen::VectorXd> x) const { GetTruth(x); }
  /// The spec for the renderer, or null for models without bodies.
  virtual const ModelSpec* spec() const { return nullptr; }
  /// Body poses (one per spec body); only for models with a spec.
  virtual void GetBodyPoses(std::vector<Pose>* poses) const {}
};

/// Spec + one realisation of its dynamics (an engine or the analytic reference, see
/// models/dynamics.h) + the shared code every realisation shares: the channel layouts, the
/// sensors (quantisation and seeded noise) and the truth (joint states, actuator states, body
/// points, loop-closure gaps, then the derived sensors' truth channels in sensor order, the
/// named driven springs' x/<name>/load and the point couplings' and hands' channels of
/// ForceTruthLayout, read from the realisation's force elements). The initial state is the spec joints' `initial` and
/// `initial_rate` (assembled: see AssembleClosures).
class MultibodyModel : public Model {
 public:
  /// `dynamics` realises `spec` with the physics step h. `seed` is the scenario seed.
  MultibodyModel(ModelSpec spec, std::unique_ptr<Dynamics> dynamics, uint64_t seed);

  std::string EngineDescription() const override { return dynamics_->Describe(); }
  const SignalLayout& commands() const override { return commands_; }
  const SignalLayout& disturbances() const override { return disturbances_; }
  const SignalLayout& measurements() const override { return sensors_.layout(); }
  const SignalLayout& truth() const override { return truth_; }
  double step() const override { return dynamics_->step(); }
  void Reset() override;
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u,
            const Eigen::Ref<const Eigen::VectorXd>& w,
            const Eigen::Ref<const Eigen::VectorXd>& w_rate) override;
  void SetDisturbances(const Eigen::Ref<const Eigen::VectorXd>& w,
                       const Eigen::Ref<const Eigen::VectorXd>& w_rate) override {
    w_ = w;
    w_rate_ = w_rate;
  }
  void Measure(Eigen::Ref<Eigen::VectorXd> y) override;
  void GetTruth(Eigen::Ref<Eigen::VectorXd> x) const override;
  int state_truth_size() const override { return state_truth_; }
  void GetStateTruth(Eigen::Ref<Eigen::VectorXd> x) const override;
  const ModelSpec* spec() const override { return &spec_; }
  void GetBodyPoses(std::vector<Pose>* poses) const override { dynamics_->GetBodyPoses(poses); }

  /// The realisation (conformance tests set joint states and step it directly).
  Dynamics& dynamics() { return *dynamics_; }

 private:
  ModelSpec spec_;
  std::unique_ptr<Dynamics> dynamics_;
  Sensors sensors_;
  SignalLayout commands_, disturbances_, truth_;
  int actuator_truth_ = 0;  // number of actuator truth values
  std::vector<DrivenSpring> loads_;  // the named driven springs (x/<name>/load)
  std::vector<int> load_w_;          // their disturbance indices
  int force_truth_ = 0;              // ForceTruthLayout(spec) size
  // Stateless point couplings of a realisation without shared force elements: the model's own.
  std::unique_ptr<ForceElements> own_forces_;
  bool reads_actuators_ = false;     // a sensor reads the actuators' truth
  bool truth_reads_acceleration_ = false;  // a derived truth channel reads qdd
  Eigen::VectorXd w_, w_rate_;       // disturbances at the current time (SetDisturbances)
  mutable Eigen::VectorXd actuator_x_;  // scratch: the actuators' truth
  int state_truth_ = 0;     // joint states + actuator truth: the leading truth values
  Eigen::VectorXd q0_, v0_;
  mutable Eigen::VectorXd q_, v_, qdd_;  // scratch for the joint state (read in const methods)
  mutable std::vector<Pose> poses_;
};

}  // namespace lb
