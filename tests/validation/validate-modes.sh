#!/usr/bin/env bash
# Validation of the modes area (issue 4; thesis 1.3, 4.2.2): PD networks near isostaticity
# have a plateau in the density of states above a crossover omega* that vanishes linearly
# with the excess coordination, omega* ~ Delta z (Silbert, Liu & Nagel, PRL 95, 098301
# (2005); thesis fig. 1.6 and sec. 4.2.2).
#
# PD networks: packings at pressures p = 1e-2 .. 3e-4 (N = 512, 3 seeds each) analysed
# "without pre-stress", which is exactly the packing-derived network (one spring at rest per
# contact; tests/regression/test_modes_reference.cpp checks the identity on the reference
# PD network). Delta z = z - 2D (1 - 1/N_active) (isostatic count of a periodic system with
# its D translations removed).
#
# omega* estimator (the window-function model of the thesis, D = D0 for omega > omega*, 0
# below): omega* = omega_ref - N(omega_ref) / D0, with N(omega) the pooled cumulative
# fraction of modes, D0 = [N(0.5) - N(0.3)] / 0.2 the plateau height and omega_ref = 0.4:
# the frequency width of the modes missing below the plateau. It uses hundreds of modes
# per point, unlike a threshold on sparse low-frequency histogram bins.
# Passes if the fitted exponent of omega* ~ Delta z^a is in [0.8, 1.2], D is flat within a
# factor 1.6 of D0 between 3 omega* and 0.6 at the smallest Delta z, and the Lanczos route
# (SLQ DOS, D Lambda^2 quadrature, lowest modes) agrees with the dense one on one network.
# Pressures are limited to N Delta z >~ 50 (below, omega* falls under the lowest
# frequencies of the periodic box: at p = 1e-4, N = 512, Delta z ~ 0.04).
# Usage: validate-modes.sh MARGINAL [WORKDIR (out/validate/modes; existing packings are reused)]   (env: VALIDATE_MODES_N, _SEEDS, _PRESSURES)
set -euo pipefail
bin=$1
work=${2:-out/validate/modes}
mkdir -p "$work"
n=${VALIDATE_MODES_N:-512}
seeds=${VALIDATE_MODES_SEEDS:-"1 2 3"}
pressures=${VALIDATE_MODES_PRESSURES:-"1e-2 3e-3 1e-3 3e-4"}
echo "modes validation: N = $n, seeds $seeds, pressures $pressures, in $work"
for p in $pressures; do
  files=()
  for s in $seeds; do
    f=$work/p$n-$p-$s.h5
    [ -s "$f" ] || "$bin" pack --n "$n" --pressure "$p" --seed "$s" -o "$f" > /dev/null
    [ -s "$work/pd$n-$p-$s.json" ] || "$bin" modes "$f" --no-prestress --json --no-extended > "$work/pd$n-$p-$s.json"
    files+=("$f")
  done
  "$bin" modes "${files[@]}" --average --no-prestress --json --bins 30 --omega-min 0.005 --omega-max 2.5 \
    > "$work/avg$n-$p.json"
done
first=$(echo $pressures | awk '{print $NF}')
one=$work/p$n-$first-1.h5
"$bin" modes "$one" --no-prestress --json --bins 25 > "$work/check-dense.json"
"$bin" modes "$one" --no-prestress --json --bins 25 --method lanczos --k 10 --lanczos-steps 300 \
  --slq-vectors 20 --slq-steps 300 > "$work/check-lanczos.json"

/usr/bin/python3 - "$work" "$n" "$pressures" <<'EOF'
import json, sys
import numpy as np
work, n, pressures = sys.argv[1], int(sys.argv[2]), sys.argv[3].split()
ok = True
rows = []
for p in pressures:
    import glob
    ds = [json.load(open(f)) for f in sorted(glob.glob(f"{work}/pd{n}-{p}-*.json"))]
    w = np.sort(np.concatenate([d["omega"] for d in ds]))
    M = len(w)
    N = lambda x: np.searchsorted(w, x) / M
    D0 = (N(0.5) - N(0.3)) / 0.2
    wstar = 0.4 - N(0.4) / D0
    dz = np.mean([2 * d["n_contacts"] / d["n_active"] - 4 * (1 - 1 / d["n_active"]) for d in ds])
    G = np.mean([d["G_direct"] for d in ds])
    sr = max(d["sum_rules"]["simple_shear"]["rel_err_modes"] for d in ds)
    rows.append((float(p), dz, wstar, D0, G, sr, w))
    print(f"  p = {p:>5}: Delta z = {dz:.4f}, omega* = {wstar:.4f}, omega*/Delta z = {wstar / dz:.3f}, "
          f"plateau D0 = {D0:.3f}, G = {G:.4g}, sum rule max rel. err {sr:.1e}")
    ok &= sr < 1e-8
dz = np.array([r[1] for r in rows]); ws = np.array([r[2] for r in rows])
a, b = np.polyfit(np.log(dz), np.log(ws), 1)
print(f"  fit omega* ~ Delta z^a: a = {a:.3f} (expected 1; pass if 0.8 <= a <= 1.2)")
ok &= 0.8 <= a <= 1.2
# plateau at the smallest Delta z: D within a factor 1.6 of D0 between 3 omega* and 0.6
p, dzs, wst, D0, G, sr, w = rows[-1]
e = np.geomspace(3 * wst, 0.6, 8)
h, _ = np.histogram(w, e)
rho = h / len(w) / np.diff(e)
flat = np.all((rho > D0 / 1.6) & (rho < 1.6 * D0))
print(f"  plateau at Delta z = {dzs:.3f}: D / D0 = {np.round(rho / D0, 2).tolist()} on [3 omega*, 0.6] "
      f"({'flat' if flat else 'NOT flat'} within x1.6)")
ok &= bool(flat)
# the Lanczos route against the dense one on one network
de = json.load(open(f"{work}/check-dense.json")); lz = json.load(open(f"{work}/check-lanczos.json"))
k = len(lz["omega"])
dev = np.abs(np.array(lz["omega"]) / np.array(de["omega"][:k]) - 1).max()
lo, hi = lz["sum_rules"]["simple_shear"]["from_modes_bounds"]
brk = lo <= de["G_direct"] * (1 + 1e-10) and hi >= de["G_direct"] * (1 - 1e-10)
print(f"  Lanczos route: lowest {k} modes max rel. deviation {dev:.1e}; G bracket [{lo:.6g}, {hi:.6g}] "
      f"contains {de['G_direct']:.6g}: {brk}")
ok &= dev < 1e-9 and brk
for key in ("dos", "dlambda2"):
    # the same bins: the dense measure binned on the Lanczos edges
    e = np.array(lz[key]["edges"]); r = np.array(lz[key]["density"]); err = np.array(lz[key]["error"])
    res = np.array(lz[key]["resolved"])
    wd = np.array(de["omega"]); wt = np.full(len(wd), 1 / len(wd)) if key == "dos" else np.array(de["lambda_shear"]) ** 2 / len(wd)
    exact = np.histogram(wd, e, weights=wt)[0] / np.diff(e)
    within = np.abs(r - exact)[res] <= err[res] + 1e-12
    frac = within.mean()
    print(f"  Lanczos {key}: {within.sum()} of {res.sum()} resolved bins within the stated error ({frac:.0%})")
    ok &= frac >= 0.8
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    for p in pressures:
        av = json.load(open(f"{work}/avg{n}-{p}.json"))
        e = np.array(av["dos"]["edges"]); c = np.sqrt(e[1:] * e[:-1])
        d = np.array(av["dos"]["density"]); m = d > 0
        ax[0].errorbar(c[m], d[m], yerr=np.array(av["dos"]["stderr"])[m], fmt="o-", ms=3, label=f"p = {p}")
    ax[0].set_xscale("log"); ax[0].set_yscale("log"); ax[0].set_xlabel(r"$\omega$"); ax[0].set_ylabel(r"$D(\omega)$")
    ax[0].legend(fontsize=7)
    ax[1].loglog(dz, ws, "o"); ax[1].loglog(dz, np.exp(b) * dz ** a, "-", label=f"slope {a:.2f}")
    ax[1].set_xlabel(r"$\Delta z$"); ax[1].set_ylabel(r"$\omega^*$"); ax[1].legend()
    fig.tight_layout(); fig.savefig(f"{work}/validate-modes.png", dpi=110)
    print(f"  plot: {work}/validate-modes.png")
except ImportError:
    pass
print("modes validation:", "PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
EOF
