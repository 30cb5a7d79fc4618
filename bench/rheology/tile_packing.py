"""Stand-in for a large packing in the rheology benchmark: an exact kx x ky periodic tiling
of a relaxed packing (HDF5 or text). A tiling of a force-balanced packing is itself force
balanced at the same pressure, with the same contact network repeated; its sparsity (one
row block per particle, about z neighbours) is that of a genuine packing of kx ky N
particles, so factorization and solve costs are representative. Its G*(omega) equals the
tile's when it is stable (the response to a homogeneous strain is then periodic with the
tile). Near jamming such a tiling is often unstable (the tile is
stable only against perturbations with its own period): with AMPLITUDE > 0 every particle
is displaced by a uniform random vector in [-AMPLITUDE, AMPLITUDE]^2 [d] (seed SEED), so
that `marginal relax` can take the tiling down to a nearby stable state.

Usage: /usr/bin/python3 tile_packing.py IN KX KY OUT.txt [AMPLITUDE SEED]
"""
import sys

import numpy as np


def read(path):
    if path.endswith(".h5"):
        import h5py
        with h5py.File(path, "r") as f:
            return np.array(f["cell"]), np.array(f["positions"]), np.array(f["radii"])
    with open(path) as f:
        lines = [l.split() for l in f if l.strip() and not l.startswith("#")]
    assert lines[0][0] == "marginal-packing", f"{path}: not a marginal packing text file"
    head = {l[0]: l[1:] for l in lines[1:4]}
    h = np.array([float(v) for v in head["cell"]]).reshape(2, 2)
    n = int(head["particles"][0])
    rows = np.array([[float(v) for v in l[:3]] for l in lines[4:4 + n]])
    return h, rows[:, :2], rows[:, 2]


src, kx, ky, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
amp = float(sys.argv[5]) if len(sys.argv) > 5 else 0.0
seed = int(sys.argv[6]) if len(sys.argv) > 6 else 1
h, x, r = read(src)
X = np.concatenate([x + i * h[:, 0] + j * h[:, 1] for j in range(ky) for i in range(kx)])
X += np.random.default_rng(seed).uniform(-amp, amp, size=X.shape)
R = np.tile(r, kx * ky)
H = np.column_stack([h[:, 0] * kx, h[:, 1] * ky])
with open(out, "w") as o:
    o.write(f"marginal-packing 1\n# {kx} x {ky} tiling of {src}, displaced by +-{amp:g} (seed {seed})\ndimension 2\n")
    o.write(f"cell {H[0, 0]:.17g} {H[0, 1]:.17g} {H[1, 0]:.17g} {H[1, 1]:.17g}\nparticles {len(R)}\n")
    for p, rad in zip(X, R):
        o.write(f"{p[0]:.17g} {p[1]:.17g} {rad:.17g}\n")
