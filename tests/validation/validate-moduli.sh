#!/usr/bin/env bash
# Validation of exact linear elasticity (issue 3; make validate). Usage:
#   validate-moduli.sh [BIN]        BIN = path to the marginal binary (default build/bin/marginal)
#
# 1. Jammed packings: N = 1024 harmonic disks, 10 seeds, pressures 1e-2 .. 1e-4. Each seed
#    is packed at the highest pressure from random positions and then decompressed step by
#    step (`marginal relax --pressure`), each stage starting from the previous equilibrium
#    (the thesis's protocol of small steps with re-minimization). Expect G ~ p^a with
#    a in [0.4, 0.6] and K finite as p -> 0.
# 2. RC networks: packings at p = 0.1 (z ~ 6), turned into unstressed networks and cut
#    with the bias of SPEC 2.2 (`marginal network rc IN --z Z --seed S`) to z = 4.1 .. 5.
#    Expect G ~ dz^b with b in [0.9, 1.3].
# The moduli come from `marginal moduli IN --json` (keys G, K, z, floppy, pressure, n,
# n_rattlers). Until that verb exists, packings fall back to the benchmark driver
# bench_elasticity (same library call) and the RC part is reported as not run (FAIL).
# The fits and PASS/FAIL lines are printed by fit_moduli.py; the exit status is non-zero
# on any FAIL. Packings are cached in the work directory, so a rerun only recomputes moduli.
#
# Environment (for quick runs): MODULI_N (1024), MODULI_SEEDS (10), MODULI_PRESSURES
# ("1e-2 3.16e-3 1e-3 3.16e-4 1e-4", decreasing), MODULI_RC_Z ("4.1 4.2 4.4 4.7 5.0"),
# MODULI_RC_SEEDS (5), MODULI_RC_PRESSURE (0.1), MODULI_WORK (work directory, default
# <build dir>/validate-moduli).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-build/bin/marginal}
[ -x "$bin" ] || { echo "validate-moduli: $bin: not an executable (build first)" >&2; exit 1; }
bindir=$(cd "$(dirname "$bin")" && pwd)
n=${MODULI_N:-1024}
seeds=${MODULI_SEEDS:-10}
pressures=${MODULI_PRESSURES:-"1e-2 3.16e-3 1e-3 3.16e-4 1e-4"}
rc_z=${MODULI_RC_Z:-"4.1 4.2 4.4 4.7 5.0"}
rc_seeds=${MODULI_RC_SEEDS:-5}
rc_p=${MODULI_RC_PRESSURE:-0.1}
work=${MODULI_WORK:-$bindir/../validate-moduli}
mkdir -p "$work"
py=/usr/bin/python3
results=$work/results.jsonl
: >"$results.tmp"

# moduli FILE: one JSON line on stdout; exit status 0 (rigid) or 4 (floppy) accepted.
if "$bin" moduli --help >/dev/null 2>&1; then
  moduli() { "$bin" moduli "$1" --json; }
  echo "moduli from: $bin moduli --json"
elif [ -x "$bindir/bench_elasticity" ]; then
  moduli() { "$bindir/bench_elasticity" moduli "$1"; }
  echo "moduli from: $bindir/bench_elasticity moduli (fallback: \`marginal moduli\` not available)"
else
  echo "validate-moduli: neither '$bin moduli' nor $bindir/bench_elasticity exists" >&2
  exit 1
fi
record() {  # record KIND-FIELDS-JSON FILE: append moduli of FILE with extra fields
  local extra=$1 file=$2 out rc=0
  out=$(moduli "$file") || rc=$?
  if [ $rc -ne 0 ] && [ $rc -ne 4 ]; then
    echo "validate-moduli: moduli of $file failed (exit $rc)" >&2
    return 1
  fi
  "$py" -c 'import json,sys; r=json.loads(sys.argv[1]); r.update(json.loads(sys.argv[2])); print(json.dumps(r))' \
    "$out" "$extra" >>"$results.tmp"
}

t0=$(date +%s)
# ---------------------------------------------------------------- packings, G(p), K(p)
for s in $(seq 1 "$seeds"); do
  prev=""
  for p in $pressures; do
    f=$work/pack-n$n-s$s-p$p.h5
    if [ ! -s "$f" ]; then
      if [ -z "$prev" ]; then
        "$bin" pack --n "$n" --pressure "$p" --seed "$s" -o "$f" --json >/dev/null
      else
        "$bin" relax "$prev" --pressure "$p" -o "$f" --json >/dev/null
      fi
    fi
    record "{\"kind\": \"packing\", \"p_target\": $p, \"seed\": $s}" "$f"
    prev=$f
  done
  echo "  packings: seed $s done ($(( $(date +%s) - t0 )) s)"
done

# ---------------------------------------------------------------- RC networks, G(dz)
if "$bin" network rc --help >/dev/null 2>&1; then
  for s in $(seq 1 "$rc_seeds"); do
    src=$work/pack-n$n-s$s-p$rc_p.h5
    [ -s "$src" ] || "$bin" pack --n "$n" --pressure "$rc_p" --seed "$s" -o "$src" --json >/dev/null
    for z in $rc_z; do
      f=$work/rc-n$n-s$s-z$z.h5
      [ -s "$f" ] || "$bin" network rc "$src" --z "$z" --seed "$s" -o "$f" >/dev/null
      record "{\"kind\": \"rc\", \"z_target\": $z, \"seed\": $s}" "$f"
    done
    echo "  RC networks: seed $s done ($(( $(date +%s) - t0 )) s)"
  done
  rc_status=0
else
  echo "FAIL: RC networks not run: '$bin network rc' is not available"
  rc_status=1
fi

mv "$results.tmp" "$results"
echo "records: $results ($(wc -l <"$results") systems, $(( $(date +%s) - t0 )) s)"
fit_status=0
"$py" "$here/fit_moduli.py" "$results" || fit_status=$?
[ $fit_status -eq 0 ] && [ $rc_status -eq 0 ]
