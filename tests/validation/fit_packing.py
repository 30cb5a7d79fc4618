#!/usr/bin/python3
"""Fits for tests/validation/validate-packing.sh: jamming scaling of bidisperse disks.

Input: JSON lines, one `marginal pack/relax --json` report per (seed, target pressure), with
the keys seed and target added. Checks (issue 2), each printed with its numbers and PASS/FAIL:

 1. packing fraction at p = 1e-5: the seed mean lies in [0.835, 0.845] (O'Hern et al.,
    PRE 68, 011306 (2003): phi_J ~ 0.84 for the 2D 1:1.4 mixture).
 2. excess coordination: z - z_c ~ p^a with a in [0.4, 0.6] over 1e-4 <= p <= 1e-2, from a
    least-squares line through log(<z> - <z_c>) versus log p (seed means at each pressure).
    z excludes rattlers; z_c = 2D - D(D+1)/N' = 4 - 6/N' (thesis eq. (1.2)) with N' the
    non-rattlers of each packing. The fit with the infinite-N z_c = 4 is printed as well.
 3. p linear in phi - phi_J: model p = A (phi - phi_J,s)^beta with a jamming point phi_J,s
    per sample and shared A, beta (all pressures); PASS if beta is in [0.9, 1.1]. The
    linear fit (beta = 1) is printed with its largest relative residual.
Exit status 1 if any check fails or data are missing.
"""
import json
import sys
from collections import defaultdict

import numpy as np
from scipy.optimize import least_squares


def main(path):
    rows = [json.loads(line) for line in open(path) if line.strip()]
    if not rows:
        print("FAIL: no reports in", path)
        return 1
    seeds = sorted({r["seed"] for r in rows})
    targets = sorted({r["target"] for r in rows})
    n = rows[0]["n"]
    by = {(r["seed"], r["target"]): r for r in rows}
    missing = [(s, t) for s in seeds for t in targets if (s, t) not in by]
    ok = True
    print(f"N = {n}, {len(seeds)} seeds, pressures {targets}")
    if missing:
        print(f"FAIL: {len(missing)} missing (seed, pressure) reports: {missing[:6]}")
        ok = False
    for r in rows:
        if r["max_force"] >= 1e-10 or abs(r["pressure"] - r["target"]) > 1e-3 * r["target"]:
            print(f"FAIL: seed {r['seed']} p {r['target']}: max_force {r['max_force']:.2e}, pressure {r['pressure']:.6e}")
            ok = False

    # timing summary
    secs, cpu, its = defaultdict(list), defaultdict(list), defaultdict(list)
    for r in rows:
        secs[r["target"]].append(r.get("seconds", float("nan")))
        cpu[r["target"]].append(r.get("cpu_seconds", float("nan")))
        its[r["target"]].append(r.get("iterations", 0))
    print("per packing, mean over seeds (first pressure: pack from random; then relax of the previous one):")
    for t in targets:
        print(f"   p = {t:<7g} wall {np.mean(secs[t]):8.1f} s   cpu {np.mean(cpu[t]):8.1f} s   FIRE iterations "
              f"{np.mean(its[t]):10.0f} (max {max(its[t])})")
    print(f"   total cpu {sum(sum(v) for v in cpu.values()):.0f} s, total wall (summed) {sum(sum(v) for v in secs.values()):.0f} s")

    # 1. phi at p = 1e-5
    low = [by[(s, 1e-5)]["phi"] for s in seeds if (s, 1e-5) in by]
    if low:
        m, e = np.mean(low), np.std(low, ddof=1) / np.sqrt(len(low)) if len(low) > 1 else 0.0
        inside = sum(0.835 <= v <= 0.845 for v in low)
        verdict = 0.835 <= m <= 0.845
        ok &= verdict
        print(f"[{'PASS' if verdict else 'FAIL'}] phi(p = 1e-5) = {m:.5f} +- {e:.5f} (mean +- s.e.m., range "
              f"{min(low):.5f} .. {max(low):.5f}; {inside}/{len(low)} samples in [0.835, 0.845]); required [0.835, 0.845]")
    else:
        print("[FAIL] no packing at p = 1e-5")
        ok = False

    # 2. z - z_c versus p
    zp = [t for t in targets if 1e-4 * 0.999 <= t <= 1e-2 * 1.001]
    P, DZ, DZ4 = [], [], []
    print("   p          <z>        <z_c>      <z - z_c>   n_rattlers")
    for t in zp:
        rs = [by[(s, t)] for s in seeds if (s, t) in by]
        z = np.array([r["z"] for r in rs])
        zc = np.array([4.0 - 6.0 / (r["n"] - r["n_rattlers"]) for r in rs])
        nr = np.mean([r["n_rattlers"] for r in rs])
        P.append(np.mean([r["pressure"] for r in rs]))
        DZ.append(np.mean(z - zc))
        DZ4.append(np.mean(z) - 4.0)
        print(f"   {P[-1]:.4e} {np.mean(z):.6f}  {np.mean(zc):.6f}  {DZ[-1]:.6f}    {nr:.1f}")
    if len(P) >= 3 and min(DZ) > 0:
        a, c = np.polyfit(np.log(P), np.log(DZ), 1)
        fit = np.exp(c) * np.array(P) ** a
        dev = np.max(np.abs(fit / DZ - 1))
        verdict = 0.4 <= a <= 0.6
        ok &= verdict
        print(f"[{'PASS' if verdict else 'FAIL'}] z - z_c = {np.exp(c):.4f} p^a with a = {a:.4f} "
              f"(z_c = 4 - 6/N', max rel. deviation of the fit {dev:.3f}); required a in [0.4, 0.6]")
        if min(DZ4) > 0:
            a4, c4 = np.polyfit(np.log(P), np.log(DZ4), 1)
            print(f"       with z_c = 4: z - 4 = {np.exp(c4):.4f} p^{a4:.4f} (for comparison)")
    else:
        print("[FAIL] not enough pressures with z > z_c for the fit")
        ok = False

    # 3. p versus phi - phi_J
    S = [s for s in seeds if all((s, t) in by for t in targets)]
    if len(S) >= 1 and len(targets) >= 3:
        phi = np.array([[by[(s, t)]["phi"] for t in targets] for s in S])
        p = np.array([[by[(s, t)]["pressure"] for t in targets] for s in S])

        def residuals(x, beta_free):
            A, beta = (x[0], x[1]) if beta_free else (x[0], 1.0)
            phij = x[2:] if beta_free else x[1:]
            d = np.maximum(phi - phij[:, None], 1e-12)
            return (np.log(A * d ** beta) - np.log(p)).ravel()

        # targets ascend: column 0 is the lowest pressure, closest to jamming
        lo, hi = phi[:, 0], phi[:, -1]
        phij0 = lo - p[:, 0] * (hi - lo) / (p[:, -1] - p[:, 0])
        phij0 = np.minimum(phij0, lo - 1e-7)
        A0 = np.median((p[:, -1] - p[:, 0]) / (hi - lo))
        ub = lo - 1e-10  # phi_J below every packing of its sample
        lin = least_squares(residuals, np.concatenate([[A0], phij0]), args=(False,),
                            bounds=(np.concatenate([[1e-6], lo - 0.1]), np.concatenate([[np.inf], ub])))
        free = least_squares(residuals, np.concatenate([[lin.x[0], 1.0], lin.x[1:]]), args=(True,),
                             bounds=(np.concatenate([[1e-6, 0.2], lo - 0.1]), np.concatenate([[np.inf, 5.0], ub])))
        A, beta, phij = free.x[0], free.x[1], free.x[2:]
        maxres = np.max(np.abs(np.expm1(residuals(lin.x, False))))
        verdict = 0.9 <= beta <= 1.1
        ok &= verdict
        print(f"[{'PASS' if verdict else 'FAIL'}] p = A (phi - phi_J)^beta: beta = {beta:.4f}, A = {A:.4f}, "
              f"phi_J = {np.mean(phij):.5f} +- {np.std(phij, ddof=1) / np.sqrt(len(phij)) if len(phij) > 1 else 0:.5f} "
              f"(s.e.m.; per-sample spread {np.std(phij):.5f}); required beta in [0.9, 1.1]")
        print(f"       linear fit (beta = 1): A = {lin.x[0]:.4f}, phi_J = {np.mean(lin.x[1:]):.5f}, "
              f"largest relative residual in p {maxres:.3f} over p = {min(targets):g} .. {max(targets):g}")
    else:
        print("[FAIL] no complete pressure ladder for the phi - phi_J fit")
        ok = False

    print("validate-packing:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
