// NCTF design, step (5) and the notch of step (6): PI gains of eqs. (20)-(21), the practical
// stability limit (Fig. 7) from a stability probe, the linear sampled-loop probe, the notch with
// the eq. (26) check.

#include "bench/tune/nctf_design.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "bench/core/error.h"

namespace lb {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

}  // namespace

PiGains PiFromDesign(double alpha2, double k, double zeta, double wn) {
  if (!(alpha2 > 0)) throw ConfigError(fmt::format("PI design: alpha2 = {:g} must be > 0", alpha2));
  if (!(k > 0)) throw ConfigError(fmt::format("PI design: K = {:g} must be > 0", k));
  return {2 * zeta * wn / (alpha2 * k), wn * wn / (alpha2 * k)};
}

StabilityRange PracticalStabilityRange(double wn, const StabilityProbe& stable,
                                       const PracticalStabilityOptions& o) {
  if (!(wn > 0)) throw ConfigError(fmt::format("practical stability: wn = {:g} must be > 0", wn));
  if (!(o.zeta_start > 0) || !(o.zeta_max > o.zeta_start) || !(o.factor > 1) || !(o.rel_tol > 0)) {
    throw ConfigError(fmt::format(
        "practical stability: need zeta_start > 0 ({:g}), zeta_max > zeta_start ({:g}), factor > "
        "1 ({:g}), rel_tol > 0 ({:g})",
        o.zeta_start, o.zeta_max, o.factor, o.rel_tol));
  }
  int probes = 0;
  auto probe = [&](double zeta) {
    if (++probes > o.max_probes) {
      throw ConfigError(fmt::format(
          "practical stability: max_probes = {} reached at wn = {:g} rad/s", o.max_probes, wn));
    }
    return stable(zeta, wn);
  };
  // Bisection between a stable and an unstable zeta; returns the stable end.
  auto bisect = [&](double good, double bad) {
    while (std::abs(bad - good) > o.rel_tol * std::min(good, bad)) {
      const double mid = 0.5 * (good + bad);
      (probe(mid) ? good : bad) = mid;
    }
    return good;
  };
  StabilityRange range;
  // The first stable zeta of the geometric scan; below it the loop is integral-dominated.
  double z = o.zeta_start;
  bool found = probe(z);
  while (!found && z < o.zeta_max) {
    z = std::min(z * o.factor, o.zeta_max);
    found = probe(z);
  }
  if (!found) {
    throw ConfigError(fmt::format(
        "practical stability: no stable zeta in [zeta_start, zeta_max] = [{:g}, {:g}] for wn = "
        "{:g} rad/s; start with a smaller wn (Yakub et al. 2012, Sec. 3.3: 'the choice of wn "
        "should start with small values')",
        o.zeta_start, o.zeta_max, wn));
  }
  range.zeta_min = z > o.zeta_start ? bisect(z, z / o.factor) : o.zeta_start;
  // Expansion to the first unstable zeta, then bisection: the upper limit zeta_prac.
  double lo = z;
  while (true) {
    const double next = std::min(lo * o.factor, o.zeta_max);
    if (!probe(next)) {
      range.zeta_prac = bisect(lo, next);
      return range;
    }
    if (next >= o.zeta_max) {
      throw ConfigError(fmt::format(
          "practical stability: still stable at zeta_max = {:g} for wn = {:g} rad/s: no "
          "practical stability limit found; raise zeta_max",
          o.zeta_max, wn));
    }
    lo = next;
  }
}

double PracticalStabilityLimit(double wn, const StabilityProbe& stable,
                               const PracticalStabilityOptions& options) {
  return PracticalStabilityRange(wn, stable, options).zeta_prac;
}

PiDesign PracticalPiDesign(double alpha2, double k, double wn, const StabilityProbe& stable,
                           double margin, const PracticalStabilityOptions& options,
                           std::string* failure) {
  if (!(margin > 0 && margin <= 1)) {
    throw ConfigError(fmt::format(
        "PI design: margin = {:g} must be in (0, 1] (the fraction of zeta_prac; 0.4 = the "
        "chapter's 60 % safety margin)",
        margin));
  }
  PiFromDesign(alpha2, k, 1, wn);  // argument checks
  PiDesign d;
  d.wn = wn;
  d.margin = margin;
  const StabilityRange range = PracticalStabilityRange(wn, stable, options);
  d.zeta_min = range.zeta_min;
  d.zeta_prac = range.zeta_prac;
  d.zeta = margin * d.zeta_prac;
  if (d.zeta < d.zeta_min) {
    *failure = fmt::format(
        "PI design: zeta = margin * zeta_prac = {:g} * {:g} = {:g} is not stable at wn = {:g} "
        "rad/s (stable from zeta = {:g}: below it the PI is integral-dominated, Yakub et al. "
        "2012, Sec. 3.3); choose a smaller wn or a larger margin",
        margin, d.zeta_prac, d.zeta, wn, d.zeta_min);
    return d;
  }
  if (!stable(d.zeta, wn)) {
    *failure = fmt::format(
        "PI design: zeta = margin * zeta_prac = {:g} * {:g} = {:g} is not stable at wn = {:g} "
        "rad/s although it lies between the stable ends zeta_min = {:g} and zeta_prac: the "
        "stable zeta at this wn are not one interval (friction, quantisation); choose "
        "another wn or margin",
        margin, d.zeta_prac, d.zeta, wn, d.zeta_min);
    return d;
  }
  failure->clear();
  d.gains = PiFromDesign(alpha2, k, d.zeta, wn);
  return d;
}

PiDesign PiFromPracticalStability(double alpha2, double k, double wn, const StabilityProbe& stable,
                                  double margin, const PracticalStabilityOptions& options) {
  std::string failure;
  PiDesign d = PracticalPiDesign(alpha2, k, wn, stable, margin, options, &failure);
  if (!failure.empty()) throw ConfigError(failure);
  return d;
}

double LinearLoopSpectralRadius(const LinearLoop& loop, double kp, double ki) {
  const double T = loop.period;
  const bool res = loop.resonance_hz > 0;
  const bool diff = loop.rate_from_difference;
  const bool notch = loop.notch.wf > 0;
  const int d = std::max(0, loop.delay_steps);
  // Continuous object: [theta, omega] (+ [q, q'] of the resonance acting on u).
  const int np = res ? 4 : 2;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(np + 1, np + 1);
  m(0, 1) = 1;
  m(1, 1) = -loop.alpha2;
  if (res) {
    const double wr = kTwoPi * loop.resonance_hz;
    m(1, 2) = loop.alpha2 * loop.k;
    m(2, 3) = 1;
    m(3, 2) = -wr * wr;
    m(3, 3) = -2 * loop.resonance_zeta * wr;
    m(3, np) = wr * wr;
  } else {
    m(1, np) = loop.alpha2 * loop.k;
  }
  // Zero-order hold: exp([[A, B], [0, 0]] T) = [[Phi, Gamma], [0, 1]].
  const Eigen::MatrixXd e = (m * T).exp();
  const Eigen::MatrixXd phi = e.topLeftCorner(np, np);
  const Eigen::VectorXd gamma = e.topRightCorner(np, 1);
  // Closed-loop state: [object, theta(k-1) if diff, s1 s2 if notch, PI state S, delays].
  const int ip = np, is1 = ip + (diff ? 1 : 0), iS = is1 + (notch ? 2 : 0), id = iS + 1;
  const int n = id + d;
  auto unit = [n](int i) {
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(n);
    r[i] = 1;
    return r;
  };
  const Eigen::RowVectorXd theta = unit(0);
  const Eigen::RowVectorXd rate = diff ? Eigen::RowVectorXd((unit(0) - unit(ip)) / T) : unit(1);
  // Near the origin with r = 0: e = -theta, de/dt = -rate, u_p = de/dt + alpha2 e.
  const Eigen::RowVectorXd up = -loop.alpha2 * theta - rate;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::RowVectorXd w = up;
  if (notch) {
    const NctfBiquad b = TustinPrewarped(loop.notch, T);
    w = b.b0 * up + unit(is1);
    a.row(is1) = b.b1 * up - b.a1 * w + unit(is1 + 1);
    a.row(is1 + 1) = b.b2 * up - b.a2 * w;
  }
  const double ci = ki * T / 2;
  const Eigen::RowVectorXd v = (kp + ci) * w + unit(iS);
  a.row(iS) = unit(iS) + 2 * ci * w;
  Eigen::RowVectorXd u = v;
  if (d > 0) {
    u = unit(id + d - 1);
    a.row(id) = v;
    for (int i = 1; i < d; ++i) a.row(id + i) = unit(id + i - 1);
  }
  for (int i = 0; i < np; ++i) {
    Eigen::RowVectorXd row = gamma[i] * u;
    for (int j = 0; j < np; ++j) row[j] += phi(i, j);
    a.row(i) = row;
  }
  if (diff) a.row(ip) = theta;
  Eigen::EigenSolver<Eigen::MatrixXd> solver(a, false);
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

StabilityProbe LinearStabilityProbe(const LinearLoop& loop) {
  if (!(loop.period > 0)) {
    throw ConfigError(fmt::format("linear probe: period = {:g} s must be > 0", loop.period));
  }
  return [loop](double zeta, double wn) {
    const PiGains g = PiFromDesign(loop.alpha2, loop.k, zeta, wn);
    return LinearLoopSpectralRadius(loop, g.kp, g.ki) < 1;
  };
}

NctfNotch NotchDesign(double resonance_hz, double zeta_f, double pole_hz, double zeta_o,
                      double alpha2) {
  for (auto [name, v] :
       {std::pair{"resonance_hz (notch_frequency)", resonance_hz}, std::pair{"notch_zeta", zeta_f},
        std::pair{"notch_pole_frequency", pole_hz}, std::pair{"notch_pole_zeta", zeta_o},
        std::pair{"alpha2", alpha2}}) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw ConfigError(fmt::format("notch design: {} = {:g} must be > 0", name, v));
    }
  }
  NctfNotch f;
  f.wf = kTwoPi * resonance_hz;
  f.zeta_f = zeta_f;
  f.wo = kTwoPi * pole_hz;
  f.zeta_o = zeta_o;
  CheckNotchStability(zeta_o, f.wo, alpha2, "notch design: ");
  return f;
}

}  // namespace lb
