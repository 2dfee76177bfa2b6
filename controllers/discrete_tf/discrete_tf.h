#pragma once
/// `discrete_tf`: decentralized linear discrete-time controllers given by their coefficients,
/// a transfer function in z^-1 (num, den) or a state-space realisation (A, B, C, D), one SISO
/// controller per loop acting on the error e = r - y, so that a design exported from MATLAB
/// (`c2d`, `tfdata(C, 'v')`, `ssdata`) or python-control (`sample_system`, `tf2ss`) runs as it
/// is. Law, parameters and export recipes: controllers/discrete_tf/README.md.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"
#include "controllers/loops.h"

namespace lb {

/// A matrix as TOML rows (row-major), e.g. [[1, 0.01], [0, 1]].
using MatrixRows = std::vector<std::vector<double>>;

/// One SISO discrete controller: a transfer function (num, den) or a state-space realisation
/// (a, b, c, d); giving keys of one form excludes the other.
struct DiscreteRealisation {
  std::vector<double> num;  ///< Numerator b_0, b_1, ... (command unit per measurement unit).
  std::vector<double> den;  ///< Denominator a_0 (!= 0), a_1, ... (-).
  MatrixRows a;             ///< State matrix A, n x n (-).
  MatrixRows b;             ///< Input matrix B, n x 1 (state unit per measurement unit).
  MatrixRows c;             ///< Output matrix C, 1 x n (command unit per state unit).
  MatrixRows d;             ///< Feedthrough D, 1 x 1 (command unit per measurement unit).

  bool TransferFunction() const { return !num.empty() || !den.empty(); }
  bool StateSpace() const { return !a.empty() || !b.empty() || !c.empty() || !d.empty(); }
  bool Given() const { return TransferFunction() || StateSpace(); }
  /// Set by the reader: some of the six keys were in the table (even as empty arrays).
  bool keys_present = false;

  /// Visits the six keys; the writer writes the keys of the form in use only.
  template <class A>
  void VisitKeys(A* ar) {
    constexpr bool kWriting = std::is_same_v<A, TomlWriter>;
    if constexpr (std::is_same_v<A, TomlReader>) {
      for (const char* key : {"num", "den", "a", "b", "c", "d"}) keys_present |= ar->Has(key);
    }
    if (!kWriting || !StateSpace()) {
      ar->Visit("num", &num, "u/y",
                "transfer function numerator b_0, b_1, ... in powers of `variable` (z^-1 by "
                "default): C(z) = (b_0 + b_1 z^-1 + ...)/(a_0 + a_1 z^-1 + ...)",
                Finite());
      ar->Visit("den", &den, "-",
                "transfer function denominator a_0, a_1, ...; a_0 != 0 (the command is "
                "normalised by a_0)",
                Finite());
    }
    if (!kWriting || StateSpace()) {
      ar->Visit("a", &a, "-",
                "state space: A (n x n, array of rows) of x(k+1) = A x(k) + B e(k); giving any "
                "of a, b, c, d selects the state-space form, and then all four are needed",
                Finite());
      ar->Visit("b", &b, "x/y", "state space: B (n x 1, a column [[b1], [b2], ...])", Finite());
      ar->Visit("c", &c, "u/x", "state space: C (1 x n, one row [[c1, c2, ...]]) of "
                "u(k) = C x(k) + D e(k)", Finite());
      ar->Visit("d", &d, "u/y", "state space: D (1 x 1, [[d]])", Finite());
    }
  }
};

/// One loop of `discrete_tf`: its channels (as in every decentralized controller, loops.h)
/// and optionally its own controller; without one it runs the top-level controller.
struct DiscreteTfLoop {
  LoopChannels channels;
  DiscreteRealisation realisation;

  template <class A>
  void Serialize(A* a) {
    channels.Serialize(a);
    constexpr bool kWriting = std::is_same_v<A, TomlWriter>;
    // An inheriting loop writes no coefficients, so the effective table reads back the same.
    if (!kWriting || realisation.Given()) realisation.VisitKeys(a);
  }
};

/// Parameters of `discrete_tf`. The top-level num/den (or a/b/c/d) is the controller of every
/// loop that does not give its own; the default, num = [1], den = [1], is the unit gain u = e.
struct DiscreteTfParams {
  DiscreteRealisation realisation{{1.0}, {1.0}, {}, {}, {}, {}, false};
  /// Sample time (s) the coefficients were designed for; must equal controller.period. 0 = not
  /// given, allowed only when every loop is a static gain (no memory).
  double sample_time = 0;
  std::string variable = "z^-1";  ///< Powers the num/den coefficients are in: z^-1 | z.
  std::vector<double> u_min{-std::numeric_limits<double>::infinity()};  ///< Lower limit (u).
  std::vector<double> u_max{std::numeric_limits<double>::infinity()};   ///< Upper limit (u).
  std::string anti_windup = "none";  ///< none | saturated_feedback (transfer functions only).
  std::vector<DiscreteTfLoop> loops;  ///< Explicit loops; empty = auto-pairing (loops.h).

  template <class A>
  void Serialize(A* a) {
    constexpr bool kReading = std::is_same_v<A, TomlReader>;
    if constexpr (kReading) {
      const bool ss = a->Has("a") || a->Has("b") || a->Has("c") || a->Has("d");
      // The default unit gain is a transfer function; a state-space controller replaces it.
      if (ss) realisation.num.clear(), realisation.den.clear();
    }
    realisation.VisitKeys(a);
    a->Visit("sample_time", &sample_time, "s",
             "sample time the coefficients were designed for (c2d / sample_system); must equal "
             "controller.period (relative 1e-9); required unless every loop is a static gain; "
             "0 = not given",
             NonNegative());
    a->VisitEnum("variable", &variable, {"z^-1", "z"},
                 "powers the num/den coefficients are in: z^-1 (b_0 + b_1 z^-1 + ...) or z "
                 "(descending powers of z, as python-control's tf(...).num/.den; num is padded "
                 "with leading zeros to den's length, and must not be longer)");
    a->Visit("u_min", &u_min, "u", "lower output limit (also the command channel's min)");
    a->Visit("u_max", &u_max, "u", "upper output limit (also the command channel's max)");
    a->VisitEnum("anti_windup", &anti_windup, {"none", "saturated_feedback"},
                 "none: the controller's memory runs on its own unsaturated output (the linear "
                 "design exactly, windup included); saturated_feedback: the past outputs u(k-i) "
                 "of the transfer-function recursion are the saturated commands (velocity-form "
                 "anti-windup for a denominator with a pole at z = 1); transfer functions only");
    a->Visit("loops", &loops, "-",
             "explicit loops {measurement, reference, command} with optional num/den or "
             "a/b/c/d of their own; empty = one loop per command, paired by element, each "
             "running the top-level controller");
  }

  /// Throws KeyError for a form mix, an empty or non-causal transfer function, a zero a_0, an
  /// incomplete or mis-sized state-space realisation, anywhere (top level or a loop).
  void Validate() const;
};

/// Decentralized discrete linear controller: for each loop, e(k) = r(k) - y(k) and
///   transfer function: a_0 v(k) = sum_{i>=0} b_i e(k-i) - sum_{i>=1} a_i w(k-i),
///   state space:       v(k) = C x(k) + D e(k),  x(k+1) = A x(k) + B e(k),
/// with the command u(k) = sat(v(k)) in [u_min, u_max] intersected with the channel range, and
/// w = v (anti_windup = none) or w = u (saturated_feedback). Zero initial state after Reset.
class DiscreteTf : public Controller {
 public:
  explicit DiscreteTf(DiscreteTfParams params) : params_(std::move(params)) {}

  void Configure(const ControllerSetup& setup) override;
  void Reset() override;
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

  /// Number of loops (valid after Configure).
  int loops() const { return static_cast<int>(loops_.size()); }
  /// Order of loop i's controller: max(len(num) - 1, len(den) - 1), or n of the state space.
  int order(int i) const;

 private:
  /// Coefficients (fixed at Configure) and memory (cleared by Reset) of one loop.
  struct Loop {
    LoopIndex index;
    double lo = 0, hi = 0;
    bool state_space = false;
    // Transfer function, normalised by a_0: num[i] = b_i/a_0, den[i] = a_{i+1}/a_0.
    std::vector<double> num, den;
    std::vector<double> past_e;  ///< e(k), e(k-1), ...: len(num) samples (after the shift).
    std::vector<double> past_w;  ///< w(k-1), w(k-2), ...: len(den) - 1 samples.
    // State space.
    Eigen::MatrixXd a;
    Eigen::VectorXd b, c;
    double d = 0;
    Eigen::VectorXd x, x_next;
  };

  DiscreteTfParams params_;
  bool saturated_feedback_ = false;
  std::vector<Loop> loops_;
};

}  // namespace lb
