#include "controllers/wavenet_pid/wavenet_pid.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "bench/core/error.h"
#include "controllers/mrpid/mrpid.h"
#include "controllers/output_limits.h"

namespace lb {
namespace {

/// Throws KeyError(key) unless `values` has `expected` entries, all finite.
void CheckList(const std::vector<double>& values, size_t expected, const char* key,
               const std::string& what) {
  if (values.size() != expected) {
    throw KeyError(key, fmt::format("controller 'wavenet_pid': {} has {} values; expected {} "
                                    "({})",
                                    key, values.size(), expected, what));
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw KeyError(key, fmt::format("controller 'wavenet_pid': {}[{}] = {}; every value must "
                                      "be a finite number",
                                      key, i, values[i]));
    }
  }
}

}  // namespace

MotherWavelet ParseMotherWavelet(const std::string& name) {
  if (name == "morlet") return MotherWavelet::kMorlet;
  if (name == "mexican_hat") return MotherWavelet::kMexicanHat;
  if (name == "rasp1") return MotherWavelet::kRasp1;
  if (name == "rasp2") return MotherWavelet::kRasp2;
  if (name == "polywog1") return MotherWavelet::kPolywog1;
  throw KeyError("wavelet", fmt::format("controller 'wavenet_pid': unknown wavelet '{}'; "
                                        "allowed: morlet, mexican_hat, rasp1, rasp2, polywog1",
                                        name));
}

double WaveletValue(MotherWavelet mother, double tau, double omega0) {
  const double t2 = tau * tau;
  switch (mother) {
    case MotherWavelet::kMorlet:
      return std::cos(omega0 * tau) * std::exp(-0.5 * t2);
    case MotherWavelet::kMexicanHat:
      return (1 - t2) * std::exp(-0.5 * t2);
    case MotherWavelet::kRasp1:
      return tau / ((t2 + 1) * (t2 + 1));
    case MotherWavelet::kRasp2:
      return tau * std::cos(tau) / (t2 + 1);
    case MotherWavelet::kPolywog1:
      return tau * std::exp(-0.5 * t2);
  }
  return 0;
}

double WaveletSlope(MotherWavelet mother, double tau, double omega0) {
  const double t2 = tau * tau;
  switch (mother) {
    case MotherWavelet::kMorlet:  // -(omega0 sin(omega0 tau) + tau cos(omega0 tau)) e^(-tau^2/2)
      return -(omega0 * std::sin(omega0 * tau) + tau * std::cos(omega0 * tau)) *
             std::exp(-0.5 * t2);
    case MotherWavelet::kMexicanHat:  // (tau^3 - 3 tau) e^(-tau^2/2)
      return (t2 * tau - 3 * tau) * std::exp(-0.5 * t2);
    case MotherWavelet::kRasp1: {  // (1 - 3 tau^2) / (tau^2 + 1)^3
      const double q = t2 + 1;
      return (1 - 3 * t2) / (q * q * q);
    }
    case MotherWavelet::kRasp2: {  // ((1 - tau^2) cos tau - tau (tau^2 + 1) sin tau) / (tau^2 + 1)^2
      const double q = t2 + 1;
      return ((1 - t2) * std::cos(tau) - tau * q * std::sin(tau)) / (q * q);
    }
    case MotherWavelet::kPolywog1:  // (1 - tau^2) e^(-tau^2/2)
      return (1 - t2) * std::exp(-0.5 * t2);
  }
  return 0;
}

void WavenetPidParams::Validate() const {
  const size_t l = static_cast<size_t>(neurons);
  CheckList(initial_weights, l, "initial_weights", "one weight per neuron, neurons = " +
                                                       std::to_string(neurons));
  CheckList(initial_dilations, l, "initial_dilations",
            "one dilation (s) per neuron, neurons = " + std::to_string(neurons));
  CheckList(initial_translations, l, "initial_translations",
            "one translation (s) per neuron, neurons = " + std::to_string(neurons));
  for (size_t i = 0; i < initial_dilations.size(); ++i) {
    if (!(initial_dilations[i] >= dilation_floor)) {
      throw KeyError("initial_dilations",
                     fmt::format("controller 'wavenet_pid': initial_dilations[{}] = {} s is "
                                 "below dilation_floor = {} s; allowed: dilations >= dilation_floor (a "
                                 "dilation must be > 0; the floor keeps tau finite)",
                                 i, initial_dilations[i], dilation_floor));
    }
  }
  CheckList(initial_c, static_cast<size_t>(feedforward_order), "initial_c",
            "c_0..c_M, feedforward_order = " + std::to_string(feedforward_order));
  CheckList(initial_d, static_cast<size_t>(feedback_order), "initial_d",
            "d_1..d_J, feedback_order = " + std::to_string(feedback_order));
  const size_t per_loop = static_cast<size_t>(level) + 1;
  if (initial_gains.empty() || initial_gains.size() % per_loop != 0) {
    throw KeyError("initial_gains",
                   fmt::format("controller 'wavenet_pid': initial_gains has {} values; "
                               "not a multiple of level + 1 = {}: give {} values (order A{}, "
                               "D{}, ..., D1) for every loop, or {} per loop, loop after loop "
                               "({} for two loops, {} for three)",
                               initial_gains.size(), per_loop, per_loop, level, level, per_loop,
                               2 * per_loop, 3 * per_loop));
  }
  CheckList(initial_gains, initial_gains.size(), "initial_gains", "");
}

WavenetPid::WavenetPid(WavenetPidParams params) : params_(std::move(params)) {
  mother_ = ParseMotherWavelet(params_.wavelet);
  gain_from_tracking_ = params_.gain_error != "identification";
  feedback_measured_ = params_.model_feedback == "measured";
}

void WavenetPid::Configure(const ControllerSetup& setup) {
  params_.Validate();
  const int order = params_.wavelet_bank[2] - '0';
  CheckBankFitsRun(order, params_.level, setup, "wavenet_pid");
  if (!(setup.period > 0)) {
    throw ConfigError("controller 'wavenet_pid': needs a controller period > 0 (s): the "
                      "wavelets are functions of time t = k T");
  }
  period_ = setup.period;
  const std::vector<LoopIndex> index = ResolveLoops(params_.loops, setup, "wavenet_pid");
  const size_t m = index.size();
  bands_ = params_.level + 1;
  delay_ = WaveletBank::BankDelay(order, params_.level);
  const std::vector<double>& g = params_.initial_gains;
  const size_t per_loop = static_cast<size_t>(bands_);
  if (g.size() != per_loop && g.size() != per_loop * m) {
    throw KeyError("initial_gains",
                   fmt::format("controller 'wavenet_pid': initial_gains has {} values for {} "
                               "loop(s) at level {}; expected {} for every loop, or {} = {} "
                               "per loop, loop after loop",
                               g.size(), m, params_.level, per_loop, per_loop * m, per_loop));
  }
  std::vector<double> lo, hi;
  ResolveOutputLimits(params_.u_min, params_.u_max, index, setup.commands, &lo, &hi);

  const int n_lag = params_.feedforward_order, n_l = params_.neurons;
  loops_.assign(m, Loop{});
  internals_ = SignalLayout();
  std::vector<std::string> elements;
  for (size_t i = 0; i < m; ++i) {
    Loop& l = loops_[i];
    l.index = index[i];
    l.lo = lo[i];
    l.hi = hi[i];
    const size_t offset = g.size() == per_loop ? 0 : i * per_loop;
    l.initial_gain.assign(g.begin() + offset, g.begin() + offset + per_loop);
    l.bank.Configure(order, params_.level);
    l.yhat_past.assign(params_.feedback_order, 0.0);
    l.band_past.assign(per_loop, 0.0);
    l.psi.assign(static_cast<size_t>(n_lag) * n_l, 0.0);
    l.dpsi_db.assign(l.psi.size(), 0.0);
    l.tau.assign(l.psi.size(), 0.0);
    l.z.assign(n_lag, 0.0);

    // Internal channels, named by the command's element (element_quantity if two loops share
    // an element).
    const Channel& cmd = setup.commands[l.index.u];
    const Channel& meas = setup.measurements[l.index.y];
    const ChannelName cn = SplitChannelName(cmd.name);
    std::string element = cn.element;
    for (size_t j = 0; j < m; ++j) {
      if (j != i && SplitChannelName(setup.commands[index[j].u].name).element == cn.element) {
        element = cn.element + "_" + cn.quantity;
      }
    }
    const std::string p = "c/" + element + "/";
    const std::string gain_unit = cmd.unit + "/" + meas.unit;
    auto add = [&](const std::string& q, const std::string& unit, const std::string& doc) {
      Channel c;
      c.name = p + q;
      c.unit = unit;
      c.description = doc;
      internals_.Add(c);
    };
    add(fmt::format("gain_a{}", params_.level), gain_unit, "MRPID gain K of band A_N");
    for (int j = params_.level; j >= 1; --j) {
      add(fmt::format("gain_d{}", j), gain_unit, fmt::format("MRPID gain K of band D{}", j));
    }
    add("identification_error", meas.unit, "e_n = y - yhat");
    add("model_output", meas.unit, "wavenet + IIR model output yhat");
    add("jacobian", meas.unit + "/" + cmd.unit, "Gamma_hat = C^T Z, estimate of dy/du");
    for (int j = 1; j <= n_l; ++j) add(fmt::format("weight{}", j), "-", "wavenet weight w_l");
    for (int j = 1; j <= n_l; ++j) add(fmt::format("dilation{}", j), "s", "dilation a_l");
    for (int j = 1; j <= n_l; ++j) add(fmt::format("translation{}", j), "s", "translation b_l");
    for (int j = 0; j < n_lag; ++j) add(fmt::format("c{}", j), "-", "IIR feedforward c_m");
    for (int j = 1; j <= params_.feedback_order; ++j) {
      add(fmt::format("d{}", j), "-", "IIR feedback d_j");
    }
  }
  Reset();
}

void WavenetPid::Reset() {
  for (Loop& l : loops_) {
    Learner& n = l.learner;
    n.w = params_.initial_weights;
    n.a = params_.initial_dilations;
    n.b = params_.initial_translations;
    n.c = params_.initial_c;
    n.d = params_.initial_d;
    n.gain = l.initial_gain;
    n.identification_error = 0;
    n.model_output = 0;
    n.jacobian = 0;
    l.bank.Reset();
    std::fill(l.yhat_past.begin(), l.yhat_past.end(), 0.0);
    std::fill(l.band_past.begin(), l.band_past.end(), 0.0);
    l.u_past = 0;
  }
  k_ = 0;
}

void WavenetPid::Step(double /*t*/, const Eigen::Ref<const Eigen::VectorXd>& y,
                      const Eigen::Ref<const Eigen::VectorXd>& r,
                      Eigen::Ref<Eigen::VectorXd> u) {
  u.setZero();
  const int n_lag = params_.feedforward_order, n_l = params_.neurons,
            n_fb = params_.feedback_order;
  const double v = params_.feedback_input, omega0 = params_.morlet_omega;
  const WavenetPidParams& p = params_;
  for (Loop& l : loops_) {
    Learner& n = l.learner;
    const double e = r[l.index.r] - y[l.index.y];
    // The wavenet at the times of the previous command's window, t_(k-1-m), m = 0..M, with the
    // current parameters: psi_l, d psi_l / d b_l and z(k-1-m) = sum_l w_l psi_l.
    for (int m = 0; m < n_lag; ++m) {
      const double t_m = static_cast<double>(k_ - 1 - m) * period_;
      double z = 0;
      for (int i = 0; i < n_l; ++i) {
        const size_t at = static_cast<size_t>(m) * n_l + i;
        const double tau = (t_m - n.b[i]) / n.a[i];
        l.tau[at] = tau;
        l.psi[at] = WaveletValue(mother_, tau, omega0);
        l.dpsi_db[at] = -WaveletSlope(mother_, tau, omega0) / n.a[i];
        z += n.w[i] * l.psi[at];
      }
      l.z[m] = z;
    }
    // Eq. (42) as the one-step predictor (69): yhat(k) = D^T Yhat v + (C^T Z) u(k-1).
    double gamma = 0;
    for (int m = 0; m < n_lag; ++m) gamma += n.c[m] * l.z[m];
    double feedback = 0;
    for (int j = 0; j < n_fb; ++j) feedback += n.d[j] * l.yhat_past[j];
    const double yhat = feedback * v + gamma * l.u_past;
    const double en = y[l.index.y] - yhat;  // eq. (45)
    n.model_output = yhat;
    n.identification_error = en;
    n.jacobian = gamma;

    // Gains, eq. (75) with rule (54): K_i += mu_K e Gamma_hat e_i, the gradient of e(k)^2 / 2
    // through y(k) = ... + Gamma u(k-1), u(k-1) = K^T E_m(k-1).
    const double eg = gain_from_tracking_ ? e : en;
    for (int b = 0; b < bands_; ++b) n.gain[b] += p.rate_gains * eg * gamma * l.band_past[b];

    // LMS, eqs. (54)-(62): Theta -= mu dE/dTheta, all gradients at the current Theta.
    const double u1 = l.u_past;
    for (int i = 0; i < n_l; ++i) {
      double gw = 0, gb = 0, ga = 0;
      for (int m = 0; m < n_lag; ++m) {
        const size_t at = static_cast<size_t>(m) * n_l + i;
        gw += n.c[m] * l.psi[at];                        // (55)-(56)
        const double db = n.c[m] * l.dpsi_db[at];        // (57)-(58), per lag
        gb += db;
        ga += l.tau[at] * db;                            // (59)-(60): tau dE/db per lag
      }
      const double scale = -en * u1;
      const double wi = n.w[i];
      n.w[i] -= p.rate_weights * scale * gw;
      n.b[i] -= p.rate_translations * scale * gb * wi;
      // Floor on the dilation (a NaN stays NaN: std::max keeps its first argument).
      n.a[i] = std::max(n.a[i] - p.rate_dilations * scale * ga * wi, p.dilation_floor);
    }
    for (int m = 0; m < n_lag; ++m) n.c[m] -= p.rate_c * (-en * l.z[m] * u1);  // (62)
    for (int j = 0; j < n_fb; ++j) n.d[j] -= p.rate_d * (-en * l.yhat_past[j] * v);  // (61)

    // MRPID law, eq. (43): u = K^T E_m(k).
    const std::vector<double>& band = l.bank.Push(e);
    double sum = 0;
    for (int b = 0; b < bands_; ++b) sum += n.gain[b] * band[b];
    double out = Saturate(sum, l.lo, l.hi);
    if (!std::isfinite(out)) out = l.u_past;  // hold the last finite command
    u[l.index.u] = out;

    for (int b = 0; b < bands_; ++b) l.band_past[b] = band[b];
    for (int j = n_fb - 1; j > 0; --j) l.yhat_past[j] = l.yhat_past[j - 1];
    if (n_fb > 0) l.yhat_past[0] = feedback_measured_ ? y[l.index.y] : yhat;
    l.u_past = out;
  }
  ++k_;
}

void WavenetPid::ReadInternals(Eigen::Ref<Eigen::VectorXd> out) const {
  int i = 0;
  for (const Loop& l : loops_) {
    const Learner& n = l.learner;
    for (double g : n.gain) out[i++] = g;
    out[i++] = n.identification_error;
    out[i++] = n.model_output;
    out[i++] = n.jacobian;
    for (const std::vector<double>* v : {&n.w, &n.a, &n.b, &n.c, &n.d}) {
      for (double x : *v) out[i++] = x;
    }
  }
}

}  // namespace lb
