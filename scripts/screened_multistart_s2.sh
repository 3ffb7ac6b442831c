#!/usr/bin/env bash
# Screened multi-start of the closed cycle S2 with a polish of its best cycles (sessions 18-19;
# issue 4: "the best known optimum is established by multi-start, enough starts that the best value
# repeats"). Results: docs/best_cycles.md.
#
#   scripts/screened_multistart_s2.sh OUTDIR [UPDRAFT]
#
# UPDRAFT is the program (default: $UPDRAFT, else build/apps/updraft). Needs bash and jq. Runs
# JOBS (default 2) solver processes side by side (each on one thread; the SQP takes no Ipopt).
#
# 1. Starts: for each seed S in FIRST..LAST (default 201..330),
#      updraft solve S2 --solver sqp --presmooth 10,3,1 --screen 40 --screen-steps 50 \
#        --hops HOPS --hop-size 0.015 --seed S          (HOPS default 30)
#    into OUTDIR/starts/sS: an independent start (its own 40 screened random manoeuvres), then
#    basin hopping until HOPS hops in a row do not improve the cycle.
# 2. Polish: the ELITE (default 12) best feasible start cycles whose gains differ by more than
#    SAME_TOL (default 1e-6) m (a start that ends on the cycle of a better-ranked one, to SAME_TOL,
#    is not polished again: it is the same point). Each goes through ROUNDS (default 6) rounds of
#      updraft solve S2 --solver sqp --guess <best so far>/result.json \
#        --hops POLISH_HOPS --hop-size D --seed R     (POLISH_HOPS default 60)
#    with R = 1..ROUNDS and D = 0.015 in odd rounds, 0.02 in even ones, each round from the best
#    cycle of the chain so far: OUTDIR/polish/sS-rR.
# 3. OUTDIR/summary.md: every start's gain, its chain's final gain, and the best value: which
#    independent starts reach it (gain within SAME_TOL m) and how far each of their decision
#    vectors is from the best one (max abs difference over the variables).
#
# Re-runnable: a run whose result.json exists is not solved again, so an interrupted study resumes.
set -euo pipefail

if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: $0 OUTDIR [UPDRAFT]" >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
self=$(cd "$(dirname "$0")" && pwd)/$(basename "$0")
out=$1
bin=${2:-${UPDRAFT:-$root/build/apps/updraft}}
[ -x "$bin" ] || { echo "$0: no updraft program at '$bin'" >&2; exit 2; }
command -v jq >/dev/null || { echo "$0: needs jq" >&2; exit 2; }
first=${FIRST:-201}
last=${LAST:-330}
jobs=${JOBS:-2}
hops=${HOPS:-30}
elite=${ELITE:-12}
rounds=${ROUNDS:-6}
polish_hops=${POLISH_HOPS:-60}
same_tol=${SAME_TOL:-1e-6}
for v in first last jobs hops elite rounds polish_hops; do
  [[ ${!v} =~ ^[0-9]+$ ]] || { echo "$0: ${v^^} must be a count, not '${!v}'" >&2; exit 2; }
done
[ "$first" -le "$last" ] || { echo "$0: FIRST ($first) must not exceed LAST ($last)" >&2; exit 2; }
[ "$jobs" -ge 1 ] || { echo "$0: JOBS must be >= 1" >&2; exit 2; }
mkdir -p "$out/starts" "$out/polish"

gain() { jq -r 'if .feasible then .altitude_gain_m else "nan" end' "$1/result.json"; }
within_tol() { awk -v a="$1" -v b="$2" -v t="$same_tol" 'BEGIN { d = a - b; exit !(d <= t && -d <= t) }'; }
# max |a - b| over the decision vectors of two result.json files
distance() {
  jq -n --slurpfile a "$1/result.json" --slurpfile b "$2/result.json" \
    '[$a[0].solution, $b[0].solution] | transpose | map(.[0] - .[1] | if . < 0 then -. else . end)
     | max'
}
solve() {  # DIR ARGS...: one solve into DIR unless it has run
  local dir=$1
  shift
  [ -f "$dir/result.json" ] && return 0
  "$bin" solve S2 --solver sqp "$@" --out "$dir" >"$dir.log" 2>&1 || true
  [ -f "$dir/result.json" ] || echo "$0: no result in $dir (see $dir.log)" >&2
}

# Internal modes: one start, or one polish chain (run_parallel below calls this script in them).
case ${SCREENED_MULTISTART_MODE:-main} in
  start)
    s=$SCREENED_MULTISTART_SEED
    solve "$out/starts/s$s" --presmooth 10,3,1 --screen 40 --screen-steps 50 --hops "$hops" \
      --hop-size 0.015 --seed "$s"
    exit 0
    ;;
  chain)
    s=$SCREENED_MULTISTART_SEED
    best=$out/starts/s$s
    for ((r = 1; r <= rounds; ++r)); do
      size=0.015
      [ $((r % 2)) -eq 0 ] && size=0.02
      dir=$out/polish/s$s-r$r
      solve "$dir" --guess "$best/result.json" --hops "$polish_hops" --hop-size "$size" --seed "$r"
      [ -f "$dir/result.json" ] || continue
      if awk -v a="$(gain "$dir")" -v b="$(gain "$best")" 'BEGIN { exit !(a > b + 1e-9) }'; then
        best=$dir
      fi
    done
    echo "$best" >"$out/polish/s$s.best"
    exit 0
    ;;
esac

run_parallel() {  # MODE SEEDS...: this script in MODE once per seed, JOBS at a time
  local mode=$1
  shift
  printf '%s\n' "$@" | xargs -P "$jobs" -I{} env SCREENED_MULTISTART_MODE="$mode" \
    SCREENED_MULTISTART_SEED={} FIRST="$first" LAST="$last" HOPS="$hops" ROUNDS="$rounds" \
    POLISH_HOPS="$polish_hops" "$self" "$out" "$bin"
}

# --- 1. starts ---------------------------------------------------------------------------------
echo "starts: seeds $first..$last, $jobs at a time" >&2
run_parallel start $(seq "$first" "$last")

# --- 2. polish ---------------------------------------------------------------------------------
ranked=$(for ((s = first; s <= last; ++s)); do
  [ -f "$out/starts/s$s/result.json" ] && printf '%s %s\n' "$(gain "$out/starts/s$s")" "$s"
done | awk '$1 != "nan"' | sort -k1,1gr -k2,2n)
chosen=()
while read -r g s; do
  [ -n "$s" ] || continue
  [ "${#chosen[@]}" -ge "$elite" ] && break
  dup=0
  for c in "${chosen[@]}"; do
    within_tol "$g" "$(gain "$out/starts/s$c")" && dup=1
  done
  [ "$dup" -eq 0 ] && chosen+=("$s")
done <<<"$ranked"
echo "polish: seeds ${chosen[*]}, $rounds rounds each" >&2
[ "${#chosen[@]}" -gt 0 ] && run_parallel chain "${chosen[@]}"

# --- 3. summary --------------------------------------------------------------------------------
declare -A polished_seed=()
for c in "${chosen[@]}"; do polished_seed[$c]=1; done
final_of() {  # the chain's best dir for a seed of this study's elite, else the start's
  if [ -n "${polished_seed[$1]:-}" ] && [ -f "$out/polish/s$1.best" ]; then
    cat "$out/polish/s$1.best"
  else
    echo "$out/starts/s$1"
  fi
}
best_dir=
best_gain=nan
for ((s = first; s <= last; ++s)); do
  [ -f "$out/starts/s$s/result.json" ] || continue
  d=$(final_of "$s")
  g=$(gain "$d")
  [ "$g" = nan ] && continue
  if [ "$best_gain" = nan ] || awk -v a="$g" -v b="$best_gain" 'BEGIN { exit !(a > b) }'; then
    best_gain=$g best_dir=$d
  fi
done
[ -n "$best_dir" ] || { echo "$0: no feasible cycle in $out" >&2; exit 1; }
{
  echo "# Screened multi-start of S2: seeds $first..$last"
  echo
  echo "Starts: \`solve S2 --solver sqp --presmooth 10,3,1 --screen 40 --screen-steps 50 --hops $hops --hop-size 0.015 --seed S\`;"
  echo "polish: the $elite best distinct start cycles, $rounds rounds of $polish_hops hops each (hop seeds 1..$rounds, sizes 0.015 / 0.02)."
  echo
  echo "| seed | start gain (m) | polished gain (m) | distance to the best (max abs) |"
  echo "|---:|---:|---:|---:|"
  reach=0
  for ((s = first; s <= last; ++s)); do
    [ -f "$out/starts/s$s/result.json" ] || continue
    d=$(final_of "$s")
    g0=$(gain "$out/starts/s$s")
    g=$(gain "$d")
    polished=-
    [ -n "${polished_seed[$s]:-}" ] && polished=$(printf '%.6f' "$g")
    dist=-
    if [ "$g" != nan ] && within_tol "$g" "$best_gain"; then
      reach=$((reach + 1))
      dist=$(distance "$d" "$best_dir")
    fi
    printf '| %s | %s | %s | %s |\n' "$s" "$([ "$g0" = nan ] && echo infeasible || printf '%.6f' "$g0")" \
      "$polished" "$dist"
  done
  echo
  printf 'Best value %.6f m (%s), reached by %d independent start(s) within %s m.\n' "$best_gain" \
    "${best_dir#"$out"/}" "$reach" "$same_tol"
  echo
  echo "The best final values (within $same_tol m of each other) and the starts that reach them:"
  echo
  for ((s = first; s <= last; ++s)); do
    [ -f "$out/starts/s$s/result.json" ] || continue
    g=$(gain "$(final_of "$s")")
    [ "$g" = nan ] || printf '%s %s\n' "$g" "$s"
  done | sort -k1,1gr -k2,2n | awk -v t="$same_tol" '
    { if (n == 0 || v[n] - $1 > t) { n++; v[n] = $1; c[n] = 0; who[n] = "" }
      c[n]++; who[n] = who[n] (c[n] > 1 ? ", " : "") $2 }
    END { for (i = 1; i <= n && i <= 10; i++) printf "- %.6f m: %d start(s) (%s)\n", v[i], c[i], who[i] }'
  echo
  echo "Best decision vector:"
  echo
  jq -c '.solution' "$best_dir/result.json"
} >"$out/summary.md.tmp"
mv "$out/summary.md.tmp" "$out/summary.md"
echo "$out/summary.md: best $best_gain m" >&2
