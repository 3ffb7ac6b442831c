#!/usr/bin/env bash
# Scaling of `updraft sweep` (docs/sweeps.md): the same S1 sweep over thermal strength x radius on
# 1 and 2 local worker processes and on `mpirun -np 2` and `-np 4 --oversubscribe` (one case per
# rank), then a table of wall time, speedup and efficiency against 1 worker, and a check that every
# run gives the same rows (case, parameters, status, feasible, gain, climb rate, tf, best start at
# the printed digits).
#
#   scripts/sweep_scaling.sh [OUT_DIR] [STRENGTHS] [RADII]
#   e.g. scripts/sweep_scaling.sh out/sweep_scaling          # 8 x 8 = 64 cases
#        scripts/sweep_scaling.sh out/sweep_scaling_small 2 2 # 4 cases: checks the script
#
# The cases: hybrid+sqp, budget fast, one start, seed 1 (about 1.5 s each on this machine, so the
# 64-case 1-worker run takes about 2 minutes). Writes OUT_DIR/sweep.toml, OUT_DIR/<run>/ (each
# run's sweep folder, written fresh) and OUT_DIR/scaling.md (the table). Needs jq; the MPI runs
# are skipped when mpirun is missing. Uses build/apps/updraft (or $UPDRAFT). Run it on a quiet
# machine: every other process competes for the cores it measures.
set -euo pipefail
out=${1:-out/sweep_scaling}
strengths=${2:-8}
radii=${3:-8}
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${UPDRAFT:-$here/build/apps/updraft}
command -v jq >/dev/null || { echo "sweep_scaling.sh: jq is required" >&2; exit 2; }
[ -x "$bin" ] || { echo "sweep_scaling.sh: no $bin (build first)" >&2; exit 2; }
mkdir -p "$out"
cat > "$out/sweep.toml" <<TOML
# S1 over thermal strength x radius: $strengths x $radii cases (scripts/sweep_scaling.sh)
base = "S1"
solver = "hybrid+sqp"
budget = "fast"
starts = 1
seed = 1
[vary]
"wind.0.peak_mps" = { from = 1.3, to = 1.8, count = $strengths }
"wind.0.outer_radius_m" = { from = 35.0, to = 47.0, count = $radii }
TOML
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
runs=()
# run NAME WORKERS [LAUNCHER...]: one sweep into a fresh folder; its wall time into NAME.time.
run() {
  local name=$1 workers=$2
  shift 2
  rm -rf "${out:?}/$name"
  local t0 t1
  t0=$(date +%s.%N)
  "$@" "$bin" sweep "$out/sweep.toml" --out "$out/$name" --workers "$workers" --quiet \
    >"$out/$name.log" 2>&1 || { echo "sweep_scaling.sh: $name failed (see $out/$name.log)" >&2; exit 1; }
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f\n", b - a }' >"$out/$name.time"
  runs+=("$name")
  printf 'sweep_scaling.sh: %-14s %8.1f s\n' "$name" "$(cat "$out/$name.time")" >&2
}
run workers-1 1
run workers-2 2
if command -v mpirun >/dev/null; then
  run mpirun-np-2 1 mpirun -np 2
  run mpirun-np-4 1 mpirun -np 4 --oversubscribe
else
  echo "sweep_scaling.sh: no mpirun: the MPI runs are skipped" >&2
fi

# The rows every run must share.
rows() {
  jq -r '.rows[] | [.case, (.parameters | tojson), .status, .feasible,
                    (if .gain_m == null then "null" else (.gain_m * 1e4 | round / 1e4) end),
                    (if .climb_rate_mps == null then "null" else (.climb_rate_mps * 1e4 | round / 1e4) end),
                    (if .tf_s == null then "null" else (.tf_s * 1e4 | round / 1e4) end),
                    .best_start] | @tsv' "$out/$1/sweep.json"
}
rows workers-1 >"$out/rows.reference.tsv"
same=yes
for name in "${runs[@]}"; do
  if ! rows "$name" | cmp -s - "$out/rows.reference.tsv"; then
    same=no
    echo "sweep_scaling.sh: $name's rows differ from workers-1's:" >&2
    rows "$name" | diff "$out/rows.reference.tsv" - >&2 || true
  fi
done
cases=$(jq '.rows | length' "$out/workers-1/sweep.json")
feasible=$(jq '[.rows[] | select(.feasible)] | length' "$out/workers-1/sweep.json")
case_s=$(jq '[.rows[].wall_s] | add' "$out/workers-1/sweep.json")
t1=$(cat "$out/workers-1.time")
{
  echo "# Sweep scaling: $cases cases of S1 (strength x radius, hybrid+sqp, budget fast)"
  echo
  echo "Command: \`scripts/sweep_scaling.sh $out $strengths $radii\` on $(nproc) cores."
  echo "$feasible of $cases cases feasible; the cases' own wall times sum to $(printf '%.1f' "$case_s") s on 1 worker."
  echo
  echo "| run | processes | wall time (s) | speedup | efficiency |"
  echo "|---|---:|---:|---:|---:|"
  for name in "${runs[@]}"; do
    t=$(cat "$out/$name.time")
    n=${name##*-}
    awk -v name="$name" -v n="$n" -v t="$t" -v t1="$t1" \
      'BEGIN { printf "| %s | %s | %.1f | %.2f | %.0f %% |\n", name, n, t, t1 / t, 100 * t1 / t / n }'
  done
  echo
  echo "Rows identical in every run: $same."
} >"$out/scaling.md"
cat "$out/scaling.md"
[ "$same" = yes ]
