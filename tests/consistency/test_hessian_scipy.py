#!/usr/bin/python3
"""Read the matrices written by `marginal hessian` with scipy and rebuild the elasticity
tensor C = (K_ee - K_pe^T K_pp^-1 K_pe) / V (SPEC 4) independently of marginal's solver
(scipy's sparse LU, SuperLU). Compares with the C of `marginal moduli --json`.

usage: test_hessian_scipy.py HESSIAN_DIR MODULI_JSON [TOL]
Exit status 0 if max |C_scipy - C_marginal| <= TOL * max |C| (default 1e-10).
"""
import json
import sys

import numpy as np
import scipy.io
import scipy.sparse
import scipy.sparse.linalg


def main():
    d, moduli = sys.argv[1], sys.argv[2]
    tol = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-10
    Kpp = scipy.sparse.csc_matrix(scipy.io.mmread(f"{d}/K_pp.mtx"))
    Kpe = np.asarray(scipy.io.mmread(f"{d}/K_pe.mtx"))
    Kee = np.asarray(scipy.io.mmread(f"{d}/K_ee.mtx"))
    V = float(open(f"{d}/volume.txt").read())
    n = Kpp.shape[0]
    assert Kpp.shape == (n, n) and Kpe.shape == (n, 3) and Kee.shape == (3, 3), (Kpp.shape, Kpe.shape, Kee.shape)
    asym = abs(Kpp - Kpp.T).max()
    assert asym == 0.0, f"K_pp read back not symmetric ({asym})"
    X = scipy.sparse.linalg.splu(Kpp).solve(Kpe)
    C = (Kee - Kpe.T @ X) / V
    ref = np.array(json.load(open(moduli))["C"])
    err = np.abs(C - ref).max()
    scale = np.abs(ref).max()
    print(f"n = {n}, max |C_scipy - C_marginal| = {err:.3e} (scale {scale:.3e}, tolerance {tol:g} relative)")
    if not err <= tol * scale:
        print("C from scipy:\n", C, "\nC from marginal:\n", ref)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
