#!/usr/bin/env bash
# Validation of jammed packings near the jamming point (issue 2, `make validate`):
# N = 1024 bidisperse disks, 10 seeds. For each seed a pressure ladder through the CLI
# (all reports from --json): `marginal pack --pressure 1e-2` from a random start, then
# `marginal relax --pressure P` of the previous packing down to P = 3e-3, 1e-3, ..., 1e-5
# (decompression keeps each sample in the basin of its own jamming point, so that
# phi(p) of one sample is a smooth curve with a well-defined phi_J).
# tests/validation/fit_packing.py then checks, printing the fitted numbers and PASS/FAIL:
#   1. phi at p = 1e-5 (seed mean) lies in 0.835 - 0.845;
#   2. z - z_c ~ p^a with a in 0.4 - 0.6 over p = 1e-4 .. 1e-2 (z without rattlers,
#      z_c = 4 - 6/N' the finite-N isostatic value of thesis eq. (1.2), N' non-rattlers);
#   3. p grows linearly with phi - phi_J (per-sample phi_J, exponent in 0.9 - 1.1).
# Exit status non-zero on FAIL.
# Usage: validate-packing.sh [path/to/marginal]
# Environment: N (1024), SEEDS ("1 2 ... 10"), JOBS (2 parallel seeds, one thread each),
#              OUT (directory for packings and reports; default out/validate/packing).
set -euo pipefail
bin=$(realpath "${1:-build/bin/marginal}")
here=$(cd "$(dirname "$0")" && pwd)
N=${N:-1024}
SEEDS=${SEEDS:-"1 2 3 4 5 6 7 8 9 10"}
JOBS=${JOBS:-2}
OUT=${OUT:-out/validate/packing}
LADDER="1e-2 3e-3 1e-3 3e-4 1e-4 3e-5 1e-5"
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
export bin N OUT LADDER

# One seed: the ladder, one JSON report line per pressure in $OUT/seed-S.jsonl.
run_seed() {
    local s=$1 prev="" log=$OUT/seed-$1.jsonl
    : >"$log.tmp"
    for p in $LADDER; do
        local f=$OUT/n$N-seed$s-p$p.h5
        local rc=0
        # /usr/bin/time records the CPU seconds (the machine may be shared: wall time alone misleads)
        if [ -z "$prev" ]; then
            OMP_NUM_THREADS=1 /usr/bin/time -f "%U %S" -o "$f.cpu" \
                "$bin" pack --n "$N" --pressure "$p" --seed "$s" --json -o "$f" >"$f.json" || rc=$?
        else
            OMP_NUM_THREADS=1 /usr/bin/time -f "%U %S" -o "$f.cpu" \
                "$bin" relax "$prev" --pressure "$p" --json -o "$f" >"$f.json" || rc=$?
        fi
        if [ "$rc" -ne 0 ]; then
            echo "seed $s p $p: FAILED with exit status $rc (the fit counts it as missing)" >&2
            break
        fi
        /usr/bin/python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); u,s=map(float,open(sys.argv[4]).read().split()[-2:]); r.update(seed=int(sys.argv[2]), target=float(sys.argv[3]), cpu_seconds=u+s); print(json.dumps(r))' \
            "$f.json" "$s" "$p" "$f.cpu" >>"$log.tmp"
        echo "seed $s p $p: $(cat "$f.json" | head -c 160)..." >&2
        prev=$f
    done
    mv "$log.tmp" "$log"
}
export -f run_seed

start=$(date +%s)
printf '%s\n' $SEEDS | xargs -P "$JOBS" -I{} bash -c 'run_seed {}'
end=$(date +%s)
echo "validate-packing: $(echo $SEEDS | wc -w) seeds x $(echo $LADDER | wc -w) pressures, N = $N, $((end - start)) s wall on $JOBS parallel job(s)"
cat "$OUT"/seed-*.jsonl >"$OUT/all.jsonl"
/usr/bin/python3 "$here/fit_packing.py" "$OUT/all.jsonl"
