#!/usr/bin/env bash
# Benchmark of the exact elasticity tensor (issue 3; docs/bench-elasticity.md). Usage:
#   bench/run-elasticity.sh [BUILD_DIR]
# 1. An N = 65536 packing timed by marginal (CHOLMOD) and by Eigen SimplicialLDLT on the
#    same K_pp in one program, C equal to 1e-10 asserted; which BLAS is linked. The packing
#    is bench/results/p65536.h5 (p = 1e-4) if it exists (BENCH_MAKE_P65536=1 makes it with
#    `marginal pack`: hours on a loaded 2-core machine), else a 2 x 2 tiling of an
#    N = 16384 packing at fixed phi = 0.86 (bench/results/n16384-phi086.h5).
# 2. Size sweep: k x k tilings of the N = 16384 packing (a tiling is an exact equilibrium
#    with the tile's contact structure and, when it stays stable, the tile's C: checked),
#    each in its own process under /usr/bin/time -v for the peak memory, until the moduli
#    take more than 60 s.
# Environment: BENCH_PACKING (the packing of part 1), BENCH_BASE (the tile of part 2),
# BENCH_REPEAT (3), BENCH_TILES ("2 4 6 8 10"), BENCH_SWEEP=0 to skip the sweep,
# BENCH_LIMIT_S (60).
set -euo pipefail
build=${1:-build}
bin=$build/bin
drv=$bin/bench_elasticity
[ -x "$drv" ] || { echo "run-elasticity: $drv missing (cmake --build $build --target bench_elasticity)" >&2; exit 1; }
[ -x "$bin/marginal" ] || { echo "run-elasticity: $bin/marginal missing" >&2; exit 1; }
mkdir -p bench/results
repeat=${BENCH_REPEAT:-3}
limit=${BENCH_LIMIT_S:-60}

echo "cores: $(nproc); load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "linked libraries (ldd $drv):"
ldd "$drv" | grep -E 'blas|lapack|cholmod|metis|gomp' | sed 's/^/  /'
for l in libblas.so.3 liblapack.so.3; do
  f=$(ldconfig -p | awk -v l="$l" '$1 == l && /x86-64/ && !found {print $NF; found = 1}')
  [ -n "$f" ] && echo "  $l -> $(readlink -f "$f")"
done

# The N = 16384 fixed-phi = 0.86 packing that stands in when no N = 65536, p = 1e-4
# packing can be made (see docs/bench-elasticity.md), and the base of the size sweep.
base=${BENCH_BASE:-bench/results/n16384-phi086.h5}
make_base() {
  if [ ! -s "$base" ]; then
    echo "making $base: marginal pack --n 16384 --phi 0.86 --seed 1"
    "$bin/marginal" pack --n 16384 --phi 0.86 --seed 1 -o "$base" --json >/dev/null
  fi
}
if [ -n "${BENCH_PACKING:-}" ]; then
  packing=$BENCH_PACKING
elif [ -s bench/results/p65536.h5 ]; then
  packing=bench/results/p65536.h5
elif [ "${BENCH_MAKE_P65536:-0}" = 1 ]; then
  packing=bench/results/p65536.h5
  echo "making $packing: marginal pack --n 65536 --pressure 1e-4 --seed 1"
  /usr/bin/time -f "pack: %e s wall, %M KiB peak" \
    "$bin/marginal" pack --n 65536 --pressure 1e-4 --seed 1 -o "$packing" --json >bench/results/p65536-pack.json
else
  # a 2 x 2 tiling of the N = 16384 packing: N = 65536, an exact equilibrium
  make_base
  packing=bench/results/n65536-phi086-tiled.h5
  [ -s "$packing" ] || "$drv" tile "$base" --k 2 -o "$packing"
  echo "no bench/results/p65536.h5 (BENCH_MAKE_P65536=1 makes it): using $packing, a 2 x 2 tiling of $base"
fi

# Both with the default threads (OpenBLAS: one per core) and single-threaded: on a shared,
# oversubscribed machine OpenBLAS's spinning threads can be much slower than one thread.
echo "== CHOLMOD vs Eigen SimplicialLDLT on $packing (repeat $repeat, default threads)"
"$drv" compare "$packing" --repeat "$repeat" | tee bench/results/elasticity-compare.txt
echo "== the same, single-threaded (OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1)"
OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 "$drv" compare "$packing" --repeat "$repeat" |
  tee bench/results/elasticity-compare-1thread.txt

[ "${BENCH_SWEEP:-1}" = 0 ] && exit 0
make_base
echo "== size sweep: k x k tilings of $base, limit $limit s"
printf "%9s %10s %7s %9s %9s %9s %9s %8s %10s\n" N DOFs order flops GF/s moduli_s total_s RSS_GiB dC_vs_tile
: >bench/results/elasticity-sweep.jsonl
for k in ${BENCH_TILES:-2 4 6 8 10}; do
  log=$(mktemp)
  rc=0
  /usr/bin/time -v "$drv" moduli "$base" --tile "$k" --expect-from "$base" >"$log.out" 2>"$log" || rc=$?
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.2f", $2 / 1048576}' "$log")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$log")
  if [ $rc -ne 0 ]; then
    echo "k = $k: exit $rc"; cat "$log.out" "$log"; rm -f "$log" "$log.out"; exit 1
  fi
  /usr/bin/python3 - "$log.out" "$rss" "$wall" <<'EOF' | tee -a bench/results/elasticity-sweep.jsonl >/dev/null
import json, sys
r = json.loads(open(sys.argv[1]).read())
r["time_v_peak_rss_gib"] = float(sys.argv[2])
r["time_v_wall"] = sys.argv[3]
print(json.dumps(r))
EOF
  /usr/bin/python3 - bench/results/elasticity-sweep.jsonl <<'EOF'
import json, sys
r = [json.loads(l) for l in open(sys.argv[1])][-1]
print(f"{r['n']:9d} {r['n_dofs']:10d} {r['cholmod_ordering']:>7} {r['cholmod_flops']:9.3g} "
      f"{r['cholmod_gflops_per_s']:9.2f} {r['elasticity_seconds']:9.2f} {r['total_seconds']:9.2f} "
      f"{r['time_v_peak_rss_gib']:8.2f} {r.get('max_rel_diff_C_vs_tile', float('nan')):10.2e}")
EOF
  read -r secs nsys < <(/usr/bin/python3 -c "import json,sys; r = json.loads(open(sys.argv[1]).read()); print(r['total_seconds'], r['n'])" "$log.out")
  rm -f "$log" "$log.out"
  if /usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > float(sys.argv[2]) else 1)" "$secs" "$limit"; then
    echo "N = $nsys took $secs s > $limit s: sweep stopped"
    break
  fi
done
