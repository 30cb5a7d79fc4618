#!/usr/bin/env bash
# Command-line tests of the linear area (docs/cli-linear.md): `marginal moduli`,
# `marginal hessian` (+ scipy reproduces C), `marginal network pd|rc`, exit statuses and
# --json keys. usage: test_elasticity_cli.sh BIN REFERENCE_DIR SOURCE_DIR
set -euo pipefail
bin=$1; ref=$2; src=$3
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# 1. moduli --json of a reference packing: keys and values against the reference data
"$bin" moduli "$ref/packing-N64-p1e-2.txt" --json > "$tmp/m64.json"
"$bin" moduli "$ref/packing-N64-p1e-2.txt" --json --no-prestress > "$tmp/m64np.json"
$py - "$tmp/m64.json" "$tmp/m64np.json" "$ref/packing-N64-p1e-2.moduli.json" <<'PY' || fail "moduli --json"
import json, sys
a, b, r = (json.load(open(p)) for p in sys.argv[1:4])
need = ["C", "C_affine", "S", "K", "G", "G_simple_shear", "pressure", "z", "n_rattlers", "n_contacts",
        "prestress", "floppy", "n_zero_modes", "seconds", "factor_seconds", "stress", "volume",
        "compliance_residual", "cholesky"]
for j in (a, b):
    missing = [k for k in need if k not in j]
    assert not missing, missing
assert a["prestress"] is True and b["prestress"] is False and not a["floppy"] and a["n_zero_modes"] == 0
for j, k in ((a, "prestress"), (b, "no_prestress")):
    R = r[k]
    for x, y in zip(sum(j["C"], []), sum(R["C"], [])):
        assert abs(x - y) < 1e-8, (k, x, y)
    for key in ("K", "G", "G_simple_shear"):
        assert abs(j[key] - R[key]) < 1e-8, (k, key)
    assert j["compliance_residual"] < 1e-10
    assert j["n_rattlers"] == r["n_rattlers"] and j["n_contacts"] == r["n_contacts"]
assert abs(a["pressure"] - r["p"]) < 1e-12
# a small factor: Best keeps AMD and tries no nested dissection (docs/cli-linear.md)
c = a["cholesky"]
assert c["ordering"] == "amd" and c["flops_amd"] > 0 and c["flops"] == c["flops_amd"], c
assert c["flops_metis"] == 0 and c["flops_geometric"] == 0 and c["nnz_L_geometric"] == 0, c
PY

# 2. a square lattice without diagonals is floppy: report written, exit status 4
$py - "$tmp/square.txt" <<'PY'
import sys
L = 6
lines = ["marginal-network 1", "dimension 2", f"cell {L} 0 0 {L}", f"nodes {L*L}"]
lines += [f"{i} {j}" for i in range(L) for j in range(L)]
bonds = []
for i in range(L):
    for j in range(L):
        bonds.append(f"{i*L+j} {((i+1)%L)*L+j} 1 1")
        bonds.append(f"{i*L+j} {i*L+(j+1)%L} 1 1")
lines += [f"bonds {len(bonds)}"] + bonds
open(sys.argv[1], "w").write("\n".join(lines) + "\n")
PY
set +e
"$bin" moduli "$tmp/square.txt" --json > "$tmp/square.json"; rc=$?
"$bin" moduli "$tmp/square.txt" > "$tmp/square.human"; rch=$?
set -e
[ "$rc" = 4 ] && [ "$rch" = 4 ] || fail "floppy exit status $rc / $rch (expected 4)"
grep -q FLOPPY "$tmp/square.human" || fail "human report of a floppy system"
$py -c "
import json; j = json.load(open('$tmp/square.json'))
assert j['floppy'] is True and j['C'] is None and j['K'] is None and j['S'] is None, j
assert j['n_zero_modes'] == 10, j['n_zero_modes']" || fail "floppy JSON"

# 3. the isostatic N256 packing: unstable with pre-stress (S by LDL^T), no S without
"$bin" moduli "$ref/packing-N256-p1e-4.txt" --json > "$tmp/m256.json"
"$bin" moduli "$ref/packing-N256-p1e-4.txt" --json --no-prestress > "$tmp/m256np.json"
$py -c "
import json
a = json.load(open('$tmp/m256.json')); b = json.load(open('$tmp/m256np.json'))
assert not a['floppy'] and not a['stable'] and a['C_min_eigenvalue'] < 0 and a['compliance_residual'] < 1e-10, a
assert not b['floppy'] and b['S'] is None and b['compliance_residual'] is None and 'singular' in b['compliance_note'], b" \
  || fail "isostatic packing"

# 4. hessian: scipy reads the matrices back and reproduces C to 1e-10
for np_flag in "" "--no-prestress"; do
  "$bin" hessian "$ref/packing-N128-p1e-3.txt" -o "$tmp/h" $np_flag > /dev/null
  "$bin" moduli "$ref/packing-N128-p1e-3.txt" --json $np_flag > "$tmp/m128.json"
  $py "$src/tests/consistency/test_hessian_scipy.py" "$tmp/h" "$tmp/m128.json" 1e-10 || fail "scipy C ($np_flag)"
done
ls -a "$tmp" | grep -q '\.h\.' && fail "temporary directory left behind"

# 5. non-affine fields to HDF5 and text
"$bin" moduli "$ref/packing-N128-p1e-3.txt" -o "$tmp/fields.h5" --json > /dev/null
"$bin" moduli "$ref/packing-N128-p1e-3.txt" -o "$tmp/fields.txt" > /dev/null
$py -c "
import h5py, numpy as np
f = h5py.File('$tmp/fields.h5', 'r')
assert f.attrs['format'] in (b'marginal-fields', 'marginal-fields')
u = f['nonaffine/e_xx'][:]; r = f['rattler'][:]
assert u.shape == (128, 2) and set(f['nonaffine'].keys()) == {'e_xx', 'e_yy', '2e_xy', 'gamma'}
assert np.all(u[r == 1] == 0) and np.abs(u[r == 0].mean(axis=0)).max() < 1e-12 and np.abs(u).max() > 1e-3
t = np.loadtxt('$tmp/fields.txt')
assert t.shape == (128, 12) and np.abs(t[:, 4:6] - u).max() == 0" || fail "fields file"

# 6. networks: PD has the packing's moduli without pre-stress; RC reaches its target z
"$bin" network pd "$ref/packing-N128-p1e-3.txt" -o "$tmp/pd.h5" > /dev/null
"$bin" moduli "$tmp/pd.h5" --json > "$tmp/mpd.json"
"$bin" info "$tmp/pd.h5" --json > "$tmp/ipd.json"
"$bin" network rc "$ref/packing-N64-p1e-2.txt" --z 4.3 --seed 2 -o "$tmp/rc.txt" --json > "$tmp/rc.json"
"$bin" info "$tmp/rc.txt" --json > "$tmp/irc.json"
$py -c "
import json
r = json.load(open('$ref/pd-network-N128.moduli.json'))
p = json.load(open('$tmp/mpd.json')); i = json.load(open('$tmp/ipd.json'))
assert i['kind'] == 'network' and i['n'] == r['N'] - r['n_rattlers'] and i['n_bonds'] == r['n_contacts'], i
for x, y in zip(sum(p['C'], []), sum(r['no_prestress']['C'], [])): assert abs(x - y) < 1e-10, (x, y)
c = json.load(open('$tmp/rc.json')); q = json.load(open('$tmp/irc.json'))
assert c['z_final'] <= 4.3 and q['z'] <= 4.3 + 1e-12 and q['n_rattlers'] == 0 and c['bonds_removed'] > 0, (c, q)" \
  || fail "networks"

# 7. bad input: one clear line on stderr, non-zero exit, no output file
set +e
"$bin" moduli "$tmp/missing.txt" 2> "$tmp/err1"; rc1=$?
"$bin" network rc "$ref/packing-N64-p1e-2.txt" --z 7 -o "$tmp/bad.txt" 2> "$tmp/err2"; rc2=$?
"$bin" network rc "$tmp/pd.h5" --z 2.5 -o "$tmp/bad.txt" 2> "$tmp/err3"; rc3=$?
set -e
[ "$rc1" = 1 ] && [ "$rc2" = 1 ] && [ "$rc3" = 1 ] || fail "bad input exit statuses $rc1 $rc2 $rc3"
[ "$(wc -l < "$tmp/err1")" = 1 ] && [ "$(wc -l < "$tmp/err3")" = 1 ] || fail "error messages must be one line"
grep -q "allow-low" "$tmp/err3" || fail "unreachable cut should suggest --allow-low"
[ ! -e "$tmp/bad.txt" ] || fail "partial output written"
echo "linear CLI tests passed"
