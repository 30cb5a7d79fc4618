#!/usr/bin/env bash
# Files are exact and reproducible:
#  - HDF5 -> text -> HDF5 (marginal export) keeps cell, positions, radii (and bonds, angles
#    for networks) bitwise, and the text of a round trip is byte-identical;
#  - the same command with the same seed writes byte-identical files (HDF5 and text), a
#    different seed a different one, with or without huge pages;
#  - h5py (without our code) reads our HDF5 files and finds exactly the numbers of the text
#    export (tests/cli/h5check.py).
# Usage: test_roundtrip.sh path/to/marginal [source-dir]
set -euo pipefail
bin=$(realpath "$1")
src=$(realpath "${2:-$(dirname "$0")/../..}")
ref=$src/../shared/reference-data
py=/usr/bin/python3
check=$src/tests/cli/h5check.py
work=$(mktemp -d "${TMPDIR:-/tmp}/marginal-test-roundtrip.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
die() { echo "FAIL: $*" >&2; exit 1; }

# same seed -> same bytes; different seed -> different bytes
for ext in h5 txt; do
    "$bin" pack --n 64 --pressure 1e-2 --seed 7 -o "a1.$ext" >/dev/null
    "$bin" pack --n 64 --pressure 1e-2 --seed 7 -o "a2.$ext" >/dev/null
    "$bin" pack --n 64 --pressure 1e-2 --seed 8 -o "b.$ext" >/dev/null
    cmp "a1.$ext" "a2.$ext" || die "same seed, different .$ext bytes"
    ! cmp -s "a1.$ext" "b.$ext" || die "different seeds gave identical .$ext files"
done
# the restart with huge pages (glibc.malloc.hugetlb=1, core/HugePages.hpp) changes no byte
MARGINAL_HUGEPAGES=0 "$bin" pack --n 64 --pressure 1e-2 --seed 7 -o a3.txt >/dev/null
cmp a1.txt a3.txt || die "MARGINAL_HUGEPAGES=0 changed the output bytes"
GLIBC_TUNABLES=glibc.malloc.arena_max=2 "$bin" pack --n 64 --pressure 1e-2 --seed 7 -o a4.txt >/dev/null
cmp a1.txt a4.txt || die "another glibc tunable (the restart appends to it) changed the output bytes"
# and the same moduli (CHOLMOD through the advised allocator), to the last bit
for hp in 1 0; do
    MARGINAL_HUGEPAGES=$hp "$bin" moduli "$ref/packing-N256-p1e-4.txt" --json >"moduli-hp$hp.json"
done
$py - moduli-hp1.json moduli-hp0.json <<'PY' || die "MARGINAL_HUGEPAGES=0 changed the moduli"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
for k in ("C", "C_affine", "S", "K", "G", "G_simple_shear", "pressure"):
    assert a[k] == b[k], k
PY
"$bin" pack --n 64 --phi 0.87 --seed 7 --fire2 -o f1.h5 >/dev/null
"$bin" pack --n 64 --phi 0.87 --seed 7 --fire2 -o f2.h5 >/dev/null
cmp f1.h5 f2.h5 || die "same seed, FIRE 2.0: different bytes"

# HDF5 -> text -> HDF5 -> text, for our packing and for the reference systems
roundtrip() {
    local start=$1 tag=$2
    "$bin" export "$start" -o "$tag.1.h5" >/dev/null
    "$bin" export "$tag.1.h5" -o "$tag.2.txt" >/dev/null
    "$bin" export "$tag.2.txt" -o "$tag.3.h5" >/dev/null
    "$bin" export "$tag.3.h5" -o "$tag.4.txt" >/dev/null
    cmp "$tag.2.txt" "$tag.4.txt" || die "$tag: text differs after HDF5 -> text -> HDF5 -> text"
    $py "$check" same-system "$tag.1.h5" "$tag.3.h5"
    $py "$check" compare-text "$tag.3.h5" "$tag.2.txt"
    $py "$check" same-system "$start" "$tag.3.h5"
    $py "$check" schema "$tag.3.h5"
}
roundtrip a1.h5 packing
roundtrip "$ref/packing-N128-p1e-3.txt" ref-packing
roundtrip "$ref/pd-network-N128.txt" pd-network
roundtrip "$ref/triangular-8x8.txt" triangular

# export to HDF5 keeps the provenance of an HDF5 input
"$bin" export a1.h5 -o copy.h5 >/dev/null
$py - a1.h5 copy.h5 <<'PY'
import sys, h5py
a, b = h5py.File(sys.argv[1]), h5py.File(sys.argv[2])
for g in ("parameters", "results"):
    assert a[g].attrs["json"] == b[g].attrs["json"], g
assert int(a["parameters/seed"][()]) == 7
PY
cmp a1.h5 copy.h5 || die "export of an HDF5 file to HDF5 changed its bytes"

# info reads the exported formats' source and LAMMPS / xyz exports are well formed
"$bin" export a1.h5 -o a1.data >/dev/null
"$bin" export a1.h5 -o a1.xyz >/dev/null
grep -q "^64 atoms$" a1.data || die "LAMMPS data file lacks '64 atoms'"
[ "$(head -1 a1.xyz)" = "64" ] || die "xyz first line is not the particle count"
# LAMMPS (if installed) reads the export of an overlapping packing in a strongly tilted cell
# (tilt 0.7 Lx, reduced to -0.3 Lx by the export) and finds the same energy and max force
# with its own nm/cut evaluation of the harmonic contact (bench/lammps/in.energy).
if command -v lmp >/dev/null; then
    L=$(awk '/^cell/ {print $2}' "$ref/packing-N64-p1e-2.txt")
    awk -v L="$L" '/^cell/ {printf "cell %.17g %.17g 0 %.17g\n", L, 0.7 * L, L; next} {print}' \
        "$ref/packing-N64-p1e-2.txt" >tilted.txt
    "$bin" export tilted.txt -o tilted.data >/dev/null
    "$bin" info tilted.txt --json >tilted.json
    lmp -log none -var dir "$src/bench/lammps" -var data "$work/tilted.data" -in "$src/bench/lammps/in.energy" \
        >lammps.out 2>&1 || die "LAMMPS could not read the export: $(tail -3 lammps.out)"
    $py - tilted.json lammps.out <<'PY'
import json, re, sys
ours = json.load(open(sys.argv[1]))
m = re.search(r"RESULT energy (\S+) max_fx (\S+) max_fy (\S+)", open(sys.argv[2]).read())
assert m, "no RESULT line from LAMMPS"
e, fx, fy = map(float, m.groups())
assert ours["energy"] > 1e-3, ours["energy"]
assert abs(e - ours["energy"]) <= 1e-10 * ours["energy"], f"energy: LAMMPS {e!r}, marginal {ours['energy']!r}"
assert abs(max(fx, fy) - ours["max_force"]) <= 1e-10 * ours["max_force"], f"max force: LAMMPS {max(fx, fy)!r}, marginal {ours['max_force']!r}"
print(f"LAMMPS agrees on the tilted-cell export: energy {e:.15e} (marginal {ours['energy']:.15e}), max force {max(fx, fy):.6e}")
PY
else
    echo "lmp not installed: LAMMPS read-back check skipped"
fi
echo "test_roundtrip: ok"
