#!/usr/bin/python3
"""Scaling fits of the validation of exact linear elasticity (issue 3, make validate).

Input: a JSON-lines file written by validate-moduli.sh, one record per system, the
output of `marginal moduli IN --json` plus the fields the script adds:
  {"kind": "packing", "p_target": ..., "seed": ..., "G": ..., "K": ..., "z": ..., "floppy": ...}
  {"kind": "rc", "z_target": ..., "seed": ..., "G": ..., "z": ..., "floppy": ...}

Checks (thesis ch. 3 and 4; O'Hern et al. 2003; Ellenbroek et al. 2009):
  * jammed harmonic disks: G ~ p^a with a in [0.4, 0.6] (mean-field a = 1/2), while the
    bulk modulus K stays finite as p -> 0: its fitted exponent |a_K| <= 0.1 and
    K(p_min) / K(p_max) >= 0.5;
  * randomly cut (RC) spring networks: G ~ dz^b with b in [0.9, 1.3] (b = 1), where
    dz = z - z_c, z_c = 2D - D(D+1)/N_active (thesis 1.2).
Fits are least squares of log(mean G) against log(p) or log(dz), each point weighted by
the standard error of log(mean G) over the seeds. Prints the tables, the fitted
exponents with their standard errors, PASS/FAIL per check; exits 1 on any FAIL.
"""
import json
import math
import sys

import numpy as np

D = 2


def load(path):
    recs = []
    with open(path) as f:
        for line_no, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                recs.append(json.loads(line))
            except json.JSONDecodeError as e:
                sys.exit(f"{path}:{line_no}: not a JSON object ({e})")
    return recs


def group(recs, kind, key):
    out = {}
    for r in recs:
        if r.get("kind") == kind:
            out.setdefault(r[key], []).append(r)
    return dict(sorted(out.items()))


def power_fit(x, y, sy):
    """Weighted least squares of log y = c + e log x; returns (e, stderr(e), c)."""
    X = np.log(np.asarray(x))
    Y = np.log(np.asarray(y))
    w = 1.0 / np.maximum(np.asarray(sy), 1e-3) ** 2  # sy: standard error of log y
    A = np.vstack([np.ones_like(X), X]).T
    W = np.diag(w)
    cov = np.linalg.inv(A.T @ W @ A)
    coef = cov @ A.T @ W @ Y
    resid = Y - A @ coef
    dof = max(len(X) - 2, 1)
    chi2 = float(resid @ W @ resid) / dof
    return float(coef[1]), float(math.sqrt(cov[1, 1] * max(chi2, 1.0))), float(coef[0])


def mean_log_err(values):
    v = np.asarray(values, dtype=float)
    m = v.mean()
    if len(v) < 2:
        return m, 0.0
    return m, float(v.std(ddof=1) / math.sqrt(len(v)) / m)


def check(name, ok, detail):
    print(f"{'PASS' if ok else 'FAIL'}: {name}: {detail}")
    return ok


def packings(recs):
    groups = group(recs, "packing", "p_target")
    if not groups:
        return []
    print("packings: G and K against pressure")
    print(f"  {'p_target':>9} {'p':>10} {'seeds':>5} {'floppy':>6} {'z':>7} {'G':>11} {'+-rel':>7} {'K':>9}")
    ps, Gs, sG, Ks, sK = [], [], [], [], []
    results = []
    for pt, rs in groups.items():
        good = [r for r in rs if not r.get("floppy")]
        nfl = len(rs) - len(good)
        results.append(check(f"p = {pt:g}: at most 20% floppy", nfl <= 0.2 * len(rs), f"{nfl} of {len(rs)}"))
        if len(good) < 2:
            continue
        G, eG = mean_log_err([r["G"] for r in good])
        K, eK = mean_log_err([r["K"] for r in good])
        p = float(np.mean([r["pressure"] for r in good]))
        z = float(np.mean([r["z"] for r in good]))
        print(f"  {pt:9.3g} {p:10.4g} {len(good):5d} {nfl:6d} {z:7.4f} {G:11.5g} {eG:7.3f} {K:9.5g}")
        ps.append(p); Gs.append(G); sG.append(eG); Ks.append(K); sK.append(eK)
    if len(ps) < 3:
        results.append(check("packings: at least 3 pressures with data", False, f"{len(ps)}"))
        return results
    a, ea, _ = power_fit(ps, Gs, sG)
    aK, eaK, _ = power_fit(ps, Ks, sK)
    print(f"  fit: G ~ p^a, a = {a:.3f} +- {ea:.3f};  K ~ p^aK, aK = {aK:.3f} +- {eaK:.3f}")
    results.append(check("G ~ p^a with 0.4 <= a <= 0.6", 0.4 <= a <= 0.6, f"a = {a:.3f}"))
    results.append(check("K finite as p -> 0: |aK| <= 0.1", abs(aK) <= 0.1, f"aK = {aK:.3f}"))
    ratio = Ks[0] / Ks[-1]
    results.append(check("K finite as p -> 0: K(p_min)/K(p_max) >= 0.5", ratio >= 0.5, f"{ratio:.3f}"))
    return results


def rc_networks(recs):
    groups = group(recs, "rc", "z_target")
    if not groups:
        return []
    print("RC networks: G against dz = z - z_c")
    print(f"  {'z_target':>8} {'seeds':>5} {'floppy':>6} {'z':>7} {'dz':>8} {'G':>11} {'+-rel':>7}")
    dzs, Gs, sG = [], [], []
    results = []
    for zt, rs in groups.items():
        good = [r for r in rs if not r.get("floppy")]
        nfl = len(rs) - len(good)
        results.append(check(f"z = {zt:g}: at most half floppy", nfl <= 0.5 * len(rs), f"{nfl} of {len(rs)}"))
        if len(good) < 2:
            continue
        G, eG = mean_log_err([r["G"] for r in good])
        dz = []
        for r in good:
            n_active = r.get("n", 0) - r.get("n_rattlers", 0)
            zc = 2 * D - (D * (D + 1) / n_active if n_active > 0 else 0.0)
            dz.append(r["z"] - zc)
        dz = float(np.mean(dz))
        z = float(np.mean([r["z"] for r in good]))
        print(f"  {zt:8.3g} {len(good):5d} {nfl:6d} {z:7.4f} {dz:8.4f} {G:11.5g} {eG:7.3f}")
        if dz > 0:
            dzs.append(dz); Gs.append(G); sG.append(eG)
    if len(dzs) < 3:
        results.append(check("RC: at least 3 connectivities with data", False, f"{len(dzs)}"))
        return results
    b, eb, _ = power_fit(dzs, Gs, sG)
    print(f"  fit: G ~ dz^b, b = {b:.3f} +- {eb:.3f}")
    results.append(check("RC: G ~ dz^b with 0.9 <= b <= 1.3", 0.9 <= b <= 1.3, f"b = {b:.3f}"))
    return results


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: fit_moduli.py RESULTS.jsonl")
    recs = load(sys.argv[1])
    results = packings(recs) + rc_networks(recs)
    if not results:
        print("FAIL: no records")
        return 1
    nfail = sum(not r for r in results)
    print(f"validate-moduli: {len(results) - nfail} passed, {nfail} failed")
    return 1 if nfail else 0


if __name__ == "__main__":
    sys.exit(main())
