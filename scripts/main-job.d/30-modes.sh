#!/usr/bin/env bash
# Main-job step of the modes area (issue 4): normal modes of the standard packing
# $2/packing.h5 (dense LAPACK, with and without pre-stress), the DOS and D Lambda^2 on 50
# common log bins as a table and a plot, and both sum rules against the direct modulus.
# Usage: 30-modes.sh MARGINAL OUT
set -euo pipefail
bin=$1
out=$2
echo "== modes: DOS and D Lambda^2 of $out/packing.h5"
"$bin" modes "$out/packing.h5" --json -o "$out/modes.h5" > "$out/modes.json"
"$bin" modes "$out/packing.h5" --json --no-prestress > "$out/modes-no-prestress.json"
/usr/bin/python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
a = json.load(open(f"{out}/modes.json"))
b = json.load(open(f"{out}/modes-no-prestress.json"))
for r, label in [(a, "with pre-stress"), (b, "without pre-stress")]:
    s = r["sum_rules"]["simple_shear"]
    print(f"  {label:<19} {r['n_modes']} modes, omega {r['omega_range'][0]:.4g} .. {r['omega_range'][1]:.4g}; "
          f"G: modes {s['from_modes']:.10g}, extended {s['from_extended_modes']:.10g}, direct {s['direct']:.10g} "
          f"(rel. {s['rel_err_modes']:.1e}, {s['rel_err_extended']:.1e}); {r['timings']['eigen']:.2f} s dsyevd, "
          f"{r['memory']['dense_bytes'] / 2**20:.0f} MB")
# Both curves on common log bins (the union of the two frequency ranges), binned here from
# the listed modes (dense: all of them); checked against the CLI's own binning first.
import numpy as np
def curves(r, e):
    w, lam2, M = np.array(r["omega"]), np.array(r["lambda_shear"]) ** 2, r["n_modes"]
    width = np.diff(e)
    return np.histogram(w, e)[0] / M / width, np.histogram(w, e, weights=lam2)[0] / M / width
for r in (a, b):
    d, dl = curves(r, np.array(r["dos"]["edges"]))
    assert np.allclose(d, r["dos"]["density"], rtol=1e-12, atol=0) and \
        np.allclose(dl, r["dlambda2"]["density"], rtol=1e-12, atol=1e-300), "binning differs from the CLI's"
lo = min(a["omega_range"][0], b["omega_range"][0]); hi = max(a["omega_range"][1], b["omega_range"][1])
e = np.geomspace(lo, hi, 51)
da, dla = curves(a, e)
db, dlb = curves(b, e)
with open(f"{out}/modes-dos.tsv", "w") as f:
    f.write("# marginal modes: DOS D(omega) and D Lambda^2 (per unit omega, 50 common log bins; docs/cli-modes.md)\n")
    f.write("# omega_lo\tomega_hi\tD_prestress\tDLambda2_prestress\tD_no_prestress\tDLambda2_no_prestress\n")
    for k in range(len(e) - 1):
        f.write(f"{e[k]:.10g}\t{e[k+1]:.10g}\t{da[k]:.10g}\t{dla[k]:.10g}\t{db[k]:.10g}\t{dlb[k]:.10g}\n")
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    c = np.sqrt(e[1:] * e[:-1])
    for d, dl, label in [(da, dla, "with pre-stress"), (db, dlb, "without pre-stress")]:
        for axis, y in [(ax[0], d), (ax[1], dl)]:
            m = y > 0
            axis.loglog(c[m], y[m], "o-", ms=3, label=label)
    ax[0].set_ylabel(r"$D(\omega)$"); ax[1].set_ylabel(r"$D\Lambda^2(\omega)$")
    for axis in ax:
        axis.set_xlabel(r"$\omega$"); axis.legend(fontsize=8)
    try:
        p = f", p = {json.load(open(f'{out}/packing.json'))['pressure']:.3g}"
    except (OSError, KeyError, ValueError):
        p = ""
    fig.suptitle(f"normal modes of the N = {a['n']} packing{p} (rattlers removed)", fontsize=9)
    fig.tight_layout(); fig.savefig(f"{out}/modes-dos.png", dpi=120)
    print(f"  written {out}/modes.json, modes-no-prestress.json, modes.h5, modes-dos.tsv, modes-dos.png")
except ImportError:
    print(f"  written {out}/modes.json, modes-no-prestress.json, modes.h5, modes-dos.tsv (no matplotlib: no plot)")
PY
