#!/usr/bin/env bash
# The report of `marginal pack --json` describes the file it wrote: the pressure, stress,
# energy, max |force|, contacts, rattlers, z and phi recomputed from scratch from the file
# (by tests/cli/h5check.py: h5py + numpy, all pairs, no marginal code) agree with the
# report, and `marginal info` on the file reproduces the report exactly. Both for HDF5 and
# text outputs, fixed packing fraction and target pressure (both routes).
# Usage: test_report.sh path/to/marginal [source-dir]
set -euo pipefail
bin=$(realpath "$1")
src=$(realpath "${2:-$(dirname "$0")/../..}")
py=/usr/bin/python3
check=$src/tests/cli/h5check.py
work=$(mktemp -d "${TMPDIR:-/tmp}/marginal-test-report.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"

# jq-free JSON field access
field() { $py -c 'import json,sys; v=json.load(open(sys.argv[1]))[sys.argv[2]]; print(repr(v) if isinstance(v,float) else json.dumps(v))' "$1" "$2"; }

run_case() {
    local name=$1
    shift
    "$bin" pack "$@" --json -o "$name" >"$name.report.json"
    $py "$check" recompute "$name" "$name.report.json"
    "$bin" info "$name" --json >"$name.info.json"
    local keys="n n_rattlers phi pressure stress z n_contacts energy max_force volume cell"
    case "$name" in *.h5) keys="$keys iterations" ;; esac  # only HDF5 files keep the iteration count
    for k in $keys; do
        [ "$(field "$name.report.json" $k)" = "$(field "$name.info.json" $k)" ] ||
            { echo "FAIL: $name: '$k' differs between pack report and info: $(field "$name.report.json" $k) vs $(field "$name.info.json" $k)" >&2; exit 1; }
    done
    $py - "$name.report.json" "$@" <<'PY'
import json, sys
rep = json.load(open(sys.argv[1]))
args = sys.argv[2:]
for key in ("n", "n_rattlers", "phi", "pressure", "stress", "z", "n_contacts", "energy", "max_force",
            "iterations", "seconds"):
    assert key in rep, f"--json report lacks '{key}'"
assert rep["max_force"] < 1e-10, f"max_force {rep['max_force']} not below the default tolerance 1e-10"
if "--pressure" in args:
    target = float(args[args.index("--pressure") + 1])
    assert abs(rep["pressure"] - target) <= 1e-3 * target, f"pressure {rep['pressure']} misses target {target}"
print(f"report ok: p = {rep['pressure']:.6e}, max_force = {rep['max_force']:.2e}, iterations = {rep['iterations']}")
PY
}

run_case fixed.h5 --n 64 --phi 0.88 --seed 4
run_case fixed.txt --n 64 --phi 0.88 --seed 4
run_case cellroute.h5 --n 64 --pressure 1e-2 --seed 5
run_case steps.txt --n 64 --pressure 1e-2 --seed 6 --route steps
$py "$check" schema fixed.h5
$py "$check" schema cellroute.h5
# text and HDF5 outputs of the same run hold the same system, bit for bit
$py "$check" same-system fixed.h5 fixed.txt
echo "test_report: ok"
