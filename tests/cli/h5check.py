#!/usr/bin/python3
"""Independent checks of marginal's files, with h5py + numpy only (no marginal code).

  h5check.py schema FILE.h5                 the file follows docs/hdf5-schema.md
  h5check.py recompute FILE REPORT.json     energy, stress, pressure, max |force|, contacts,
                                            rattlers, z and phi recomputed from scratch (all
                                            pairs, minimum image) agree with the JSON report
  h5check.py same-system A B                A and B (.h5 or text) hold bitwise the same system
  h5check.py compare-text FILE.h5 FILE.txt  the HDF5 arrays equal the text file's numbers exactly

Exit status 0 on success, 1 with one line on stderr naming what differs.
"""
import json
import sys

import h5py
import numpy as np


def fail(msg):
    sys.stderr.write("h5check: " + msg + "\n")
    sys.exit(1)


def attr_str(v):
    return v.decode() if isinstance(v, bytes) else str(v)


# ---------------------------------------------------------------- readers
def read_h5(path):
    with h5py.File(path, "r") as f:
        s = {"kind": attr_str(f.attrs["kind"]), "cell": f["cell"][()], "positions": f["positions"][()]}
        if s["kind"] == "packing":
            s["radii"] = f["radii"][()]
        else:
            b = f["bonds"]
            s["bonds"] = {k: b[k][()] for k in ("i", "j", "rest_length", "stiffness", "image")}
            a = f["angles"]
            s["angles"] = {k: a[k][()] for k in ("i", "j", "k", "kappa", "theta0")}
        return s


def min_image_offset(cell, x, row):
    """Cell offset n of node j that makes x_j + h n - x_i the minimum image (FORMATS.md)."""
    i, j = int(row[0]), int(row[1])
    return [int(v) for v in -np.round(np.linalg.solve(cell, x[j] - x[i]))]


def read_text(path):
    """FORMATS.md text format (packings and networks), comments and blank lines skipped."""
    rows = []
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].split()
            if line:
                rows.append(line)
    kind = rows[0][0].split("-")[1]
    cell = np.array([float(v) for v in rows[2][1:5]]).reshape(2, 2)
    n = int(rows[3][1])
    body = rows[4:4 + n]
    s = {"kind": kind, "cell": cell, "positions": np.array([[float(v) for v in r[:2]] for r in body]).reshape(n, 2)}
    if kind == "packing":
        s["radii"] = np.array([float(r[2]) for r in body])
        return s
    nb = int(rows[4 + n][1])
    bl = rows[5 + n:5 + n + nb]
    s["bonds"] = {
        "i": np.array([int(r[0]) for r in bl], dtype=np.int64),
        "j": np.array([int(r[1]) for r in bl], dtype=np.int64),
        "rest_length": np.array([float(r[2]) for r in bl]),
        "stiffness": np.array([float(r[3]) for r in bl]),
        "image": np.array([[int(r[4]), int(r[5])] if len(r) == 6 else min_image_offset(cell, s["positions"], r)
                           for r in bl], dtype=np.int64).reshape(nb, 2),
    }
    rest = rows[5 + n + nb:]
    na = int(rest[0][1]) if rest else 0
    al = rest[1:1 + na]
    s["angles"] = {
        "i": np.array([int(r[0]) for r in al], dtype=np.int64),
        "j": np.array([int(r[1]) for r in al], dtype=np.int64),
        "k": np.array([int(r[2]) for r in al], dtype=np.int64),
        "kappa": np.array([float(r[3]) for r in al]),
        "theta0": np.array([float(r[4]) for r in al]),
    }
    return s


def read_any(path):
    return read_h5(path) if path.lower().endswith((".h5", ".hdf5")) else read_text(path)


def bitwise_equal(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if a.dtype.kind == "f":
        return np.array_equal(a.astype(np.float64).view(np.uint64), b.astype(np.float64).view(np.uint64))
    return np.array_equal(a, b)


def same_system(a, b, what):
    if a["kind"] != b["kind"]:
        fail(f"{what}: kind {a['kind']} != {b['kind']}")
    for key in ("cell", "positions", "radii"):
        if key in a and not bitwise_equal(a[key], b[key]):
            fail(f"{what}: {key} differ (max |diff| {np.max(np.abs(a[key] - b[key])):.3e})")
    for group in ("bonds", "angles"):
        if group in a:
            for key in a[group]:
                if not bitwise_equal(a[group][key], b[group][key]):
                    fail(f"{what}: {group}/{key} differ")


# ---------------------------------------------------------------- physics from scratch
def contacts(cell, x, radii):
    """All overlapping pairs (i < j) by brute force, minimum image in fractional coordinates."""
    hinv = np.linalg.inv(cell)
    n = len(radii)
    pairs, vecs = [], []
    for i in range(n - 1):
        d = x[i + 1:] - x[i]
        s = d @ hinv.T
        s -= np.round(s)
        r = s @ cell.T
        dist = np.linalg.norm(r, axis=1)
        R = radii[i] + radii[i + 1:]
        k = np.nonzero(dist < R)[0]
        for kk in k:
            pairs.append((i, i + 1 + kk))
            vecs.append(r[kk])
    return pairs, np.array(vecs).reshape(-1, 2)


def rattlers(n, pairs, dim=2):
    z = np.zeros(n, dtype=int)
    for i, j in pairs:
        z[i] += 1
        z[j] += 1
    rat = np.zeros(n, dtype=bool)
    changed = True
    while changed:
        changed = False
        for p in range(n):
            if not rat[p] and z[p] < dim + 1:
                rat[p] = True
                changed = True
                for i, j in pairs:
                    if i == p and not rat[j]:
                        z[j] -= 1
                    elif j == p and not rat[i]:
                        z[i] -= 1
    return rat


def recompute(path, report_path):
    s = read_any(path)
    if s["kind"] != "packing":
        fail("recompute: packings only")
    with open(report_path) as f:
        rep = json.loads(f.read())
    cell, x, radii = s["cell"], s["positions"], s["radii"]
    V = np.linalg.det(cell)
    pairs, r = contacts(cell, x, radii)
    dist = np.linalg.norm(r, axis=1)
    R = np.array([radii[i] + radii[j] for i, j in pairs])
    delta = R - dist
    energy = 0.5 * np.sum(delta ** 2)
    fvec = (delta / dist)[:, None] * r  # force i exerts on j: k delta n
    force = np.zeros_like(x)
    for c, (i, j) in enumerate(pairs):
        force[j] += fvec[c]
        force[i] -= fvec[c]
    stress = -(r.T @ fvec) / V  # sigma_ab = -(1/V) sum r_a F_b  (SPEC 1, tension positive)
    pressure = -np.trace(stress) / 2
    maxf = np.max(np.abs(force))
    rat = rattlers(len(radii), pairs)
    nc = sum(1 for i, j in pairs if not rat[i] and not rat[j])
    z = 2.0 * nc / (len(radii) - rat.sum())
    phi = np.sum(np.pi * radii ** 2) / V

    devs = {}

    def close(name, got, want, rtol, atol=0.0):
        if not abs(got - want) <= atol + rtol * abs(want):
            fail(f"recompute {path}: {name} = {got!r} from scratch, report says {want!r}")
        devs[name] = abs(got - want) / (abs(want) if rtol > 0 and want != 0 else 1.0)

    close("energy", energy, rep["energy"], 1e-9)
    close("pressure", pressure, rep["pressure"], 1e-9)
    for a in range(2):
        for b in range(2):
            close(f"stress[{a}][{b}]", stress[a, b], rep["stress"][a][b], 0.0, 1e-9 * abs(pressure))
    # forces at a minimum are sums of O(p) contact forces cancelling to < 1e-10: compare
    # absolutely at the round-off level of those contact forces
    close("max_force", maxf, rep["max_force"], 0.0, 1e-13)
    if rep["n_contacts"] != nc or rep["n_rattlers"] != int(rat.sum()) or rep["n"] != len(radii):
        fail(f"recompute {path}: contacts/rattlers/n = {nc}/{int(rat.sum())}/{len(radii)} from scratch, "
             f"report says {rep['n_contacts']}/{rep['n_rattlers']}/{rep['n']}")
    close("z", z, rep["z"], 1e-15)
    close("phi", phi, rep["phi"], 1e-13)
    print(f"recomputed {path}: energy {energy:.12e} pressure {pressure:.12e} max_force {maxf:.3e} "
          f"z {z:.6f} contacts {nc} rattlers {int(rat.sum())}; deviation from the report: energy {devs['energy']:.1e} "
          f"(rel), pressure {devs['pressure']:.1e} (rel), max_force {devs['max_force']:.1e} (abs)")


# ---------------------------------------------------------------- schema
def schema(path):
    with h5py.File(path, "r") as f:
        for a in ("format", "format_version", "kind", "dimension", "code_version"):
            if a not in f.attrs:
                fail(f"{path}: root attribute {a} missing")
        if attr_str(f.attrs["format"]) != "marginal" or int(f.attrs["format_version"]) != 1:
            fail(f"{path}: format/format_version")
        kind = attr_str(f.attrs["kind"])
        n = f["positions"].shape[0]
        if f["cell"].shape != (2, 2) or f["positions"].shape != (n, 2) or f["positions"].dtype != np.float64:
            fail(f"{path}: cell/positions shapes {f['cell'].shape} {f['positions'].shape}")
        if kind == "packing":
            if f["radii"].shape != (n,):
                fail(f"{path}: radii shape")
        else:
            nb = f["bonds/i"].shape[0]
            for k, shape in (("j", (nb,)), ("rest_length", (nb,)), ("stiffness", (nb,)), ("image", (nb, 2))):
                if f["bonds/" + k].shape != shape:
                    fail(f"{path}: bonds/{k} shape")
            if f["bonds/i"].dtype.kind != "i":
                fail(f"{path}: bond indices must be integers")
        for g in ("parameters", "results"):
            if g in f:
                obj = json.loads(attr_str(f[g].attrs["json"]))
                for key, val in obj.items():
                    if isinstance(val, (int, float)) and not isinstance(val, bool):
                        if key not in f[g] or f[g][key][()] != val:
                            fail(f"{path}: /{g}/{key} dataset does not match the json attribute")
                    if isinstance(val, str) and attr_str(f[g].attrs[key]) != val:
                        fail(f"{path}: /{g} attribute {key} does not match the json attribute")
                if "seconds" in obj:
                    fail(f"{path}: /{g} holds a wall-clock time; files must be reproducible")
    print(f"schema ok: {path} ({kind}, N = {n})")


def main(argv):
    if len(argv) < 3:
        fail(__doc__.strip().splitlines()[0])
    cmd = argv[1]
    if cmd == "schema":
        schema(argv[2])
    elif cmd == "recompute":
        recompute(argv[2], argv[3])
    elif cmd == "same-system":
        same_system(read_any(argv[2]), read_any(argv[3]), f"{argv[2]} vs {argv[3]}")
        print(f"same system: {argv[2]} {argv[3]}")
    elif cmd == "compare-text":
        same_system(read_h5(argv[2]), read_text(argv[3]), f"{argv[2]} vs {argv[3]}")
        print(f"h5py arrays equal the text numbers: {argv[2]} {argv[3]}")
    else:
        fail(f"unknown command {cmd}")


if __name__ == "__main__":
    main(sys.argv)
