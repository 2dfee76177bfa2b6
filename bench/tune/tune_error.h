#pragma once
/// The outcome of a tuning experiment that found no design, and how a tuning command ends then.

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <string>

#include "bench/core/error.h"
#include "bench/record/recorder.h"
#include "bench/run/exit_codes.h"
#include "bench/run/staged_output.h"

namespace lb {

/// A tuner ran its experiments on the plant and found no design: no finite ultimate gain up
/// to tune.k_max, a loop already unstable at tune.k_min, no limit cycle of the relay, no
/// stable NCTF design at any ω_n. A result, not a typo: `loopbench tune` exits 1 with a
/// verdict line, and a study reports the controller's rows as not run. It is a ConfigError so
/// that a caller that only knows "this tuning cannot succeed as configured" treats it as one;
/// the message names the options that bound the search.
class NoDesignError : public ConfigError {
 public:
  explicit NoDesignError(const std::string& message) : ConfigError(message) {}
};

/// Ends a tuning command whose search found no design (`error`): `json` (what the search
/// measured, after the version fields) gets "passed": false and the "error" and is written as
/// the stage's tune.json, the stage replaces its target (so no controller.toml of an earlier
/// design is left), and the failed verdict `where` and the verdict line are printed. Returns
/// the exit code: 1.
inline int EndWithoutDesign(const NoDesignError& error, nlohmann::ordered_json json,
                            StagedOutput* stage, const std::string& where, Verdicts* verdicts) {
  json["passed"] = false;
  json["error"] = error.what();
  WriteFileAtomically(stage->dir().string() + "/tune.json", json.dump(2) + "\n");
  stage->Commit();
  fmt::print("  no design: {}\n  -> {}/tune.json\n", error.what(), stage->target().string());
  verdicts->Fail(where, std::string("no design: ") + error.what());
  fmt::print("{}\n", verdicts->SummaryLine());
  return verdicts->exit_code();
}

}  // namespace lb
