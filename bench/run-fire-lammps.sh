#!/usr/bin/env bash
# FIRE benchmark, marginal versus LAMMPS (issue 2; method and numbers in docs/bench-fire.md).
# From one random start (N = 4096 and 16384, phi = 0.86, seed 1) both codes minimize to
# max |force component| < 1e-10 with classic FIRE and the same parameters; LAMMPS (Debian's,
# serial) uses gran/hooke (the faster exact stand-in for harmonic contacts); both final states
# are re-judged by `marginal info`. Prints a table with wall and CPU seconds, iterations,
# energies, per-iteration cost and the speed-ups with the core counts.
# Usage: bench/run-fire-lammps.sh BUILD_DIR
# Environment (optional):
#   FIRE_BENCH_N        sizes, default "4096 16384"
#   FIRE_BENCH_THREADS  marginal's OpenMP thread counts, default "1" (same core as serial LAMMPS);
#                       "1,2p" adds 2 threads with OMP_WAIT_POLICY=passive, "2" with the default
#                       (spinning) policy, which collapses on an oversubscribed machine
#   FIRE_BENCH_REPEAT   timed runs per configuration, the fastest kept, default 3
#   FIRE_BENCH_VARIANTS marginal runs, default "newton,no-newton"; add fire2 for --fire2
#   FIRE_BENCH_FIRE     LAMMPS FIRE flavours, default "classic"; "classic,fire2" adds FIRE 2.0
#   FIRE_BENCH_PAIRS    LAMMPS pair styles, default "hooke"; "hooke,nm" adds the nm/cut stand-in
#   FIRE_BENCH_SEEDS    e.g. "1 2 3 4 5 6 7 8": also an ensemble of starts at N = FIRE_BENCH_SEEDS_N
#                       (default 1024), classic FIRE and FIRE 2.0 in both codes, reported as
#                       iteration-count statistics (one seed's iteration count is not a measure)
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
marginal=$(cd "$build" && pwd)/bin/marginal
lmp=$(command -v lmp || command -v lmp_serial || true)
if [ -z "$lmp" ]; then
  echo "run-fire-lammps: no LAMMPS executable (lmp) on PATH; install the Debian package lammps" >&2
  exit 1
fi
[ -x "$marginal" ] || { echo "run-fire-lammps: $marginal not found (build first)" >&2; exit 1; }
out="$here/results/fire-lammps"
mkdir -p "$out/seeds"
# single-core streaming bandwidth, for the bandwidth bound of a FIRE step
c++ -O3 -o "$build/bench-fire-bandwidth" "$here/lammps/bandwidth.cpp"
"$build/bench-fire-bandwidth" > "$out/bandwidth.txt"
files=()
for n in ${FIRE_BENCH_N:-4096 16384}; do
  /usr/bin/python3 "$here/lammps/fire_bench.py" --marginal "$marginal" --lmp "$lmp" --n "$n" \
    --threads "${FIRE_BENCH_THREADS:-1}" --variants "${FIRE_BENCH_VARIANTS:-newton,no-newton}" \
    --lammps-pairs "${FIRE_BENCH_PAIRS:-hooke}" --lammps-fire "${FIRE_BENCH_FIRE:-classic}" \
    --repeat "${FIRE_BENCH_REPEAT:-3}" --workdir "$out/n$n" > "$out/n$n.txt"
  files+=("$out/n$n/results.json")
done
echo "FIRE to max |F| < 1e-10: marginal relax vs LAMMPS min_style fire (serial); results in $out"
/usr/bin/python3 "$here/lammps/fire_bench.py" report --bandwidth "$out/bandwidth.txt" "${files[@]}"
if [ -n "${FIRE_BENCH_SEEDS:-}" ]; then
  sn=${FIRE_BENCH_SEEDS_N:-1024}
  seedfiles=()
  for s in $FIRE_BENCH_SEEDS; do
    /usr/bin/python3 "$here/lammps/fire_bench.py" --marginal "$marginal" --lmp "$lmp" --n "$sn" --seed "$s" \
      --threads 1 --variants no-newton,fire2 --lammps-pairs hooke --lammps-fire classic,fire2 \
      --workdir "$out/seeds/n$sn-s$s" > "$out/seeds/n$sn-s$s.txt"
    seedfiles+=("$out/seeds/n$sn-s$s/results.json")
  done
  /usr/bin/python3 "$here/lammps/fire_bench.py" stats "${seedfiles[@]}"
fi
