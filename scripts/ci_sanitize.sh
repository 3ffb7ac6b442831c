#!/usr/bin/env bash
# The sanitizer stage of CI (README's test command, after the release suite):
#  1. the fast ASan + UBSan subset: an UPDRAFT_SANITIZE build (clang, RelWithDebInfo with line
#     tables only) of the libraries and the test programs of $UPDRAFT_SANITIZE_MODULES, whose
#     tests (ctest labels = module names) must pass with no sanitizer report. clang, because GCC
#     12 with -fsanitize=address,undefined spends over 8 minutes and 2 GB on single files (glider.cpp)
#     where clang takes well under one;
#  2. every libFuzzer harness of fuzz/ for $UPDRAFT_FUZZ_SECONDS s each (scripts/fuzz.sh).
# Environment: UPDRAFT_SANITIZE_MODULES (default "core sqp"; "all" = the whole suite, as the
# README's sanitizer line), UPDRAFT_ASAN_BUILD_DIR (build-asan), UPDRAFT_FUZZ_SECONDS (60; 0 skips
# fuzzing), UPDRAFT_JOBS (2). docs/contributing.md lists what the subset covers and why.
set -euo pipefail
cd "$(dirname "$0")/.."

modules=${UPDRAFT_SANITIZE_MODULES:-core sqp}
build=${UPDRAFT_ASAN_BUILD_DIR:-build-asan}
jobs=${UPDRAFT_JOBS:-2}
fuzz_seconds=${UPDRAFT_FUZZ_SECONDS:-60}

launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
t0=$(date +%s)
# -g1: line tables for the reports' stack traces, without the full debug information that makes
# the template-heavy test files need several GB each under ASan.
compiler=()
if command -v clang++ >/dev/null; then compiler=(-DCMAKE_CXX_COMPILER=clang++); fi
cmake -S . -B "$build" "${compiler[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DUPDRAFT_SANITIZE=ON \
  -DUPDRAFT_BUILD_BENCHMARKS=OFF "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" \
  "${launcher[@]}" >/dev/null
labels=()
if [ "$modules" = all ]; then
  nice -n 10 cmake --build "$build" -j"$jobs"
else
  targets=()
  for m in $modules; do targets+=("${m}_tests"); done
  nice -n 10 cmake --build "$build" -j"$jobs" --target "${targets[@]}"
  labels=(-L "^($(echo "$modules" | tr ' ' '|'))\$")
fi
t1=$(date +%s)
# halt_on_error: the first report fails the test; UBSan is already fatal (-fno-sanitize-recover).
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$build" --output-on-failure -j"$jobs" "${labels[@]}"
t2=$(date +%s)
echo "ci_sanitize.sh: ASan+UBSan ($modules): build $((t1 - t0)) s, tests $((t2 - t1)) s"

if [ "$fuzz_seconds" != 0 ]; then
  scripts/fuzz.sh --time "$fuzz_seconds"
  echo "ci_sanitize.sh: fuzzing $(( $(date +%s) - t2 )) s"
fi
