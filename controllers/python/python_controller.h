#pragma once
/// `python`: a controller written in Python, a class with configure(channels, params), reset()
/// and step(t, y, r) -> u, run by an interpreter embedded in the bench (pybind11). Protocol,
/// errors, GIL and determinism, cost: controllers/python/README.md.

#include <toml++/toml.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "bench/core/params.h"
#include "controllers/controller.h"

namespace lb {

/// Rows of `loopbench describe python`: the two keys every Python controller has.
std::vector<ParamRow> DescribePythonController();

/// Reads a [controller.params] table of type "python" as the registry keeps it: `module` (the
/// Python file; a relative path is resolved against the folder of `file` and written back
/// absolute), `class` (a Python identifier) and every other key, passed to the class as it is
/// (numbers, strings, booleans, arrays and tables). Throws ConfigError naming `path`.`key`.
toml::table ExpandPythonParams(const toml::table* params, const std::string& path,
                               const std::string& file);

/// A Python class driven through the Controller interface. Every call into Python holds the
/// GIL, so controllers of parallel runs (`--jobs`) take turns, one Python call at a time.
class PythonController : public Controller {
 public:
  /// `params`: an expanded table (ExpandPythonParams).
  explicit PythonController(toml::table params);
  ~PythonController() override;

  /// Loads the module (a fresh module object per controller, so module-level state is not
  /// shared between runs), instantiates the class, calls configure(channels, params) and
  /// reset(). Throws ConfigError with the Python traceback and the file.
  void Configure(const ControllerSetup& setup) override;
  /// Calls reset(); an exception there is kept and stops the run at the next Step.
  void Reset() override;
  /// Copies y and r into the NumPy arrays made at Configure, calls step(t, y, r) and reads u.
  /// Never throws: an exception, a result of the wrong length or a non-number makes every
  /// command and the internal c/python/exception NaN (the runner then ends the run as
  /// diverged at t, channel c/python/exception) and prints the traceback to stderr once.
  void Step(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
            const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::Ref<Eigen::VectorXd> u) override;

  /// One internal channel, c/python/exception (-): 0 while Python steps, NaN once it failed.
  const SignalLayout& internals() const override { return internals_; }
  void ReadInternals(Eigen::Ref<Eigen::VectorXd> out) const override;

  /// The failure text (what failed, at which t, the Python traceback); "" while none.
  const std::string& failure() const { return failure_; }

 private:
  struct Python;  ///< The Python objects (module, instance, bound methods, arrays).

  /// Marks the controller failed with `what`; prints it to stderr (once).
  void Fail(std::string what);

  toml::table params_;
  std::string module_path_, class_name_;
  std::unique_ptr<Python> py_;
  SignalLayout internals_;
  int nu_ = 0;
  bool failed_ = false;
  bool reported_ = false;
  std::string failure_;
};

}  // namespace lb
