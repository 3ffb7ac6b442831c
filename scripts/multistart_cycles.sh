#!/usr/bin/env bash
# Multi-start study of a closed-cycle scenario: one `updraft solve` per seed, two at a time, and a
# summary of the distinct optima and how many independent starts reach each.
#
#   scripts/multistart_cycles.sh SCENARIO FIRST LAST OUT_DIR [solve flags...]
#   e.g. scripts/multistart_cycles.sh S1 1 40 out/ms_s1 --solver hybrid+sqp --budget fast \
#          --guess manoeuvre --hops 10
#
# Writes OUT_DIR/<seed>/result.json (and trajectory.csv) per start, OUT_DIR/runs.tsv (seed, status,
# feasible, gain, tf, wall time, re-integrated closure) and OUT_DIR/summary.md (optima rounded to
# 1e-4 m with the seeds that reach them, best first). Needs jq. Uses build/apps/updraft.
set -euo pipefail
if [ $# -lt 4 ]; then
  sed -n '2,12p' "$0" >&2
  exit 2
fi
scenario=$1 first=$2 last=$3 out=$4
shift 4
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${UPDRAFT:-$here/build/apps/updraft}
command -v jq >/dev/null || { echo "multistart_cycles.sh: jq is required" >&2; exit 2; }
mkdir -p "$out"
export bin scenario out
run_one() {
  local seed=$1
  shift
  "$bin" solve "$scenario" --seed "$seed" --out "$out/$seed" "$@" >/dev/null 2>&1 || true
  jq -r --arg seed "$seed" \
    '[$seed, .status, .feasible, .altitude_gain_m, .tf_s, .wall_time_s, .reintegrated.closes] | @tsv' \
    "$out/$seed/result.json"
}
export -f run_one
seq "$first" "$last" | xargs -P 2 -I{} bash -c 'run_one "$@"' _ {} "$@" | sort -n > "$out/runs.tsv"
{
  echo "# Multi-start: $scenario, seeds $first..$last"
  echo
  echo "Command: \`scripts/multistart_cycles.sh $scenario $first $last $out $*\`"
  echo
  echo "| gain (m) | starts reaching it | seeds |"
  echo "|---:|---:|---|"
  awk -F'\t' '$3 == "true" { g = sprintf("%.4f", $4); n[g]++; s[g] = s[g] (s[g] ? ", " : "") $1 }
              END { for (g in n) print g "\t" n[g] "\t" s[g] }' "$out/runs.tsv" |
    sort -t$'\t' -k1,1 -g -r | awk -F'\t' '{ print "| " $1 " | " $2 " | " $3 " |" }'
  echo
  awk -F'\t' '{ n++; if ($3 == "true") f++ } END { print f + 0 " of " n " starts feasible." }' \
    "$out/runs.tsv"
} > "$out/summary.md"
cat "$out/summary.md"
