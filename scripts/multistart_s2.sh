#!/usr/bin/env bash
# Multi-start study of the closed cycle S2 (MODELS.md section 4; issue 4: "the best known optimum is
# established by multi-start, enough starts that the best value repeats"). Results: docs/best_cycles.md.
#
#   scripts/multistart_s2.sh OUTDIR [UPDRAFT]
#
# UPDRAFT is the program (default: $UPDRAFT, else build-ms/apps/updraft, else build/apps/updraft).
# Needs bash and jq. Runs one solver process at a time (Ipopt/MUMPS is not thread-safe; the runs'
# wall times are then comparable).
#
# 1. Writes OUTDIR/variants/vNN.toml: copies of problems/scenarios/S2.toml that differ ONLY in the
#    [closed_cycle.guess] tables (same id "S2", same bounds and controls, so every result.json fits
#    S2 as a --guess). v00 is S2.toml's own guess (30 deg weave, tf 20 s, psi0 0, V0 9 m/s, y0 0,
#    CL 1.2); v01..v39 are a deterministic spread (a fixed-seed LCG in bash arithmetic, so the same
#    on every machine) of bank sine phi = A sin(2 pi k t / tf) with A in 20..45 deg (cycled),
#    k = 1 (k = 2 for every fifth), mean 0, tf 16..20 s, psi0 -30..30 deg, V0 8..11 m/s,
#    y0 0..20 m, constant CL 1.0..1.2, gamma0 0. v40..v63 (a second LCG stream) sample the
#    neighbourhood of S2.toml's guess, the only wide-spread start whose cycle reached 31 m in the
#    first run of this study: A 25..35 deg, k = 1, tf 18..20 s, psi0 -15..15 deg, V0 8..10 m/s,
#    y0 0..10 m, CL 1.1..1.2. v64..v79 (a third stream) sample closer still to the two starts
#    that reached 31 m with SLSQP (v00 and v49): A 30..35 deg, tf 20 s, psi0 0..15 deg,
#    V0 9..9.5 m/s, y0 0..2.5 m, CL 1.15..1.2 (a small grid: 4 of the 16 draws repeat an earlier
#    variant, v68 = v49, v75 = v66, v78 = v56, v79 = v74, and are not independent starts).
#    v80..v94 are 15 distinct starts around v73 (the first 31.2 m cycle, A 35, psi0 15, V0 9.5,
#    y0 0, CL 1.2): (A, psi0) runs through {32.5, 35, 37.5} x {10, 12.5, 15, 17.5, 20}, V0 in
#    {9, 9.25, 9.75, 10} (never v73's 9.5), y0 in {0, 1, 2.5}, CL 1.2, tf 20 s.
#    With NEXTRA=N (default 0; session 16), v95..v(94+N) are a fourth LCG stream over the
#    whole structured family: A 15..50 deg, k = 1 (k = 2 for every fourth), mean -10..10 deg,
#    tf 14..20 s, psi0 -40..40 deg, V0 7..12 m/s, y0 0..40 m, CL 0.9..1.2.
#    OUTDIR/variants.tsv lists them.
# 2. Solves each variant with NLopt SLSQP (single shooting): OUTDIR/runs/vNN-slsqp/. With LOCAL=sqp,
#    with the sparse SQP on multiple shooting and HOPS (default 5) basin hops instead:
#    OUTDIR/runs/vNN-sqp/ (session 15; HOPS=0 is one SQP solve per start).
# 3. Polishes the best POLISH (default 12) distinct feasible SLSQP cycles (gains more than 1e-3 m
#    apart), and every SLSQP cycle within BAND (default 0.1) m of the best one, on S2 itself with `--solver ipopt --guess <their result.json>` (vNN-ipopt) and with
#    `--solver nlopt:slsqp --guess ...` (vNN-slsqp2), then each Ipopt result once more with SLSQP
#    (vNN-ipopt-slsqp).
#    With LOCAL=sqp: Ipopt (vNN-ipopt) and the SQP with POLISH_HOPS (default 2 HOPS) hops and hop
#    seed 2 (vNN-sqp2).
# 4. Writes OUTDIR/table.md (every run: guess parameters, solver, status, feasible,
#    altitude_gain_m, max_closure_ratio, wall_time_s) and OUTDIR/summary.md (the best polished value,
#    which variants reach it within REPEAT_TOL (default 1e-3) m, and the best decision vector).
#
# Re-runnable: a run whose result.json exists is not solved again (FORCE=1 redoes everything), so
# an interrupted study resumes; the variant files are rewritten identically each time.
set -euo pipefail

if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: $0 OUTDIR [UPDRAFT]" >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
out=$1
bin=${2:-${UPDRAFT:-}}
if [ -z "$bin" ]; then
  bin=$root/build-ms/apps/updraft
  [ -x "$bin" ] || bin=$root/build/apps/updraft
fi
[ -x "$bin" ] || { echo "$0: no updraft program at '$bin'" >&2; exit 2; }
command -v jq >/dev/null || { echo "$0: needs jq" >&2; exit 2; }
polish=${POLISH:-12}
method=${LOCAL:-slsqp}
hops=${HOPS:-5}
polish_hops=${POLISH_HOPS:-$((2 * hops))}
case $method in
  slsqp) local_args=(--solver nlopt:slsqp) ;;
  sqp) local_args=(--solver sqp --hops "$hops" --seed 1) ;;
  *) echo "$0: LOCAL must be slsqp or sqp, not '$method'" >&2; exit 2 ;;
esac
band=${BAND:-0.1}
repeat_tol=${REPEAT_TOL:-1e-3}
force=${FORCE:-0}
base=$root/problems/scenarios/S2.toml
grep -q '^\[closed_cycle.guess\]' "$base" || { echo "$0: no [closed_cycle.guess] in $base" >&2; exit 2; }
mkdir -p "$out/variants" "$out/runs"

# --- 1. variants -------------------------------------------------------------------------------
rng=20240611  # LCG state (glibc constants); draw() sets r to a value in [0, n)
draw() {
  rng=$(((rng * 1103515245 + 12345) % 2147483648))
  r=$(((rng / 65536) % $1))
}
nwide=40   # v00..v39: the wide spread
nlocal=64  # v40..v63: near S2.toml's guess; v64..v79: near the 31 m starts v00 and v49
ntight=80  # v80..v94: around v73
amps=(20 25 30 35 40 45)
tfs=(16 17 18 19 20)
psis=(-30 -20 -10 0 10 20 30)
v0s=(8 8.5 9 9.5 10 10.5 11)
y0s=(0 5 10 15 20)
cls=(1.0 1.05 1.1 1.15 1.2)
local_amps=(25 27.5 30 32.5 35)
local_tfs=(18 19 20 20)
local_psis=(-15 -10 -5 0 5 10 15)
local_v0s=(8 8.5 9 9.5 10)
local_y0s=(0 2.5 5 10)
local_cls=(1.1 1.15 1.2)
tight_amps=(30 32.5 35)
tight_psis=(0 5 10 15)
tight_v0s=(9 9.5)
tight_y0s=(0 2.5)
tight_cls=(1.15 1.2)
ring_amps=(32.5 35 37.5)
ring_psis=(10 12.5 15 17.5 20)
ring_v0s=(9 9.25 9.75 10)
ring_y0s=(0 1 2.5)
extra_amps=(15 20 25 30 35 40 45 50)
extra_means=(-10 -5 0 0 5 10)
extra_tfs=(14 15 16 17 18 19 20 20)
extra_psis=(-40 -30 -20 -10 0 10 20 30 40)
extra_v0s=(7 8 9 10 11 12)
extra_y0s=(0 5 10 20 30 40)
extra_cls=(0.9 1.0 1.1 1.15 1.2)
nextra=${NEXTRA:-0}
[[ $nextra =~ ^[0-9]+$ ]] || { echo "$0: NEXTRA must be a count, not '$nextra'" >&2; exit 2; }
nvar=$((95 + nextra))
fl() { case $1 in *.*) echo "$1" ;; *) echo "$1.0" ;; esac; }  # TOML float
printf 'variant\tamplitude_deg\tcycles\ttf_s\tpsi0_deg\tV0_mps\ty0_m\tCL\tmean_deg\n' >"$out/variants.tsv"
for ((i = 0; i < nvar; ++i)); do
  mean=0
  if [ "$i" -eq 0 ]; then
    a=30 k=1 tf=20 psi=0 v0=9 y0=0 cl=1.2
  elif [ "$i" -ge 95 ]; then
    if [ "$i" -eq 95 ]; then rng=20261222; fi  # the fourth stream
    k=1
    if [ $((i % 4)) -eq 0 ]; then k=2; fi
    draw 8; a=${extra_amps[$r]}
    draw 6; mean=${extra_means[$r]}
    draw 8; tf=${extra_tfs[$r]}
    draw 9; psi=${extra_psis[$r]}
    draw 6; v0=${extra_v0s[$r]}
    draw 6; y0=${extra_y0s[$r]}
    draw 5; cl=${extra_cls[$r]}
  elif [ "$i" -ge "$ntight" ]; then
    j=$((i - ntight))  # j mod 3 and j mod 5 together: 15 distinct (A, psi0) pairs
    k=1 tf=20 cl=1.2
    a=${ring_amps[$((j % 3))]}
    psi=${ring_psis[$((j % 5))]}
    v0=${ring_v0s[$((j % 4))]}
    y0=${ring_y0s[$((j / 5))]}
  elif [ "$i" -ge "$nlocal" ]; then
    if [ "$i" -eq "$nlocal" ]; then rng=20000229; fi  # the third stream
    k=1 tf=20
    draw 3; a=${tight_amps[$r]}
    draw 4; psi=${tight_psis[$r]}
    draw 2; v0=${tight_v0s[$r]}
    draw 2; y0=${tight_y0s[$r]}
    draw 2; cl=${tight_cls[$r]}
  elif [ "$i" -ge "$nwide" ]; then
    if [ "$i" -eq "$nwide" ]; then rng=19700101; fi  # the second stream
    k=1
    draw 5; a=${local_amps[$r]}
    draw 4; tf=${local_tfs[$r]}
    draw 7; psi=${local_psis[$r]}
    draw 5; v0=${local_v0s[$r]}
    draw 4; y0=${local_y0s[$r]}
    draw 3; cl=${local_cls[$r]}
  else
    a=${amps[$(((i - 1) % 6))]}
    k=1
    if [ $((i % 5)) -eq 0 ]; then k=2; fi
    draw 5; tf=${tfs[$r]}
    draw 7; psi=${psis[$r]}
    draw 7; v0=${v0s[$r]}
    draw 5; y0=${y0s[$r]}
    draw 5; cl=${cls[$r]}
  fi
  id=$(printf 'v%02d' "$i")
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$id" "$a" "$k" "$tf" "$psi" "$v0" "$y0" "$cl" "$mean" \
    >>"$out/variants.tsv"
  {
    sed '/^\[closed_cycle.guess\]/,$d' "$base"
    echo "# multistart_s2.sh variant $id: only the guess differs from S2.toml."
    echo "[closed_cycle.guess]"
    echo "y0_m = $(fl "$y0")"
    echo "V0_mps = $(fl "$v0")"
    echo "gamma0_rad = 0.0"
    echo "psi0_deg = $(fl "$psi")"
    echo "tf_s = $(fl "$tf")"
    echo
    echo "[closed_cycle.guess.phi]"
    echo "mean_deg = $(fl "$mean")"
    echo "amplitude_deg = $(fl "$a")"
    echo "cycles = $k"
    echo
    echo "[closed_cycle.guess.CL]"
    echo "value = $(fl "$cl")"
  } >"$out/variants/$id.toml.tmp"
  mv "$out/variants/$id.toml.tmp" "$out/variants/$id.toml"
done

# Runs one solve into runs/NAME unless its result.json exists; a failed solve (exit 1) is kept.
solve() {
  local name=$1
  shift
  local dir=$out/runs/$name
  if [ "$force" != 1 ] && [ -f "$dir/result.json" ]; then return 0; fi
  echo "== $name: updraft solve $*" >&2
  local rc=0
  "$bin" solve "$@" --out "$dir" >"$out/runs/$name.log" 2>&1 || rc=$?
  if [ "$rc" -ge 2 ]; then
    echo "$0: $name failed with exit code $rc (see $out/runs/$name.log)" >&2
    exit 1
  fi
  tail -n +2 "$out/runs/$name.log" | grep -m1 'altitude gain' >&2 || true
}

# --- 2. the local solver from every variant ---------------------------------------------------------------
for ((i = 0; i < nvar; ++i)); do
  id=$(printf 'v%02d' "$i")
  solve "$id-$method" "$out/variants/$id.toml" "${local_args[@]}"
done

# gain TAB variant of the feasible runs with the given suffix, best first.
ranked() {
  local suffix=$1 f
  for f in "$out"/runs/v[0-9]*-"$suffix"/result.json; do
    [ -f "$f" ] || continue
    v=$(basename "$(dirname "$f")" "-$suffix")
    [[ $v =~ ^v[0-9]+$ ]] || continue  # e.g. vNN-ipopt-slsqp is not an slsqp start
    jq -r --arg v "$v" \
      'select(.feasible) | "\(.altitude_gain_m)\t\($v)"' "$f"
  done | sort -g -r -k1,1
}

# --- 3. polish the best distinct local cycles --------------------------------------------------
chosen=()
last=""
top=""
distinct=0
while IFS=$'\t' read -r gain id; do
  if [ -z "$top" ]; then top=$gain; fi
  if awk -v a="$top" -v b="$gain" -v t="$band" 'BEGIN { exit !(a - b <= t) }'; then
    chosen+=("$id")  # near the best: polished even if it looks like the same cycle
    last=$gain
    distinct=$((distinct + 1))
    continue
  fi
  if [ "$distinct" -ge "$polish" ]; then break; fi
  if [ -n "$last" ] && awk -v a="$last" -v b="$gain" -v t="$repeat_tol" \
    'BEGIN { exit !(a - b <= t) }'; then
    continue  # the same cycle as the previous one (within the tolerance): not distinct
  fi
  chosen+=("$id")
  last=$gain
  distinct=$((distinct + 1))
done < <(ranked "$method")
for id in "${chosen[@]}"; do
  guess=$out/runs/$id-$method/result.json
  if [ "$method" = sqp ]; then
    solve "$id-ipopt" S2 --solver ipopt --guess "$guess"
    solve "$id-sqp2" S2 --solver sqp --guess "$guess" --hops "$polish_hops" --seed 2
    continue
  fi
  solve "$id-ipopt" S2 --solver ipopt --guess "$guess"
  solve "$id-slsqp2" S2 --solver nlopt:slsqp --guess "$guess"
  if [ -f "$out/runs/$id-ipopt/result.json" ]; then
    solve "$id-ipopt-slsqp" S2 --solver nlopt:slsqp --guess "$out/runs/$id-ipopt/result.json"
  fi
done

# --- 4. tables -----------------------------------------------------------------------------------
{
  echo "| run | A deg | k | tf s | psi0 deg | V0 m/s | y0 m | CL | mean deg | solver | guess | status | feasible | altitude_gain_m | max_closure_ratio | wall_time_s |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|---|---:|---:|---:|"
  for f in "$out"/runs/v*/result.json; do
    [ -f "$f" ] || continue
    run=$(basename "$(dirname "$f")")
    id=${run%%-*}
    params=$(awk -F'\t' -v v="$id" '$1 == v { print $2 " | " $3 " | " $4 " | " $5 " | " $6 " | " $7 " | " $8 " | " ($9 == "" ? 0 : $9) }' \
      "$out/variants.tsv")
    jq -r --arg run "$run" --arg p "$params" \
      '"| \($run) | \($p) | \(.solver) | \(.guess | if test("/") then (split("/") | .[-2] + "/result.json") else . end) | \(.status) | \(.feasible) | \(.altitude_gain_m * 10000 | round / 10000) | \(.max_closure_ratio * 1000 | round / 1000) | \(.wall_time_s * 100 | round / 100) |"' \
      "$f"
  done
} >"$out/table.md"

best=$( { ranked ipopt; ranked slsqp2; ranked ipopt-slsqp; ranked slsqp; ranked sqp; ranked sqp2; } | sort -g -r -k1,1 | awk "NR == 1")
best_gain=${best%%$'\t'*}
{
  echo "# S2 multi-start ($nvar $method starts, ${#chosen[@]} polished)"
  echo
  echo "Best feasible gain over all runs: $best_gain m"
  echo
  echo "Per variant, the best feasible gain after polishing (max over its runs) and whether it is"
  echo "within $repeat_tol m of the best:"
  echo
  echo "| variant | best gain m | runs | reaches best |"
  echo "|---|---:|---|---|"
  hits=0
  for ((i = 0; i < nvar; ++i)); do
    id=$(printf 'v%02d' "$i")
    vbest="" runs=""
    for f in "$out"/runs/"$id"-*/result.json; do
      [ -f "$f" ] || continue
      run=$(basename "$(dirname "$f")")
      g=$(jq -r 'if .feasible then .altitude_gain_m else empty end' "$f")
      [ -n "$g" ] || continue
      runs="$runs ${run#"$id"-}"
      if [ -z "$vbest" ] || awk -v a="$g" -v b="$vbest" 'BEGIN { exit !(a > b) }'; then vbest=$g; fi
    done
    [ -n "$vbest" ] || continue
    reach=no
    if awk -v a="$best_gain" -v b="$vbest" -v t="$repeat_tol" 'BEGIN { exit !(a - b <= t) }'; then
      reach=yes
      hits=$((hits + 1))
    fi
    printf '| %s | %.4f |%s | %s |\n' "$id" "$vbest" "$runs" "$reach"
  done
  echo
  echo "Independent starts (variants) reaching the best within $repeat_tol m: $hits"
  echo
  best_run=$(for f in "$out"/runs/v*/result.json; do
    [ -f "$f" ] || continue
    jq -r --arg r "$(basename "$(dirname "$f")")" 'select(.feasible) | "\(.altitude_gain_m)\t\($r)"' "$f"
  done | sort -g -r -k1,1 | awk -F"\t" "NR == 1 { print \$2 }")
  if [ -z "$best_run" ]; then
    echo "No feasible run."
    exit 0
  fi
  echo "Best run: $best_run; decision vector (SingleShooting layout):"
  echo
  echo '```'
  jq -r '.solution | map(tostring) | join(" ")' "$out/runs/$best_run/result.json"
  echo '```'
} >"$out/summary.md"
cat "$out/summary.md"
