#!/usr/bin/python3
"""`marginal damping` exports the viscoelastic problem exactly as `marginal rheology` solves
it: K.mtx, B.mtx (MatrixMarket), b.txt, volume.txt with G*(omega) = 1 / (V b^T (K + i omega
B)^-1 b). This script rebuilds G* from the files with scipy (sparse LU per frequency), and
compares it with the CLI's own sweep (1e-10) and with the reference data (1e-8).
Usage: test_damping_export.py MARGINAL REFERENCE_DIR"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.io
import scipy.sparse.linalg

bin_, ref = sys.argv[1], sys.argv[2]
cases = [
    ("packing-N64-p1e-2", "contact-beta1", ["--damping", "contact", "--beta", "1"]),
    ("packing-N128-p1e-3", "stokes-etaF1", ["--damping", "stokes", "--eta-f", "1"]),
    ("packing-N64-p1e-2", "contact-beta0-no-prestress", ["--damping", "contact", "--beta", "0", "--no-prestress"]),
]
with tempfile.TemporaryDirectory() as tmp:
    for system, variant, opts in cases:
        inp = f"{ref}/{system}.txt"
        out = os.path.join(tmp, variant)
        meta = json.loads(subprocess.run([bin_, "damping", inp, *opts, "-o", out, "--json"], check=True,
                                         capture_output=True, text=True).stdout)
        for f in ["K.mtx", "B.mtx", "b.txt", "volume.txt"]:
            assert os.path.exists(os.path.join(out, f)), f
        K = scipy.io.mmread(os.path.join(out, "K.mtx")).tocsc()
        B = scipy.io.mmread(os.path.join(out, "B.mtx")).tocsc()
        b = np.loadtxt(os.path.join(out, "b.txt"))
        V = float(open(os.path.join(out, "volume.txt")).read())
        n = meta["n_dofs"]
        assert K.shape == (n, n) and B.shape == (n, n) and b.shape == (n,)
        assert b[meta["gamma_index"]] == 1 and abs(b).sum() == 1
        assert abs(K - K.T).max() == 0 and abs(B - B.T).max() == 0
        R = json.load(open(f"{ref}/{system}.rheology-{variant}.json"))
        omega = np.array(R["omega"])
        G = np.array([1.0 / (V * b @ scipy.sparse.linalg.spsolve((K + 1j * w * B).tocsc(), b.astype(complex)))
                      for w in omega])
        cli = json.loads(subprocess.run([bin_, "rheology", inp, *opts, "--method", "direct", "--omega",
                                         "1e-4:1e2:13", "--json"], check=True, capture_output=True,
                                        text=True).stdout)
        Gc = np.array(cli["G_storage"]) + 1j * np.array(cli["G_loss"])
        Gr = np.array(R["Gp"]) + 1j * np.array(R["Gpp"])
        e_cli = np.max(np.abs(G - Gc) / np.abs(Gc))
        e_ref = max(np.max(np.abs(G.real - Gr.real) / np.abs(Gr.real)),
                    np.max(np.abs(G.imag - Gr.imag) / np.abs(Gr.imag)))
        print(f"{system} {variant}: n = {n}, scipy vs CLI {e_cli:.1e}, scipy vs reference {e_ref:.1e}")
        assert e_cli < 1e-10, e_cli
        assert e_ref < 1e-8, e_ref
        assert abs(V - cli["volume"]) <= 1e-15 * V
print("ok")
