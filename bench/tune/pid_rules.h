#pragma once
/// The tuning rules of `loopbench tune pid --rule`: PID settings from the ultimate gain K_u and
/// period T_u (Ziegler–Nichols, Tyreus–Luyben) or from a first-order-plus-dead-time model
/// k e^{-Ls}/(Ts+1) (the classic rules compared by Li et al. 2012, ch. 9 Table 1: zn_step, chr,
/// cohen_coon, imc, ist2e, gpm). Forms and sources: bench/tune/README.md ("Rules",
/// "FOPTD rules").

#include <string>
#include <vector>

#include "bench/tune/foptd.h"

namespace lb {

/// Settings of the `pid` controller.
struct PidGains {
  double k = 0;   ///< K
  double ti = 0;  ///< T_i (s); 0 = no integral action.
  double td = 0;  ///< T_d (s).
  double b = 1;   ///< Set-point weight of the proportional term.
  double c = 0;   ///< Set-point weight of the derivative term (derivative on y only).
  double n = 10;  ///< Derivative filter T_d/N; inf = no filter.
};

/// What a rule is computed from.
enum class PidRuleKind {
  kUltimateGain,  ///< K_u, T_u of the closed-loop experiment: factors.
  kFoptd,         ///< A FOPTD model k, T, L: a formula (a function).
};

/// A FOPTD rule's formula: the settings for the model (k, T > 0, L > 0: CheckFoptdModel; or an
/// integrating model: the rule's limit T -> inf, ConfigError where it has none); sets
/// `*warning` when the model is outside the range the rule was derived for ("" = none).
using FoptdRuleFunction = PidGains (*)(const FoptdModel& model, std::string* warning);

/// A tuning rule. Ultimate gain: K = k_factor K_u, T_i = ti_factor T_u, T_d = td_factor T_u
/// (standard/ISA form, as `pid` implements it); ti_factor = 0 means no integral action.
/// FOPTD: `foptd` computes the settings (standard form) from the model.
struct PidRule {
  std::string name;       ///< e.g. "zn", "zn_pi", "tl_classic", "imc".
  std::string structure;  ///< "PID" | "PI" | "P".
  std::string formula;    ///< As published, e.g. "K = K_u/1.7, T_i = T_u/2, T_d = T_u/8".
  double k_factor = 0, ti_factor = 0, td_factor = 0;  ///< Ultimate-gain rules only.
  std::string source;                                 ///< Where the numbers are published.
  PidRuleKind kind = PidRuleKind::kUltimateGain;
  FoptdRuleFunction foptd = nullptr;  ///< FOPTD rules only.
  /// FOPTD rules: the structure and formula of the limit T -> inf (k/T fixed) the rule takes on
  /// an integrating model k e^{-Ls}/s; "" = the rule has none (refused).
  std::string integrating_structure{}, integrating_formula{};
};

/// The ultimate-gain rules: zn, zn_pi, zn_p (Yakub et al. 2012 Table 2 form, Luyben's ZN
/// table), tl, tl_pi (ch. 8 Table 2 form), zn_classic, zn_classic_pi, zn_classic_p (Ziegler &
/// Nichols 1942), tl_classic, tl_classic_pi (Tyreus & Luyben 1992).
const std::vector<PidRule>& PidRules();
/// The FOPTD rules of Li et al. (2012) Table 1: zn_step, chr, cohen_coon, imc, ist2e, gpm.
const std::vector<PidRule>& FoptdPidRules();
/// Every rule `tune pid --rule` takes: PidRules() then FoptdPidRules().
std::vector<PidRule> AllPidRules();
/// The names of AllPidRules(), in table order.
std::vector<std::string> PidRuleNames();
/// The rule called `name` (either kind); throws ConfigError listing every rule name.
const PidRule& FindPidRule(const std::string& name);

/// An ultimate-gain rule's settings for K_u > 0, T_u > 0 (ConfigError otherwise, and for a
/// FOPTD rule, naming the ultimate-gain rules).
PidGains PidGainsFromRule(const PidRule& rule, double ku, double tu);
PidGains PidGainsFromRule(const std::string& rule, double ku, double tu);

/// A FOPTD rule's settings for `model` (CheckFoptdModel first); `*warning` (may be null) gets
/// the rule's warning or "". ConfigError for an ultimate-gain rule, naming the FOPTD rules.
PidGains PidGainsFromFoptd(const PidRule& rule, const FoptdModel& model,
                           std::string* warning = nullptr);
PidGains PidGainsFromFoptd(const std::string& rule, const FoptdModel& model,
                           std::string* warning = nullptr);

/// `g` with the inner rate loop u -= D dy/dt of a damped step experiment folded in: T_d + D/K
/// (with c = 0 the PID's derivative acts on the measurement, so the law is the same). `rule`
/// names it in the ConfigError for K <= 0.
PidGains WithInnerDamping(PidGains g, double damping, const std::string& rule);

/// The structure and formula of `rule` as it applies to `model` with the inner damping
/// `damping` (tune.foptd_damping; 0 = none): on an integrating model a FOPTD rule's limit; with
/// damping the derivative D/K added (P -> PD, PI -> PID).
struct RuleForm {
  std::string structure, formula;
  bool limit = false;  ///< The rule's limit T -> inf on an integrating model.
};
RuleForm RuleFormFor(const PidRule& rule, const FoptdModel& model, double damping);
/// "rule NAME (STRUCTURE[, its limit T -> inf on the integrating model]): FORMULA" of RuleFormFor.
std::string DescribeRule(const PidRule& rule, const FoptdModel& model, double damping = 0);

/// The IMC filter time T_f of Li et al. (2012) eq. (8), fitted for zero overshoot:
/// p1 L^3 + p2 L^2 + p3 L + p4 for L <= 100 s, L/2 above (p1 = -1.7385e-5, p2 = 3.0807e-3,
/// p3 = 0.3376, p4 = 5.6400; L and T_f in s, the fit's units).
double ImcFilterTime(double l);

/// The gain- and phase-margin PI of Ho, Hang & Cao (1995) for the margins `am` (-) and
/// `phim` (rad): w_p = (A_m Phi_m + pi A_m (A_m - 1)/2) / ((A_m^2 - 1) L),
/// K = w_p T/(A_m k), T_i = 1/(2 w_p - 4 w_p^2 L/pi + 1/T). The `gpm` rule is am = 3,
/// phim = pi/3. ConfigError for am <= 1 or a T_i that is not positive.
PidGains GpmPi(const FoptdModel& model, double am, double phim);

}  // namespace lb
