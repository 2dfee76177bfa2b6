#pragma once
/// The NCTF design procedure of Yakub et al. (2012), Sec. 3, as functions on recorded samples of
/// open-loop stepwise-input experiment (t, θ_l, θ̇_l): moving average (eqs. 1–2), resonance
/// identification, NCT construction (h, m; eqs. 4–9), PI gains from the practical stability
/// limit (eqs. 20–21), notch filter with the eq. (26) check. Pure signal processing: no model,
/// no engine; for `loopbench tune nctf`. Procedure, choices and sources:
/// controllers/nctf/README.md ("Design procedure").

#include <functional>
#include <string>
#include <vector>

#include "controllers/nctf/nctf_filters.h"

namespace lb {

/// Eqs. (1)–(2): the centred moving average of M points (M odd, >= 1),
///   x_av(i) = (1/M) Σ_{j=−(M−1)/2}^{(M−1)/2} x(i + j).
/// Ends: within (M−1)/2 samples of either end the window keeps its M points and is shifted
/// inward (the first outputs are the mean of x[0..M−1], the last of x[n−M..n−1]), so a
/// vibration is still averaged over a whole period there (the experiment's record ends where
/// the NCT ends, at rest: a shrinking window would hand the raw, vibrating samples to the NCT);
/// the average is not centred there. A record shorter than M is averaged over all its
/// samples. Throws ConfigError naming M if M is even or < 1.
std::vector<double> CenteredMovingAverage(const std::vector<double>& x, int M);

/// Options of IdentifyResonance.
struct ResonanceOptions {
  double min_hz = 0;  ///< Lowest frequency searched (Hz); 0 = 2/(record length), above the DC lobe.
  double max_hz = 0;  ///< Highest frequency searched (Hz); 0 = the Nyquist frequency.
  int zero_pad = 8;   ///< FFT length >= zero_pad × samples (power of two).
};

/// Frequency (Hz) of the dominant vibration in x(t): the linear trend removed, a Hann window,
/// a zero-padded FFT (Eigen's kissfft), the largest magnitude in [min_hz, max_hz], refined by a
/// parabola through the log-magnitudes of the three bins around it. Pass the residual vibration
/// (x minus its moving average) or a signal the vibration dominates. t must be uniformly
/// sampled (0.1 % tolerance). Throws ConfigError for fewer than 16 samples, non-uniform or
/// non-increasing t, an empty search band or a signal without a peak (constant).
double IdentifyResonance(const std::vector<double>& t, const std::vector<double>& x,
                         const ResonanceOptions& options = {});

/// The moving-average length M covering one vibration period: the odd integer closest to
/// 1/(resonance_hz · dt). Throws ConfigError if the period is shorter than 3 samples or an
/// argument is not positive.
int ChooseAverageWindow(double resonance_hz, double dt);

/// Options of BuildNct.
struct NctOptions {
  /// m is fitted (least squares through the origin, ė = m e) over the deceleration points near
  /// the origin, |ė| <= slope_fraction·h: the last 20 % of the rate range (for the linear NCT
  /// the last 20 % of its linear error range h/α₂; unlike a fraction of e_max it does not
  /// depend on how much constant-speed travel the record has before the deceleration).
  double slope_fraction = 0.2;
  /// At rest: |θ̇| <= rest_tolerance · h. The record must end at rest.
  double rest_tolerance = 0.01;
  int points = 51;  ///< Table points, uniformly spaced in e over [0, e_max] (>= 2).
};

/// The nominal characteristic trajectory of one experiment, in the controller's convention.
struct Nct {
  std::vector<double> error;  ///< e (rad), 0 … e_max, strictly ascending (for `nct_error`).
  std::vector<double> rate;   ///< ė (rad/s), 0 … ≈ −h, non-increasing (for `nct_rate`).
  double h = 0;               ///< Maximum error rate (rad/s): the peak |θ̇| of the averaged rate.
  double m = 0;               ///< Inclination near the origin dė/de (1/s), < 0 (eq. 4).
  double alpha2 = 0;          ///< α₂ = −m (1/s), eq. (7).
  double e_max = 0;           ///< Error at the peak velocity (rad), the NCT's extent.
  double final_angle = 0;     ///< θ_final (rad): the angle at the end of the record (at rest).
  double t_peak = 0;          ///< Time of the maximum velocity (s): start of the deceleration part.
  double t_rest = 0;          ///< First time after t_peak with |θ̇| <= rest_tolerance·h (s).
  int direction = 1;  ///< +1 if the experiment moved in +θ, −1 (then mirrored) otherwise.
};

/// Steps (ii)–(iii) of Sec. 3.1: the NCT from the deceleration part of the averaged response,
/// from the time of maximum |velocity| to the end of the record (at rest), with
/// e = s(θ_final − θ), ė = −s θ̇ (s = direction), sorted by e, made monotone (ė non-increasing
/// in e, pool-adjacent-violators), resampled at `points` errors, pinned to (0, 0); h = max |θ̇|;
/// m from the points with |ė| <= slope_fraction·h. Throws ConfigError naming the quantity and
/// its value: sizes differ or fewer than 5 samples, the object never moves (h = 0), never
/// decelerates (maximum at the last sample), does not end at rest, too few deceleration or
/// near-origin samples, or m >= 0.
Nct BuildNct(const std::vector<double>& t, const std::vector<double>& angle_avg,
             const std::vector<double>& rate_avg, const NctOptions& options = {});

/// PI gains of eqs. (20)–(21): K_p = 2ζω_n/(α₂K), K_i = ω_n²/(α₂K).
struct PiGains {
  double kp = 0;  ///< Proportional gain (command unit per rad/s).
  double ki = 0;  ///< Integral gain (command unit per rad).
};
/// Eqs. (20)–(21) for α₂ (1/s), K (rad/s per command unit), ζ (-) and ω_n (rad/s). Throws
/// ConfigError unless α₂ > 0 and K > 0.
PiGains PiFromDesign(double alpha2, double k, double zeta, double wn);

/// True if the closed loop with design parameters (ζ, ω_n) is stable. The tune command passes
/// a closed-loop run of the actual mechanism (the practical limit); LinearStabilityProbe is the
/// linear, conservative one.
using StabilityProbe = std::function<bool(double zeta, double wn)>;

/// Options of the ζ search of PracticalStabilityLimit.
struct PracticalStabilityOptions {
  double zeta_start = 0.01;  ///< First ζ tried.
  double zeta_max = 1e4;     ///< No instability up to here: ConfigError naming zeta_max.
  double factor = 2;         ///< Geometric expansion until the first unstable ζ.
  double rel_tol = 1e-3;     ///< Bisection stops at (ζ_hi − ζ_lo) <= rel_tol · ζ_lo.
  int max_probes = 200;      ///< Limit on probe calls.
};

/// The stable range of ζ at one ω_n.
struct StabilityRange {
  /// Smallest stable ζ found (bisected when zeta_start is unstable, else zeta_start): below it
  /// the PI is integral-dominated ("excessively large values of ω_n will cause the controller to
  /// behave as a pure integral controller", Sec. 3.3).
  double zeta_min = 0;
  double zeta_prac = 0;  ///< Largest stable ζ: the practical stability limit ζ_prac(ω_n).
};

/// The practical stability limit at ω_n (Fig. 7): a geometric scan from zeta_start to the first
/// stable ζ, expansion to the first unstable one, bisection of both boundaries; assumes one
/// stable interval. Throws ConfigError if no ζ in [zeta_start, zeta_max] is stable (ω_n too
/// large) or nothing up to zeta_max is unstable.
StabilityRange PracticalStabilityRange(double wn, const StabilityProbe& stable,
                                       const PracticalStabilityOptions& options = {});
/// PracticalStabilityRange(...).zeta_prac.
double PracticalStabilityLimit(double wn, const StabilityProbe& stable,
                               const PracticalStabilityOptions& options = {});

/// The PI design of Sec. 3.3.
struct PiDesign {
  double wn = 0;         ///< ω_n (rad/s), the designer's choice.
  double zeta_prac = 0;  ///< Practical stability limit ζ_prac(ω_n).
  double zeta_min = 0;   ///< Lower end of the stable range at ω_n.
  double margin = 0;     ///< Fraction of ζ_prac used (0.4 = 60 % safety margin).
  double zeta = 0;       ///< ζ = margin · ζ_prac.
  PiGains gains;         ///< Eqs. (20)–(21) at (ζ, ω_n).
};

/// "The selection of ω_n and ζ are chosen to have 40 % of the values of ζ_prac, so that the
/// margin safety of design is 60 %" (Sec. 3.3): at the designer's ω_n, ζ = margin ·
/// ζ_prac(ω_n), then eqs. (20)–(21). Throws ConfigError unless 0 < margin <= 1, if that ζ is not
/// stable (below zeta_min), and as PracticalStabilityRange and PiFromDesign.
PiDesign PiFromPracticalStability(double alpha2, double k, double wn, const StabilityProbe& stable,
                                  double margin = 0.4,
                                  const PracticalStabilityOptions& options = {});

/// PiFromPracticalStability without the throw for a margin ζ that is not stable: then
/// `*failure` says why and the result has wn, zeta_prac, zeta_min, margin and zeta but no gains
/// (for a search over ω_n that reports every ζ_prac); else `*failure` is cleared. Still throws
/// as PracticalStabilityRange (no stable ζ at all) and for a bad margin.
PiDesign PracticalPiDesign(double alpha2, double k, double wn, const StabilityProbe& stable,
                           double margin, const PracticalStabilityOptions& options,
                           std::string* failure);

/// The linear sampled loop that LinearStabilityProbe checks: the simplified object
/// Kα₂/(s(s+α₂)) (eq. 2), optionally times the resonance ω_r²/(s² + 2ζ_r ω_r s + ω_r²) of the
/// fourth-order object (Sec. 3.2, eq. 1), zero-order held at the controller period, and the
/// nctf controller near the origin (u_p = ė + α₂e, notch, Tustin PI, no saturation).
struct LinearLoop {
  double alpha2 = 0;                 ///< α₂ (1/s).
  double k = 0;                      ///< K (rad/s per command unit).
  double period = 1e-3;              ///< Controller period T (s).
  double resonance_hz = 0;           ///< ω_r/2π (Hz); 0 = the second-order object only.
  double resonance_zeta = 0.02;      ///< ζ_r (-).
  bool rate_from_difference = true;  ///< ė from the backward difference (false: exact rate).
  int delay_steps = 0;               ///< Command latency in controller periods.
  NctfNotch notch;                   ///< wf = 0: no notch.
};

/// Spectral radius of the closed-loop transition matrix of `loop` with gains K_p, K_i.
double LinearLoopSpectralRadius(const LinearLoop& loop, double kp, double ki);

/// A probe that is true where LinearLoopSpectralRadius < 1, gains from eqs. (20)–(21). The
/// chapter calls this linear limit "too limited" (friction allows more); it is the
/// conservative default when no closed-loop experiment is available.
StabilityProbe LinearStabilityProbe(const LinearLoop& loop);

/// Step (6): the notch of eq. (10) with zeros at the resonance and the eq. (26) check.
/// Frequencies in Hz, α₂ in 1/s. Throws ConfigError naming the argument if a frequency or
/// damping is not positive, or naming notch_pole_zeta/notch_pole_frequency if eq. (26) fails.
NctfNotch NotchDesign(double resonance_hz, double zeta_f, double pole_hz, double zeta_o,
                      double alpha2);

/// The recorded open-loop stepwise-input experiment (step i).
struct NctfExperiment {
  std::vector<double> t;      ///< Sample times (s), uniform.
  std::vector<double> angle;  ///< Load angle θ_l (rad).
  std::vector<double> rate;   ///< Load rate θ̇_l (rad/s); empty = backward difference of angle.
  double u_r = 0;             ///< Height of the stepwise input (command unit), eq. (9).
};

/// Options of DesignNctf.
struct NctfDesignOptions {
  /// Known resonance (Hz); 0 = identify it from the rate; < 0 = none (a rigid object: no
  /// averaging, M = 1, no notch).
  double resonance_hz = 0;
  double resonance_zeta = 0.02;  ///< ζ_r of the resonance in the linear probe (-).
  double trend_window = 0.1;     ///< s: the rate minus its moving average over this window is the
                                 ///< vibration searched (resonances above ~1/trend_window pass).
  ResonanceOptions resonance;
  int average_window = 0;  ///< M; 0 = ChooseAverageWindow(resonance).
  NctOptions nct;
  double wn = 10.5;     ///< ω_n (rad/s), the chapter's Sec. 5 choice.
  double margin = 0.4;  ///< ζ = margin · ζ_prac.
  PracticalStabilityOptions stability;
  bool notch = true;                 ///< Design the notch (needs a resonance).
  double notch_zeta = 0.7;           ///< ζ_f.
  double notch_pole_hz = 100;        ///< ω_o/2π (Hz).
  double notch_pole_zeta = 0.9;      ///< ζ_o.
  double period = 1e-3;              ///< Controller period of the linear probe (s).
  bool rate_from_difference = true;  ///< Linear probe: ė by backward difference.
  int delay_steps = 0;               ///< Linear probe: command latency.
};

/// Everything DesignNctf found, ready for an `nctf` [controller.params] block.
struct NctfDesign {
  double resonance_hz = 0;  ///< Identified (or given) resonance (Hz); 0 = none found/used.
  int average_window = 1;   ///< M used for eqs. (1)–(2).
  std::vector<double> angle_avg, rate_avg;  ///< The averaged responses.
  Nct nct;
  double alpha2 = 0;  ///< α₂ = −m (1/s).
  double k = 0;       ///< K = h/u_r (rad/s per command unit), eq. (9).
  bool has_notch = false;
  NctfNotch notch;  ///< Valid if has_notch.
  PiDesign pi;
};

/// Steps (i)–(6) on one experiment: rate (given or backward difference), resonance (given or
/// identified from the rate minus its `trend_window` moving average, over the driven part of the
/// record: up to the last sample at >= 95 % of the maximum trend speed), M, averaged responses,
/// NCT, α₂ and K, notch, and the PI from `probe` (empty = LinearStabilityProbe of the loop with
/// the identified resonance, `resonance_zeta`, the designed notch and `period`). Throws ConfigError
/// naming the quantity (u_r, sizes, and the errors of the steps).
NctfDesign DesignNctf(const NctfExperiment& experiment, const NctfDesignOptions& options = {},
                      const StabilityProbe& probe = {});

/// Steps (i)–(iii) and (6) of DesignNctf — everything but the PI (`pi` left empty): for a caller
/// whose stability probe needs the NCT and notch (a closed-loop run of the designed controller)
/// and which then calls PiFromPracticalStability itself. Throws as DesignNctf.
NctfDesign DesignNctfObject(const NctfExperiment& experiment, const NctfDesignOptions& options = {});

/// The linear probe DesignNctf uses when none is given: LinearStabilityProbe of the loop with
/// the design's α₂, K, resonance (`options.resonance_zeta`) and notch, `options.period`,
/// `rate_from_difference` and `delay_steps`.
StabilityProbe DefaultLinearProbe(const NctfDesign& design, const NctfDesignOptions& options);

}  // namespace lb
