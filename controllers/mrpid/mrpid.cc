#include "controllers/mrpid/mrpid.h"

#include <fmt/format.h>

#include <cmath>

#include "bench/core/error.h"
#include "controllers/output_limits.h"

namespace lb {
void MrpidParams::Validate() const {
  for (size_t i = 0; i < gains.size(); ++i) {
    if (!std::isfinite(gains[i])) {
      throw KeyError(
          "gains",
          fmt::format("controller 'mrpid': gains[{}] = {}; every gain must "
                      "be a finite number (command unit per measurement "
                      "unit)",
                      i, gains[i]));
    }
  }
  const size_t per_loop = static_cast<size_t>(level) + 1;
  if (gains.size() % per_loop != 0) {
    throw KeyError(
        "gains",
        fmt::format(
            "controller 'mrpid': gains has {} values, not a multiple of level + 1 = {}: "
            "give {} values (order A{}, D{}, ..., D1) for every loop, or {} per loop, loop "
            "after loop ({} for two loops, {} for three)",
            gains.size(), per_loop, per_loop, level, level, per_loop, 2 * per_loop,
            3 * per_loop));
  }
}

void Mrpid::Configure(const ControllerSetup &setup) {
  const int order = params_.wavelet[2] - '0';
  const int level = params_.level;
  if (level < 1 || level > MrpidParams::kMaxLevel) {
    throw KeyError("level", fmt::format("controller 'mrpid': level {} is outside the allowed "
                                        "range 1 to {}",
                                        level, MrpidParams::kMaxLevel));
  }
  CheckBankFitsRun(order, level, setup, "mrpid");
  const std::vector<LoopIndex> index = ResolveLoops(params_.loops, setup, "mrpid");
  const size_t m = index.size();
  bands_ = level + 1;
  delay_ = WaveletBank::BankDelay(order, level);

  const std::vector<double> &g = params_.gains;
  const size_t per_loop = static_cast<size_t>(bands_);
  if (!g.empty() && g.size() != per_loop && g.size() != per_loop * m) {
    throw KeyError("gains", fmt::format("controller 'mrpid': gains has {} values for {} "
                                        "loop(s) at level {}; expected {} (order "
                                        "A{}, D{}, ..., D1) for every loop, or {} = "
                                        "{} per loop, loop after loop",
                                        g.size(), m, level, per_loop, level, level,
                                        per_loop * m, per_loop));
  }
  std::vector<double> lo, hi;
  ResolveOutputLimits(params_.u_min, params_.u_max, index, setup.commands, &lo, &hi);
  incremental_ = params_.form == "incremental";

  loops_.assign(m, Loop{});
  for (size_t i = 0; i < m; ++i) {
    Loop &l = loops_[i];
    l.index = index[i];
    l.gain.assign(per_loop, 1.0);
    if (!g.empty()) {
      const size_t offset = g.size() == per_loop ? 0 : i * per_loop;
      for (size_t b = 0; b < per_loop; ++b) l.gain[b] = g[offset + b];
    }
    l.lo = lo[i];
    l.hi = hi[i];
    l.bank.Configure(order, level);
  }
  Reset();
}

void Mrpid::Reset() {
  for (Loop &l : loops_) {
    l.bank.Reset();
    l.previous_sum = 0;
    l.previous_u = 0;
  }
}

void Mrpid::Step(double /*t*/, const Eigen::Ref<const Eigen::VectorXd> &y,
                 const Eigen::Ref<const Eigen::VectorXd> &r,
                 Eigen::Ref<Eigen::VectorXd> u) {
  // Commands that no explicit loop drives stay at zero.
  u.setZero();
  for (Loop &l : loops_) {
    const std::vector<double> &band = l.bank.Push(r[l.index.r] - y[l.index.y]);
    double sum = 0;
    for (int b = 0; b < bands_; ++b) sum += l.gain[b] * band[b];
    double out;
    if (incremental_) {
      out = Saturate(l.previous_u + (sum - l.previous_sum), l.lo, l.hi);
    } else {
      out = Saturate(sum, l.lo, l.hi);
    }
    l.previous_sum = sum;
    l.previous_u = out;
    u[l.index.u] = out;
  }
}

void CheckBankFitsRun(int order, int level, const ControllerSetup &setup,
                      const std::string &controller) {
  if (setup.duration <= 0 || setup.period <= 0) return;
  const int delay = WaveletBank::BankDelay(order, level);
  const double seconds = delay * setup.period;
  if (seconds < setup.duration) return;
  int deepest = 0;
  while (deepest < WaveletBank::kMaxLevel &&
         WaveletBank::BankDelay(order, deepest + 1) * setup.period < setup.duration) {
    ++deepest;
  }
  throw KeyError(
      "level",
      fmt::format("controller '{}': level {} gives a filter-bank delay of {} samples = {:g} s "
                  "at the controller period {:g} s, not shorter than the run ({:g} s): the "
                  "bands would see only the delayed start; {}",
                  controller, level, delay, seconds, setup.period, setup.duration,
                  deepest >= 1 ? fmt::format("the deepest level allowed for db{} is {}", order,
                                             deepest)
                               : fmt::format("no level of db{} fits; lengthen the run", order)));
}

} // namespace lb
