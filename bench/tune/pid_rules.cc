#include "bench/tune/pid_rules.h"

#include <fmt/format.h>

#include <cmath>

#include "bench/core/error.h"

namespace lb {

const std::vector<PidRule>& PidRules() {
  static const std::vector<PidRule> rules = {
      {"zn", "PID", "K = K_u/1.7, T_i = T_u/2, T_d = T_u/8", 1 / 1.7, 1 / 2.0, 1 / 8.0,
       "Yakub et al. (2012) Table 2 (Ziegler-Nichols, citing Astrom & Hagglund 1995); the same "
       "numbers as the Ziegler-Nichols table of Luyben & Luyben (1997)"},
      {"zn_pi", "PI", "K = K_u/2.2, T_i = T_u/1.2", 1 / 2.2, 1 / 1.2, 0,
       "Ziegler-Nichols table in the form of Luyben & Luyben (1997), of which Yakub et al. "
       "(2012) Table 2 prints the PID row"},
      {"zn_p", "P", "K = K_u/2", 1 / 2.0, 0, 0,
       "Ziegler-Nichols table in the form of Luyben & Luyben (1997); Ziegler & Nichols (1942)"},
      {"tl", "PID", "K = K_u/2.2, T_i = 2.2 T_u, T_d = T_u/6.3", 1 / 2.2, 2.2, 1 / 6.3,
       "Yakub et al. (2012) Table 2 (Tyreus-Luyben)"},
      {"tl_pi", "PI", "K = K_u/3.2, T_i = 2.2 T_u", 1 / 3.2, 2.2, 0,
       "Tyreus & Luyben (1992), Ind. Eng. Chem. Res. 31, 2625-2628 (PI); Shamsuzzoha & Lee "
       "(2012) (K_c = 0.313 K_u, tau_I = 2.2 P_u)"},
      {"zn_classic", "PID", "K = 0.6 K_u, T_i = T_u/2, T_d = T_u/8", 0.6, 0.5, 0.125,
       "Ziegler & Nichols (1942), Trans. ASME 64, 759-768; Calvo-Rolle et al. "
       "(2012) Table 1 (0.6 K_c, 0.5 T_c, 0.125 T_c)"},
      {"zn_classic_pi", "PI", "K = 0.45 K_u, T_i = T_u/1.2", 0.45, 1 / 1.2, 0,
       "Ziegler & Nichols (1942); Shamsuzzoha & Lee (2012) (K_c = 0.45 K_u, tau_I = 0.83 P_u)"},
      {"zn_classic_p", "P", "K = 0.5 K_u", 0.5, 0, 0, "Ziegler & Nichols (1942)"},
      {"tl_classic", "PID", "K = K_u/2.2, T_i = 2.2 T_u, T_d = T_u/6.3", 1 / 2.2, 2.2, 1 / 6.3,
       "Tyreus & Luyben (1992) as tabulated by Luyben & Luyben (1997); Calvo-Rolle et al. "
       "(2012) Table 1 prints K = 0.45 K_c (K_u/2.2 rounded)"},
      {"tl_classic_pi", "PI", "K = K_u/3.2, T_i = 2.2 T_u", 1 / 3.2, 2.2, 0,
       "Tyreus & Luyben (1992), Ind. Eng. Chem. Res. 31, 2625-2628"},
  };
  return rules;
}

std::vector<PidRule> AllPidRules() {
  std::vector<PidRule> all = PidRules();
  const std::vector<PidRule>& foptd = FoptdPidRules();
  all.insert(all.end(), foptd.begin(), foptd.end());
  return all;
}

std::vector<std::string> PidRuleNames() {
  std::vector<std::string> names;
  for (const PidRule& r : PidRules()) names.push_back(r.name);
  for (const PidRule& r : FoptdPidRules()) names.push_back(r.name);
  return names;
}

namespace {

std::string NamesOf(const std::vector<PidRule>& rules) {
  std::string names;
  for (const PidRule& r : rules) names += (names.empty() ? "" : ", ") + r.name;
  return names;
}

}  // namespace

const PidRule& FindPidRule(const std::string& name) {
  for (const std::vector<PidRule>* table : {&PidRules(), &FoptdPidRules()}) {
    for (const PidRule& r : *table) {
      if (r.name == name) return r;
    }
  }
  throw ConfigError(fmt::format(
      "tune pid: unknown rule '{}'; rules are: {} (from the ultimate gain K_u, T_u) and {} "
      "(from a FOPTD model k e^(-Ls)/(Ts+1))",
      name, NamesOf(PidRules()), NamesOf(FoptdPidRules())));
}

PidGains PidGainsFromRule(const PidRule& rule, double ku, double tu) {
  if (rule.kind != PidRuleKind::kUltimateGain) {
    throw ConfigError(fmt::format(
        "rule {} is computed from a FOPTD model k e^(-Ls)/(Ts+1), not from K_u and T_u; the "
        "ultimate-gain rules are: {}",
        rule.name, NamesOf(PidRules())));
  }
  if (!(ku > 0) || !std::isfinite(ku)) {
    throw ConfigError(fmt::format("rule {}: K_u = {:g} must be > 0 and finite", rule.name, ku));
  }
  if (!(tu > 0) || !std::isfinite(tu)) {
    throw ConfigError(fmt::format("rule {}: T_u = {:g} s must be > 0 and finite", rule.name, tu));
  }
  PidGains g;
  g.k = rule.k_factor * ku;
  g.ti = rule.ti_factor * tu;
  g.td = rule.td_factor * tu;
  return g;
}

PidGains PidGainsFromRule(const std::string& rule, double ku, double tu) {
  return PidGainsFromRule(FindPidRule(rule), ku, tu);
}

PidGains PidGainsFromFoptd(const PidRule& rule, const FoptdModel& model, std::string* warning) {
  if (rule.kind != PidRuleKind::kFoptd || rule.foptd == nullptr) {
    throw ConfigError(fmt::format(
        "rule {} is computed from the ultimate gain K_u and period T_u, not from a FOPTD "
        "model; the FOPTD rules are: {}",
        rule.name, NamesOf(FoptdPidRules())));
  }
  CheckFoptdModel(model, "rule " + rule.name + ": FOPTD model");
  std::string w;
  const PidGains g = rule.foptd(model, &w);
  if (warning) *warning = w;
  return g;
}

PidGains WithInnerDamping(PidGains g, double damping, const std::string& rule) {
  if (!(g.k > 0) || !std::isfinite(g.k)) {
    throw ConfigError(fmt::format(
        "rule {}: K = {:g}: the inner damping D = {:g} (tune.foptd_damping) folds into the PID "
        "as T_d + D/K, which needs K > 0 (a plant of negative gain: tune without it)",
        rule, g.k, damping));
  }
  g.td += damping / g.k;
  return g;
}

RuleForm RuleFormFor(const PidRule& rule, const FoptdModel& model, double damping) {
  RuleForm f;
  f.limit = rule.kind == PidRuleKind::kFoptd && model.integrating;
  f.structure = f.limit ? rule.integrating_structure : rule.structure;
  f.formula = f.limit ? rule.integrating_formula : rule.formula;
  if (damping > 0) {
    if (f.structure == "P") f.structure = "PD";
    if (f.structure == "PI") f.structure = "PID";
    f.formula += fmt::format("; then T_d + D/K, the inner damping D = {:g} kept", damping);
  }
  return f;
}

std::string DescribeRule(const PidRule& rule, const FoptdModel& model, double damping) {
  const RuleForm f = RuleFormFor(rule, model, damping);
  return fmt::format("rule {} ({}{}): {}", rule.name, f.structure,
                     f.limit ? ", its limit T -> inf on the integrating model" : "", f.formula);
}

PidGains PidGainsFromFoptd(const std::string& rule, const FoptdModel& model, std::string* warning) {
  return PidGainsFromFoptd(FindPidRule(rule), model, warning);
}

}  // namespace lb
