#pragma once
/// The exit codes of every `loopbench` command, in one place (README "Exit codes",
/// `loopbench --help`), the verdicts a command collects to choose between 0 and 1 and the
/// summary line it prints, and the mapping of an escaped exception to 2 or 3.

#include <fmt/format.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "bench/core/error.h"
#include "bench/core/version.h"
#include "renders/render_error.h"

namespace lb {

/// The one exit-code rule of every command (run, sweep, demo, render, tune pid, tune nctf,
/// study, list, describe).
enum ExitCode : int {
  kExitOk = 0,        ///< Ran, and every verdict passed.
  kExitFailed = 1,    ///< Ran, but a verdict failed (the "verdicts:" line says which, where).
  kExitUsage = 2,     ///< Usage or configuration error: nothing was judged.
  kExitInternal = 3,  ///< Internal error: a bug in loopbench (the message asks to report it).
};

/// The rule as `loopbench --help` prints it (its footer).
inline constexpr const char* kExitCodeHelp =
    "Exit codes (every command):\n"
    "  0  ran, and every verdict passed\n"
    "  1  ran, but a verdict failed: a run diverged (checks declared or not) or failed a\n"
    "     check, parity failed (--engine all), a video failed, a sweep point diverged,\n"
    "     failed or could not run, a study controller could not be tuned or a study run\n"
    "     could not run, a tuner found no design or its verification failed; the last\n"
    "     line on stdout, \"verdicts: ...\", says which verdicts failed and where\n"
    "  2  usage or configuration error: the message names the file, line, key and what\n"
    "     is allowed\n"
    "  3  internal error: a bug in loopbench; the message asks you to report it\n";

/// The verdicts of one command: every item it judged (a run, a parity comparison, a video, a
/// sweep point, a tuning), the failed ones with where and what. Its exit code is 0 when every
/// verdict passed, 1 when one failed, 3 when an internal error was recorded.
class Verdicts {
 public:
  /// One verdict that passed.
  void Pass() { ++judged_; }
  /// One verdict that failed: `where` names the item (e.g. "scara_tdc_step/bullet"), `what`
  /// says how (e.g. "diverged at t = 0.43 s on u/joint1/torque").
  void Fail(std::string where, std::string what) {
    ++judged_;
    failed_.push_back({std::move(where), std::move(what), false});
  }
  void Judge(bool passed, std::string where, std::string what) {
    if (passed) {
      Pass();
    } else {
      Fail(std::move(where), std::move(what));
    }
  }
  /// An internal error at `where` (a bug, not a verdict): the exit code becomes 3.
  void Internal(std::string where, std::string what) {
    failed_.push_back({std::move(where), std::move(what), true});
  }
  void Add(const Verdicts& other) {
    judged_ += other.judged_;
    failed_.insert(failed_.end(), other.failed_.begin(), other.failed_.end());
  }

  int judged() const { return judged_; }
  /// Failed verdicts (internal errors not counted).
  int failed() const {
    return static_cast<int>(std::count_if(failed_.begin(), failed_.end(),
                                          [](const Failure& f) { return !f.internal; }));
  }
  bool internal() const { return static_cast<int>(failed_.size()) > failed(); }
  int exit_code() const {
    return internal() ? kExitInternal : failed() > 0 ? kExitFailed : kExitOk;
  }

  /// "verdicts: 3 passed", or "verdicts: 1 of 3 FAILED: <where>: <what>; ..." (at most
  /// `max_listed` items, then how many more), an internal error first.
  std::string SummaryLine(size_t max_listed = 10) const {
    if (failed_.empty()) return fmt::format("verdicts: {} passed", judged_);
    std::string line = "verdicts:";
    if (internal()) {
      line += fmt::format(" INTERNAL ERROR (a bug in loopbench {}: please report it with the "
                          "command line and this line)",
                          LoopbenchVersion());
      if (failed() > 0) line += ",";
    }
    if (failed() > 0) line += fmt::format(" {} of {} FAILED", failed(), judged_);
    line += ":";
    std::vector<const Failure*> order;
    for (const Failure& f : failed_) {
      if (f.internal) order.push_back(&f);
    }
    for (const Failure& f : failed_) {
      if (!f.internal) order.push_back(&f);
    }
    for (size_t i = 0; i < order.size() && i < max_listed; ++i) {
      line += fmt::format("{} {}{}: {}", i == 0 ? "" : ";", order[i]->internal ? "internal: " : "",
                          order[i]->where, order[i]->what);
    }
    if (order.size() > max_listed) line += fmt::format("; and {} more", order.size() - max_listed);
    return line;
  }

 private:
  struct Failure {
    std::string where, what;
    bool internal = false;
  };
  int judged_ = 0;
  std::vector<Failure> failed_;
};

/// What main() prints and returns for an exception that ended a command.
struct ErrorExit {
  int code = kExitInternal;
  std::string message;  ///< For stderr.
};

/// The exit of `error`: a ConfigError, an output path that cannot be written, or rendering
/// asked for without a GL context is a usage or configuration error (2); anything else is an
/// internal error (3) whose message says it is a bug and asks for a report.
inline ErrorExit ErrorExitOf(const std::exception_ptr& error) {
  const auto internal = [](const std::string& what) {
    return ErrorExit{kExitInternal,
                     fmt::format("internal error: {}\nThis is a bug in loopbench {}, not in your "
                                 "input: please report it with the command line and this "
                                 "message.",
                                 what, LoopbenchVersion())};
  };
  try {
    std::rethrow_exception(error);
  } catch (const ConfigError& e) {
    return {kExitUsage, fmt::format("error: {}", e.what())};
  } catch (const GlUnavailableError& e) {
    return {kExitUsage,
            fmt::format("error: rendering was asked for but no GL context is available: {}",
                        e.what())};
  } catch (const std::filesystem::filesystem_error& e) {
    // An output path that cannot be created or written (e.g. --out names a file).
    return {kExitUsage, fmt::format("error: cannot write the output: {}", e.what())};
  } catch (const std::exception& e) {
    return internal(e.what());
  } catch (...) {
    return internal("an exception that is not a std::exception");
  }
}

}  // namespace lb
