#pragma once
/// A single-input single-output LTI transfer-function plant with input dead time (see
/// README.md). Default: the simulation plant of Lee (2008), Sec. 5,
/// G(s) = 1/((1+s)(1+0.2s)(1+0.05s)(1+0.01s)).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "bench/core/error.h"
#include "bench/core/params.h"
#include "bench/core/rng.h"
#include "bench/core/signal.h"
#include "models/model.h"
#include "models/registry.h"

namespace lb {

/// Parameters of `lti`. The plant is
///
///   y(t) = gain * N(s)/D(s) [u(t - delay) + w_in(t)] + w_out(t),
///
/// with N, D given either as coefficient lists (`num`, `den`, descending powers of s) or by
/// their roots (`zeros`, `poles`, `complex_zeros`, `complex_poles`; then N and D are monic).
/// The two forms are exclusive: giving roots and a non-empty `num` or `den` is an error.
/// With roots, `gain` is the zpk (root-locus) gain, e.g. poles [-1, -5, -20, -100] with
/// gain 10000 is the default plant.
struct LtiParams {
  /// N(s) coefficients, descending powers of s. Leading zeros are ignored.
  std::vector<double> num{1.0};
  /// D(s) coefficients, descending powers of s: (1+s)(1+0.2s)(1+0.05s)(1+0.01s) expanded.
  std::vector<double> den{1e-4, 0.0126, 0.2725, 1.26, 1.0};
  std::vector<double> zeros;          ///< 1/s, real zeros z_i: factors (s - z_i).
  std::vector<double> poles;          ///< 1/s, real poles p_i: factors (s - p_i).
  std::vector<double> complex_zeros;  ///< 1/s, flat [re, im, ...]: pairs re +- j*im.
  std::vector<double> complex_poles;  ///< 1/s, flat [re, im, ...]: pairs re +- j*im.
  double gain = 1.0;                  ///< Output unit per input unit, multiplies N/D.
  double delay = 0.0;                 ///< s, input dead time (any value >= 0, exact).
  double noise_std = 0.0;             ///< Output unit, std of white measurement noise.
  double noise_bound = 0.0;           ///< Output unit, half-width of uniform white noise.
  double initial_output = 0.0;        ///< Output unit, y(0) at equilibrium (0 = at rest).
  /// Unit label of the input u (u/plant/input, w/plant/input), e.g. "V"; "-" = none. A label
  /// only (the model computes in whatever unit num/den/gain imply): printable ASCII, no
  /// whitespace, commas, double quotes or '|'.
  std::string input_unit = "-";
  /// Unit label of the output y (y/plant/output, x/plant/output, w/plant/output) and of
  /// noise_std, noise_bound, initial_output, e.g. "rad"; "-" = none. Same rules as input_unit.
  std::string output_unit = "-";

  template <class A>
  void Serialize(A* a) {
    a->Visit("num", &num, "-",
             "numerator N(s) coefficients, descending powers of s (empty when roots are given)");
    a->Visit("den", &den, "-",
             "denominator D(s) coefficients, descending powers of s; default the Lee (2008) "
             "Sec. 5 plant (1+s)(1+0.2s)(1+0.05s)(1+0.01s) (empty when roots are given)");
    a->Visit("zeros", &zeros, "1/s", "real zeros z: factors (s - z) of N(s); excludes num/den");
    a->Visit("poles", &poles, "1/s", "real poles p: factors (s - p) of D(s); excludes num/den");
    a->Visit("complex_zeros", &complex_zeros, "1/s",
             "complex zero pairs as flat [re, im, ...]: factors (s - re)^2 + im^2");
    a->Visit("complex_poles", &complex_poles, "1/s",
             "complex pole pairs as flat [re, im, ...]: factors (s - re)^2 + im^2");
    a->Visit("gain", &gain, "-", "gain K multiplying N(s)/D(s) (zpk gain when roots are given)");
    a->Visit("delay", &delay, "s",
             "input dead time; fractional multiples of the step are exact (split ZOH)",
             NonNegative());
    a->Visit("noise_std", &noise_std, "output unit", "std of white noise added to y/plant/output",
             NonNegative());
    a->Visit("noise_bound", &noise_bound, "output unit",
             "half-width b of white noise uniform on [-b, b] added to y/plant/output (adds to "
             "noise_std's Gaussian noise)",
             NonNegative());
    a->Visit("initial_output", &initial_output, "output unit",
             "output at t = 0; nonzero starts at the equilibrium giving it (input held at "
             "initial_output/G(0), or zero input if D(0) = 0); needs N(0) != 0");
    a->Visit("input_unit", &input_unit, "-",
             "unit label of u/plant/input and w/plant/input, e.g. \"V\" (\"-\" = none; printable "
             "ASCII without whitespace, commas, double quotes or '|')");
    a->Visit("output_unit", &output_unit, "-",
             "unit label of y/plant/output, x/plant/output, w/plant/output and of noise_std, "
             "noise_bound, initial_output, e.g. \"rad\" (same rules as input_unit)");
    if constexpr (std::is_same_v<A, TomlReader>) ResolveForm(a);
  }

  /// Checks finiteness, den leading coefficient, properness, root lists, initial_output and
  /// the unit labels.
  /// Throws ConfigError naming the parameter.
  void Validate() const;

  /// True when the plant is given by its roots (zeros/poles lists non-empty).
  bool UsesRoots() const {
    return !zeros.empty() || !poles.empty() || !complex_zeros.empty() || !complex_poles.empty();
  }

 private:
  /// Reading only: with roots given, `num`/`den` must be absent or empty in the table (their
  /// defaults are then cleared, so the effective table records the roots form only).
  void ResolveForm(TomlReader* a);
};

/// A transfer function gain * num(s)/den(s), coefficients in descending powers of s, den
/// leading coefficient nonzero, num without leading zeros, deg num <= deg den, gain folded
/// into num.
struct TransferFunction {
  std::vector<double> num;
  std::vector<double> den;
};

/// The effective transfer function of `p` (expanding roots if given). Assumes p.Validate().
TransferFunction EffectiveTransferFunction(const LtiParams& p);

/// Monic polynomial (descending powers) with real roots `real` and conjugate pairs
/// `pairs` = [re, im, ...].
std::vector<double> PolynomialFromRoots(const std::vector<double>& real,
                                        const std::vector<double>& pairs);

/// Continuous state space x' = A x + B u, y = C x + D u.
struct StateSpace {
  Eigen::MatrixXd a;     ///< n x n.
  Eigen::VectorXd b;     ///< n.
  Eigen::RowVectorXd c;  ///< 1 x n.
  double d = 0;
};

/// Controllable canonical (phase-variable) realisation of `tf`: with D(s) made monic,
/// D(s) = s^n + a_{n-1} s^{n-1} + ... + a_0, the states are x_i = d^{i-1}v/dt^{i-1} of the
/// partial state V(s) = U(s)/D(s); A is the companion matrix with last row -[a_0 ... a_{n-1}],
/// B = e_n, C = coefficients of the strictly proper numerator N(s) - d*D(s), d = direct
/// feedthrough.
StateSpace ControllableCanonical(const TransferFunction& tf);

/// Exact zero-order-hold discretisation over a step h with an input delay of
/// `steps` whole steps plus a fraction `fraction` in [0, 1) of a step (split ZOH):
///
///   x_{k+1} = phi x_k + gamma0 u_{k-steps} + gamma1 u_{k-steps-1} + gamma w_k,
///
/// gamma0 = int_0^{(1-f)h} e^{A s} ds B, gamma1 = e^{A (1-f) h} int_0^{f h} e^{A s} ds B,
/// gamma = gamma0 + gamma1 = int_0^h e^{A s} ds B (for an undelayed input w).
/// Each integral comes from the augmented matrix exponential expm([[A, B], [0, 0]] t).
struct DiscreteLti {
  Eigen::MatrixXd phi;
  Eigen::VectorXd gamma0, gamma1, gamma;
};
DiscreteLti DiscretiseZoh(const StateSpace& ss, double h, double fraction);

/// Splits `delay` into whole steps of h and a fraction of a step in [0, 1). A ratio
/// delay/h within 1e-9 (relative) of an integer is snapped to it (0.006/0.002 is 3 steps).
void SplitDelay(double delay, double h, int* steps, double* fraction);

/// The `lti` model: one command u/plant/input, disturbances w/plant/input (added to the
/// plant input after the dead time) and w/plant/output (added to the output), measurement
/// y/plant/output (with noise), truth x/plant/output and x/plant/state1..n.
///
/// Timing (runner order: Measure at t_k, then Step(u_k, w_k) over [t_k, t_k + h)): the input
/// acting on the plant is u(t - delay), u piecewise constant. Measure and GetTruth report
/// y(t_k) = C x_k + D u(t_k - delay) when delay > 0; with no delay (u_k not yet known) and
/// for the disturbances, the value held over the last step is used (left limit). For a
/// strictly proper plant (D = 0) the input disturbance does not enter y(t_k) directly.
class LtiModel : public Model {
 public:
  /// `h` is the physics step (s), `seed` the scenario seed (the noise stream is
  /// DeriveSeed(seed, "y/plant/output")). Throws ConfigError on invalid parameters or h.
  LtiModel(const LtiParams& params, double h, uint64_t seed);

  std::string EngineDescription() const override;
  const SignalLayout& commands() const override { return commands_; }
  const SignalLayout& disturbances() const override { return disturbances_; }
  const SignalLayout& measurements() const override { return measurements_; }
  const SignalLayout& truth() const override { return truth_; }
  double step() const override { return h_; }
  void Reset() override;
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u,
            const Eigen::Ref<const Eigen::VectorXd>& w,
            const Eigen::Ref<const Eigen::VectorXd>& w_rate) override;
  void Measure(Eigen::Ref<Eigen::VectorXd> y) override;
  void GetTruth(Eigen::Ref<Eigen::VectorXd> x) const override;

  /// Model order n (number of states).
  int order() const { return static_cast<int>(state_.size()); }
  /// Whole steps of the input delay.
  int delay_steps() const { return delay_steps_; }
  /// Fraction of a step of the input delay, in [0, 1).
  double delay_fraction() const { return delay_fraction_; }
  /// Continuous realisation and its discretisation.
  const StateSpace& continuous() const { return ss_; }
  const DiscreteLti& discrete() const { return disc_; }
  /// Current state x_k (controllable canonical coordinates).
  const Eigen::VectorXd& state() const { return state_; }
  /// Input held at the initial equilibrium (0 when starting at rest).
  double equilibrium_input() const { return u_eq_; }

 private:
  /// Noise-free output at the current sample.
  double Output() const;
  /// The delayed input `offset` steps back in the ring (0 = the latest command).
  double Past(int offset) const {
    int i = head_ - offset;
    if (i < 0) i += static_cast<int>(ring_.size());
    return ring_[i];
  }

  LtiParams params_;
  double h_;
  uint64_t seed_;
  StateSpace ss_;
  DiscreteLti disc_;
  int delay_steps_ = 0;
  double delay_fraction_ = 0;
  int measure_offset_ = 0;  // ring offset of u(t_k - delay) (or the left limit) at Measure
  double u_eq_ = 0;
  Eigen::VectorXd x_eq_;
  SignalLayout commands_, disturbances_, measurements_, truth_;

  Eigen::VectorXd state_, next_;
  std::vector<double> ring_;  // the last delay_steps + 2 commands, ring_[head_] the latest
  int head_ = 0;
  double w_in_last_ = 0;   // input disturbance over the last step
  double w_out_last_ = 0;  // output disturbance over the last step
  NoiseStream noise_;
};

/// Registry entry: name "lti", engine "reference" only.
ModelEntry LtiModelEntry();

}  // namespace lb
