#!/usr/bin/env bash
# Benchmark of the exact elasticity tensor (issue 3; docs/bench-elasticity.md). Usage:
#   bench/run-elasticity.sh [BUILD_DIR]
# 1. The N = 65536, p = 1e-4 packing (cached in bench/results/p65536.h5; made with
#    `marginal pack` if missing) timed by marginal (CHOLMOD) and by Eigen SimplicialLDLT on
#    the same K_pp in one program, C equal to 1e-10 asserted; which BLAS is linked.
# 2. Size sweep: k x k tilings of a relaxed N = 4096, p = 1e-4 packing (a tiling is an
#    exact equilibrium with the tile's contact structure and the tile's moduli), each in
#    its own process under /usr/bin/time -v for the peak memory, until the moduli take
#    more than 60 s.
# Environment: BENCH_PACKING (use this packing instead of bench/results/p65536.h5),
# BENCH_REPEAT (3), BENCH_TILES ("4 8 12 16 20"), BENCH_SWEEP=0 to skip the sweep,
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
  f=$(ldconfig -p | awk -v l="$l" '$1 == l && /x86-64/ {print $NF; exit}')
  [ -n "$f" ] && echo "  $l -> $(readlink -f "$f")"
done

packing=${BENCH_PACKING:-bench/results/p65536.h5}
if [ ! -s "$packing" ]; then
  echo "making $packing: marginal pack --n 65536 --pressure 1e-4 --seed 1"
  /usr/bin/time -f "pack: %e s wall, %M KiB peak" \
    "$bin/marginal" pack --n 65536 --pressure 1e-4 --seed 1 -o "$packing" --json >bench/results/p65536-pack.json
fi

echo "== CHOLMOD vs Eigen SimplicialLDLT on $packing (repeat $repeat)"
"$drv" compare "$packing" --repeat "$repeat" | tee bench/results/elasticity-compare.txt
"$drv" compare "$packing" --repeat 1 --json >bench/results/elasticity-compare.json

[ "${BENCH_SWEEP:-1}" = 0 ] && exit 0
base=bench/results/p4096.h5
if [ ! -s "$base" ]; then
  echo "making $base: marginal pack --n 4096 --pressure 1e-4 --seed 1"
  "$bin/marginal" pack --n 4096 --pressure 1e-4 --seed 1 -o "$base" --json >/dev/null
fi
echo "== size sweep: k x k tilings of $base, limit $limit s"
printf "%9s %10s %7s %9s %9s %9s %9s %8s %10s\n" N DOFs order flops GF/s moduli_s total_s RSS_GiB dC_vs_tile
: >bench/results/elasticity-sweep.jsonl
for k in ${BENCH_TILES:-4 8 12 16 20}; do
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
  secs=$(/usr/bin/python3 -c "import json,sys; print(json.loads(open(sys.argv[1]).read())['total_seconds'])" "$log.out")
  rm -f "$log" "$log.out"
  if /usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > float(sys.argv[2]) else 1)" "$secs" "$limit"; then
    echo "N = $((4096 * k * k)) took $secs s > $limit s: sweep stopped"
    break
  fi
done
