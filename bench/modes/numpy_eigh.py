"""numpy.linalg.eigh on the matrix written by bench_modes_dense (issue 4 benchmark).

Usage: /usr/bin/python3 numpy_eigh.py K.npy EIGENVALUES.bin REPEAT
Prints one JSON object: n, seconds (min and all), modes per second, the largest deviation
from marginal's eigenvalues, and which BLAS/LAPACK numpy uses (threadpoolctl if present,
else the libraries numpy's extension modules are linked against).
"""
import json
import subprocess
import sys
import time

import numpy as np

path, ev_path, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
K = np.load(path)
ours = np.fromfile(ev_path, dtype=np.float64)
times = []
for _ in range(repeat):
    A = K.copy()
    t0 = time.perf_counter()
    w, V = np.linalg.eigh(A)
    times.append(time.perf_counter() - t0)
scale = np.abs(w).max()
info = {}
try:
    from threadpoolctl import threadpool_info
    info["threadpoolctl"] = [{k: d.get(k) for k in ("internal_api", "num_threads", "filepath", "version")}
                             for d in threadpool_info()]
except ImportError:
    import os
    import numpy.linalg as la
    libs = subprocess.run(["ldd", la._umath_linalg.__file__], capture_output=True, text=True).stdout
    info["ldd_umath_linalg"] = [f"{l.split()[0]} -> {os.path.realpath(l.split()[2])}" for l in libs.splitlines()
                                if ("blas" in l or "lapack" in l) and "=>" in l]
print(json.dumps({
    "n": K.shape[0],
    "numpy": np.__version__,
    "seconds_min": min(times),
    "seconds": times,
    "modes_per_second": K.shape[0] / min(times),
    "max_eigenvalue_deviation_rel": float(np.abs(np.sort(w) - ours).max() / scale),
    "residual_rel": float(np.abs(K @ V - V * w).max() / scale),
    "blas": info,
}))
