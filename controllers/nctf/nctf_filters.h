#pragma once
/// The linear filter of the NCTF compensator of Yakub et al. (2012), eq. (10), header-only so that
/// the controller (controllers/nctf) and the design functions (bench/tune/nctf_design) use one
/// implementation:
///
///   G_NF(s) = K_dc (s² + 2ζ_f ω_f s + ω_f²) / (s² + 2ζ_o ω_o s + ω_o²),  K_dc = ω_o²/ω_f²,
///
/// discretised by Tustin with pre-warping at ω_f, and the stability condition eq. (26),
/// 2ζ_o ω_o ≥ α₂ (printed "≥ −α₂"; with α₂ > 0 as a magnitude the condition is ≥ α₂). Law and
/// sources:
/// controllers/nctf/README.md.

#include <fmt/format.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "bench/core/error.h"

namespace lb {

/// Continuous notch (pole–zero replacement) filter of eq. (10). Frequencies in rad/s.
struct NctfNotch {
  double wf = 0;      ///< Zero frequency ω_f (rad/s): the resonance to cancel.
  double zeta_f = 0;  ///< Zero damping ζ_f (-).
  double wo = 0;      ///< Pole frequency ω_o (rad/s).
  double zeta_o = 0;  ///< Pole damping ζ_o (-).
  /// Filter gain K_dc = ω_o²/ω_f² (-): unity gain at DC ("the transfer function of the NF
  /// becomes one" in steady state, Sec. 3.3); also the gain at high frequency.
  double Kdc() const { return wo * wo / (wf * wf); }
  /// G_NF(jω) at ω (rad/s).
  std::complex<double> Response(double w) const {
    const std::complex<double> s(0, w);
    return Kdc() * (s * s + 2 * zeta_f * wf * s + wf * wf) /
           (s * s + 2 * zeta_o * wo * s + wo * wo);
  }
  /// |G_NF(jω_f)| (-) = 2ζ_f ω_o² / sqrt((ω_o² − ω_f²)² + (2ζ_o ω_o ω_f)²); equals ζ_f/ζ_o when
  /// ω_o = ω_f (a classic notch) and exceeds 1 for the chapter's ζ_f = 0.7, ω_o > ω_f.
  double GainAtZero() const {
    const double d = wo * wo - wf * wf, q = 2 * zeta_o * wo * wf;
    return 2 * zeta_f * wo * wo / std::sqrt(d * d + q * q);
  }
};

/// A discrete second-order section, y = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²) x,
/// run in transposed direct form II (states s1, s2).
struct NctfBiquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  /// H(e^{jωT}) at ω (rad/s) for sample period T (s).
  std::complex<double> Response(double w, double period) const {
    const std::complex<double> zi = std::exp(std::complex<double>(0, -w * period));
    return (b0 + b1 * zi + b2 * zi * zi) / (1.0 + a1 * zi + a2 * zi * zi);
  }
  /// One sample; s1, s2 are the section's states.
  double Step(double x, double* s1, double* s2) const {
    const double y = b0 * x + *s1;
    *s1 = b1 * x - a1 * y + *s2;
    *s2 = b2 * x - a2 * y;
    return y;
  }
};

/// Tustin discretisation of `f` with pre-warping at ω_f: s = c (z − 1)/(z + 1),
/// c = ω_f / tan(ω_f T/2), so the discrete response at ω_f equals the continuous one exactly and
/// the DC gain stays 1. Needs 0 < ω_f < π/T (below the Nyquist frequency); the caller checks.
inline NctfBiquad TustinPrewarped(const NctfNotch& f, double period) {
  const double c = f.wf / std::tan(f.wf * period / 2);
  const double k = f.Kdc();
  // Numerator and denominator of s² + 2ζω s + ω² with s = c(z−1)/(z+1), times (z+1)²:
  // z²(c² + 2ζωc + ω²) + z(2ω² − 2c²) + (c² − 2ζωc + ω²).
  const double n2 = c * c + 2 * f.zeta_f * f.wf * c + f.wf * f.wf;
  const double n1 = 2 * f.wf * f.wf - 2 * c * c;
  const double n0 = c * c - 2 * f.zeta_f * f.wf * c + f.wf * f.wf;
  const double d2 = c * c + 2 * f.zeta_o * f.wo * c + f.wo * f.wo;
  const double d1 = 2 * f.wo * f.wo - 2 * c * c;
  const double d0 = c * c - 2 * f.zeta_o * f.wo * c + f.wo * f.wo;
  NctfBiquad b;
  b.b0 = k * n2 / d2;
  b.b1 = k * n1 / d2;
  b.b2 = k * n0 / d2;
  b.a1 = d1 / d2;
  b.a2 = d0 / d2;
  return b;
}

/// Eq. (26): throws ConfigError unless 2ζ_o ω_o ≥ α₂ (α₂ = −m > 0, 1/s). `where` prefixes the
/// message (e.g. "controller.params" or "loop 0"); the message names notch_pole_zeta and
/// notch_pole_frequency, the value of 2ζ_oω_o and α₂.
inline void CheckNotchStability(double zeta_o, double wo, double alpha2, const std::string& where) {
  const double two_zw = 2 * zeta_o * wo;
  if (two_zw >= alpha2) return;
  throw ConfigError(fmt::format(
      "{}notch_pole_zeta/notch_pole_frequency: 2 zeta_o omega_o = 2 * {:g} * {:g} rad/s = {:g} "
      "rad/s < alpha2 = {:g} 1/s; eq. (26) of Yakub et al. (2012) needs 2 zeta_o omega_o >= "
      "alpha2 for a stable loop: raise notch_pole_zeta or notch_pole_frequency (>= {:g} Hz at "
      "this zeta_o)",
      where, zeta_o, wo, two_zw, alpha2, alpha2 / (2 * zeta_o) / (2 * std::numbers::pi)));
}

}  // namespace lb
