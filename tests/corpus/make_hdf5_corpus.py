#!/usr/bin/python3
"""Write the broken HDF5 inputs of tests/corpus/hdf5/ (committed; rerun only to change them).

Each file starts from a minimal valid marginal file, written with h5py alone following
docs/hdf5-schema.md, and breaks one thing. tests/corpus/MANIFEST lists what the reader must
say about each. Usage: /usr/bin/python3 tests/corpus/make_hdf5_corpus.py
"""
import os

import h5py
import numpy as np

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "hdf5")


def packing(f, cell=None, positions=None, radii=None, kind="packing", fmt="marginal", skip=()):
    """A 4-disk packing in a 6 x 6 cell; `skip` names datasets/attributes to leave out."""
    attrs = {"format": fmt, "format_version": 1, "dimension": 2, "kind": kind, "code_version": "corpus"}
    for k, v in attrs.items():
        if k not in skip:
            f.attrs[k] = v
    data = {
        "cell": np.array([[6.0, 0.0], [0.0, 6.0]]) if cell is None else cell,
        "positions": np.array([[0.5, 0.5], [2.0, 0.5], [3.5, 3.0], [1.0, 4.0]]) if positions is None else positions,
        "radii": np.array([0.5, 0.7, 0.5, 0.7]) if radii is None else radii,
    }
    for k, v in data.items():
        if k not in skip:
            f[k] = v


def network(f, i=(0, 1, 2), j=(1, 2, 3), skip=(), image=None):
    for k, v in {"format": "marginal", "format_version": 1, "dimension": 2, "kind": "network"}.items():
        f.attrs[k] = v
    f["cell"] = np.array([[6.0, 0.0], [0.0, 6.0]])
    f["positions"] = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    if "bonds" in skip:
        return
    g = f.create_group("bonds")
    g["i"] = np.array(i, dtype=np.int64)
    g["j"] = np.array(j, dtype=np.int64)
    g["rest_length"] = np.ones(len(i))
    g["stiffness"] = np.ones(len(i))
    g["image"] = np.zeros((len(i), 2), dtype=np.int64) if image is None else image


def make(name, writer):
    path = os.path.join(HERE, name)
    with h5py.File(path, "w", track_order=False) as f:
        writer(f)


def main():
    os.makedirs(HERE, exist_ok=True)
    # not HDF5 at all, but with the extension
    with open(os.path.join(HERE, "not-hdf5.h5"), "w") as f:
        f.write("marginal-packing 1\ndimension 2\ncell 6 0 0 6\nparticles 1\n1 1 0.5\n")
    open(os.path.join(HERE, "empty.h5"), "w").close()
    make("valid.h5", packing)
    with open(os.path.join(HERE, "valid.h5"), "rb") as f:
        data = f.read()
    with open(os.path.join(HERE, "truncated.h5"), "wb") as f:
        f.write(data[: len(data) // 2])
    os.remove(os.path.join(HERE, "valid.h5"))

    make("no-format-attribute.h5", lambda f: packing(f, skip=("format",)))
    make("wrong-format.h5", lambda f: packing(f, fmt="gsd"))
    make("unknown-kind.h5", lambda f: packing(f, kind="fluid"))
    make("no-kind-attribute.h5", lambda f: packing(f, skip=("kind",)))
    make("missing-cell.h5", lambda f: packing(f, skip=("cell",)))
    make("missing-positions.h5", lambda f: packing(f, skip=("positions",)))
    make("missing-radii.h5", lambda f: packing(f, skip=("radii",)))
    make("cell-wrong-shape.h5", lambda f: packing(f, cell=np.eye(3) * 6.0))
    make("cell-zero-determinant.h5", lambda f: packing(f, cell=np.array([[6.0, 6.0], [1.0, 1.0]])))
    make("positions-wrong-rank.h5", lambda f: packing(f, positions=np.arange(8.0)))
    make("positions-nan.h5", lambda f: packing(f, positions=np.array([[0.5, 0.5], [np.nan, 0.5], [3.5, 3.0], [1.0, 4.0]])))
    make("positions-empty.h5", lambda f: packing(f, positions=np.zeros((0, 2)), radii=np.zeros(0)))
    make("positions-not-numeric.h5", lambda f: packing(f, positions=np.array([b"a", b"b"])))
    make("radii-wrong-length.h5", lambda f: packing(f, radii=np.array([0.5, 0.7, 0.5])))
    make("negative-radius.h5", lambda f: packing(f, radii=np.array([0.5, 0.7, -0.5, 0.7])))
    make("dimension-3.h5", lambda f: (packing(f), f.attrs.__setitem__("dimension", 3)))

    def cell_group(f):
        packing(f, skip=("cell",))
        f.create_group("cell")
    make("cell-is-a-group.h5", cell_group)

    def bad_json(f):
        packing(f)
        f.create_group("parameters").attrs["json"] = "{not json"
    make("parameters-bad-json.h5", bad_json)

    make("network-missing-bonds.h5", lambda f: network(f, skip=("bonds",)))
    make("network-bond-out-of-range.h5", lambda f: network(f, j=(1, 2, 9)))
    make("network-bond-wrong-length.h5", lambda f: network(f, image=np.zeros((2, 2), dtype=np.int64)))

    def float_indices(f):
        network(f)
        del f["bonds/i"]
        f["bonds/i"] = np.array([0.0, 1.0, 2.0])
    make("network-bond-float-indices.h5", float_indices)


if __name__ == "__main__":
    main()
