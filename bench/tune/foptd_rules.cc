// The FOPTD rules of `loopbench tune pid` (bench/tune/pid_rules.h): the classic PID settings
// for G(s) = k e^{-Ls}/(Ts + 1) that Li et al. (2012), ch. 9 Table 1, compare, each as its
// formula. Conventions (1-DOF, derivative on the measurement, no derivative filter) and
// sources: bench/tune/README.md ("FOPTD rules").

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "bench/core/error.h"
#include "bench/tune/pid_rules.h"

namespace lb {
namespace {

constexpr double kPi = std::numbers::pi;
/// The smallest dead time of Li et al. (2012) Table 2's boxes (s), where the T_f fit of eq. (8)
/// was made.
constexpr double kImcFitLow = 18;

/// The chapter's controller: 1-DOF PID, u = K[(r - y) + (1/T_i)∫e dt - T_d dy/dt]: b = 1,
/// c = 0 (derivative on the measurement), no derivative filter (n = inf).
PidGains Gains(double k, double ti, double td) {
  PidGains g;
  g.k = k;
  g.ti = ti;
  g.td = td;
  g.b = 1;
  g.c = 0;
  g.n = std::numeric_limits<double>::infinity();
  return g;
}

// Each rule for an integrating model k e^{-Ls}/s is its limit T -> inf at k/T fixed (the
// FOPTD model's k/T is the integrating model's k): finite where the limit exists.

PidGains ZieglerNicholsStep(const FoptdModel& m, std::string*) {
  if (m.integrating) return Gains(1.2 / (m.k * m.l), 2 * m.l, 0.5 * m.l);
  return Gains(1.2 * m.t / (m.k * m.l), 2 * m.l, 0.5 * m.l);
}

PidGains ChienHronesReswick(const FoptdModel& m, std::string*) {
  // T_i = T -> inf: no integral action (PD).
  if (m.integrating) return Gains(0.6 / (m.k * m.l), 0, 0.5 * m.l);
  return Gains(0.6 * m.t / (m.k * m.l), m.t, 0.5 * m.l);
}

PidGains CohenCoon(const FoptdModel& m, std::string*) {
  if (m.integrating) return Gains(1.35 / (m.k * m.l), 2.5 * m.l, 0.37 * m.l);
  const double l = m.l, t = m.t;
  return Gains(1.35 * t / (m.k * l) * (1 + 0.18 * l / t), (0.5 * l + 2.5 * t) / (0.61 * l + t) * l,
               0.37 * t / (0.19 * l + t) * l);
}

PidGains Imc(const FoptdModel& m, std::string* warning) {
  const double l = m.l, t = m.t;
  if (l < kImcFitLow) {
    *warning = fmt::format(
        "imc: L = {:.4g} s is below the dead times (18 s to 220 s) the T_f fit of eq. (8) was made "
        "for: its constant p4 = 5.64 s gives T_f = {:.4g} s, {:.3g} times L, and a sluggish loop "
        "(K {:.3g} times the T_f = 0 value); the fit is in seconds of the chapter's slow plants",
        l, ImcFilterTime(l), ImcFilterTime(l) / l, l / (l + ImcFilterTime(l)));
  }
  // T_i = T + L/2 -> inf: no integral action (PD).
  if (m.integrating) return Gains(1 / (m.k * (l + ImcFilterTime(l))), 0, 0.5 * l);
  return Gains((0.5 * l + t) / (m.k * (l + ImcFilterTime(l))), t + 0.5 * l, l * t / (l + 2 * t));
}

PidGains ZhuangAthertonIst2e(const FoptdModel& m, std::string* warning) {
  if (m.integrating) {
    throw ConfigError(
        "ist2e: the rule has no integrating form: as T -> inf (L/T -> 0, far outside the "
        "0.1 <= L/T <= 1 Zhuang & Atherton fitted it on) its gain K = 0.968/k (L/T)^-0.904 "
        "vanishes; for an integrating plant use zn_step, chr, cohen_coon, imc or gpm");
  }
  const double r = m.l / m.t;
  PidGains g = Gains(0.968 / m.k * std::pow(r, -0.904), m.t / (0.977 - 0.253 * r),
                     0.316 * m.t * std::pow(r, 0.892));
  if (r < 0.1 || r > 1) {
    *warning = fmt::format(
        "ist2e: L/T = {:.4g} is outside 0.1 <= L/T <= 1, the range Zhuang & Atherton (1993) "
        "fitted the rule on; the settings are extrapolated{}",
        r,
        g.ti < 0 ? fmt::format(" and T_i = T/(0.977 - 0.253 L/T) = {:.4g} s < 0 (L/T > 3.86): "
                               "the integral acts with the wrong sign",
                               g.ti)
                 : std::string());
  }
  return g;
}

PidGains GainPhaseMargin(const FoptdModel& m, std::string*) { return GpmPi(m, 3, kPi / 3); }

}  // namespace

double ImcFilterTime(double l) {
  if (l > 100) return l / 2;
  constexpr double p1 = -1.7385e-5, p2 = 3.0807e-3, p3 = 0.3376, p4 = 5.6400;
  return ((p1 * l + p2) * l + p3) * l + p4;
}

PidGains GpmPi(const FoptdModel& m, double am, double phim) {
  if (!(am > 1) || !std::isfinite(am)) {
    throw ConfigError(fmt::format("gpm: gain margin A_m = {:g} must be > 1", am));
  }
  const double wp = (am * phim + 0.5 * kPi * am * (am - 1)) / ((am * am - 1) * m.l);
  if (m.integrating) {
    // T -> inf: K = w_p/(A_m k), 1/T_i = 2 w_p - 4 w_p^2 L/pi. At A_m = 3, Phi_m = 60 deg,
    // w_p = pi/(2L) and 1/T_i = 0 exactly: the P controller that has both margins on
    // k e^{-Ls}/s. Below a rounding error of 2 w_p, 1/T_i is that 0.
    double inv = 2 * wp - 4 * wp * wp * m.l / kPi;
    if (std::abs(inv) <= 1e-12 * 2 * wp) inv = 0;
    if (inv < 0) {
      throw ConfigError(fmt::format(
          "gpm: A_m = {:g}, Phi_m = {:g} rad on the integrating k e^(-Ls)/s, L = {:g} s give "
          "1/T_i = {:g} < 0: no PI of the Ho-Hang-Cao form",
          am, phim, m.l, inv));
    }
    return Gains(wp / (am * m.k), inv > 0 ? 1 / inv : 0, 0);
  }
  const double inv_ti = 2 * wp - 4 * wp * wp * m.l / kPi + 1 / m.t;
  if (!(inv_ti > 0)) {
    throw ConfigError(fmt::format(
        "gpm: A_m = {:g}, Phi_m = {:g} rad on L = {:g} s, T = {:g} s give 1/T_i = {:g} <= 0: "
        "no PI of the Ho-Hang-Cao form",
        am, phim, m.l, m.t, inv_ti));
  }
  return Gains(wp * m.t / (am * m.k), 1 / inv_ti, 0);
}

const std::vector<PidRule>& FoptdPidRules() {
  static const std::vector<PidRule> rules = [] {
    std::vector<PidRule> r = {
        {"zn_step", "PID", "K = 1.2 T/(k L), T_i = 2 L, T_d = L/2", 0, 0, 0,
         "Ziegler & Nichols (1942), step-response (reaction curve) rule; Li et al. (2012) "
         "Table 1 (Z-N)"},
        {"chr", "PID", "K = 0.6 T/(k L), T_i = T, T_d = L/2", 0, 0, 0,
         "Chien, Hrones & Reswick (1952), set-point response with 0 % overshoot; Li et al. "
         "(2012) Table 1 (CHR)"},
        {"cohen_coon", "PID",
         "K = 1.35 T/(k L) (1 + 0.18 L/T), T_i = L (0.5 L + 2.5 T)/(0.61 L + T), "
         "T_d = 0.37 L T/(0.19 L + T)",
         0, 0, 0,
         "Cohen & Coon (1953) in the form of Astrom & Hagglund (1995); Li et al. (2012) Table 1 "
         "(Cohen-Coon)"},
        {"imc", "PID",
         "K = (0.5 L + T)/(k (L + T_f)), T_i = T + L/2, T_d = L T/(L + 2 T); T_f = p1 L^3 + "
         "p2 L^2 + p3 L + p4 (L <= 100), L/2 (L > 100)",
         0, 0, 0,
         "Rivera, Morari & Skogestad (1986) IMC-PID (first-order Pade of the dead time); "
         "Li et al. (2012) Table 1 (IMC) and eq. (8) for T_f"},
        {"ist2e", "PID",
         "K = 0.968/k (L/T)^-0.904, T_i = T/(0.977 - 0.253 L/T), T_d = 0.316 T (L/T)^0.892; "
         "for 0.1 <= L/T <= 1",
         0, 0, 0,
         "Zhuang & Atherton (1993), IEE Proc. D 140(3), set-point ISTSE (IST2E) rule; Li et al. "
         "(2012) Table 1 (IST2E)"},
        {"gpm", "PI",
         "K = w_p T/(A_m k), T_i = 1/(2 w_p - 4 w_p^2 L/pi + 1/T), w_p = (A_m Phi_m + "
         "pi A_m (A_m - 1)/2)/((A_m^2 - 1) L); A_m = 3, Phi_m = 60 deg",
         0, 0, 0,
         "Ho, Hang & Cao (1995), Automatica 31(3), gain and phase margin PI; Li et al. (2012) "
         "Table 1 (GPM)"},
    };
    const FoptdRuleFunction functions[] = {ZieglerNicholsStep,  ChienHronesReswick, CohenCoon, Imc,
                                           ZhuangAthertonIst2e, GainPhaseMargin};
    const char* integrating[][2] = {
        {"PID", "K = 1.2/(k L), T_i = 2 L, T_d = L/2"},
        {"PD", "K = 0.6/(k L), T_d = L/2 (T_i = T -> inf)"},
        {"PID", "K = 1.35/(k L), T_i = 2.5 L, T_d = 0.37 L"},
        {"PD", "K = 1/(k (L + T_f)), T_d = L/2 (T_i = T + L/2 -> inf)"},
        {"", ""},
        {"P",
         "K = w_p/(A_m k) = pi/(6 k L) (1/T_i = 2 w_p - 4 w_p^2 L/pi = 0 at A_m = 3, "
         "Phi_m = 60 deg)"},
    };
    for (size_t i = 0; i < r.size(); ++i) {
      r[i].kind = PidRuleKind::kFoptd;
      r[i].foptd = functions[i];
      r[i].integrating_structure = integrating[i][0];
      r[i].integrating_formula = integrating[i][1];
    }
    return r;
  }();
  return rules;
}

}  // namespace lb
