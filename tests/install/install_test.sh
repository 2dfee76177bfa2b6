#!/usr/bin/env bash
# One case of the install and set-up contract (tests/install/CMakeLists.txt):
#   install_test.sh <case> <source dir> <build dir> <project version> <scratch dir>
# Exits 0 when every check of the case holds; else prints what failed and exits 1.
set -uo pipefail

case_name=$1
src=$2
build=$3
version=$4
tmp=$5

failures=0
fail() {
  echo "FAILED: $*" >&2
  failures=$((failures + 1))
}
# check <description> <command...>: the command must succeed.
check() {
  local what=$1
  shift
  "$@" || fail "$what"
}
contains() { grep -qF -- "$2" <<<"$1"; }

# run <command...>: runs the command with stdout+stderr into $out, its exit code into $rc.
out=""
rc=0
run() {
  out=$("$@" 2>&1)
  rc=$?
  echo "\$ $* -> exit $rc"
  echo "$out" | sed 's/^/  /'
}

rm -rf "$tmp"
mkdir -p "$tmp"
shipped=$(cd "$src/bench/scenarios" && ls -- *.toml | sed 's/\.toml$//')

# `cmake --install` into a prefix, the prefix moved, the binary run from there (from another
# working folder, with no override): it finds its data relative to itself, never the clone.
relocated_install() {
  run cmake --install "$build" --prefix "$tmp/first"
  check "cmake --install exits 0" [ "$rc" -eq 0 ]
  mv "$tmp/first" "$tmp/moved"
  local p="$tmp/moved"
  local share="$p/share/loopbench"
  check "the binary is installed in bin/" [ -x "$p/bin/loopbench" ]
  for s in $shipped; do
    check "scenario $s installed" cmp -s "$src/bench/scenarios/$s.toml" "$share/scenarios/$s.toml"
  done
  for f in "$src"/bench/studies/*.toml; do
    check "study $(basename "$f") installed" cmp -s "$f" "$share/studies/$(basename "$f")"
    # A study names its scenarios relative to itself (../scenarios/...): they must resolve.
    for ref in $(sed -n 's/^[a-z_]* *= *"\(\.\.\/scenarios\/[^"]*\)".*/\1/p' "$f"); do
      check "$(basename "$f") names $ref, installed" [ -f "$share/studies/$ref" ]
    done
  done

  cd "$tmp"
  run env -u LOOPBENCH_SCENARIOS "$p/bin/loopbench" list
  check "list exits 0" [ "$rc" -eq 0 ]
  check "list says where it looked: $share/scenarios" \
    contains "$out" "scenarios ($share/scenarios):"
  for s in $shipped; do
    check "list shows $s" grep -qE "^  $s " <<<"$out"
    check "$s loads from the install" \
      bash -c '! grep -E "^  '"$s"' .*does not load" <<<"$1"' _ "$out"
  done

  run env -u LOOPBENCH_SCENARIOS "$p/bin/loopbench" demo --no-render --out "$tmp/demo"
  check "demo exits 0" [ "$rc" -eq 0 ]
  local demo_runs
  demo_runs=$(find "$tmp/demo" -name signals.csv 2>/dev/null | wc -l)
  check "demo wrote runs ($demo_runs signals.csv)" [ "$demo_runs" -gt 0 ]

  # The override wins over the install's folder.
  mkdir -p "$tmp/mine"
  cp "$src/bench/scenarios/$(echo "$shipped" | head -n 1).toml" "$tmp/mine/only.toml"
  run env LOOPBENCH_SCENARIOS="$tmp/mine" "$p/bin/loopbench" list
  check "list with LOOPBENCH_SCENARIOS exits 0" [ "$rc" -eq 0 ]
  check "list with LOOPBENCH_SCENARIOS reads it" contains "$out" "scenarios ($tmp/mine):"
  check "list with LOOPBENCH_SCENARIOS shows its file" grep -qE "^  only " <<<"$out"

  # Without its data folder the install is an error that says where it looked and how to
  # override, for demo and list alike: never a silent exit 0 that ran nothing.
  mv "$share" "$tmp/share_aside"
  for cmd in "demo --no-render --out $tmp/demo_none" list; do
    # shellcheck disable=SC2086
    run env -u LOOPBENCH_SCENARIOS "$p/bin/loopbench" $cmd
    check "$cmd without data exits 2" [ "$rc" -eq 2 ]
    check "$cmd without data names the folder it looked in" contains "$out" "$share/scenarios"
    check "$cmd without data names LOOPBENCH_SCENARIOS" contains "$out" "LOOPBENCH_SCENARIOS"
  done
  check "demo without data wrote nothing" [ ! -e "$tmp/demo_none" ]
  run env LOOPBENCH_SCENARIOS="$tmp/empty" "$p/bin/loopbench" demo --no-render --out "$tmp/d2"
  check "demo with a LOOPBENCH_SCENARIOS that does not exist exits 2" [ "$rc" -eq 2 ]
  check "... naming it" contains "$out" "$tmp/empty does not exist"

  # The version: the project version and the commit, the same from the install.
  run "$p/bin/loopbench" --version
  check "--version exits 0" [ "$rc" -eq 0 ]
  check "--version is 'loopbench $version (git <commit>)'" \
    grep -qxE "loopbench ${version//./\\.} \(git [A-Za-z0-9._+-]+\)" <<<"$out"
  local git_part
  git_part=$(sed -n 's/.*(git \(.*\))$/\1/p' <<<"$out")
  if git -C "$src" rev-parse --show-toplevel >/dev/null 2>&1; then
    # `git describe --always --dirty`: [<tag>-<n>-g]<hash>[-dirty]; the hash is a commit here.
    local hash=${git_part%-dirty}
    hash=${hash##*-g}
    check "--version names a commit of the checkout ($git_part)" \
      git -C "$src" cat-file -e "$hash^{commit}"
  else
    check "--version outside a checkout says unknown ($git_part)" [ "$git_part" = unknown ]
  fi
}

# The version header made from a source folder that is no git checkout says "unknown".
version_outside_git() {
  # Outside any checkout: a scratch folder under the build folder may sit inside the clone.
  local plain
  plain=$(mktemp -d)
  run cmake -DSOURCE_DIR="$plain" -DVERSION=9.8.7 -DOUTPUT="$tmp/lb_version.h" \
    -P "$src/bench/core/version_header.cmake"
  check "version_header.cmake exits 0" [ "$rc" -eq 0 ]
  local text
  text=$(cat "$tmp/lb_version.h" 2>/dev/null)
  check "LB_PROJECT_VERSION is the given version" \
    contains "$text" '#define LB_PROJECT_VERSION "9.8.7"'
  check "LB_GIT_DESCRIBE is unknown" contains "$text" '#define LB_GIT_DESCRIBE "unknown"'
  # Inside the clone: a commit, not unknown (when the clone is a git checkout).
  if git -C "$src" rev-parse --show-toplevel >/dev/null 2>&1; then
    run cmake -DSOURCE_DIR="$src" -DVERSION=9.8.7 -DOUTPUT="$tmp/lb_version_git.h" \
      -P "$src/bench/core/version_header.cmake"
    text=$(cat "$tmp/lb_version_git.h" 2>/dev/null)
    check "LB_GIT_DESCRIBE of the checkout is a commit" \
      bash -c '! grep -qF "LB_GIT_DESCRIBE \"unknown\"" <<<"$1"' _ "$text"
  fi
  rm -rf "$plain"
}

# Anything but Debian 12 is refused before anything is installed or built, with what is
# supported and the packages to install by hand.
quickstart_refuses_unsupported_system() {
  printf 'PRETTY_NAME="Ubuntu 24.04 LTS"\nID=ubuntu\nVERSION_ID="24.04"\n' >"$tmp/ubuntu"
  printf 'PRETTY_NAME="Debian GNU/Linux 11 (bullseye)"\nID=debian\nVERSION_ID="11"\n' \
    >"$tmp/debian11"
  for os in ubuntu debian11 missing; do
    run env -u LOOPBENCH_NO_PACKAGES LOOPBENCH_OS_RELEASE="$tmp/$os" \
      LOOPBENCH_BUILD_DIR="$tmp/build_$os" "$src/bench/quickstart" build
    check "$os: exits 2" [ "$rc" -eq 2 ]
    check "$os: says it is unsupported" contains "$out" "unsupported system"
    check "$os: says what is supported" contains "$out" "Debian 12"
    for p in libbullet-dev libode-dev catch2 fonts-dejavu-core; do
      check "$os: lists package $p" contains "$out" "$p"
    done
    check "$os: configured nothing" [ ! -e "$tmp/build_$os" ]
  done
  run env -u LOOPBENCH_NO_PACKAGES LOOPBENCH_OS_RELEASE="$tmp/ubuntu" \
    LOOPBENCH_BUILD_DIR="$tmp/build_ubuntu" "$src/bench/quickstart" configure
  check "ubuntu, configure: exits 2" [ "$rc" -eq 2 ]
  check "ubuntu: names the system found" contains "$out" "this is Ubuntu 24.04 LTS"
  run "$src/bench/quickstart" nonsense
  check "an unknown subcommand exits 2" [ "$rc" -eq 2 ]
  check "an unknown subcommand prints the usage" contains "$out" "usage: bench/quickstart"
}

# The configure of $1 is complete and of this clone.
configured_here() {
  [ -f "$1/Makefile" ] &&
    [ "$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$1/CMakeCache.txt")" = "$src" ]
}

# A build folder whose cache is from another source folder (a moved or copied clone) is
# re-configured from scratch instead of failing on cmake's "different source" error.
quickstart_reconfigures_foreign_cache() {
  local b="$tmp/build"
  mkdir -p "$b"
  printf 'CMAKE_HOME_DIRECTORY:INTERNAL=%s\nCMAKE_BUILD_TYPE:STRING=Release\n' \
    "$tmp/elsewhere/loopbench" >"$b/CMakeCache.txt"
  run env LOOPBENCH_NO_PACKAGES=1 LOOPBENCH_BUILD_DIR="$b" "$src/bench/quickstart" configure
  check "quickstart configure exits 0" [ "$rc" -eq 0 ]
  check "it says why it re-configures" contains "$out" "cache is from another source folder"
  check "the build folder is configured for this clone" configured_here "$b"
  # A second run finds it complete and does not configure again.
  run env LOOPBENCH_NO_PACKAGES=1 LOOPBENCH_BUILD_DIR="$b" "$src/bench/quickstart" configure
  check "a second configure exits 0" [ "$rc" -eq 0 ]
  check "a second configure keeps the complete configure" \
    bash -c '! grep -q "configuring" <<<"$1"' _ "$out"
}

# A build folder left by a configure that failed (here: a compiler that does not exist, cached)
# is re-configured from scratch; plain `cmake -S -B` would keep the cached compiler and fail.
quickstart_reconfigures_failed_configure() {
  local b="$tmp/build"
  run cmake -S "$src" -B "$b" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$tmp/no-such-c++"
  check "the broken configure fails" [ "$rc" -ne 0 ]
  check "the broken configure leaves a cache" [ -f "$b/CMakeCache.txt" ]
  run env LOOPBENCH_NO_PACKAGES=1 LOOPBENCH_BUILD_DIR="$b" "$src/bench/quickstart" configure
  check "quickstart configure exits 0" [ "$rc" -eq 0 ]
  check "it says why it re-configures" contains "$out" "an earlier configure did not finish"
  check "the build folder is configured for this clone" configured_here "$b"
  check "the cached compiler is gone" bash -c '! grep -q "no-such-c++" "$1/CMakeCache.txt"' _ "$b"
}

case "$case_name" in
  relocated_install | version_outside_git | quickstart_refuses_unsupported_system | \
    quickstart_reconfigures_foreign_cache | quickstart_reconfigures_failed_configure)
    "$case_name"
    ;;
  *)
    echo "install_test.sh: unknown case '$case_name'" >&2
    exit 2
    ;;
esac

if [ "$failures" -ne 0 ]; then
  echo "$case_name: $failures check(s) failed" >&2
  exit 1
fi
echo "$case_name: every check passed"
rm -rf "$tmp"
