#!/usr/bin/env bash
# The trajectory library's warm starts against cold multi-starts on S1 (docs/trajectory_library.md).
#
#   scripts/library_study.sh OUT_DIR [solve flags...]
#   e.g. scripts/library_study.sh out/library_study --budget fast
#
# 1. A 5 x 5 sweep of S1 over the thermal's peak updraft (wind.0.peak_mps 1.3 .. 1.8) and outer
#    radius (wind.0.outer_radius_m 36 .. 46), one `updraft solve S1 [solve flags]` per case, in the
#    layout of `updraft sweep` (OUT_DIR/sweep/sweep.json and cases/cNNNN/), then
#    `updraft library OUT_DIR/sweep`.
# 2. Ten held-back points between the grid's nodes (and one outside it): for each the cold
#    multi-start `solve S1 [solve flags] --starts STARTS` (STARTS=4 by default) and the warm start
#    `solve S1 [solve flags] --guess library:OUT_DIR/sweep [WARM_FLAGS]`; with
#    WARM_SOLVER=NAME the warm start runs `--solver NAME [WARM_FLAGS]` instead (e.g. sqp: the local
#    solver alone from the library's guess). WARM_FLAGS (default none), e.g. "--library-starts 3":
#    solves from the three best-ranked library candidates, keeping the best.
# Writes OUT_DIR/held.tsv and OUT_DIR/summary.md: per point the cold best gain and time, the warm
# gain and time, whether the warm gain is within 0.5 % of the cold best, the time ratio; and the
# fraction of points meeting both (within 0.5 %, at most a third of the time). Times are the CPU
# seconds (user + system, /usr/bin/time) of each whole command, run one at a time on one thread:
# for the warm start they include reading the library and evaluating its candidates. A rerun into the same OUT_DIR
# keeps the sweep and the cold multi-starts (with their times) and reruns the warm starts. Needs jq. Uses
# build/apps/updraft (or $UPDRAFT).
set -euo pipefail
if [ $# -lt 1 ]; then
  sed -n '2,21p' "$0" >&2
  exit 2
fi
out=$1
shift
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${UPDRAFT:-$here/build/apps/updraft}
starts=${STARTS:-4}
command -v jq >/dev/null || { echo "library_study.sh: jq is required" >&2; exit 2; }
# SWEEP_FLAGS: extra flags of the sweep's solves only (e.g. "--starts 4": a library of multi-start
# optima), into OUT_DIR/sweep-<SWEEP_TAG> when SWEEP_TAG is set; the held-back cold multi-starts
# are shared by every library of OUT_DIR.
read -r -a sweep_flags <<< "${SWEEP_FLAGS:-}"
sweep=$out/sweep${SWEEP_TAG:+-$SWEEP_TAG}
mkdir -p "$sweep/cases" "$out/held"

peaks=(1.3 1.425 1.55 1.675 1.8)
radii=(36 38.5 41 43.5 46)
# CPU seconds (user + system) of a command, into the file $1; the command's own exit is ignored.
cpu_time() {
  local file=$1
  shift
  /usr/bin/time -f '%U %S' -o "$file.t" "$@" >/dev/null 2>&1 || true
  awk 'END { printf "%.2f\n", $1 + $2 }' "$file.t" > "$file"
  rm -f "$file.t"
}

# 1. The sweep, in `updraft sweep`'s layout.
rows=()
k=0
for p in "${peaks[@]}"; do
  for r in "${radii[@]}"; do
    id=$(printf 'c%04d' "$k")
    dir=$sweep/cases/$id
    if [ ! -f "$dir/result.json" ]; then
      "$bin" solve S1 "$@" "${sweep_flags[@]}" --set "wind.0.peak_mps=$p" --set "wind.0.outer_radius_m=$r" \
        --out "$dir" --quiet >/dev/null 2>&1 || true
    fi
    rows+=("$(jq -c --arg id "$id" --argjson p "$p" --argjson r "$r" --arg dir "cases/$id" \
      '{case: $id, parameters: {"wind.0.peak_mps": $p, "wind.0.outer_radius_m": $r},
        status: (.status | ascii_downcase), feasible: (.feasible and .usable), gain_m: .altitude_gain_m,
        climb_rate_mps: .climb_rate_mps, tf_s: .tf_s, wall_s: .wall_time_s,
        best_start: (.best_start - 1), reason: "", dir: $dir}' "$dir/result.json")")
    k=$((k + 1))
  done
done
printf '%s\n' "${rows[@]}" | jq -s --arg flags "$* ${SWEEP_FLAGS:-}" \
  '{sweep_hash: "", base: "S1", solver: ("solve S1 " + $flags),
    parameters: ["wind.0.peak_mps", "wind.0.outer_radius_m"], rows: .}' > "$sweep/sweep.json"
"$bin" library "$sweep"

# 2. Held-back points: between the nodes, and one beyond the radius range.
held=("1.36 37.2" "1.49 39.7" "1.61 42.3" "1.74 44.8" "1.33 45.1"
      "1.77 36.9" "1.52 43.9" "1.44 41.6" "1.66 38.1" "1.58 47.0")
warm_solver=${WARM_SOLVER:-}
read -r -a warm_flags <<< "${WARM_FLAGS:-}"
: > "$out/held.tsv"
i=0
for pr in "${held[@]}"; do
  read -r p r <<< "$pr"
  set_flags=(--set "wind.0.peak_mps=$p" --set "wind.0.outer_radius_m=$r")
  cold=$out/held/h$i-cold
  warm=$out/held/h$i-warm
  warm=$warm${SWEEP_TAG:+-$SWEEP_TAG}
  rm -rf "$warm"
  if [ ! -f "$cold/cpu_s" ]; then  # the cold multi-start of a rerun (other warm flags) is kept
    rm -rf "$cold"
    cpu_time "$out/held/h$i-cold.cpu_s" "$bin" solve S1 "$@" --starts "$starts" "${set_flags[@]}" \
      --out "$cold" --quiet
    mv "$out/held/h$i-cold.cpu_s" "$cold/cpu_s"
  fi
  cold_s=$(cat "$cold/cpu_s")
  if [ -n "$warm_solver" ]; then
    cpu_time "$out/held/h$i-warm.cpu_s" "$bin" solve S1 --solver "$warm_solver" "${warm_flags[@]}" \
      --guess "library:$sweep" "${set_flags[@]}" --out "$warm" --quiet
  else
    cpu_time "$out/held/h$i-warm.cpu_s" "$bin" solve S1 "$@" --guess "library:$sweep" \
      "${warm_flags[@]}" "${set_flags[@]}" --out "$warm" --quiet
  fi
  warm_s=$(cat "$out/held/h$i-warm.cpu_s")
  cg=$(jq -r 'if .feasible then .altitude_gain_m else "infeasible" end' "$cold/result.json")
  wg=$(jq -r 'if .feasible then .altitude_gain_m else "infeasible" end' "$warm/result.json")
  ws=$(jq -r '.status' "$warm/result.json")
  won=$(jq -r '.library_guess.chosen' "$warm/result.json")
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$p" "$r" "$cg" \
    "$cold_s" "$wg" "$warm_s" "$ws" "$won" >> "$out/held.tsv"
  i=$((i + 1))
done

{
  echo "# Trajectory library: warm starts against cold multi-starts on S1"
  echo
  echo "Command: \`scripts/library_study.sh $out $*\`" \
       "(STARTS=$starts${warm_solver:+, WARM_SOLVER=$warm_solver}${WARM_FLAGS:+, WARM_FLAGS=\"$WARM_FLAGS\"}${SWEEP_FLAGS:+, SWEEP_FLAGS=\"$SWEEP_FLAGS\", SWEEP_TAG=$SWEEP_TAG})"
  echo
  echo "Library: $(jq '.cases | length' "$sweep/library/index.json") feasible cases of 25."
  echo
  echo "| peak (m/s) | radius (m) | cold best (m) | cold CPU (s) | warm (m) | warm CPU (s) | warm status | warm from | within 0.5 % | time ratio |"
  echo "|---:|---:|---:|---:|---:|---:|---|---|---|---:|"
  awk -F'\t' '{
      within = ($3 != "infeasible" && $5 != "infeasible" && $5 >= $3 * 0.995) ? "yes" : "no";
      ratio = $6 / $4;
      if (within == "yes" && ratio <= 1.0 / 3.0) both++;
      n++;
      cg = $3 == "infeasible" ? $3 : sprintf("%.3f", $3);
      wg = $5 == "infeasible" ? $5 : sprintf("%.3f", $5);
      printf "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %.2f |\n", $1, $2, cg, $4, wg, $6, $7, $8, within, ratio;
    } END { printf "\n%d of %d held-back points (%.0f %%) within 0.5 %% of the cold best at no more than a third of its time.\n", both, n, 100.0 * both / n }' \
    "$out/held.tsv"
} > "$out/summary.md"
cat "$out/summary.md"
