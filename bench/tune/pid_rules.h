#pragma once
/// Ziegler–Nichols and Tyreus–Luyben rules: PID settings from the ultimate gain K_u and period
/// T_u (`loopbench tune pid --rule`). Forms and sources: bench/tune/README.md ("Rules").

#include <string>
#include <vector>

namespace lb {

/// A tuning rule from (K_u, T_u): K = k_factor K_u, T_i = ti_factor T_u, T_d = td_factor T_u
/// (standard/ISA form, as `pid` implements it); ti_factor = 0 means no integral action.
struct PidRule {
  std::string name;       ///< e.g. "zn", "zn_pi", "tl_classic".
  std::string structure;  ///< "PID" | "PI" | "P".
  std::string formula;    ///< As published, e.g. "K = K_u/1.7, T_i = T_u/2, T_d = T_u/8".
  double k_factor = 0, ti_factor = 0, td_factor = 0;
  std::string source;  ///< Where the numbers are published.
};

/// The rule table: zn, zn_pi, zn_p (Yakub et al. 2012 Table 2 form, Luyben's ZN table),
/// tl, tl_pi (ch. 8 Table 2 form), zn_classic, zn_classic_pi, zn_classic_p (Ziegler & Nichols
/// 1942), tl_classic, tl_classic_pi (Tyreus & Luyben 1992).
const std::vector<PidRule>& PidRules();
/// The names of PidRules(), in table order.
std::vector<std::string> PidRuleNames();
/// The rule called `name`; throws ConfigError listing the names that exist.
const PidRule& FindPidRule(const std::string& name);

/// Settings of the `pid` controller.
struct PidGains {
  double k = 0;   ///< K
  double ti = 0;  ///< T_i (s); 0 = no integral action.
  double td = 0;  ///< T_d (s).
  double b = 1;   ///< Set-point weight of the proportional term.
  double c = 0;   ///< Set-point weight of the derivative term (derivative on y only).
  double n = 10;  ///< Derivative filter T_d/N.
};

/// The rule's settings for K_u > 0, T_u > 0 (ConfigError otherwise).
PidGains PidGainsFromRule(const PidRule& rule, double ku, double tu);
PidGains PidGainsFromRule(const std::string& rule, double ku, double tu);

}  // namespace lb
