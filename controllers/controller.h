#pragma once
/// The controller interface. Controllers see only signals (core), never models or engines.

#include <Eigen/Core>
#include <string>

#include "bench/core/signal.h"

namespace lb {

/// What a controller is bound to. Commands are zero-order held for `period` seconds.
struct ControllerSetup {
  double period = 0;             ///< Controller sample time T_s (s), a multiple of h.
  SignalLayout measurements;     ///< y/...: inputs from the model's sensors.
  SignalLayout references;       ///< r/...: set-points from the scenario's sources.
  SignalLayout commands;         ///< u/...: outputs, one per model actuator.
  double duration = 0;           ///< Run length (s) the controller will see; 0 = unknown.
};

/// A discrete controller: u_k = C(y_k, r_k), called every `period`.
class Controller {
 public:
  virtual ~Controller() = default;
  /// Binds channels by name and preallocates; throws ConfigError listing what exists.
  virtual void Configure(const ControllerSetup& setup) = 0;
  /// Back to the state after Configure (integrators, filters, past samples cleared).
  virtual void Reset() = 0;
  /// One sample at time t (s): reads y and r, writes every entry of u. No allocation, no throw.
  virtual void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
                    const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) = 0;

  /// Controller-owned channels, role `c` (`c/<element>/<quantity>`, e.g. adapted gains or a
  /// model's identification error), in the order ReadInternals writes them. Valid after
  /// Configure; the runner records them after x (row order r, u, y, w, x, c) and checks them
  /// for divergence like every channel. Default: none.
  virtual const SignalLayout& internals() const {
    static const SignalLayout kNone;
    return kNone;
  }
  /// Writes the internals (internals().size() values, in its units) as they are after the last
  /// Step; called after every Step. No allocation, no throw. Default: nothing.
  virtual void ReadInternals(Eigen::Ref<Eigen::VectorXd> /*out*/) const {}
};

}  // namespace lb
