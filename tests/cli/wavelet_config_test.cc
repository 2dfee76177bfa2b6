// `loopbench run` with bad wavelet-controller input (mrpid, wavenet_pid): exit 2, the message
// at the key's file:line:col, naming the key and what is allowed; a diverging wavenet learner
// stops the run as diverged naming its c/ channel.

#include <catch2/catch.hpp>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace lb::cli_test {
namespace {

/// The DC motor 22/(s(s + 4)) for 5 s under `controller` with `params` (TOML lines).
std::string Motor(const std::string& controller, const std::string& params) {
  return R"(name = "cli_wavelet"
duration = 5.0
seed = 1
[physics]
engine = "reference"
step = 0.01
[model]
type = "lti"
[model.params]
num = [22.0]
den = [1.0, 4.0, 0.0]
[controller]
type = ")" + controller + R"("
period = 0.01
[controller.params]
)" + params + R"(
[references."r/plant/output"]
type = "step"
final = 1.0
)";
}

TEST_CASE("cli mrpid: an unknown wavelet exits 2 at its line listing the Daubechies orders",
          "[cli][config][mrpid]") {
  const CaseRun c = RunText("mrpid_wavelet", Motor("mrpid", "wavelet = \"db9\"\n"));
  CheckExit2(c, "wavelet = ", {"controller.params.wavelet", "db1", "db4"});
}

TEST_CASE("cli mrpid: a wrong gain count exits 2 at its line", "[cli][config][mrpid]") {
  const CaseRun c = RunText("mrpid_gains", Motor("mrpid", "gains = [1.0, 2.0, 3.0]\n"));
  CheckExit2(c, "gains = ", {"gains", "level + 1 = 4"});
}

TEST_CASE("cli mrpid: a non-finite gain exits 2 at its line", "[cli][config][mrpid]") {
  const CaseRun c = RunText("mrpid_nan", Motor("mrpid", "gains = [1.0, nan, 3.0, 4.0]\n"));
  CheckExit2(c, "gains = ", {"gains"});
}

TEST_CASE("cli mrpid: a level deeper than the run exits 2 at the level's line",
          "[cli][config][mrpid]") {
  // db2 at level 8: (2*2 - 1)(2^8 - 1) = 765 samples = 7.65 s > the 5 s run; level 7 delays
  // 381 samples = 3.81 s.
  const CaseRun c = RunText("mrpid_deep", Motor("mrpid", "level = 8\n"));
  CheckExit2(c, "level = ", {"controller.params.level", "765 samples", "7.65 s", "5 s",
                             "deepest level allowed for db2 is 7"});
}

TEST_CASE("cli wavenet_pid: bad lists and rates exit 2 at the key's line",
          "[cli][config][wavenet_pid]") {
  CheckExit2(RunText("wavenet_weights", Motor("wavenet_pid", "initial_weights = [1.0, 2.0]\n")),
             "initial_weights = ", {"controller.params", "initial_weights", "expected 5"});
  CheckExit2(RunText("wavenet_rate", Motor("wavenet_pid", "rate_c = -0.2\n")), "rate_c = ",
             {"controller.params.rate_c"});
  CheckExit2(RunText("wavenet_wavelet", Motor("wavenet_pid", "wavelet = \"haar\"\n")),
             "wavelet = ", {"controller.params.wavelet", "morlet", "rasp1"});
  CheckExit2(
      RunText("wavenet_dilation",
              Motor("wavenet_pid", "initial_dilations = [10.0, 0.0, 10.0, 10.0, 10.0]\n")),
      "initial_dilations = ", {"controller.params.initial_dilations"});
}

TEST_CASE("cli wavenet_pid: a diverging learner stops the run as diverged on a c/ channel",
          "[cli][wavenet_pid]") {
  const CaseRun c = RunText("wavenet_diverges",
                            Motor("wavenet_pid", "rate_weights = 1e6\nrate_c = 1e6\n"
                                                 "rate_d = 1e6\nrate_gains = 1e6\n"));
  INFO(c.result.output);
  CHECK(c.result.code == 1);
  CHECK(Contains(c.result.output, "diverged"));
  CHECK(Contains(c.result.output, "on c/plant/"));
  const Csv csv = ReadSignals(c.out + "/cli_wavelet/reference/signals.csv");
  CHECK_FALSE(csv.time.empty());  // the record is kept
}

}  // namespace
}  // namespace lb::cli_test
