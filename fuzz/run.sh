#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs the libFuzzer targets built in BUILD (COSEG_BUILD_FUZZ=ON), one after
# the other, SECONDS each (docs/robustness.md).
#
#   fuzz/run.sh BUILD SECONDS          explore: new inputs go to BUILD/corpus/<target>/
#                                      (kept from run to run), never into fuzz/corpus/
#   fuzz/run.sh BUILD SECONDS --ci     CI: fixed seed (-seed=1) from the committed corpus
#                                      alone, then every file of tests/fuzz-regressions/<target>/
#
# FUZZ_TARGETS (names without fuzz_) picks targets; default all. A crash,
# timeout, leak or sanitizer report leaves its input in BUILD/crashes/<target>/
# and makes the script fail once every target has run. The last line of each
# target's log (BUILD/logs/<target>.log) gives its executions and coverage.
set -uo pipefail
build=${1:?usage: fuzz/run.sh BUILD SECONDS [--ci]}
seconds=${2:?usage: fuzz/run.sh BUILD SECONDS [--ci]}
ci=0
[ "${3:-}" = --ci ] && ci=1
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=$(cd "$build" && pwd)
targets=${FUZZ_TARGETS:-off obj ply_ascii ply_binary stl_ascii stl_binary gltf glb describe model}

declare -A dict=([off]=off [obj]=obj [ply_ascii]=ply [ply_binary]=ply [stl_ascii]=stl [stl_binary]=stl
                 [gltf]=gltf [glb]=gltf [describe]=off [model]=json)
# Leaks: every report is a failure (no suppressions are needed; see docs/robustness.md).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

failed=()
ran=0
mkdir -p "$build/logs"
printf '%-11s %10s %8s %7s %7s %7s  %s\n' target runs seconds exec/s cov ft corpus
for t in $targets; do
  exe=$build/fuzz/fuzz_$t
  [ -x "$exe" ] || { echo "fuzz: $exe is not built (cmake --build $build --target fuzz_targets)"; exit 2; }
  scratch=$build/corpus/$t
  [ $ci = 1 ] && rm -rf "$scratch"
  mkdir -p "$scratch" "$build/crashes/$t"
  flags=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
         -dict="$here/dict/${dict[$t]}.dict" -artifact_prefix="$build/crashes/$t/")
  [ $ci = 1 ] && flags+=(-seed=1)
  log=$build/logs/$t.log
  ran=$((ran + 1))
  start=$(date +%s)
  "$exe" "${flags[@]}" "$scratch" "$here/corpus/$t" >"$log" 2>&1
  status=$?
  took=$(( $(date +%s) - start ))
  # The last status line: "#RUNS DONE cov: C ft: F corp: N/Sb ... exec/s: E ...".
  last=$(grep -E '^#[0-9]+' "$log" | tail -n 1)
  field() { sed -nE "s|.*$1: ([0-9]+).*|\\1|p" <<<"$last"; }
  runs=$(sed -nE 's/^#([0-9]+).*/\1/p' <<<"$last")
  printf '%-11s %10s %8s %7s %7s %7s  %s\n' "$t" "${runs:-?}" "$took" "$(field exec/s)" "$(field cov)" \
    "$(field ft)" "$(sed -nE 's/.*corp: ([0-9]+\/[0-9]+[a-zA-Z]+).*/\1/p' <<<"$last")"
  if [ $status != 0 ]; then
    failed+=("$t")
    echo "fuzz: fuzz_$t failed (exit $status); its log is $log:"
    grep -E 'ERROR|SUMMARY|runtime error|Test unit written|invariant|deadly|Timeout|out-of-memory' "$log" | head -n 20
  fi
done

if [ $ci = 1 ]; then
  # Every input that once crashed a target, run once more.
  for t in $targets; do
    dir=$root/tests/fuzz-regressions/$t
    [ -d "$dir" ] || continue
    files=("$dir"/*)
    [ -e "${files[0]}" ] || continue
    ran=$((ran + 1))
    if "$build/fuzz/fuzz_$t" -timeout=10 -rss_limit_mb=2048 "${files[@]}" >"$build/logs/$t-regressions.log" 2>&1; then
      echo "fuzz: fuzz_$t: ${#files[@]} regression inputs pass"
    else
      failed+=("$t-regressions")
      echo "fuzz: fuzz_$t fails on a regression input; its log is $build/logs/$t-regressions.log:"
      grep -E 'Running:|ERROR|SUMMARY|runtime error|invariant' "$build/logs/$t-regressions.log" | tail -n 20
    fi
  done
fi

if [ ${#failed[@]} != 0 ]; then
  echo "fuzz: failed: ${failed[*]}; the inputs are in $build/crashes/ (docs/robustness.md: make each a regression file)"
fi
# One line a CI log reader takes as the count: runs (and regression sets) that passed and failed.
echo "fuzz: $((ran - ${#failed[@]})) passed, ${#failed[@]} failed"
[ ${#failed[@]} = 0 ]
