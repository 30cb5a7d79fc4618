#!/usr/bin/env bash
# Command-line contract of the rheology verbs (issue 5): the documented --json keys and
# default sweep of `marginal rheology`, fast = direct through the CLI, the report file,
# `relaxation` and `correlation` keys and their consistency with `rheology`, and one clear
# error line with the documented exit status for bad input (nothing written on failure).
# Usage: test_rheology_cli.sh MARGINAL REFERENCE_DIR
set -euo pipefail
bin=$1
ref=$2
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
p64=$ref/packing-N64-p1e-2.txt

"$bin" rheology "$p64" --damping contact --json -o "$tmp/report.json" > "$tmp/fast.json"
"$bin" rheology "$p64" --damping contact --method direct --json > "$tmp/direct.json"
"$bin" rheology "$ref/pd-network-N128.txt" --damping stokes --eta-f 0.5 --omega 1e-6:1e1:15 --json > "$tmp/net.json"
"$bin" rheology "$p64" --damping contact --alpha 0.5 --stress-amplitude 1e-3 --omega 1e-3:1:4 --json > "$tmp/nl.json"
"$bin" relaxation "$p64" --damping contact --json > "$tmp/relax.json"
"$bin" correlation "$ref/packing-N128-p1e-3.txt" --damping stokes --omega 0 1e-3 --json > "$tmp/corr.json"
"$bin" rheology "$p64" --damping contact > "$tmp/human.txt"
grep -q "G_static" "$tmp/human.txt"

$py - "$tmp" <<'PY'
import json, sys
import numpy as np
tmp = sys.argv[1]
def load(n): return json.load(open(f"{tmp}/{n}"))
fast, direct, rep, net, nl, relax, corr = (load(n) for n in
    ["fast.json", "direct.json", "report.json", "net.json", "nl.json", "relax.json", "corr.json"])
for key in ["omega", "G_storage", "G_loss", "phase", "eta0", "G_static", "method", "error_estimate",
            "seconds", "error_estimates", "control", "shifts", "G_inf", "eta_inf", "law", "beta"]:
    assert key in fast, key
assert rep == {**rep, **{k: fast[k] for k in ["omega", "G_storage", "G_loss"]}}
w = np.array(fast["omega"])
assert len(w) == 100 and abs(w[0] - 1e-8) < 1e-20 and abs(w[-1] - 1e2) < 1e-12
assert np.allclose(np.diff(np.log(w)), np.log(1e10) / 99, rtol=1e-12)
assert fast["method"] == "fast" and direct["method"] == "direct"
assert fast["error_estimate"] <= 1e-8 and fast["control"]["max"] <= 1e-8
G = np.array(fast["G_storage"]) + 1j * np.array(fast["G_loss"])
Gd = np.array(direct["G_storage"]) + 1j * np.array(direct["G_loss"])
assert np.max(np.abs(G - Gd) / np.abs(Gd)) < 1e-8
assert np.allclose(fast["phase"], np.arctan2(G.imag, G.real), rtol=0, atol=1e-14)
assert abs(G[0].real - fast["G_static"]) < 1e-8 * fast["G_static"]
assert abs(G[0].imag / w[0] - fast["eta0"]) < 1e-6 * fast["eta0"]
assert fast["rotations"] is True and net["rotations"] is False and net["kind"] == "network"
assert net["eta_f"] == 0.5 and min(net["G_storage"]) > 0 and min(net["G_loss"]) > 0
assert nl["method"] == "direct" and nl["alpha"] == 0.5 and len(nl["iterations"]) == 4
for key in ["rates", "weights", "creep_compliance", "times", "static_compliance", "null_modes"]:
    assert key in relax, key
assert abs(relax["static_compliance"] * relax["G_static"] - 1) < 1e-8
assert abs(relax["creep_compliance"][-1] * relax["G_static"] - 1) < 1e-6
assert relax["null_modes"] == fast["n_dofs"] - 1 - 2 * (fast["n"] - fast["n_rattlers"] - 1)
res = corr["results"]
assert [r["omega"] for r in res] == [0, 1e-3]
for r in res:
    for key in ["real", "imag", "median_du_parallel", "median_du_perpendicular", "median_u_nonaffine"]:
        assert key in r, key
    assert len(r["real"]["C"]) == len(r["real"]["delta"]) and r["median_u_nonaffine"] > 0
print("rheology CLI contract ok")
PY

# bad input: one line on stderr, documented exit status, no report written
expect_fail() {
  local code=$1; shift
  set +e
  "$@" > "$tmp/out.txt" 2> "$tmp/err.txt"
  local rc=$?
  set -e
  if [ "$rc" -ne "$code" ]; then echo "expected exit $code, got $rc: $*"; cat "$tmp/err.txt"; exit 1; fi
  if [ "$(wc -l < "$tmp/err.txt")" -ne 1 ]; then echo "expected one error line: $*"; cat "$tmp/err.txt"; exit 1; fi
}
expect_fail 1 "$bin" rheology "$p64" --damping contact --omega 1e-3:1 -o "$tmp/bad.json"
expect_fail 1 "$bin" rheology "$p64" --damping contact --omega 0:1:10 -o "$tmp/bad.json"
expect_fail 1 "$bin" rheology "$p64" --damping contact --omega 1:x:10 -o "$tmp/bad.json"
expect_fail 1 "$bin" rheology "$p64" --damping contact --beta -1 -o "$tmp/bad.json"
expect_fail 1 "$bin" rheology "$p64" --damping stokes --eta-f -2 -o "$tmp/bad.json"
expect_fail 1 "$bin" rheology "$p64" --damping contact --alpha 3 -o "$tmp/bad.json"
expect_fail 1 "$bin" rheology "$tmp/missing.txt" --damping contact -o "$tmp/bad.json"
expect_fail 2 "$bin" rheology "$p64" --damping foo -o "$tmp/bad.json"
expect_fail 2 "$bin" rheology "$p64" -o "$tmp/bad.json"
expect_fail 1 "$bin" relaxation "$p64" --damping contact --max-dofs 10
expect_fail 1 "$bin" correlation "$p64" --damping contact --omega -1
# a floppy system (square lattice: sheared rows cost nothing) has no linear response: exit 4
$py - > "$tmp/square.txt" <<'PY'
print("marginal-network 1\ndimension 2\ncell 4 0 0 4\nnodes 16")
for j in range(4):
    for i in range(4): print(f"{i + 0.5} {j + 0.5}")
print("bonds 32")
for j in range(4):
    for i in range(4):
        print(f"{4 * j + i} {4 * j + (i + 1) % 4} 1 1\n{4 * j + i} {4 * ((j + 1) % 4) + i} 1 1")
PY
expect_fail 4 "$bin" rheology "$tmp/square.txt" --damping contact -o "$tmp/bad.json"
expect_fail 4 "$bin" rheology "$tmp/square.txt" --damping stokes -o "$tmp/bad.json"
expect_fail 4 "$bin" relaxation "$tmp/square.txt" --damping contact
expect_fail 4 "$bin" correlation "$tmp/square.txt" --damping stokes
[ ! -e "$tmp/bad.json" ] || { echo "a failed run wrote its report"; exit 1; }
echo "rheology CLI errors ok"
