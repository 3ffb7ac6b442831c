#!/usr/bin/env bash
# Builds the libFuzzer harnesses of fuzz/ (clang, ASan + UBSan, assertions on) and runs each on its
# seed corpus for a bounded time or number of inputs; exits non-zero on the first finding.
#
#   scripts/fuzz.sh                      # every harness for 60 s
#   scripts/fuzz.sh --time 600 scenario  # one harness (scenario, static_soar_scenario, guess,
#                                        # plot_inputs) for 10 minutes
#   scripts/fuzz.sh --runs 1000000       # a fixed number of inputs per harness
#
# Build directory: $UPDRAFT_FUZZ_BUILD_DIR (default build-fuzz). Each harness's corpus grows in
# <build>/corpus/<harness> (seeded from the shipped scenario files, the bad-file corpus of
# tests/problems/data, docs/*_best_cycle.json and fuzz/seeds/<harness>); a finding is saved as
# <build>/findings/<harness>-crash-<sha1> and reproduced by running the harness on that file.
# Every finding becomes a regression test in the normal suite (docs/contributing.md).
set -euo pipefail
cd "$(dirname "$0")/.."

limit=(-max_total_time=60)
harnesses=()
while [ $# -gt 0 ]; do
  case "$1" in
    --time) limit=(-max_total_time="$2"); shift 2 ;;
    --runs) limit=(-runs="$2"); shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option '$1' (expected --time SECONDS or --runs N)" >&2; exit 2 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
all=(scenario static_soar_scenario guess plot_inputs)
if [ ${#harnesses[@]} -eq 0 ]; then harnesses=("${all[@]}"); fi
for h in "${harnesses[@]}"; do
  case " ${all[*]} " in
    *" $h "*) ;;
    *) echo "fuzz.sh: unknown harness '$h' (expected one of: ${all[*]})" >&2; exit 2 ;;
  esac
done

if ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: clang++ not found (scripts/bootstrap.sh installs clang and libclang-rt-14-dev)" >&2
  exit 2
fi
build=${UPDRAFT_FUZZ_BUILD_DIR:-build-fuzz}
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DUPDRAFT_BUILD_FUZZERS=ON -DUPDRAFT_BUILD_TESTS=OFF -DUPDRAFT_BUILD_BENCHMARKS=OFF \
  "${launcher[@]}" >/dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("${h}_fuzzer"); done
nice -n 10 cmake --build "$build" -j"${UPDRAFT_JOBS:-2}" --target "${targets[@]}"

seeds() {
  case "$1" in
    scenario)
      ls problems/scenarios/{S1,S2,M1,M2,M3}.toml tests/problems/data/bad_scenarios/*.toml ;;
    static_soar_scenario)
      ls problems/scenarios/static_soar.toml fuzz/seeds/static_soar_scenario/* ;;
    guess)
      ls docs/*_best_cycle.json fuzz/seeds/guess/* ;;
    plot_inputs)
      ls fuzz/seeds/plot_inputs/* docs/*_best_cycle.json ;;
  esac
}

mkdir -p "$build/findings"
for h in "${harnesses[@]}"; do
  corpus="$build/corpus/$h"
  mkdir -p "$corpus"
  while read -r f; do cp -n "$f" "$corpus/seed-$(basename "$f")"; done < <(seeds "$h")
  log="$build/fuzz-$h.log"
  start=$(date +%s)
  # -timeout: one input running 10 s is a hang; -rss_limit_mb: a 2 GiB input is a finding too.
  # ASan's leak check is on (libFuzzer reports a leaking input as a finding).
  if ! nice -n 10 "$build/fuzz/${h}_fuzzer" "${limit[@]}" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$build/findings/$h-" "$corpus" >"$log" 2>&1; then
    tail -n 60 "$log" >&2
    echo "fuzz.sh: $h: FINDING (log $log; inputs in $build/findings/)" >&2
    exit 1
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  echo "fuzz.sh: $h: ${runs:-?} inputs in $(( $(date +%s) - start )) s (${rate:-?}/s), no finding," \
       "corpus $(ls "$corpus" | wc -l) files"
done
