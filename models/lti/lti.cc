#include "models/lti/lti.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

namespace lb {
namespace {

/// Dead times longer than this many steps are rejected (the ring buffer holds one double per
/// step of delay).
constexpr int64_t kMaxDelaySteps = 10'000'000;

std::string List(const std::vector<double>& v) { return fmt::format("[{:g}]", fmt::join(v, ", ")); }

/// Product of two polynomials in descending powers.
std::vector<double> Multiply(const std::vector<double>& p, const std::vector<double>& q) {
  std::vector<double> r(p.size() + q.size() - 1, 0.0);
  for (size_t i = 0; i < p.size(); ++i) {
    for (size_t j = 0; j < q.size(); ++j) r[i + j] += p[i] * q[j];
  }
  return r;
}

void CheckFinite(const char* key, const std::vector<double>& v) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      throw ConfigError(fmt::format("{}[{}] = {:g} is not finite", key, i, v[i]));
    }
  }
}

void CheckFinite(const char* key, double v) {
  if (!std::isfinite(v)) throw ConfigError(fmt::format("{} = {:g} is not finite", key, v));
}

void CheckPairs(const char* key, const std::vector<double>& v) {
  if (v.size() % 2 != 0) {
    throw ConfigError(
        fmt::format("{} must be a flat list of [re, im] pairs (even length); got {} values {}", key,
                    v.size(), List(v)));
  }
  for (size_t i = 1; i < v.size(); i += 2) {
    if (v[i] == 0) {
      throw ConfigError(fmt::format(
          "{}[{}]: imaginary part 0 is not a complex pair; put the real root twice in {}", key, i,
          std::string(key).substr(std::string("complex_").size())));
    }
  }
}

/// The first non-empty roots key, for messages.
const char* RootsKey(const LtiParams& p) {
  if (!p.poles.empty()) return "poles";
  if (!p.complex_poles.empty()) return "complex_poles";
  if (!p.zeros.empty()) return "zeros";
  return "complex_zeros";
}

/// exp([[A, B], [0, 0]] t) = [[Phi(t), Gamma(t)], [0, 1]]: Phi(t) = e^{A t},
/// Gamma(t) = int_0^t e^{A s} ds B.
void ZohIntegrals(const StateSpace& ss, double t, Eigen::MatrixXd* phi, Eigen::VectorXd* gamma) {
  const int n = static_cast<int>(ss.b.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
  m.topLeftCorner(n, n) = ss.a * t;
  m.topRightCorner(n, 1) = ss.b * t;
  const Eigen::MatrixXd e = m.exp();
  *phi = e.topLeftCorner(n, n);
  *gamma = e.topRightCorner(n, 1);
}

/// A unit label goes into summary.json, plot axis labels and table.md cells: printable ASCII
/// (the plots' glyphs), no whitespace, commas (CSV tables), double quotes or '|' (Markdown).
void CheckUnitLabel(const char* key, const std::string& unit) {
  if (unit.empty()) {
    throw ConfigError(
        fmt::format("{} is empty: give a unit label such as \"V\" or \"rad\", or "
                    "\"-\" for none",
                    key));
  }
  for (const char c : unit) {
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x21 || b > 0x7e || c == ',' || c == '"' || c == '|') {
      throw ConfigError(fmt::format(
          "{} = \"{}\" is not a valid unit label: allowed are printable ASCII characters "
          "without whitespace, commas, double quotes or '|' (e.g. \"V\", \"rad\", \"m/s^2\", "
          "\"N*m\"; \"-\" for none)",
          key, unit));
    }
  }
}

}  // namespace

void LtiParams::ResolveForm(TomlReader* a) {
  if (!UsesRoots()) return;
  const bool num_set = a->Has("num") && !num.empty();
  const bool den_set = a->Has("den") && !den.empty();
  if (num_set || den_set) {
    const char* coef = num_set ? "num" : "den";
    throw ConfigError(fmt::format(
        "{}: {} and {} are both given: give the plant either as coefficients (num, den) or "
        "by its roots (zeros, poles, complex_zeros, complex_poles) with gain, not both",
        a->WhereKey(coef), a->Path(RootsKey(*this)), a->Path(coef)));
  }
  // The roots replace the default coefficient lists; the effective table keeps them empty.
  num.clear();
  den.clear();
}

void LtiParams::Validate() const {
  CheckFinite("num", num);
  CheckFinite("den", den);
  CheckFinite("zeros", zeros);
  CheckFinite("poles", poles);
  CheckFinite("complex_zeros", complex_zeros);
  CheckFinite("complex_poles", complex_poles);
  CheckFinite("gain", gain);
  CheckFinite("delay", delay);
  CheckFinite("noise_std", noise_std);
  CheckFinite("noise_bound", noise_bound);
  CheckFinite("initial_output", initial_output);
  CheckUnitLabel("input_unit", input_unit);
  CheckUnitLabel("output_unit", output_unit);
  if (delay < 0) throw ConfigError(fmt::format("delay = {:g} s must be >= 0", delay));
  if (noise_std < 0) throw ConfigError(fmt::format("noise_std = {:g} must be >= 0", noise_std));
  if (noise_bound < 0) {
    throw ConfigError(fmt::format("noise_bound = {:g} must be >= 0", noise_bound));
  }
  if (gain == 0) {
    throw ConfigError("gain = 0 makes G(s) identically zero; a plant needs a nonzero gain");
  }

  if (UsesRoots()) {
    if (!num.empty() || !den.empty()) {
      throw ConfigError(fmt::format(
          "{} and {} are both given: give the plant either as coefficients (num, den) or by "
          "its roots (zeros, poles, complex_zeros, complex_poles) with gain, not both",
          RootsKey(*this), num.empty() ? "den" : "num"));
    }
    CheckPairs("complex_zeros", complex_zeros);
    CheckPairs("complex_poles", complex_poles);
    const size_t nz = zeros.size() + complex_zeros.size();
    const size_t np = poles.size() + complex_poles.size();
    if (nz > np) {
      throw ConfigError(fmt::format(
          "improper transfer function: {} zeros (zeros, complex_zeros) but only {} poles "
          "(poles, complex_poles); the number of zeros must not exceed the number of poles",
          nz, np));
    }
  } else {
    if (den.empty()) {
      throw ConfigError(
          "den is empty: give the denominator coefficients (descending powers "
          "of s) or the poles");
    }
    if (den.front() == 0) {
      throw ConfigError(fmt::format(
          "den[0], the leading coefficient of the denominator, must be nonzero; got den = {}",
          List(den)));
    }
    auto first = std::find_if(num.begin(), num.end(), [](double c) { return c != 0; });
    if (first == num.end()) {
      throw ConfigError(
          fmt::format("num = {} makes G(s) identically zero; give at least one nonzero coefficient",
                      List(num)));
    }
    const size_t deg_num = static_cast<size_t>(num.end() - first) - 1;
    const size_t deg_den = den.size() - 1;
    if (deg_num > deg_den) {
      throw ConfigError(
          fmt::format("improper transfer function: num = {} has degree {} > degree {} of den = {}; "
                      "deg num must be <= deg den",
                      List(num), deg_num, deg_den, List(den)));
    }
  }

  if (initial_output != 0) {
    const TransferFunction tf = EffectiveTransferFunction(*this);
    if (tf.num.back() == 0) {
      throw ConfigError(fmt::format(
          "initial_output = {:g} needs a plant with nonzero N(0): with a zero at s = 0 the "
          "DC gain is 0 and no equilibrium gives a nonzero output; use initial_output = 0",
          initial_output));
    }
  }
}

std::vector<double> PolynomialFromRoots(const std::vector<double>& real,
                                        const std::vector<double>& pairs) {
  std::vector<double> p{1.0};
  for (double r : real) p = Multiply(p, {1.0, -r});
  for (size_t i = 0; i + 1 < pairs.size(); i += 2) {
    const double re = pairs[i], im = pairs[i + 1];
    p = Multiply(p, {1.0, -2.0 * re, re * re + im * im});
  }
  return p;
}

TransferFunction EffectiveTransferFunction(const LtiParams& p) {
  TransferFunction tf;
  if (p.UsesRoots()) {
    tf.num = PolynomialFromRoots(p.zeros, p.complex_zeros);
    tf.den = PolynomialFromRoots(p.poles, p.complex_poles);
  } else {
    auto first = std::find_if(p.num.begin(), p.num.end(), [](double c) { return c != 0; });
    tf.num.assign(first, p.num.end());
    tf.den = p.den;
  }
  for (double& c : tf.num) c *= p.gain;
  return tf;
}

StateSpace ControllableCanonical(const TransferFunction& tf) {
  const int n = static_cast<int>(tf.den.size()) - 1;
  const double lead = tf.den.front();
  // num padded to n + 1 coefficients, descending powers.
  std::vector<double> num(n + 1 - tf.num.size(), 0.0);
  num.insert(num.end(), tf.num.begin(), tf.num.end());

  StateSpace ss;
  ss.d = num[0] / lead;
  ss.a = Eigen::MatrixXd::Zero(n, n);
  ss.b = Eigen::VectorXd::Zero(n);
  ss.c = Eigen::RowVectorXd::Zero(n);
  if (n == 0) return ss;
  for (int i = 0; i + 1 < n; ++i) ss.a(i, i + 1) = 1.0;
  for (int i = 0; i < n; ++i) {
    // Coefficient of s^i sits at index n - i.
    ss.a(n - 1, i) = -tf.den[n - i] / lead;
    ss.c(i) = (num[n - i] - ss.d * tf.den[n - i]) / lead;
  }
  ss.b(n - 1) = 1.0;
  return ss;
}

DiscreteLti DiscretiseZoh(const StateSpace& ss, double h, double fraction) {
  const int n = static_cast<int>(ss.b.size());
  DiscreteLti dl;
  dl.gamma1 = Eigen::VectorXd::Zero(n);
  if (n == 0) {
    dl.phi = Eigen::MatrixXd::Zero(0, 0);
    dl.gamma0 = dl.gamma = Eigen::VectorXd::Zero(0);
    return dl;
  }
  ZohIntegrals(ss, h, &dl.phi, &dl.gamma);
  if (fraction == 0) {
    dl.gamma0 = dl.gamma;
    return dl;
  }
  // Over [t_k, t_k + f h) the older command acts, over [t_k + f h, t_k + h) the newer one.
  Eigen::MatrixXd phi_late, phi_early;
  Eigen::VectorXd gamma_late, gamma_early;
  ZohIntegrals(ss, (1.0 - fraction) * h, &phi_late, &gamma_late);
  ZohIntegrals(ss, fraction * h, &phi_early, &gamma_early);
  dl.gamma0 = gamma_late;
  dl.gamma1 = phi_late * gamma_early;
  return dl;
}

void SplitDelay(double delay, double h, int* steps, double* fraction) {
  const double r = delay / h;
  const double nearest = std::round(r);
  if (std::abs(r - nearest) <= 1e-9 * std::max(1.0, r)) {
    *steps = static_cast<int>(nearest);
    *fraction = 0;
    return;
  }
  const double whole = std::floor(r);
  *steps = static_cast<int>(whole);
  *fraction = r - whole;
}

LtiModel::LtiModel(const LtiParams& params, double h, uint64_t seed)
    : params_(params), h_(h), seed_(seed) {
  params_.Validate();
  if (!(h > 0) || !std::isfinite(h)) {
    throw ConfigError(fmt::format("physics.step h = {:g} s must be finite and > 0", h));
  }
  if (params_.delay / h > static_cast<double>(kMaxDelaySteps)) {
    throw ConfigError(
        fmt::format("delay = {:g} s is {:g} steps of h = {:g} s; at most {} steps are supported",
                    params_.delay, params_.delay / h, h, kMaxDelaySteps));
  }
  const TransferFunction tf = EffectiveTransferFunction(params_);
  ss_ = ControllableCanonical(tf);
  SplitDelay(params_.delay, h, &delay_steps_, &delay_fraction_);
  disc_ = DiscretiseZoh(ss_, h, delay_fraction_);
  // u(t_k - delay) at a sample: u_{k-d-1} with a fractional part, u_{k-d} for whole steps
  // d >= 1, and with no delay the command of the last step (u_k is not known yet).
  if (delay_fraction_ > 0) {
    measure_offset_ = delay_steps_;
  } else {
    measure_offset_ = std::max(delay_steps_ - 1, 0);
  }

  // Initial equilibrium: A x + B u = 0 with C x + D u = y0.
  const int n = static_cast<int>(ss_.b.size());
  x_eq_ = Eigen::VectorXd::Zero(n);
  const double y0 = params_.initial_output;
  if (y0 != 0) {
    const double n0 = tf.num.back(), d0 = tf.den.back();
    if (d0 != 0) {
      // Finite DC gain G(0) = n0 / d0: hold u = y0 / G(0); x_1 = u / a_0.
      u_eq_ = y0 * d0 / n0;
      if (n > 0) x_eq_(0) = u_eq_ * tf.den.front() / d0;
    } else {
      // A pole at s = 0: zero input, the integrating state x_1 carries the output.
      u_eq_ = 0;
      x_eq_(0) = y0 / ss_.c(0);
    }
  }

  commands_.Add({"u/plant/input", params_.input_unit, -std::numeric_limits<double>::infinity(),
                 std::numeric_limits<double>::infinity(), "plant input u (before the dead time)"});
  disturbances_.Add({"w/plant/input", params_.input_unit, -std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity(),
                     "load disturbance added to the plant input after the dead time"});
  disturbances_.Add(
      {"w/plant/output", params_.output_unit, -std::numeric_limits<double>::infinity(),
       std::numeric_limits<double>::infinity(), "disturbance added to the plant output"});
  measurements_.Add(
      {"y/plant/output", params_.output_unit, -std::numeric_limits<double>::infinity(),
       std::numeric_limits<double>::infinity(),
       "measured plant output (true output + white noise of noise_std and noise_bound)"});
  truth_.Add({"x/plant/output", params_.output_unit, -std::numeric_limits<double>::infinity(),
              std::numeric_limits<double>::infinity(), "true plant output, noise-free"});
  for (int i = 0; i < n; ++i) {
    truth_.Add(
        {fmt::format("x/plant/state{}", i + 1), "-", -std::numeric_limits<double>::infinity(),
         std::numeric_limits<double>::infinity(),
         fmt::format("controllable-canonical state {}: d^{}v/dt^{} of V = U/D(s)", i + 1, i, i)});
  }

  state_ = x_eq_;
  next_ = Eigen::VectorXd::Zero(n);
  ring_.assign(static_cast<size_t>(delay_steps_) + 2, u_eq_);
  Reset();
}

std::string LtiModel::EngineDescription() const {
  std::string delay = fmt::format("delay {} steps", delay_steps_);
  if (delay_fraction_ > 0) {
    delay += fmt::format(" + {:.6g} of a step (split ZOH)", delay_fraction_);
  }
  return fmt::format("LTI exact ZOH discretisation (Eigen {}.{}.{} expm), h = {:g} s, order {}, {}",
                     EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, h_, order(),
                     delay);
}

void LtiModel::Reset() {
  state_ = x_eq_;
  std::fill(ring_.begin(), ring_.end(), u_eq_);
  head_ = 0;
  w_in_last_ = 0;
  w_out_last_ = 0;
  noise_ = NoiseStream(DeriveSeed(seed_, "y/plant/output"));
}

void LtiModel::Step(const Eigen::Ref<const Eigen::VectorXd>& u,
                    const Eigen::Ref<const Eigen::VectorXd>& w,
                    const Eigen::Ref<const Eigen::VectorXd>& /*w_rate*/) {
  const double uk = u.size() > 0 ? u(0) : 0.0;
  const double w_in = w.size() > 0 ? w(0) : 0.0;
  const double w_out = w.size() > 1 ? w(1) : 0.0;
  ++head_;
  if (head_ == static_cast<int>(ring_.size())) head_ = 0;
  ring_[head_] = uk;
  const double u_new = Past(delay_steps_);      // u_{k-d}, over the end of the step
  const double u_old = Past(delay_steps_ + 1);  // u_{k-d-1}, over its first fraction
  next_.noalias() = disc_.phi * state_;
  next_ += disc_.gamma0 * u_new + disc_.gamma1 * u_old + disc_.gamma * w_in;
  state_.swap(next_);
  w_in_last_ = w_in;
  w_out_last_ = w_out;
}

double LtiModel::Output() const {
  const double u_now = Past(measure_offset_) + w_in_last_;
  return ss_.c.dot(state_.transpose()) + ss_.d * u_now + w_out_last_;
}

void LtiModel::Measure(Eigen::Ref<Eigen::VectorXd> y) {
  double v = Output();
  v += NoiseSample(noise_, params_.noise_std, params_.noise_bound);
  y(0) = v;
}

void LtiModel::GetTruth(Eigen::Ref<Eigen::VectorXd> x) const {
  x(0) = Output();
  x.segment(1, state_.size()) = state_;
}

ModelEntry LtiModelEntry() {
  ModelEntry e;
  e.name = "lti";
  e.summary =
      "SISO transfer function with input dead time, exact ZOH (default: the Lee (2008) Sec. 5 "
      "plant 1/((1+s)(1+0.2s)(1+0.05s)(1+0.01s)))";
  e.describe = [] { return Describer::Describe(LtiParams{}); };
  e.expand = [](const toml::table* params, const std::string& path, const std::string& file) {
    return ExpandParams<LtiParams>(params, path, file);
  };
  // No bodies: the exact ZOH discretisation is the model's only realisation ("reference").
  e.make = [](const toml::table& table, const ModelBuild& build) -> std::unique_ptr<Model> {
    const LtiParams p = ParamsFromTable<LtiParams>(table);
    return std::make_unique<LtiModel>(p, build.step, build.seed);
  };
  return e;
}

}  // namespace lb
