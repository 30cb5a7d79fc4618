#!/usr/bin/env bash
# Command-line contract of `marginal modes` (issue 4): the documented --json keys, the sum
# rules printed and satisfied, the reference frequencies through the CLI, HDF5/JSON output
# with eigenvectors, ensemble averaging, the Lanczos route, and exit codes for bad input.
# Usage: test_modes_cli.sh MARGINAL REFERENCE_DIR
set -euo pipefail
bin=$1
ref=$2
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$bin" modes "$ref/packing-N64-p1e-2.txt" --json > "$tmp/a.json"
"$bin" modes "$ref/packing-N64-p1e-2.txt" --json --no-prestress --bin-scale linear > "$tmp/b.json"
"$bin" modes "$ref/pd-network-N128.txt" --json --gruneisen-check 1e-6 > "$tmp/net.json"
"$bin" modes "$ref/packing-N128-p1e-3.txt" --json --method lanczos --k 8 --lanczos-steps 80 \
  --slq-vectors 4 --slq-steps 60 > "$tmp/lz.json"
"$bin" modes "$ref/packing-N128-p1e-3.txt" --json --method lanczos --k 4 --reorth none > "$tmp/lzn.json"
"$bin" modes "$ref/packing-N64-p1e-2.txt" --vectors -o "$tmp/m.h5" > /dev/null
"$bin" modes "$ref/packing-N64-p1e-2.txt" --vectors -o "$tmp/m.json" > /dev/null
"$bin" modes "$ref/packing-N64-p1e-2.txt" "$ref/packing-N128-p1e-3.txt" --average --json \
  --no-prestress > "$tmp/avg.json"
# the ensemble on explicit common bins, and each member alone on the same bins
bins=(--bins 12 --omega-min 0.01 --omega-max 3)
"$bin" modes "$ref/packing-N64-p1e-2.txt" "$ref/packing-N128-p1e-3.txt" --average --json "${bins[@]}" \
  > "$tmp/avgb.json"
"$bin" modes "$ref/packing-N64-p1e-2.txt" --json "${bins[@]}" > "$tmp/m1.json"
"$bin" modes "$ref/packing-N128-p1e-3.txt" --json "${bins[@]}" > "$tmp/m2.json"
# --vectors without -o: IN with the extension replaced by .modes.h5
cp "$ref/packing-N64-p1e-2.txt" "$tmp/copy.txt"
"$bin" modes "$tmp/copy.txt" --vectors --json > "$tmp/dv.json"

$py - "$tmp" "$ref" <<'EOF'
import json, sys, math
import h5py, numpy as np
tmp, ref = sys.argv[1], sys.argv[2]
def load(n): return json.load(open(f"{tmp}/{n}"))
a, b, net, lz, avg = load("a.json"), load("b.json"), load("net.json"), load("lz.json"), load("avg.json")
for key in ["omega", "lambda_shear", "dos", "dlambda2", "participation", "G_from_modes", "G_direct",
            "n_zero_modes", "seconds", "lambda_pure_shear", "normal_fraction", "transverse_fraction",
            "memory", "gruneisen", "G_extended_modes", "sum_rules"]:
    assert key in a, f"missing key {key}"
for key in ["edges", "density"]:
    assert key in a["dos"] and key in a["dlambda2"], key
def rel(x, y): return abs(x - y) / abs(y)
# sum rules through the CLI, and the reference data
for r, name in [(a, "packing-N64-p1e-2.modes.json"), (b, "packing-N64-p1e-2.modes-no-prestress.json")]:
    R = json.load(open(f"{ref}/{name}"))
    assert rel(r["G_from_modes"], r["G_direct"]) < 1e-8, (r["G_from_modes"], r["G_direct"])
    assert rel(r["G_extended_modes"], r["G_direct"]) < 1e-8
    assert rel(r["G_direct"], R["G_schur"]) < 1e-8
    w = np.array(r["omega"]); assert np.allclose(w, R["omega"], rtol=1e-8, atol=0)
    assert np.allclose(np.abs(r["lambda_shear"]), np.abs(R["Lambda"]), rtol=0, atol=1e-8 * max(np.abs(R["Lambda"])))
    assert r["n_zero_modes"] == 0 and r["n_translations_dropped"] == 2 and not r["floppy"]
    d = r["dos"]; e = np.array(d["edges"]); rho = np.array(d["density"])
    assert len(e) == 51 and abs((rho * np.diff(e)).sum() - 1) < 1e-12
    M = r["n_modes"]; lam2 = np.array(r["lambda_shear"]) ** 2
    dl = np.array(r["dlambda2"]["density"])
    assert abs((dl * np.diff(e)).sum() - lam2.sum() / M) < 1e-12 * lam2.sum()
b_dos = np.array(b["dos"]["density"])
assert np.allclose(b_dos, json.load(open(f"{ref}/packing-N64-p1e-2.modes-no-prestress.json"))["dos_density"], rtol=1e-8)
# network: Grueneisen check passes, moduli
assert net["gruneisen_check"]["max_rel_error"] < 1e-5 and net["gruneisen_check"]["n_checked"] > 200
assert rel(net["G_from_modes"], net["G_direct"]) < 1e-8
# Lanczos route: bracket contains the direct modulus, lowest modes equal the dense ones
lo, hi = lz["sum_rules"]["simple_shear"]["from_modes_bounds"]
assert lo <= lz["G_direct"] * (1 + 1e-10) and hi >= lz["G_direct"] * (1 - 1e-10), (lo, hi, lz["G_direct"])
dense = json.load(open(f"{ref}/packing-N128-p1e-3.modes.json"))
assert np.allclose(lz["omega"], dense["omega"][:8], rtol=1e-9, atol=0)
assert "error" in lz["dos"] and "resolution" in lz["dos"]
# without reorthogonalization (clustered Ritz values; the LAPACK fallback of the Gauss rule)
lzn = load("lzn.json")
lo, hi = lzn["sum_rules"]["simple_shear"]["from_modes_bounds"]
assert lo <= lzn["G_direct"] * (1 + 1e-10) and hi >= lzn["G_direct"] * (1 - 1e-10), (lo, hi, lzn["G_direct"])
assert abs(sum(np.array(lzn["dos"]["density"]) * np.diff(lzn["dos"]["edges"])) - 1) < 0.05
# the D Lambda^2 Gauss rule (m steps) reproduces the first 2m moments of the reference measure
q = lz["dlambda2_quadrature"]; m = q["steps"]
lam, wt = np.array(q["lambda"]), np.array(q["weights"])
wr, Lr = np.array(dense["omega"]), np.array(dense["Lambda"])
assert m == 80 and len(lam) == m
for j in range(2 * m):
    exact = (Lr ** 2 * wr ** (2 * j)).sum() / len(wr)
    assert abs((wt * lam ** j).sum() / exact - 1) < 1e-8, (j, (wt * lam ** j).sum(), exact)
# output files
f = h5py.File(f"{tmp}/m.h5", "r")
V = f["vectors"][()]
assert V.shape == (116, 118) and np.allclose(V @ V.T, np.eye(116), atol=1e-12)
assert np.allclose(f["omega"][()], a["omega"], rtol=1e-14)
j = json.load(open(f"{tmp}/m.json"))
assert np.array(j["vectors"]).shape == (116, 118) and len(j["nodes"]) == 59
# ensemble
assert avg["n_files"] == 2 and avg["n_averaged"] == 2
assert len(avg["dos"]["density"]) == 50 and len(avg["dos"]["stderr"]) == 50
g = [x["G_direct"] for x in avg["files"]]
assert abs(avg["G_direct"]["mean"] - np.mean(g)) < 1e-14
assert abs(avg["G_direct"]["stderr"] - np.std(g, ddof=1) / math.sqrt(2)) < 1e-14
# ensemble curves: mean and standard error of the members' curves on the common bins
avgb, m1, m2 = load("avgb.json"), load("m1.json"), load("m2.json")
assert np.allclose(avgb["dos"]["edges"], m1["dos"]["edges"], rtol=1e-15) and len(avgb["dos"]["edges"]) == 13
for key in ("dos", "dlambda2"):
    s = np.array([m1[key]["density"], m2[key]["density"]])
    assert np.allclose(avgb[key]["density"], s.mean(0), rtol=1e-13, atol=0), key
    assert np.allclose(avgb[key]["stderr"], s.std(0, ddof=1) / math.sqrt(2), rtol=1e-12, atol=1e-300), key
    assert max(avgb[key]["stderr"]) > 0, key
dv = load("dv.json")
assert dv["output"] == f"{tmp}/copy.modes.h5", dv["output"]
assert h5py.File(dv["output"], "r")["vectors"].shape == (116, 118)
print("modes CLI: ok")
EOF

# bad input: one clear line, non-zero exit, no partial output
expect() {  # expect STATUS command...
  local want=$1; shift
  set +e
  "$@" > "$tmp/out" 2> "$tmp/err"
  local got=$?
  set -e
  if [ "$got" != "$want" ]; then echo "expected exit $want, got $got: $*"; cat "$tmp/err"; exit 1; fi
  if [ "$(wc -l < "$tmp/err")" -gt 1 ]; then echo "more than one error line: $*"; cat "$tmp/err"; exit 1; fi
}
expect 1 "$bin" modes "$tmp/missing.txt"
expect 2 "$bin" modes "$ref/packing-N64-p1e-2.txt" "$ref/packing-N64-p1e-2.txt" --average --vectors
expect 2 "$bin" modes "$ref/packing-N64-p1e-2.txt" "$ref/packing-N128-p1e-3.txt"
expect 2 "$bin" modes "$ref/packing-N64-p1e-2.txt" --sigma 1
expect 2 "$bin" modes "$ref/packing-N64-p1e-2.txt" --bin-scale cubic
expect 1 "$bin" modes "$ref/packing-N64-p1e-2.txt" -o "$tmp/nodir/x.h5"
[ ! -e "$tmp/nodir" ] || { echo "partial output written"; exit 1; }
printf 'marginal-packing 1\ndimension 2\ncell 5 0 0 5\nparticles 2\n0 0 0.5\n1 1\n' > "$tmp/bad.txt"
expect 1 "$bin" modes "$tmp/bad.txt"
# a floppy system: exit status 4 with the report
# periodic 3 x 3 square lattice: 4 bonds per node (no rattlers) but floppy row/column shifts
{
  printf 'marginal-network 1\ndimension 2\ncell 3 0 0 3\nnodes 9\n'
  for j in 0 1 2; do for i in 0 1 2; do echo "$i $j"; done; done
  echo "bonds 18"
  for j in 0 1 2; do for i in 0 1 2; do
    echo "$((3 * j + i)) $((3 * j + (i + 1) % 3)) 1 1"
    echo "$((3 * j + i)) $((3 * ((j + 1) % 3) + i)) 1 1"
  done; done
} > "$tmp/square.txt"
set +e
"$bin" modes "$tmp/square.txt" --json > "$tmp/floppy.json" 2> /dev/null
rc=$?
set -e
[ "$rc" = 4 ] || { echo "floppy network: expected exit 4, got $rc"; exit 1; }
echo "modes CLI errors: ok"
