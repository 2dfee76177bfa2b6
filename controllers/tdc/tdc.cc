#include "controllers/tdc/tdc.h"

#include <fmt/format.h>

#include "bench/core/error.h"
#include "controllers/output_limits.h"

namespace lb {

TdcPidGains TdcToPid(double wn, double zeta, double bhat, double ts) {
  TdcPidGains g;
  g.k = 2 * zeta * wn / (bhat * ts);
  g.ti = 2 * zeta / wn;
  g.td = 1 / (2 * zeta * wn);
  return g;
}

void Tdc::Configure(const ControllerSetup& setup) {
  if (!(setup.period > 0)) {
    throw ConfigError(
        fmt::format("controller 'tdc': period must be > 0 s (got {:g})", setup.period));
  }
  const std::vector<LoopIndex> index = ResolveLoops(params_.loops, setup, "tdc");
  const size_t m = index.size();
  const double h = setup.period;
  const std::vector<double> wn = PerLoop(params_.wn, m, "wn");
  const std::vector<double> zeta = PerLoop(params_.zeta, m, "zeta");
  std::vector<double> bhat = PerLoop(params_.bhat, m, "bhat");
  for (double& b : bhat) b *= params_.bhat_scale;
  const std::vector<double> u0 = PerLoop(params_.u0, m, "u0");
  std::vector<double> lo, hi;
  ResolveOutputLimits(params_.u_min, params_.u_max, index, setup.commands, &lo, &hi);
  law_.loops().assign(m, IncrementalLoop{});
  for (size_t i = 0; i < m; ++i) {
    IncrementalLoop& l = law_.loops()[i];
    const double kp = wn[i] * wn[i], kv = 2 * zeta[i] * wn[i];
    l.index = index[i];
    // The set-point enters only through the integral term (I-PD): k_r = 0. The second
    // difference of y is the time-delay estimate of the acceleration at t - L.
    l.k_e = kp / bhat[i];
    l.k_1 = kv / (bhat[i] * h);
    l.k_2 = 1 / (bhat[i] * h * h);
    l.lo = lo[i];
    l.hi = hi[i];
    l.u0 = u0[i];
  }
  Reset();
}

void Tdc::Reset() { law_.Reset(); }

void Tdc::Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
               const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) {
  law_.Step(y, r, u);
}

}  // namespace lb
