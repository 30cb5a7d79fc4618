"""Fits of the rheology validation (validate-rheology.sh; issue 5; thesis 6.3.1-6.3.2).

Input: a JSON-lines file, one `marginal rheology --json` report per line with the extra
keys "p_target" and "seed" added by the script (each report: omega, G_storage, G_loss,
G_static, eta0, beta, n, ...). Output: fitted numbers and PASS/FAIL lines; the exit
status is 1 on any FAIL.

What is measured (scaling ansatz of the thesis, eqs. 6.14-6.17: G*/G0 = F(omega tau*)
with G0 ~ p^mu, tau* ~ p^-lambda, and eta0 = G0 tau*):
 1. the crossover frequency omega* = 1/tau* = G_static / eta0 of each packing (the
    frequency where the quasistatic Kelvin-Voigt asymptotes G' = G0 and G'' = eta0 omega
    cross), averaged geometrically per pressure; fit omega* ~ p^l. Expect l in 0.8-1.2
    for balanced damping (beta = 1), where eta0 ~ p^-1/2. Also reported: G0 ~ p^mu and
    eta0 ~ p^e, and, as a second definition, the frequency where the ensemble G'
    reaches 2 G0.
 2. the collapse G*/p^(1/2) against omega/p (thesis figure 6.3b) of the ensemble means
    for omega <= 0.1 (the critical regime ends at omega tau1 ~ 1, independently of p):
    on a common grid of x = omega/p the largest spread max - min of log10(G/p^(1/2))
    over pressures, for G' and G''; compared with the spread of the unscaled curves
    at the same omega/p (how much the rescaling brings them together). Expect the
    scaled spread well below the unscaled one (ratio < 0.5).
 3. the sqrt(omega) regime: the widest interval (in decades of omega) where both local
    slopes d ln G'/d ln omega and d ln G''/d ln omega of the ensemble means lie in
    [1/4, 3/4] (1/2 +- 1/4) for omega <= 0.1, with the mean slopes inside it. Expect for beta = 1 at the
    lowest pressure a width of at least 1.5 decades that grows as p decreases; for beta = 0
    (no damping of sliding) at most 0.5 decade at every pressure: the quasistatic regime
    (G' flat, G'' linear) runs straight into the affine one (thesis 6.3.2).
Packings with G_static <= 0 (stable at fixed cell, unstable under a fixed shear stress;
it happens in small systems near jamming) are left out and listed.
Usage: /usr/bin/python3 fit_rheology.py RESULTS.jsonl
"""
import json
import sys
from collections import defaultdict

import numpy as np

records = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
fails = []


def check(ok, what):
    print(f"{'PASS' if ok else 'FAIL'}: {what}")
    if not ok:
        fails.append(what)


def fit(x, y):
    """Least-squares slope and intercept of log y against log x, and the slope's standard error."""
    lx, ly = np.log(np.asarray(x)), np.log(np.asarray(y))
    A = np.column_stack([lx, np.ones_like(lx)])
    c, res, *_ = np.linalg.lstsq(A, ly, rcond=None)
    if len(lx) > 2:
        s2 = float(np.sum((ly - A @ c) ** 2)) / (len(lx) - 2)
        err = float(np.sqrt(s2 / np.sum((lx - lx.mean()) ** 2)))
    else:
        err = float("nan")
    return float(c[0]), float(c[1]), err


def slopes(w, G):
    lw = np.log(w)
    return np.gradient(np.log(G), lw)


def sqrt_window(w, Gp, Gpp, lo=0.25, hi=0.75, wmax=0.1):
    """Widest run of frequencies with both local slopes in [lo, hi]: (decades, w0, w1, mean slopes)."""
    s1, s2 = slopes(w, Gp), slopes(w, Gpp)
    ok = (s1 >= lo) & (s1 <= hi) & (s2 >= lo) & (s2 <= hi) & (w <= wmax)
    best = (0.0, None, None, float("nan"), float("nan"))
    k = 0
    while k < len(w):
        if not ok[k]:
            k += 1
            continue
        j = k
        while j + 1 < len(w) and ok[j + 1]:
            j += 1
        width = float(np.log10(w[j] / w[k]))
        if width > best[0] or best[1] is None:
            best = (width, float(w[k]), float(w[j]), float(s1[k:j + 1].mean()), float(s2[k:j + 1].mean()))
        k = j + 1
    return best


by = defaultdict(list)  # (beta, p) -> reports
dropped = defaultdict(list)
for r in records:
    # G_static <= 0: stable at fixed cell but not under a fixed shear stress (no plateau)
    key = (float(r["beta"]), float(r["p_target"]))
    (by if r["G_static"] > 0 else dropped)[key].append(r)
for (b, p), rs in sorted(dropped.items()):
    print(f"left out (G_static <= 0): beta = {b:g}, p = {p:.3g}, seeds {[r['seed'] for r in rs]}, "
          f"G_static {[float('%.3g' % r['G_static']) for r in rs]}")
betas = sorted({b for b, _ in by}, reverse=True)
print(f"{len(records)} reports; N = {sorted({r['n'] for r in records})}; betas {betas}")

for beta in betas:
    ps = sorted(p for b, p in by if b == beta)
    print(f"\n== beta = {beta:g}: pressures {ps}, seeds per pressure "
          f"{[len(by[(beta, p)]) for p in ps]}")
    ens = {}
    for p in ps:
        rs = by[(beta, p)]
        w = np.array(rs[0]["omega"])
        for r in rs:
            assert np.allclose(r["omega"], w, rtol=1e-12), "all sweeps must share one frequency grid"
        Gp = np.mean([r["G_storage"] for r in rs], axis=0)
        Gpp = np.mean([r["G_loss"] for r in rs], axis=0)
        G0 = np.array([r["G_static"] for r in rs])
        eta0 = np.array([r["eta0"] for r in rs])
        wstar = float(np.exp(np.mean(np.log(G0 / eta0))))
        G0m = float(G0.mean())
        # second definition: ensemble G' = 2 G0 (log interpolation)
        k = np.nonzero(Gp >= 2 * G0m)[0]
        w2 = float("nan")
        if len(k) and k[0] > 0:
            j = k[0]
            t = (np.log(2 * G0m) - np.log(Gp[j - 1])) / (np.log(Gp[j]) - np.log(Gp[j - 1]))
            w2 = float(np.exp(np.log(w[j - 1]) + t * np.log(w[j] / w[j - 1])))
        win = sqrt_window(w, Gp, Gpp)
        ens[p] = dict(w=w, Gp=Gp, Gpp=Gpp, G0=G0m, eta0=float(np.exp(np.mean(np.log(eta0)))), wstar=wstar,
                      w2=w2, win=win, n=len(rs), est=max(r["error_estimate"] for r in rs),
                      ctl=max((r["control"]["max"] or 0.0) for r in rs))
        print(f"  p = {p:.3g}: {len(rs)} packings, G0 = {G0m:.4e} (G0/p^0.5 = {G0m / p ** 0.5:.3f}), "
              f"eta0 = {ens[p]['eta0']:.4e}, omega* = G0/eta0 = {wstar:.3e} (omega*/p = {wstar / p:.3f}), "
              f"G' = 2 G0 at {w2:.3e}; slopes in [1/4, 3/4] over {win[0]:.2f} decades"
              + (f" ({win[1]:.2e} .. {win[2]:.2e}, mean slopes G' {win[3]:.2f}, G'' {win[4]:.2f})"
                 if win[1] is not None else "")
              + f"; max error estimate {ens[p]['est']:.1e}, direct check {ens[p]['ctl']:.1e}")
    if len(ps) >= 2:
        P = np.array(ps)
        l, _, le = fit(P, [ens[p]["wstar"] for p in ps])
        mu, _, mue = fit(P, [ens[p]["G0"] for p in ps])
        e, _, ee = fit(P, [ens[p]["eta0"] for p in ps])
        w2s = [ens[p]["w2"] for p in ps]
        l2 = fit(P, w2s)[0] if all(np.isfinite(w2s)) else float("nan")
        print(f"  fits over p = {ps[0]:.3g} .. {ps[-1]:.3g}: omega* ~ p^{l:.3f} (+- {le:.3f}), "
              f"G0 ~ p^{mu:.3f} (+- {mue:.3f}), eta0 ~ p^{e:.3f} (+- {ee:.3f}); "
              f"omega(G' = 2 G0) ~ p^{l2:.3f}")
    # collapse of the ensemble means, omega <= 0.1
    if len(ps) >= 2:
        xs = [ens[p]["w"] / p for p in ps]
        lo = max(x[0] for x in xs)
        hi = min((0.1 / p for p in ps))
        grid = np.exp(np.linspace(np.log(lo), np.log(hi), 60)) if hi > lo else np.array([])
        spread = {}
        for key in ["Gp", "Gpp"]:
            scaled = np.array([np.interp(np.log(grid), np.log(ens[p]["w"] / p), np.log10(ens[p][key] / p ** 0.5))
                               for p in ps])
            raw = np.array([np.interp(np.log(grid), np.log(ens[p]["w"] / p), np.log10(ens[p][key])) for p in ps])
            spread[key] = (float((scaled.max(0) - scaled.min(0)).max()), float((raw.max(0) - raw.min(0)).max()))
        if len(grid):
            print(f"  collapse G*/p^0.5 vs omega/p on omega/p in [{lo:.2e}, {hi:.2e}] (omega <= 0.1): max spread of "
                  f"log10 G' {spread['Gp'][0]:.3f} (unscaled {spread['Gp'][1]:.3f}), "
                  f"G'' {spread['Gpp'][0]:.3f} (unscaled {spread['Gpp'][1]:.3f})")
    ens_beta = ens
    if beta == 1.0:
        if len(ps) >= 2:
            check(0.8 <= l <= 1.2, f"beta = 1: crossover frequency omega* = G0/eta0 ~ p^l with l = {l:.3f} in [0.8, 1.2]")
            if len(grid):
                for key, name in [("Gp", "G'"), ("Gpp", "G''")]:
                    check(spread[key][0] < 0.5 * spread[key][1],
                          f"beta = 1: {name}/p^0.5 vs omega/p collapses: spread {spread[key][0]:.3f} < half the "
                          f"unscaled spread {spread[key][1]:.3f} (decades)")
            else:
                check(False, "beta = 1: no common omega/p range for the collapse")
        else:
            check(False, "beta = 1: at least two pressures are needed for the fits")
        pl = ps[0]
        width = ens[pl]["win"][0]
        check(width >= 1.5, f"beta = 1: sqrt(omega) regime at p = {pl:.3g}: both slopes in [1/4, 3/4] over "
                            f"{width:.2f} >= 1.5 decades")
        widths = [ens[p]["win"][0] for p in ps]
        check(all(widths[k] >= widths[k + 1] - 0.1 for k in range(len(ps) - 1)),
              f"beta = 1: the sqrt(omega) regime widens as p decreases: widths {['%.2f' % x for x in widths]} "
              f"(p = {ps})")
    if beta == 0.0:
        widths = [ens[p]["win"][0] for p in ps]
        check(max(widths) <= 0.5, f"beta = 0: no sqrt(omega) regime: widths {['%.2f' % x for x in widths]} "
                                  f"<= 0.5 decade at every pressure")
    for p in ps:
        check(ens[p]["est"] <= 1e-8 and ens[p]["ctl"] <= 1e-8,
              f"beta = {beta:g}, p = {p:.3g}: fast method error estimate {ens[p]['est']:.1e} and direct check "
              f"{ens[p]['ctl']:.1e} <= 1e-8")

print(f"\n{len(fails)} FAIL" if fails else "\nall PASS")
sys.exit(1 if fails else 0)
