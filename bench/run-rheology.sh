#!/usr/bin/env bash
# Benchmark of the frequency sweep of G*(omega) (issue 5; docs/bench-rheology.md). Usage:
#   bench/run-rheology.sh [BUILD_DIR]
# One program (bench_rheology) on one K and B: N = 32768 disks at p = 1e-4, balanced
# contact damping (beta = 1) with particle rotations and pre-stress, 100 frequencies
# log-spaced over 1e-8 .. 1e2: marginal's fast method (rational Krylov, real CHOLMOD
# shifts, error bound <= 1e-8) against a per-frequency complex sparse LU with Eigen
# SparseLU (the thesis's method) and with UMFPACK (symbolic analysis shared by the sweep
# in both). Reports times, ratios, the maximum relative difference of G* between the
# methods, the fast method's error estimate and control check, and the core count.
#
# The packing: $BENCH_RHEO_PACKING if set, else bench/results/rheology/p32768.h5 if it
# exists (BENCH_MAKE_P32768=1 makes it with `marginal pack --n 32768 --pressure 1e-4`:
# far too slow on a loaded 2-core machine today), else a documented stand-in. Exact
# tilings of N = 1024 packings at p = 1e-4 are unstable (3 to 33 negative modes for 2 x 2
# to 4 x 8 tilings: the tile is stable only against perturbations with its own period),
# and re-minimizing a displaced 4 x 8 tiling with `marginal relax` ran for 31 minutes
# without finishing today. So:
#   - default: bench/results/rheology/t32768-p1e-3.txt, the exact 4 x 8 tiling of the
#     N = 1024 packing at p = 1e-3, seed 1 (out/validate/rheology/, made if missing),
#     which is stable (no negative modes) and force balanced at p = 1e-3: the pattern and
#     size of an N = 32768 packing (z = 4.2 instead of 4.04 at p = 1e-4);
#   - BENCH_RELAX_P1E4=1: the 4 x 8 tiling of an N = 1024, p = 1e-4 packing, every particle
#     displaced by up to 1e-5 d and re-minimized at fixed cell (a genuine stable packing
#     near p = 1e-4; slow).
# The per-frequency LU baselines cannot run all 100 frequencies here (one complex
# factorization takes minutes on the loaded machine): Eigen SparseLU is timed on
# BENCH_LU_COUNT (2) frequencies, UMFPACK by default on the fast method's 3 control
# solves (BENCH_UMF_COUNT=0; a positive count times that many frequencies instead), both
# extrapolated linearly to 100 (each frequency is one numeric factorization of the same
# pattern). The output says which numbers are extrapolated.
set -euo pipefail
build=${1:-build}
bin=$build/bin
drv=$bin/bench_rheology
[ -x "$drv" ] || { echo "run-rheology: $drv missing (cmake --build $build --target bench_rheology)" >&2; exit 1; }
[ -x "$bin/marginal" ] || { echo "run-rheology: $bin/marginal missing" >&2; exit 1; }
res=bench/results/rheology
mkdir -p "$res"
echo "cores: $(nproc --all); load average: $(cut -d' ' -f1-3 /proc/loadavg)"

# make_tile FILE P SEED: the N = 1024 tile (shared with the validation) unless it exists
make_tile() {
  [ -s "$1" ] && return 0
  mkdir -p "$(dirname "$1")"
  echo "making the tile $1: marginal pack --n 1024 --pressure $2 --seed $3"
  "$bin/marginal" pack --n 1024 --pressure "$2" --seed "$3" -o "$1.tmp.h5" --json >/dev/null
  mv "$1.tmp.h5" "$1"
}
if [ -n "${BENCH_RHEO_PACKING:-}" ]; then
  packing=$BENCH_RHEO_PACKING
elif [ -s "$res/p32768.h5" ]; then
  packing=$res/p32768.h5
elif [ "${BENCH_MAKE_P32768:-0}" = 1 ]; then
  packing=$res/p32768.h5
  echo "making $packing: marginal pack --n 32768 --pressure 1e-4 --seed 1"
  "$bin/marginal" pack --n 32768 --pressure 1e-4 --seed 1 -o "$packing.tmp.h5" --json >"$res/p32768-pack.json"
  mv "$packing.tmp.h5" "$packing"
elif [ "${BENCH_RELAX_P1E4:-0}" = 1 ]; then
  packing=$res/t32768-p1e-4.h5
  if [ ! -s "$packing" ]; then
    tile=out/validate/rheology/packing-N1024-p1e-4-s2.h5
    make_tile "$tile" 1e-4 2
    echo "making $packing: 4 x 8 tiling of $tile, displaced by 1e-5, relaxed at fixed cell"
    /usr/bin/python3 bench/rheology/tile_packing.py "$tile" 4 8 "$res/t32768-start.txt" 1e-5 1
    /usr/bin/time -f "relax: %e s wall, %M KiB peak" \
      "$bin/marginal" relax "$res/t32768-start.txt" -o "$packing.tmp.h5" --json >"$res/t32768-relax.json"
    mv "$packing.tmp.h5" "$packing"
  fi
  echo "no $res/p32768.h5: using the stand-in $packing (relaxed tiling near p = 1e-4)"
else
  packing=$res/t32768-p1e-3.txt
  if [ ! -s "$packing" ]; then
    tile=out/validate/rheology/packing-N1024-p1e-3-s1.h5
    make_tile "$tile" 1e-3 1
    /usr/bin/python3 bench/rheology/tile_packing.py "$tile" 4 8 "$packing.tmp"
    mv "$packing.tmp" "$packing"
  fi
  echo "no $res/p32768.h5 (BENCH_MAKE_P32768=1 makes it): using the stand-in $packing, the exact 4 x 8 tiling" \
    "of an N = 1024 packing at p = 1e-3 (p = 1e-4 tilings are unstable)"
fi
"$bin/marginal" info "$packing" --json | /usr/bin/python3 -c '
import json, sys
r = json.load(sys.stdin)
print("packing {}: N = {}, {} rattlers, p = {:.4e}, z = {:.3f}, max force {:.1e}".format(
    r["input"], r["n"], r["n_rattlers"], r["pressure"], r["z"], r["max_force"]))'

lu=${BENCH_LU_COUNT:-2}
umf=${BENCH_UMF_COUNT:-0}
out=$res/bench-N32768.json
echo "== bench_rheology $packing --damping contact --beta 1 --omega 1e-8:1e2:100 --lu-count $lu --umfpack-count $umf"
"$drv" "$packing" --damping contact --beta 1 --omega 1e-8:1e2:100 --lu-count "$lu" --umfpack-count "$umf" \
  >"$out.tmp"
mv "$out.tmp" "$out"
/usr/bin/python3 - "$out" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
f, u, e = r["fast"], r["umfpack"], r["eigen_sparselu"]
print(f"system: N = {r['n']} ({r['n_rattlers']} rattlers), {r['n_dofs']} dofs ({r['n_rotations']} rotations), "
      f"{r['nnz_upper']} stored entries; {r['frequencies']} frequencies {r['omega_range'][0]:g} .. "
      f"{r['omega_range'][1]:g}; {r['cores']} cores")
print(f"{'method':<34} {'seconds':>10} {'timed':>6} {'ratio to fast':>14} {'max |dG*|/|G*| vs fast':>24}")
print(f"{'fast (rational Krylov)':<34} {f['seconds']:>10.2f} {r['frequencies']:>6} {1.0:>14.1f} "
      f"{'(estimate %.1e)' % f['max_error_estimate']:>24}")
print(f"{'fast + %d direct control solves' % f['control_frequencies']:<34} {f['seconds_with_control']:>10.2f} "
      f"{r['frequencies']:>6} {1.0:>14.1f} {'(check %.1e)' % f['control_max_rel_diff']:>24}")
for name, b, key in [("UMFPACK per frequency", u, "ratio_umfpack_over_fast"),
                     ("Eigen SparseLU per frequency", e, "ratio_sparselu_over_fast")]:
    tag = f" (extrapolated from {b['frequencies_timed']})" if b["extrapolated"] else ""
    print(f"{name:<34} {b['seconds']:>10.2f} {b['frequencies_timed']:>6} {r[key]:>14.1f} "
          f"{b['max_rel_diff_vs_fast']:>24.1e}{tag}")
print(f"Eigen SparseLU vs UMFPACK on the common frequencies: max |dG*|/|G*| = {e['max_rel_diff_vs_umfpack']:.1e}")
print(f"ratios including the control solves: SparseLU / fast {r['ratio_sparselu_over_fast_with_control']:.1f}, "
      f"UMFPACK / fast {r['ratio_umfpack_over_fast_with_control']:.1f}")
print(f"fast method: {f['shifts']} shifts, basis {f['basis']}, factorizations {f['factor_seconds']:.2f} s, "
      f"solves {f['solve_seconds']:.2f} s, nnz(L) {f['nnz_L']:.3g} ({f['ordering']})")
goal = r["ratio_sparselu_over_fast"] >= 30 and e["max_rel_diff_vs_fast"] <= 1e-8 and f["max_error_estimate"] <= 1e-8
print(f"goal (>= 30x vs per-frequency SparseLU at <= 1e-8): {'met' if goal else 'NOT met'}")
print(f"written {sys.argv[1]}")
PY
