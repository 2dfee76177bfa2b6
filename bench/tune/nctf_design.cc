#include "bench/tune/nctf_design.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <numeric>
#include <unsupported/Eigen/FFT>
#include <unsupported/Eigen/MatrixFunctions>

#include "bench/core/error.h"

namespace lb {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

/// Mean sample period of `t`; throws ConfigError unless t is increasing and uniform to 0.1 %.
double UniformPeriod(const std::vector<double>& t, const std::string& what) {
  const size_t n = t.size();
  const double dt = (t.back() - t.front()) / static_cast<double>(n - 1);
  if (!(dt > 0) || !std::isfinite(dt)) {
    throw ConfigError(fmt::format("{}: sample times must increase (t from {:g} to {:g} s)", what,
                                  t.front(), t.back()));
  }
  for (size_t i = 1; i < n; ++i) {
    const double d = t[i] - t[i - 1];
    if (!(std::abs(d - dt) <= 1e-3 * dt)) {
      throw ConfigError(
          fmt::format("{}: samples must be uniform: t[{}] - t[{}] = {:g} s, mean period {:g} s",
                      what, i, i - 1, d, dt));
    }
  }
  return dt;
}

/// The odd integer closest to `x` (>= 1); ties go to the larger.
int NearestOdd(double x) {
  const int lo = 2 * static_cast<int>(std::floor((x - 1) / 2)) + 1;
  const int hi = lo + 2;
  const int best = (x - lo < hi - x) ? lo : hi;
  return std::max(1, best);
}

}  // namespace

std::vector<double> CenteredMovingAverage(const std::vector<double>& x, int M) {
  if (M < 1 || M % 2 == 0) {
    throw ConfigError(fmt::format(
        "moving average: M = {} points; eqs. (1)-(2) average (M-1)/2 samples on each side, so M "
        "must be odd and >= 1",
        M));
  }
  if (M == 1) return x;
  const int n = static_cast<int>(x.size());
  // Prefix sums: the sum of x[a..b] is c[b+1] - c[a].
  std::vector<double> c(n + 1, 0.0);
  for (int i = 0; i < n; ++i) c[i + 1] = c[i] + x[i];
  std::vector<double> out(n);
  const int half = (M - 1) / 2;
  for (int i = 0; i < n; ++i) {
    // The window [i - half, i + half], shifted inward at the ends; shorter records use all.
    const int a = std::clamp(i - half, 0, std::max(0, n - M));
    const int b = std::min(n, a + M);
    out[i] = (c[b] - c[a]) / (b - a);
  }
  return out;
}

double IdentifyResonance(const std::vector<double>& t, const std::vector<double>& x,
                         const ResonanceOptions& options) {
  const size_t n = x.size();
  if (t.size() != n) {
    throw ConfigError(fmt::format("resonance: {} times but {} samples", t.size(), n));
  }
  if (n < 16) {
    throw ConfigError(
        fmt::format("resonance: {} samples are too short to identify a vibration (need >= 16)", n));
  }
  if (options.zero_pad < 1) {
    throw ConfigError(fmt::format("resonance: zero_pad = {} must be >= 1", options.zero_pad));
  }
  const double dt = UniformPeriod(t, "resonance");
  // Linear trend removed (least squares on the sample index), then a Hann window.
  const double nd = static_cast<double>(n);
  double si = 0, sx = 0, sii = 0, six = 0;
  for (size_t i = 0; i < n; ++i) {
    si += i;
    sx += x[i];
    sii += static_cast<double>(i) * i;
    six += i * x[i];
  }
  const double slope = (nd * six - si * sx) / (nd * sii - si * si);
  const double offset = (sx - slope * si) / nd;
  size_t nfft = 1;
  while (nfft < n * static_cast<size_t>(options.zero_pad)) nfft *= 2;
  std::vector<double> in(nfft, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const double w = 0.5 - 0.5 * std::cos(kTwoPi * static_cast<double>(i) / (nd - 1));
    in[i] = w * (x[i] - offset - slope * static_cast<double>(i));
  }
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, in);
  // Search band in bins; the default lower edge clears the Hann main lobe around DC
  // (2 bins of the unpadded record).
  const double df = 1.0 / (static_cast<double>(nfft) * dt);
  const double min_hz = options.min_hz > 0 ? options.min_hz : 2.0 / (nd * dt);
  const double max_hz = options.max_hz > 0 ? options.max_hz : 0.5 / dt;
  const long k_lo = std::max(1L, static_cast<long>(std::ceil(min_hz / df)));
  const long k_hi =
      std::min(static_cast<long>(nfft / 2) - 1, static_cast<long>(std::floor(max_hz / df)));
  if (k_hi < k_lo) {
    throw ConfigError(fmt::format(
        "resonance: empty search band [{:g}, {:g}] Hz (record {:g} s at {:g} s sampling)", min_hz,
        max_hz, nd * dt, dt));
  }
  long k = k_lo;
  for (long j = k_lo; j <= k_hi; ++j) {
    if (std::abs(spectrum[j]) > std::abs(spectrum[k])) k = j;
  }
  const double peak = std::abs(spectrum[k]);
  double total = 0;
  for (long j = 0; j <= static_cast<long>(nfft / 2); ++j) total += std::abs(spectrum[j]);
  if (!(peak > 1e-12 * total) || !(peak > 0)) {
    throw ConfigError(
        "resonance: the signal has no vibration (its spectrum is zero after the trend is "
        "removed)");
  }
  // Parabola through the log-magnitudes of bins k-1, k, k+1.
  const double a = std::log(std::abs(spectrum[k - 1]) + 1e-300);
  const double b = std::log(peak);
  const double c = std::log(std::abs(spectrum[k + 1]) + 1e-300);
  const double den = a - 2 * b + c;
  const double delta = den < 0 ? 0.5 * (a - c) / den : 0.0;
  return (static_cast<double>(k) + std::clamp(delta, -0.5, 0.5)) * df;
}

int ChooseAverageWindow(double resonance_hz, double dt) {
  if (!(resonance_hz > 0) || !std::isfinite(resonance_hz)) {
    throw ConfigError(
        fmt::format("moving average window: resonance = {:g} Hz must be > 0", resonance_hz));
  }
  if (!(dt > 0) || !std::isfinite(dt)) {
    throw ConfigError(fmt::format("moving average window: dt = {:g} s must be > 0", dt));
  }
  const double samples = 1.0 / (resonance_hz * dt);
  if (samples < 3) {
    throw ConfigError(fmt::format(
        "moving average window: the vibration period 1/{:g} Hz is only {:.3g} samples of dt = "
        "{:g} s; record at dt <= {:g} s",
        resonance_hz, samples, dt, 1.0 / (3 * resonance_hz)));
  }
  return NearestOdd(samples);
}

Nct BuildNct(const std::vector<double>& t, const std::vector<double>& angle_avg,
             const std::vector<double>& rate_avg, const NctOptions& options) {
  const size_t n = t.size();
  if (angle_avg.size() != n || rate_avg.size() != n) {
    throw ConfigError(fmt::format("NCT: {} times, {} angles and {} rates; the sizes must agree", n,
                                  angle_avg.size(), rate_avg.size()));
  }
  if (n < 5) {
    throw ConfigError(fmt::format("NCT: {} samples are too short (need >= 5)", n));
  }
  for (size_t i = 1; i < n; ++i) {
    if (!(t[i] > t[i - 1])) {
      throw ConfigError(fmt::format("NCT: sample times must increase: t[{}] = {:g} s after {:g} s",
                                    i, t[i], t[i - 1]));
    }
  }
  if (!(options.slope_fraction > 0 && options.slope_fraction <= 1)) {
    throw ConfigError(
        fmt::format("NCT: slope_fraction = {:g} must be in (0, 1]", options.slope_fraction));
  }
  if (!(options.rest_tolerance > 0 && options.rest_tolerance < 1)) {
    throw ConfigError(
        fmt::format("NCT: rest_tolerance = {:g} must be in (0, 1)", options.rest_tolerance));
  }
  if (options.points < 2) {
    throw ConfigError(fmt::format("NCT: points = {} must be >= 2", options.points));
  }
  Nct nct;
  // Start of the deceleration part: the maximum |velocity| (first one if several).
  size_t peak = 0;
  for (size_t i = 1; i < n; ++i) {
    if (std::abs(rate_avg[i]) > std::abs(rate_avg[peak])) peak = i;
  }
  nct.h = std::abs(rate_avg[peak]);
  if (!(nct.h > 0) || !std::isfinite(nct.h)) {
    throw ConfigError(fmt::format(
        "NCT: h = max |rate| = {:g} rad/s: the object never moves in this record", nct.h));
  }
  if (peak == n - 1) {
    throw ConfigError(fmt::format(
        "NCT: the experiment never decelerates: the maximum |rate| h = {:g} rad/s is at the last "
        "sample (t = {:g} s); record until the object is at rest after the input returns to 0",
        nct.h, t[peak]));
  }
  const int s = rate_avg[peak] > 0 ? 1 : -1;
  nct.direction = s;
  nct.t_peak = t[peak];
  const double rest = options.rest_tolerance * nct.h;
  if (std::abs(rate_avg[n - 1]) > rest) {
    throw ConfigError(fmt::format(
        "NCT: the record ends before the object comes to rest: |rate| = {:g} rad/s at t = {:g} s "
        "> rest_tolerance * h = {:g} rad/s; record longer",
        std::abs(rate_avg[n - 1]), t[n - 1], rest));
  }
  size_t at_rest = peak + 1;
  while (std::abs(rate_avg[at_rest]) > rest) ++at_rest;
  nct.t_rest = t[at_rest];
  if (at_rest - peak < 3) {
    throw ConfigError(fmt::format(
        "NCT: the deceleration part has only {} samples (t = {:g} to {:g} s); record at a "
        "higher rate",
        at_rest - peak, t[peak], t[at_rest]));
  }
  // Phase-plane points of the deceleration part, in the convention e >= 0, de/dt <= 0.
  nct.final_angle = angle_avg[n - 1];
  nct.e_max = s * (nct.final_angle - angle_avg[peak]);
  if (!(nct.e_max > 0)) {
    throw ConfigError(fmt::format(
        "NCT: e_max = {:g} rad: the final angle {:g} rad is not ahead of the angle {:g} rad at "
        "the maximum velocity",
        nct.e_max, nct.final_angle, angle_avg[peak]));
  }
  std::vector<std::pair<double, double>> pts;
  for (size_t i = peak; i < n; ++i) {
    const double e = s * (nct.final_angle - angle_avg[i]);
    if (e < 0 || e > nct.e_max) continue;
    pts.emplace_back(e, -s * rate_avg[i]);
  }
  std::stable_sort(pts.begin(), pts.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  // m: least squares through the origin over the points near it, |de/dt| <= slope_fraction h.
  const double r_fit = options.slope_fraction * nct.h;
  double see = 0, sed = 0;
  int fit_points = 0;
  for (const auto& [e, ed] : pts) {
    if (std::abs(ed) > r_fit || e <= 0) continue;
    see += e * e;
    sed += e * ed;
    ++fit_points;
  }
  if (fit_points < 2) {
    throw ConfigError(fmt::format(
        "NCT: only {} samples with e > 0 and |rate| <= slope_fraction * h = {:g} rad/s to fit "
        "m; record at a higher rate or raise slope_fraction",
        fit_points, r_fit));
  }
  nct.m = sed / see;
  if (!(nct.m < 0)) {
    throw ConfigError(fmt::format(
        "NCT: m = {:g} 1/s >= 0 near the origin: the error rate does not fall with the error",
        nct.m));
  }
  nct.alpha2 = -nct.m;
  // Pool adjacent violators: de/dt non-increasing in e (blocks of equal fitted values).
  struct Block {
    double sum_e, sum_r;
    int count;
  };
  std::vector<Block> blocks;
  for (const auto& [e, ed] : pts) {
    blocks.push_back({e, ed, 1});
    while (blocks.size() >= 2) {
      const Block& b = blocks[blocks.size() - 1];
      const Block& a = blocks[blocks.size() - 2];
      if (b.sum_r / b.count <= a.sum_r / a.count) break;
      Block merged{a.sum_e + b.sum_e, a.sum_r + b.sum_r, a.count + b.count};
      blocks.pop_back();
      blocks.back() = merged;
    }
  }
  std::vector<double> be, br;
  for (const Block& b : blocks) {
    const double e = b.sum_e / b.count, r = b.sum_r / b.count;
    if (!be.empty() && e <= be.back()) continue;
    be.push_back(e);
    br.push_back(r);
  }
  // Resampled on a uniform error grid, pinned to the origin, kept non-increasing and <= 0.
  nct.error.resize(options.points);
  nct.rate.resize(options.points);
  size_t j = 0;
  for (int p = 0; p < options.points; ++p) {
    const double e = nct.e_max * p / (options.points - 1);
    double r;
    if (e <= be.front()) {
      r = br.front();
    } else if (e >= be.back()) {
      r = br.back();
    } else {
      while (be[j + 1] < e) ++j;
      r = br[j] + (br[j + 1] - br[j]) * (e - be[j]) / (be[j + 1] - be[j]);
    }
    nct.error[p] = e;
    nct.rate[p] = p == 0 ? 0.0 : std::min({r, nct.rate[p - 1], 0.0});
  }
  if (!(nct.rate[1] < 0)) {
    throw ConfigError(fmt::format(
        "NCT: the table is flat next to the origin (rate {:g} rad/s at e = {:g} rad); use more "
        "points or a longer record",
        nct.rate[1], nct.error[1]));
  }
  return nct;
}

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
        "{:g} rad/s; start with a smaller wn (seed line 3600: 'the choice of wn should start "
        "with small values')",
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
        "rad/s (stable from zeta = {:g}: below it the PI is integral-dominated, seed 001 ch. 8 "
        "line 3600); choose a smaller wn or a larger margin",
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

NctfDesign DesignNctfObject(const NctfExperiment& x, const NctfDesignOptions& o) {
  const size_t n = x.t.size();
  if (x.angle.size() != n || (!x.rate.empty() && x.rate.size() != n)) {
    throw ConfigError(
        fmt::format("NCTF design: {} times, {} angles and {} rates; the sizes must agree", n,
                    x.angle.size(), x.rate.size()));
  }
  if (n < 16) {
    throw ConfigError(fmt::format("NCTF design: {} samples are too short (need >= 16)", n));
  }
  if (!(x.u_r != 0) || !std::isfinite(x.u_r)) {
    throw ConfigError(fmt::format(
        "NCTF design: u_r = {:g}: the height of the stepwise input must be non-zero (K = h/u_r, "
        "eq. 9)",
        x.u_r));
  }
  const double dt = UniformPeriod(x.t, "NCTF design");
  if (o.resonance_hz == 0 && !(o.trend_window >= 3 * dt)) {
    throw ConfigError(
        fmt::format("NCTF design: trend_window = {:g} s must span at least 3 samples ({:g} s)",
                    o.trend_window, 3 * dt));
  }
  NctfDesign out;
  // Step (i): the rate, measured or by backward difference.
  std::vector<double> rate = x.rate;
  if (rate.empty()) {
    rate.assign(n, 0.0);
    for (size_t i = 1; i < n; ++i) rate[i] = (x.angle[i] - x.angle[i - 1]) / dt;
  }
  // The resonance, from the rate minus its trend.
  out.resonance_hz = std::max(0.0, o.resonance_hz);
  if (o.resonance_hz == 0) {
    const int mt = std::max(3, NearestOdd(o.trend_window / dt));
    const std::vector<double> trend = CenteredMovingAverage(rate, mt);
    // The driven part, up to the last sample at >= 95 % of the maximum trend speed (about where
    // the input returns to 0): the stepwise input excites the mode while the load moves freely
    // (a second ring after the stop would interfere with it in one spectrum, and a load stuck
    // by friction rings at another frequency).
    double top = 0;
    for (size_t i = 0; i < n; ++i) top = std::max(top, std::abs(trend[i]));
    size_t end = 0;
    for (size_t i = 0; i < n; ++i) {
      if (std::abs(trend[i]) >= 0.95 * top) end = i;
    }
    if (end + 1 < 16) end = n - 1;
    const std::vector<double> t(x.t.begin(), x.t.begin() + end + 1);
    std::vector<double> residual(end + 1);
    for (size_t i = 0; i <= end; ++i) residual[i] = rate[i] - trend[i];
    out.resonance_hz = IdentifyResonance(t, residual, o.resonance);
  }
  // Step (ii): averaged responses, eqs. (1)-(2).
  out.average_window = o.average_window > 0   ? o.average_window
                       : out.resonance_hz > 0 ? ChooseAverageWindow(out.resonance_hz, dt)
                                              : 1;
  out.angle_avg = CenteredMovingAverage(x.angle, out.average_window);
  out.rate_avg = CenteredMovingAverage(rate, out.average_window);
  // Step (iii): NCT, then alpha2 = -m (eq. 7) and K = h/u_r (eq. 9).
  out.nct = BuildNct(x.t, out.angle_avg, out.rate_avg, o.nct);
  out.alpha2 = out.nct.alpha2;
  out.k = out.nct.h / std::abs(x.u_r);
  if ((x.u_r > 0) != (out.nct.direction > 0)) {
    throw ConfigError(fmt::format(
        "NCTF design: the object moved in the {} direction under u_r = {:g}: K = h/u_r < 0; "
        "the nctf sign convention needs K > 0 (swap the command's sign)",
        out.nct.direction > 0 ? "+" : "-", x.u_r));
  }
  // Step (6): the notch on the resonance, eq. (26).
  if (o.notch && out.resonance_hz > 0) {
    out.notch =
        NotchDesign(out.resonance_hz, o.notch_zeta, o.notch_pole_hz, o.notch_pole_zeta, out.alpha2);
    out.has_notch = true;
  }
  return out;
}

StabilityProbe DefaultLinearProbe(const NctfDesign& d, const NctfDesignOptions& o) {
  LinearLoop loop;
  loop.alpha2 = d.alpha2;
  loop.k = d.k;
  loop.period = o.period;
  loop.resonance_hz = std::max(0.0, d.resonance_hz);
  loop.resonance_zeta = o.resonance_zeta;
  loop.rate_from_difference = o.rate_from_difference;
  loop.delay_steps = o.delay_steps;
  if (d.has_notch) loop.notch = d.notch;
  return LinearStabilityProbe(loop);
}

NctfDesign DesignNctf(const NctfExperiment& x, const NctfDesignOptions& o,
                      const StabilityProbe& probe) {
  NctfDesign out = DesignNctfObject(x, o);
  // Step (5): PI from the practical stability limit.
  const StabilityProbe p = probe ? probe : DefaultLinearProbe(out, o);
  out.pi = PiFromPracticalStability(out.alpha2, out.k, o.wn, p, o.margin, o.stability);
  return out;
}

}  // namespace lb
