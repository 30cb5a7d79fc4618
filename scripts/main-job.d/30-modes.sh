#!/usr/bin/env bash
# Main-job step of the modes area (issue 4): normal modes of the standard packing
# $2/packing.h5 (dense LAPACK, with and without pre-stress), the DOS and D Lambda^2 on 50
# log bins as a table and a plot, and both sum rules against the direct modulus.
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
with open(f"{out}/modes-dos.tsv", "w") as f:
    f.write("# marginal modes: DOS D(omega) and D Lambda^2 (per unit omega, 50 log bins; docs/cli-modes.md)\n")
    f.write("# omega_lo\tomega_hi\tD_prestress\tDLambda2_prestress\tD_no_prestress\tDLambda2_no_prestress\n")
    ea, eb = a["dos"]["edges"], b["dos"]["edges"]
    for k in range(len(ea) - 1):
        f.write(f"{ea[k]:.10g}\t{ea[k+1]:.10g}\t{a['dos']['density'][k]:.10g}\t{a['dlambda2']['density'][k]:.10g}\t"
                f"{b['dos']['density'][k]:.10g}\t{b['dlambda2']['density'][k]:.10g}\n")
    f.write("# no-prestress bins: " + " ".join(f"{x:.10g}" for x in eb) + "\n")
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    for r, label in [(a, "with pre-stress"), (b, "without pre-stress")]:
        e = np.array(r["dos"]["edges"]); c = np.sqrt(e[1:] * e[:-1])
        for axis, key in [(ax[0], "dos"), (ax[1], "dlambda2")]:
            d = np.array(r[key]["density"]); m = d > 0
            axis.loglog(c[m], d[m], "o-", ms=3, label=label)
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
