#!/usr/bin/env bash
# The example plugin as a user builds it: the bench installed into a prefix, the example
# (controllers/examples/lead_lag_plugin) configured as its own CMake project with
# find_package(loopbench) against that prefix, its library run by the installed `loopbench`
# from a scenario that names it relative to the scenario file, and the controller contract
# (tests/contract) run on both of its controllers.
# Usage: out_of_tree_test.sh <source dir> <build dir> <scratch dir> <contract_test binary>
set -euo pipefail
src=$1
build=$2
tmp=$3
contract=$4
rm -rf "$tmp"
mkdir -p "$tmp"

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log"
test -f "$tmp/prefix/include/loopbench/loopbench_plugin.h"

cmake -S "$src/controllers/examples/lead_lag_plugin" -B "$tmp/example" \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release >"$tmp/example_configure.log"
cmake --build "$tmp/example" >"$tmp/example_build.log"
lib="$tmp/example/liblead_lag.so"
test -f "$lib"

cat >"$tmp/s.toml" <<'TOML'
name = "plugin_out_of_tree"
duration = 1.0
[physics]
engine = "reference"
step = 2.5e-4
[model]
type = "mass_spring"
[controller]
type = "plugin"
period = 1e-3
[controller.params]
library = "example/liblead_lag.so"
name = "lead_lag"
gain = 400.0
t_lead = 0.05
t_lag = 0.005
u_max = 100.0
[references."r/cart/position"]
type = "step"
final = 0.05
start = 0.1
TOML
"$tmp/prefix/bin/loopbench" run "$tmp/s.toml" --out "$tmp/out" >"$tmp/run.log" 2>&1 || {
  cat "$tmp/run.log"
  exit 1
}
grep -q 'library = ".*/example/liblead_lag.so"' "$tmp/out/plugin_out_of_tree/reference/scenario.toml"
test -s "$tmp/out/plugin_out_of_tree/reference/signals.csv"

LB_CONTRACT_PLUGINS="$lib:lead_lag;$lib:proportional" "$contract" "[contract]"
echo "out-of-tree plugin: built, run and contract passed"
