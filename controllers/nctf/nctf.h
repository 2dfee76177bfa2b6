#pragma once
/// `nctf`: decentralized nominal characteristic trajectory following (NCTF) controller of Yakub
/// et al. (2012) (two-mass rotary point-to-point positioning; README, References): per loop, the
/// error rate is compared with the nominal characteristic trajectory (NCT) at the current error,
/// and a PI compensator in series with a notch filter drives the difference u_p to zero.
/// Law, discretisation, parameters and sources: controllers/nctf/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"
#include "controllers/loops.h"
#include "controllers/nctf/nctf_filters.h"

namespace lb {

/// Throws ConfigError (naming `error_key`/`rate_key`) unless (`error`, `rate`) is a valid NCT
/// table: the same length >= 2, finite, errors strictly ascending and containing 0 with rate 0
/// there, rates non-increasing (ė ≤ 0 for e > 0, ė ≥ 0 for e < 0), and a non-zero inclination
/// next to the origin. Empty and empty is valid (no table).
void ValidateNctTable(const std::vector<double>& error, const std::vector<double>& rate,
                      const std::string& error_key, const std::string& rate_key);

/// α₂ (1/s) of a valid NCT table: minus the slope dė/de of the segment next to e = 0 (the larger
/// of the two sides when the table has both), the inclination −m of eq. (7).
double NctTableAlpha2(const std::vector<double>& error, const std::vector<double>& rate);

/// One loop of `nctf`: the channels of LoopChannels plus an optional rate measurement and an
/// optional NCT table of this loop only.
struct NctfLoopChannels {
  std::string measurement;  ///< Load angle θ_l, e.g. "y/load/angle" (rad).
  std::string reference;    ///< Constant target θ_r, e.g. "r/load/angle" (rad).
  std::string command;      ///< Actuator input u, e.g. "u/motor/voltage".
  std::string rate;         ///< Rate θ̇_l, e.g. "y/load/rate" (rad/s); empty = see rate_source.
  std::vector<double> nct_error;  ///< This loop's NCT errors (rad); empty = the controller's.
  std::vector<double> nct_rate;   ///< This loop's NCT error rates (rad/s).

  template <class A>
  void Serialize(A* a) {
    a->Visit("measurement", &measurement, "-", "measured load angle channel y (rad)");
    a->Visit("reference", &reference, "-", "reference angle channel r (rad)");
    a->Visit("command", &command, "-", "command channel u");
    a->Visit("rate", &rate, "-",
             "measured rate channel of the same load (rad/s); empty = y/<element>/rate if it "
             "exists (rate_source = auto), else the backward difference of the angle");
    a->Visit("nct_error", &nct_error, "rad",
             "NCT table of this loop only: errors e, ascending, containing 0; empty = the "
             "controller's NCT");
    a->Visit("nct_rate", &nct_rate, "rad/s", "NCT table of this loop only: error rates de/dt");
  }
  void Validate() const;
  /// The channel part, for ResolveLoops.
  LoopChannels Channels() const { return {measurement, reference, command}; }
};

/// Parameters of `nctf`. Every numeric key except the NCT table is one value for every loop or
/// an array with one value per loop. The NCT is either a table (nct_error, nct_rate) or the
/// linear-saturated NCT (h, alpha2); giving keys of both forms is an error. Defaults are the
/// chapter's Sec. 5 design: h = 61.6 rad/s, m = −81.169 1/s, and Table 3's K_p, K_i.
struct NctfParams {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  std::vector<double> nct_error;  ///< NCT errors e (rad), ascending, containing 0; empty = none.
  std::vector<double> nct_rate;   ///< NCT error rates ė (rad/s), one per nct_error.
  std::vector<double> h{61.6};    ///< Linear NCT: maximum error rate h (rad/s).
  std::vector<double> alpha2{81.169};  ///< Linear NCT: inclination α₂ = −m near e = 0 (1/s).
  std::vector<double> kp{0.479};       ///< PI proportional gain K_p (u per rad/s), eq. (20).
  std::vector<double> ki{0.265};       ///< PI integral gain K_i (u per rad), eq. (21).
  std::vector<double> notch_frequency{0.0};         ///< Notch zeros ω_f/2π (Hz); 0 = no notch.
  std::vector<double> notch_zeta{0.7};              ///< Notch zero damping ζ_f (-).
  std::vector<double> notch_pole_frequency{100.0};  ///< Notch poles ω_o/2π (Hz).
  std::vector<double> notch_pole_zeta{0.9};         ///< Notch pole damping ζ_o (-).
  std::vector<double> u_min{-kInf};                 ///< Lower output limit (command unit).
  std::vector<double> u_max{kInf};                  ///< Upper output limit (command unit).
  std::string rate_source = "auto";                 ///< auto | measurement | difference.
  std::vector<NctfLoopChannels> loops;  ///< Explicit loops; empty = auto-pairing (loops.h).

  /// True if the NCT is the table (nct_error, nct_rate) rather than (h, alpha2).
  bool Table() const { return !nct_error.empty() || !nct_rate.empty(); }

  template <class A>
  void Serialize(A* a) {
    constexpr bool kReading = std::is_same_v<A, TomlReader>;
    constexpr bool kWriting = std::is_same_v<A, TomlWriter>;
    if constexpr (kReading) CheckOneForm(*a);
    // The writer writes the NCT form in use only, so the effective table reads back as the
    // same form; reader and describer see both.
    const bool table = Table();
    if (!kWriting || table) {
      a->Visit("nct_error", &nct_error, "rad",
               "NCT table: errors e = r - y, strictly ascending, containing 0 (rate 0 there); a "
               "table with e >= 0 only is mirrored (e(-x) = -e(x)); beyond its ends the NCT "
               "holds the end rates (+-h); giving the table excludes h and alpha2");
      a->Visit("nct_rate", &nct_rate, "rad/s",
               "NCT table: error rates de/dt at nct_error, non-increasing (<= 0 for e > 0)");
    }
    if (!kWriting || !table) {
      a->Visit("h", &h, "rad/s",
               "linear-saturated NCT de/dt = -sign(e) min(alpha2 |e|, h): maximum error rate h",
               Positive());
      a->Visit("alpha2", &alpha2, "1/s",
               "linear-saturated NCT: inclination alpha2 = -m near the origin (eq. 7)", Positive());
    }
    a->Visit("kp", &kp, "u*s/rad",
             "PI proportional gain K_p = 2 zeta wn/(alpha2 K) (eq. 20), >= 0 for K > 0",
             NonNegative());
    a->Visit("ki", &ki, "u/rad", "PI integral gain K_i = wn^2/(alpha2 K) (eq. 21)", NonNegative());
    a->Visit("notch_frequency", &notch_frequency, "Hz",
             "notch zeros omega_f/2pi: the identified resonance; 0 = no notch filter",
             NonNegative());
    a->Visit("notch_zeta", &notch_zeta, "-", "notch zero damping zeta_f", Positive());
    a->Visit("notch_pole_frequency", &notch_pole_frequency, "Hz",
             "notch poles omega_o/2pi; eq. (26) needs 2 zeta_o omega_o >= alpha2", Positive());
    a->Visit("notch_pole_zeta", &notch_pole_zeta, "-", "notch pole damping zeta_o", Positive());
    a->Visit("u_min", &u_min, "u", "lower output limit (also the command channel's min)");
    a->Visit("u_max", &u_max, "u", "upper output limit (also the command channel's max)");
    a->VisitEnum("rate_source", &rate_source, {"auto", "measurement", "difference"},
                 "where de/dt = -dy/dt comes from: auto (the loop's rate channel, or "
                 "y/<element>/rate if it exists, else the backward difference of y), "
                 "measurement (a rate channel is required) or difference (always the backward "
                 "difference of y at the controller period)");
    a->Visit("loops", &loops, "-",
             "explicit loops {measurement, reference, command, rate, nct_error, nct_rate}; "
             "empty = one loop per command, paired by element");
  }
  void Validate() const;

 private:
  /// Throws ConfigError if keys of both NCT forms are given.
  static void CheckOneForm(const TomlReader& a);
};

/// Decentralized NCTF. For each loop, with e = r − y (load angle), ė = −θ̇_l (constant r),
///   u_p = ė − ė_NCT(e),   u = sat( (K_p + K_i/s) · G_NF(s) · u_p ),
/// G_NF the notch of eq. (10) (unity DC gain), discretised by Tustin at the controller period
/// (the notch pre-warped at ω_f), anti-windup by conditional integration.
class Nctf : public Controller {
 public:
  explicit Nctf(NctfParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

  /// ė_NCT(e) of loop `i` (rad/s) at error `e` (rad).
  double NctRate(int i, double e) const;
  /// u_p of loop `i` at the last sample (rad/s).
  double up(int i) const { return loops_[i].up; }
  /// Integrator state of loop `i` (command unit).
  double integral(int i) const { return loops_[i].integral; }
  /// True if loop `i` reads a rate channel (false: backward difference of the angle).
  bool rate_measured(int i) const { return loops_[i].rate >= 0; }
  /// α₂ of loop `i` (1/s): the parameter, or the table's inclination next to the origin.
  double alpha2(int i) const { return loops_[i].alpha2; }
  /// The discrete notch of loop `i` (identity when notch_frequency = 0).
  const NctfBiquad& notch(int i) const { return loops_[i].notch; }

 private:
  /// Coefficients (fixed at Configure) and state (cleared by Reset) of one loop.
  struct Loop {
    LoopIndex index;
    int rate = -1;                     ///< Index of the rate measurement, -1 = difference.
    std::vector<double> nct_e, nct_r;  ///< Two-sided NCT table; empty = linear (h, alpha2).
    double h = 0, alpha2 = 0;
    double kp = 0, ci = 0;  ///< ci = K_i T/2 (Tustin).
    bool has_notch = false;
    NctfBiquad notch;
    double lo = 0, hi = 0;
    double s1 = 0, s2 = 0, integral = 0, prev_y = 0, up = 0;
  };

  NctfParams params_;
  double period_ = 0;
  std::vector<Loop> loops_;
  bool first_ = true;
};

}  // namespace lb
