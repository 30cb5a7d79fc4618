"""Make a large packing start for the modes benchmark: tile a relaxed packing k x k and
displace every particle by a uniform random vector of amplitude A (in d), so that the
tiling's periodicity is broken; `marginal relax` then finds a nearby jammed state. Much
cheaper than minimizing from random positions, and the result is a genuine N k^2 packing
(not a periodic copy: its modes are not Bloch waves of the tile).

Usage: /usr/bin/python3 tile_packing.py IN.h5 K AMPLITUDE SEED OUT.txt
"""
import sys

import h5py
import numpy as np

src, k, amp, seed, out = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
f = h5py.File(src, "r")
h = np.array(f["cell"])          # columns = lattice vectors
x = np.array(f["positions"])     # [N, 2]
r = np.array(f["radii"])
rng = np.random.default_rng(seed)
tiles = [x + i * h[:, 0] + j * h[:, 1] for j in range(k) for i in range(k)]
X = np.concatenate(tiles) + rng.uniform(-amp, amp, size=(len(r) * k * k, 2))
R = np.tile(r, k * k)
H = h * k
with open(out, "w") as o:
    o.write(f"marginal-packing 1\n# {k} x {k} tiling of {src}, displaced by +-{amp}, seed {seed}\ndimension 2\n")
    o.write(f"cell {H[0, 0]:.17g} {H[0, 1]:.17g} {H[1, 0]:.17g} {H[1, 1]:.17g}\nparticles {len(R)}\n")
    for p, rad in zip(X, R):
        o.write(f"{p[0]:.17g} {p[1]:.17g} {rad:.17g}\n")
