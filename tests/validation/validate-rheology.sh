#!/usr/bin/env bash
# Validation of the complex shear modulus near jamming (issue 5; make validate; thesis
# 6.3.1-6.3.2, figures 6.3 and 6.4). Usage:
#   validate-rheology.sh [BIN]      BIN = path to the marginal binary (default build/bin/marginal)
#
# N = 1024 harmonic disks, pressures 1e-2 .. 1e-4, a few seeds. G*(omega) over
# 1e-8 .. 1e2 (201 log-spaced frequencies, fast method with its direct control check) for
# balanced contact damping (beta = 1, particle rotations) and for normal-only damping
# (beta = 0), both with pre-stress. tests/validation/fit_rheology.py then checks:
#   - beta = 1: the crossover frequency omega* = G0/eta0 ~ p^l with l in [0.8, 1.2];
#     G*/p^0.5 against omega/p collapses (spread below half the unscaled spread);
#     a sqrt(omega) regime (both log-slopes in [1/4, 3/4]) over >= 1.5 decades at the
#     lowest pressure, widening as p decreases;
#   - beta = 0: no such regime (<= 0.5 decade at every pressure);
#   - every sweep: error estimate and direct check <= 1e-8.
# Packings with G_static <= 0 (stable at fixed cell but not under a fixed shear stress,
# which happens in small systems near jamming) have no quasistatic plateau; they are
# left out of the fits and counted.
# It prints the fitted numbers and PASS/FAIL lines (also to <work>/fit-N<N>.txt); the exit
# status is non-zero on FAIL.
#
# Packings are cached in out/validate/rheology/packing-N<N>-p<P>-s<S>.h5 (git-ignored):
# the highest pressure is made by `marginal pack --pressure`, each lower one by
# `marginal relax --pressure` from the previous stage of the same seed (small steps with
# re-minimization). Sweeps are cached next to them (rheo-...-b<beta>.json), so a rerun
# only recomputes what is missing (RHEO_FORCE=1 recomputes the sweeps).
# Environment: RHEO_N (1024), RHEO_SEEDS ("1 2 3 4"), RHEO_PRESSURES
# ("1e-2 1e-3 1e-4", decreasing), RHEO_WORK (out/validate/rheology).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-build/bin/marginal}
[ -x "$bin" ] || { echo "validate-rheology: $bin: not an executable (build first)" >&2; exit 1; }
n=${RHEO_N:-1024}
seeds=${RHEO_SEEDS:-"1 2 3 4"}
pressures=${RHEO_PRESSURES:-"1e-2 1e-3 1e-4"}
work=${RHEO_WORK:-out/validate/rheology}
mkdir -p "$work"
py=/usr/bin/python3
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
results=$work/results-N$n.jsonl
: >"$results.tmp"

echo "validate-rheology: N = $n, seeds [$seeds], pressures [$pressures], work $work"
t_start=$SECONDS
for s in $seeds; do
  prev=
  for p in $pressures; do
    pk=$work/packing-N$n-p$p-s$s.h5
    if [ ! -s "$pk" ]; then
      t0=$SECONDS
      if [ -z "$prev" ]; then
        "$bin" pack --n "$n" --pressure "$p" --seed "$s" -o "$pk.tmp.h5" --json >/dev/null
        how="packed"
      else
        "$bin" relax "$prev" --pressure "$p" -o "$pk.tmp.h5" --json >/dev/null
        how="relaxed from $prev"
      fi
      mv "$pk.tmp.h5" "$pk"
      echo "  made $pk ($((SECONDS - t0)) s, $how)"
    fi
    prev=$pk
    for b in 1 0; do
      rj=$work/rheo-N$n-p$p-s$s-b$b.json
      if [ ! -s "$rj" ] || [ "${RHEO_FORCE:-0}" = 1 ]; then
        # a packing with G_static < 0 (stable at fixed cell, unstable at fixed shear stress)
        # still gives a report (direct method); fit_rheology.py leaves it out and says so
        "$bin" rheology "$pk" --damping contact --beta "$b" --omega 1e-8:1e2:201 --json -o "$rj.tmp" \
          >/dev/null 2>"$rj.err" || { cat "$rj.err" >&2; exit 1; }
        rm -f "$rj.err"
        mv "$rj.tmp" "$rj"
      fi
      "$py" -c 'import json,sys; r=json.load(open(sys.argv[1])); r["p_target"]=float(sys.argv[2]); r["seed"]=int(sys.argv[3]); print(json.dumps(r))' \
        "$rj" "$p" "$s" >>"$results.tmp"
    done
  done
done
mv "$results.tmp" "$results"
echo "validate-rheology: packings and sweeps ready ($((SECONDS - t_start)) s); results in $results"
"$py" "$here/fit_rheology.py" "$results" | tee "$work/fit-N$n.txt"
