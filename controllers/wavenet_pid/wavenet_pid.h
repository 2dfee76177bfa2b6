#pragma once
/// `wavenet_pid`: the self-tuning multiresolution PID of Cruz Tolentino et al. (2012), §4. Per
/// loop, an adaptive wavelet network of L daughter wavelets of time in cascade with an IIR
/// filter identifies the plant online by LMS (eqs. 42-62); its Jacobian estimate C^T Z (eq. 72)
/// tunes the gains of an MRPID law u = K^T E_m (eqs. 43, 75) whose bands E_m come from the
/// mrpid filter bank. Equations, choices and parameters: controllers/wavenet_pid/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"
#include "controllers/loops.h"
#include "controllers/mrpid/wavelet_bank.h"

namespace lb {

/// Mother wavelets of the chapter's Table 11 and the rest of the family it names.
enum class MotherWavelet { kMorlet, kMexicanHat, kRasp1, kRasp2, kPolywog1 };

/// psi(tau) of `mother` (`omega0` is Morlet's frequency, rad per unit tau).
double WaveletValue(MotherWavelet mother, double tau, double omega0);
/// d psi / d tau of `mother`; the chapter's d psi / d b (Table 11) is -(1 / a) d psi / d tau.
double WaveletSlope(MotherWavelet mother, double tau, double omega0);
/// Parses a wavelet name (morlet | mexican_hat | rasp1 | rasp2 | polywog1).
MotherWavelet ParseMotherWavelet(const std::string& name);

/// Parameters of `wavenet_pid`; defaults are the chapter's Tables 12-13.
struct WavenetPidParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  std::string wavelet = "morlet";  ///< Mother wavelet of the network.
  double morlet_omega = 5;         ///< Morlet's omega_0 (rad per unit tau).
  int neurons = 5;                 ///< L, daughter wavelets.
  int feedforward_order = 2;       ///< M + 1, number of IIR feedforward coefficients c_0..c_M.
  int feedback_order = 2;          ///< J, number of IIR feedback coefficients d_1..d_J.
  std::vector<double> initial_weights{-0.5, -0.5, -0.5, -0.5, -0.5};  ///< w_l(0), L values.
  std::vector<double> initial_dilations{10, 10, 10, 10, 10};          ///< a_l(0) (s), L values.
  std::vector<double> initial_translations{0, 30, 60, 90, 120};       ///< b_l(0) (s), L values.
  std::vector<double> initial_c{0.1, 0.1};  ///< c_m(0), M + 1 values.
  std::vector<double> initial_d{0.1, 0.1};  ///< d_j(0), J values.
  std::vector<double> initial_gains{0.1, 0.5, 0.5, 0.1};  ///< K(0), order A_N, D_N..D1.
  double rate_weights = 0.2;       ///< mu_W.
  double rate_dilations = 0.2;     ///< mu_A.
  double rate_translations = 0.2;  ///< mu_B.
  double rate_c = 0.2;             ///< mu_C.
  double rate_d = 0.2;             ///< mu_D.
  double rate_gains = 0.05;        ///< mu_K.
  std::string gain_error = "identification";  ///< Error of eq. (75): identification | tracking (r - y).
  double feedback_input = 1;       ///< v(k) of eq. (42), constant (not defined by the chapter).
  /// Past outputs the IIR feedback of eq. (42) reads: model (yhat, the chapter's eq. 41, a
  /// parallel / output-error model) | measured (y, a series-parallel / equation-error model).
  std::string model_feedback = "model";
  double dilation_floor = 1e-3;    ///< Smallest dilation a_l (s) the LMS may reach.
  std::string wavelet_bank = "db2";  ///< Daubechies filter bank of the MRPID law (db1..db4).
  int level = 3;                     ///< Decomposition level N: N + 1 gains.
  std::vector<double> u_min{-kInf};  ///< Lower output limit (command unit).
  std::vector<double> u_max{kInf};   ///< Upper output limit (command unit).
  std::vector<LoopChannels> loops;   ///< Explicit loops; empty = auto-pairing (loops.h).

  template <class A>
  void Serialize(A* a) {
    a->VisitEnum("wavelet", &wavelet, {"morlet", "mexican_hat", "rasp1", "rasp2", "polywog1"},
                 "mother wavelet psi of the network (Table 11)");
    a->Visit("morlet_omega", &morlet_omega, "rad", "Morlet frequency omega_0", Positive());
    a->Visit("neurons", &neurons, "-", "L, daughter wavelets (integer 1 to 64)", Range(1, 64));
    a->Visit("feedforward_order", &feedforward_order, "-",
             "M + 1, IIR feedforward coefficients c_0..c_M (integer 1 to 16)", Range(1, 16));
    a->Visit("feedback_order", &feedback_order, "-",
             "J, IIR feedback coefficients d_1..d_J (integer 0 to 16)", Range(0, 16));
    a->Visit("initial_weights", &initial_weights, "-", "w_l(0): neurons values, finite");
    a->Visit("initial_dilations", &initial_dilations, "s",
             "a_l(0): neurons values, each > 0 (time is in seconds)", Positive());
    a->Visit("initial_translations", &initial_translations, "s",
             "b_l(0): neurons values, finite");
    a->Visit("initial_c", &initial_c, "-", "c_m(0): feedforward_order values, finite");
    a->Visit("initial_d", &initial_d, "-", "d_j(0): feedback_order values, finite");
    a->Visit("initial_gains", &initial_gains, "u/y",
             "K(0) in the order A_N, D_N, ..., D1: level + 1 values for every loop, or "
             "(level + 1) * loops, loop after loop; finite");
    a->Visit("rate_weights", &rate_weights, "-", "LMS rate mu_W, >= 0", NonNegative());
    a->Visit("rate_dilations", &rate_dilations, "-", "LMS rate mu_A, >= 0", NonNegative());
    a->Visit("rate_translations", &rate_translations, "-", "LMS rate mu_B, >= 0",
             NonNegative());
    a->Visit("rate_c", &rate_c, "-", "LMS rate mu_C, >= 0", NonNegative());
    a->Visit("rate_d", &rate_d, "-", "LMS rate mu_D, >= 0", NonNegative());
    a->Visit("rate_gains", &rate_gains, "-", "gain rate mu_K of eq. (75), >= 0", NonNegative());
    a->VisitEnum("gain_error", &gain_error, {"identification", "tracking"},
                 "error of eq. (75): identification = y - yhat (the chapter's text; reproduces "
                 "its Table 14 gains), tracking = r - y (the autotuning the chapter cites)");
    a->Visit("feedback_input", &feedback_input, "-",
             "v of eq. (42), the constant multiplying the IIR feedback", Range(-1e6, 1e6));
    a->VisitEnum("model_feedback", &model_feedback, {"model", "measured"},
                 "past outputs of the IIR feedback: model = yhat(k-j) (eq. 41, parallel "
                 "model), measured = y(k-j) (series-parallel model)");
    a->Visit("dilation_floor", &dilation_floor, "s", "smallest dilation a_l the LMS may reach",
             Positive());
    a->VisitEnum("wavelet_bank", &wavelet_bank, {"db1", "db2", "db3", "db4"},
                 "Daubechies filter bank of the MRPID law (as mrpid's `wavelet`)");
    a->Visit("level", &level, "-", "decomposition level N of the bank (integer 1 to 8)",
             Range(1, WaveletBank::kMaxLevel));
    a->Visit("u_min", &u_min, "u", "lower output limit (also the command channel's min)");
    a->Visit("u_max", &u_max, "u", "upper output limit (also the command channel's max)");
    a->Visit("loops", &loops, "-",
             "explicit loops {measurement, reference, command}; empty = one loop per command, "
             "paired by element");
  }
  /// Throws KeyError naming the list whose length or values are wrong.
  void Validate() const;
};

/// Decentralized wavenet PID (one identifier and one self-tuned MRPID per loop). Starts from
/// rest with the initial parameters; Reset restores them. Never outputs a non-finite command:
/// if the learner goes non-finite it holds the last finite command, and the non-finite value
/// shows in the internals so the runner stops the run as diverged.
class WavenetPid : public Controller {
 public:
  explicit WavenetPid(WavenetPidParams params);

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;
  /// Per loop element E: c/E/gain_a3, gain_d3, ..., gain_d1 (band names lower case),
  /// identification_error, model_output, jacobian, weight1..L, dilation1..L (s),
  /// translation1..L (s), c0..cM, d1..dJ.
  const SignalLayout& internals() const override { return internals_; }
  void ReadInternals(Eigen::Ref<Eigen::VectorXd> out) const override;

  /// Learner state of one loop (read by tests).
  struct Learner {
    std::vector<double> w, a, b, c, d, gain;  ///< W, A (s), B (s), C, D, K.
    double identification_error = 0;           ///< e_n(k) = y(k) - yhat(k).
    double model_output = 0;                   ///< yhat(k).
    double jacobian = 0;                       ///< Gamma_hat = C^T Z used at k.
  };
  const Learner& learner(int loop) const { return loops_[loop].learner; }
  int delay() const { return delay_; }  ///< Filter-bank delay (samples).

 private:
  struct Loop {
    LoopIndex index;
    double lo = 0, hi = 0;
    std::vector<double> initial_gain;
    Learner learner;
    WaveletBank bank;
    std::vector<double> yhat_past;  ///< yhat(k-1)..yhat(k-J), or y(k-1)..y(k-J) (measured).
    std::vector<double> band_past;  ///< E_m(k-1).
    double u_past = 0;              ///< u(k-1), the command applied (saturated, finite).
    // Scratch, sized at Configure: psi and d psi / d b per lag m and neuron l (m-major), z per lag.
    std::vector<double> psi, dpsi_db, tau, z;
  };

  WavenetPidParams params_;
  MotherWavelet mother_ = MotherWavelet::kMorlet;
  bool gain_from_tracking_ = true;
  bool feedback_measured_ = false;
  double period_ = 0;
  int delay_ = 0, bands_ = 0;
  int64_t k_ = 0;  ///< Samples since Reset: t_k = k T.
  std::vector<Loop> loops_;
  SignalLayout internals_;
};

}  // namespace lb
