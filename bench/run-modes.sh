#!/usr/bin/env bash
# Benchmarks of the modes area (issue 4). Usage: bench/run-modes.sh [BUILD_DIR]
# 1. Dense: the N = 1024 PD network of a p = 1e-3 packing (`marginal network pd`; without
#    that verb the packing without pre-stress, which is the same matrix). marginal's LAPACK
#    route (bench_modes_dense: LAPACKE dsyevd / dsyevr) vs numpy.linalg.eigh (dsyevd) on
#    the very same matrix (.npy), same OpenBLAS, same thread count; modes per second,
#    best of BENCH_REPEAT runs, ratio marginal / numpy. Then `marginal modes` end to end.
# 2. Large: an N = 65536 packing (p = 1e-4 if bench/results/p65536.h5 exists, else a relaxed
#    tiling at p ~ 8e-3, see below): `marginal modes --method lanczos`: the lowest 20 modes,
#    D Lambda^2 by Lanczos from K_p,gamma and the DOS by stochastic Lanczos quadrature,
#    with their time and error estimates (goal <= 30 s each on 2 cores).
# Environment: BENCH_REPEAT (3), BENCH_THREADS (nproc), BENCH_MODES_PACKING (packing of part 2),
# BENCH_MODES_LARGE=0 to skip part 2.
# Results: bench/results/modes-*.json and a summary on stdout.
set -euo pipefail
build=${1:-build}
bin=$build/bin
res=bench/results
mkdir -p "$res"
repeat=${BENCH_REPEAT:-3}
threads=${BENCH_THREADS:-$(nproc)}
export OPENBLAS_NUM_THREADS=$threads OMP_NUM_THREADS=$threads
for exe in marginal bench_modes_dense; do
  [ -x "$bin/$exe" ] || { echo "run-modes: $bin/$exe missing (cmake --build $build)" >&2; exit 1; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "cores: $(nproc); threads: $threads; load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "BLAS/LAPACK of marginal: $(ldd "$bin/bench_modes_dense" | grep -E 'openblas|lapack' | awk '{print $3}' | xargs -n1 readlink -f | xargs)"

# ---------------------------------------------------------------- 1. dense
p1024=$res/modes-p1024.h5
if [ ! -s "$p1024" ]; then
  echo "making $p1024: marginal pack --n 1024 --pressure 1e-3 --seed 1"
  "$bin/marginal" pack --n 1024 --pressure 1e-3 --seed 1 -o "$p1024" > /dev/null
fi
net=$res/modes-pd1024.txt
prestress=()
if "$bin/marginal" network pd --help > /dev/null 2>&1; then
  "$bin/marginal" network pd "$p1024" -o "$net" > /dev/null
  system=$net
else
  echo "(no 'marginal network pd': using the packing without pre-stress, the same matrix)"
  system=$p1024
  prestress=(--no-prestress)
fi
echo "== dense: $system, best of $repeat rounds (marginal and numpy alternate, so both see the same load)"
"$bin/bench_modes_dense" "$system" "${prestress[@]}" --repeat 1 --npy "$tmp/K.npy" --eigenvalues "$tmp/ev.bin" \
  > /dev/null
: > "$res/modes-dense-marginal.jsonl"
: > "$res/modes-dense-numpy.jsonl"
for round in $(seq "$repeat"); do
  "$bin/bench_modes_dense" "$system" "${prestress[@]}" --repeat 1 >> "$res/modes-dense-marginal.jsonl"
  /usr/bin/python3 bench/modes/numpy_eigh.py "$tmp/K.npy" "$tmp/ev.bin" 1 >> "$res/modes-dense-numpy.jsonl"
done
/usr/bin/time -f "%e %M" -o "$tmp/time" "$bin/marginal" modes "$system" "${prestress[@]}" --json \
  > "$res/modes-dense-cli.json"
/usr/bin/python3 - "$res" "$tmp/time" "$threads" <<'EOF'
import json, sys
res, tfile, threads = sys.argv[1], sys.argv[2], sys.argv[3]
ms = [json.loads(l) for l in open(f"{res}/modes-dense-marginal.jsonl")]
ns = [json.loads(l) for l in open(f"{res}/modes-dense-numpy.jsonl")]
m, n = ms[0], ns[0]
for d in ("dsyevd", "dsyevr"):
    m[d]["seconds"] = [x[d]["seconds_min"] for x in ms]
    m[d]["seconds_min"] = min(m[d]["seconds"])
    m[d]["modes_per_second"] = m["n"] / m[d]["seconds_min"]
n["seconds"] = [x["seconds_min"] for x in ns]
n["seconds_min"] = min(n["seconds"])
n["modes_per_second"] = n["n"] / n["seconds_min"]
json.dump({"marginal": m, "numpy": n}, open(f"{res}/modes-dense.json", "w"), indent=1)
c = json.load(open(f"{res}/modes-dense-cli.json"))
wall, rss = open(tfile).read().split()
print(f"  matrix: n = {m['n']} DOFs ({m['n_active']} nodes), {threads} threads")
for d in ("dsyevd", "dsyevr"):
    print(f"  marginal {d}: {m[d]['seconds_min']:.3f} s  {m[d]['modes_per_second']:.0f} modes/s  "
          f"(workspace {m[d]['workspace_bytes'] / 2**20:.0f} MB; rounds {', '.join(f'{x:.2f}' for x in m[d]['seconds'])} s)")
print(f"  numpy {n['numpy']} eigh: {n['seconds_min']:.3f} s  {n['modes_per_second']:.0f} modes/s  "
      f"(rounds {', '.join(f'{x:.2f}' for x in n['seconds'])} s) "
      f"(max |eigenvalue difference| / max = {n['max_eigenvalue_deviation_rel']:.1e})")
print(f"  ratio (modes/s) marginal dsyevd / numpy eigh = {m['dsyevd']['modes_per_second'] / n['modes_per_second']:.2f}")
print(f"  numpy BLAS: {json.dumps(n['blas'])}")
s = c["sum_rules"]["simple_shear"]
print(f"  marginal modes (CLI, all observables + extended sum rule): {float(wall):.2f} s wall, peak {int(rss) / 1024:.0f} MB; "
      f"eigen {c['timings']['eigen']:.2f} s, extended {c['timings']['extended']:.2f} s; "
      f"G modes/direct - 1 = {s['rel_err_modes']:.1e}, extended {s['rel_err_extended']:.1e}")
EOF

echo "  load average now: $(cut -d' ' -f1-3 /proc/loadavg)"

# ---------------------------------------------------------------- 2. large
[ "${BENCH_MODES_LARGE:-1}" = 0 ] && exit 0
# The packing: BENCH_MODES_PACKING, else bench/results/p65536.h5 (N = 65536, p = 1e-4, made
# by bench/run-elasticity.sh with BENCH_MAKE_P65536=1), else the stand-in
# bench/results/p65536-tiled-relaxed.h5: the N = 16384, phi = 0.86 packing of the
# elasticity benchmark tiled 2 x 2, every particle displaced by up to +-0.1 d (seed 1,
# bench/modes/tile_packing.py) and relaxed at fixed cell (FIRE + Newton). That is a genuine
# N = 65536 jammed packing (not a periodic copy), at p ~ 8e-3 instead of 1e-4; making it
# took 2250 s on the 2 shared cores, so it is made only if missing.
packing=${BENCH_MODES_PACKING:-}
if [ -z "$packing" ]; then
  if [ -s "$res/p65536.h5" ]; then
    packing=$res/p65536.h5
  else
    packing=$res/p65536-tiled-relaxed.h5
    if [ ! -s "$packing" ]; then
      base=$res/n16384-phi086.h5
      if [ ! -s "$base" ]; then
        echo "making $base: marginal pack --n 16384 --phi 0.86 --seed 1"
        "$bin/marginal" pack --n 16384 --phi 0.86 --seed 1 -o "$base" > /dev/null
      fi
      echo "making $packing: 2 x 2 tiling of $base, displaced by +-0.1, relaxed (tens of minutes)"
      /usr/bin/python3 bench/modes/tile_packing.py "$base" 2 0.1 1 "$tmp/tiled.txt"
      "$bin/marginal" relax "$tmp/tiled.txt" -o "$packing" --json > "$res/p65536-tiled-relaxed.json"
    fi
  fi
fi
echo "== large: $packing, --method lanczos --k 20"
"$bin/marginal" info "$packing" --json > "$tmp/info.json"
/usr/bin/time -f "%e %M" -o "$tmp/time" "$bin/marginal" modes "$packing" --method lanczos --k 20 --json \
  > "$res/modes-65536.json"
/usr/bin/python3 - "$res" "$tmp/time" "$tmp/info.json" <<'EOF'
import json, sys
import numpy as np
res, tfile = sys.argv[1], sys.argv[2]
r = json.load(open(f"{res}/modes-65536.json"))
info = json.load(open(sys.argv[3]))
wall, rss = open(tfile).read().split()
t, lz = r["timings"], r["lanczos"]
print(f"  N = {r['n']} ({r['n_active']} active, {r['n_dofs']} DOFs), {r['n_contacts']} contacts, "
      f"p = {info['pressure']:.3g}, phi = {info['phi']:.4f}; "
      f"total {float(wall):.1f} s wall, peak {int(rss) / 1024:.0f} MB")
print(f"  lowest {lz['k']} modes (shift-invert, sigma = {lz['sigma']}): {t['lowest_modes']:.1f} s, "
      f"{lz['solves']} solves, residual {lz['residual']:.1e}; omega_1 = {r['omega'][0]:.6g}")
s = r["sum_rules"]["simple_shear"]
lo, hi = s["from_modes_bounds"]
print(f"  D Lambda^2 by Lanczos ({lz['measure_steps']} steps, reorth {lz['reorthogonalized']}): "
      f"{t['dlambda2_lanczos']:.1f} s; G bracket [{lo:.6g}, {hi:.6g}] vs direct {s['direct']:.6g} "
      f"(rel. width {(hi - lo) / s['direct']:.1e})")
for key, label, onK, onInv in [("dlambda2", "D Lambda^2", "dlambda2_lanczos", "dlambda2_lanczos_inverse"),
                               ("dos", "DOS (SLQ)", "dos_slq", "dos_slq_inverse")]:
    d = r[key]
    rho, err, ok = np.array(d["density"]), np.array(d["error"]), np.array(d["resolved"])
    sel = ok & (rho > 0)
    relerr = err[sel] / rho[sel]
    e = np.array(d["edges"])
    print(f"  {label}: {t[onK] + t[onInv]:.1f} s (K {t[onK]:.1f} s + K^+ {t[onInv]:.1f} s); resolution of the K rule "
          f"d omega = {d['resolution']:.3g}; {sel.sum()} of {len(rho)} bins resolved and non-empty, relative error "
          f"median {np.median(relerr):.2g}, max {relerr.max():.2g}; bins with relative error <= 0.25: "
          f"{(relerr <= 0.25).sum()} (omega {e[:-1][sel][relerr <= 0.25].min():.3g} .. {e[1:][sel][relerr <= 0.25].max():.3g})")
print(f"  direct Schur complement (CHOLMOD): {t['direct']:.1f} s")
EOF
