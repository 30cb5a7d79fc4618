#!/usr/bin/env bash
# Main job step (issue 3): the exact linear elasticity of the main packing, with and
# without pre-stress (marginal moduli; docs/cli-linear.md). usage: 20-moduli.sh BIN OUT
set -euo pipefail
bin=$1
out=$2
for mode in prestress no-prestress; do
  flag=""
  [ "$mode" = no-prestress ] && flag="--no-prestress"
  echo "== moduli of $out/packing.h5 ($mode)"
  status=0
  "$bin" moduli "$out/packing.h5" $flag --json > "$out/moduli-$mode.json" || status=$?
  # exit status 4 = floppy: the report is still written and printed
  [ "$status" = 0 ] || [ "$status" = 4 ] || exit "$status"
  /usr/bin/python3 - "$out/moduli-$mode.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print(f"  N = {j['n']}, rattlers = {j['n_rattlers']}, contacts = {j['n_contacts']}, z = {j['z']:.6f}, "
      f"p = {j['pressure']:.6e}")
if j["floppy"]:
    print(f"  FLOPPY (K_pp singular or indefinite): {j['n_zero_modes']} zero modes, {j['n_negative_modes']} negative "
          f"modes ({j['zero_mode_method']}); no moduli")
else:
    print("  C (Voigt e_xx, e_yy, 2e_xy) =")
    for row in j["C"]:
        print("    [" + ", ".join(f"{x:14.8e}" for x in row) + "]")
    print(f"  K = {j['K']:.10e}   G = {j['G']:.10e}   G_simple_shear = {j['G_simple_shear']:.10e}")
    res = j["compliance_residual"]
    print(f"  stable = {j['stable']}, ||S C - 1|| = {res if res is None else f'{res:.2e}'}, "
          f"{j['seconds']:.3f} s (factor {j['factor_seconds']:.3f} s, {j['cholesky']['ordering']})")
PY
done
