#!/usr/bin/env bash
# Main-job step of the rheology area (issue 5): the complex shear modulus
# G*(omega) = G' + i G'' of the standard packing $2/packing.h5 with balanced linear
# contact damping (beta = 1, particle rotations included, pre-stress included) over the
# default sweep 1e-8 .. 1e2 [1/tau1], 100 log-spaced frequencies, by the fast method
# (rational Krylov, checked against direct complex solves at control frequencies).
# Writes $2/rheology.json (the `marginal rheology --json` report), $2/rheology.tsv (a
# table of omega, G', G'', phase) and $2/rheology.png (G' and G'' against omega), and
# prints a short summary: G_static, eta0, the crossover frequency where G' = 2 G_static,
# the local slopes of G' and G'' there (1/2 in the sqrt(omega) regime), the method's
# error estimate and its direct check.
# Usage: 40-rheology.sh MARGINAL OUT
set -euo pipefail
bin=$1
out=$2
echo "== rheology: G*(omega) of $out/packing.h5, balanced contact damping (beta = 1, rotations)"
"$bin" rheology "$out/packing.h5" --damping contact --beta 1 --json -o "$out/rheology.json" > /dev/null
/usr/bin/python3 - "$out" <<'PY'
import json, sys
import numpy as np
out = sys.argv[1]
r = json.load(open(f"{out}/rheology.json"))
w = np.array(r["omega"]); Gp = np.array(r["G_storage"]); Gpp = np.array(r["G_loss"]); ph = np.array(r["phase"])
with open(f"{out}/rheology.tsv", "w") as f:
    f.write(f"# marginal rheology {r['input']}: law {r['law']}, beta {r['beta']}, rotations {r['rotations']}, "
            f"prestress {r['prestress']}; units k = d = tau1 = 1 (docs/cli-rheology.md)\n")
    f.write(f"# G_static {r['G_static']:.12g}  eta0 {r['eta0']:.12g}  G_inf {r['G_inf']:.12g}  "
            f"eta_inf {r['eta_inf']:.12g}  method {r['method']}  error_estimate {r['error_estimate']:.3g}\n")
    f.write("# omega\tG_storage\tG_loss\tphase_rad\n")
    for row in zip(w, Gp, Gpp, ph):
        f.write("\t".join(f"{x:.12g}" for x in row) + "\n")
# crossover: first frequency where G' reaches 2 G_static (log interpolation)
G0 = r["G_static"]
k = np.nonzero(Gp >= 2 * G0)[0]
if len(k) and k[0] > 0:
    j = k[0]
    t = (np.log(2 * G0) - np.log(Gp[j - 1])) / (np.log(Gp[j]) - np.log(Gp[j - 1]))
    wc = float(np.exp(np.log(w[j - 1]) + t * (np.log(w[j]) - np.log(w[j - 1]))))
    lw = np.log(w)
    sp = np.interp(np.log(wc), lw[1:-1], np.gradient(np.log(Gp), lw)[1:-1])
    spp = np.interp(np.log(wc), lw[1:-1], np.gradient(np.log(Gpp), lw)[1:-1])
    cross = f"G' = 2 G_static at omega = {wc:.3e} (local slopes d ln G'/d ln omega {sp:.2f}, G'' {spp:.2f})"
else:
    cross = "G' stays below 2 G_static over the sweep"
ctl = r["control"]["max"]
print(f"  {r['n']} particles ({r['n_rattlers']} rattlers), {r['n_dofs']} dofs; G_static {G0:.6e}, "
      f"eta0 {r['eta0']:.6e}, G_inf {r['G_inf']:.6e}, eta_inf {r['eta_inf']:.6e}")
print(f"  {cross}")
print(f"  method {r['method']}: {len(r['shifts'])} real shifts, basis {r['basis']}, error estimate "
      f"{r['error_estimate']:.2e}, direct check {ctl if ctl is None else f'{ctl:.2e}'}; {r['seconds']:.2f} s")
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    ax.loglog(w, Gp, "-", label=r"$G'$")
    ax.loglog(w, Gpp, "--", label=r"$G''$")
    ax.axhline(G0, color="gray", lw=0.6, ls=":", label=r"$G_{static}$")
    ax.set_xlabel(r"$\omega\,\tau_1$"); ax.set_ylabel(r"$G^*/k$")
    ax.legend(fontsize=8)
    ax.set_title(f"N = {r['n']}, contact damping beta = {r['beta']:g} with rotations", fontsize=9)
    fig.tight_layout(); fig.savefig(f"{out}/rheology.png", dpi=120)
    print(f"  written {out}/rheology.json, rheology.tsv, rheology.png")
except ImportError:
    print(f"  written {out}/rheology.json, rheology.tsv (no matplotlib: no plot)")
PY
