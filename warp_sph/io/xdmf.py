"""XDMF3 sidecar (snapshots.xdmf) for ParaView beside the HDF5 snapshots of a run.

A temporal collection of uniform grids, one per snapshot file: Polyvertex topology with an explicit connectivity
dataset (0..N-1, in xdmf_connectivity.h5, written once per particle count; without it ParaView's default reader
shows 0 cells), GeometryType="XYZ" on the (N, 3) dataset x_full (also in 2D, where x is (N, 2)), and one
node-centred attribute per per-particle field of rank <= 2 (warp_sph/snapshot.py FIELDS, FieldSpec.xdmf):
Scalar (N,), Vector (N, 3), Matrix (N, k) for other widths (e.g. the 2-component v of a 2D run).
"""
from __future__ import annotations

import os
import re
from xml.sax.saxutils import escape

import h5py
import numpy as np

from warp_sph.io.atomic import output_error, write_atomic
from warp_sph.snapshot import FIELD

XDMF_NAME = "snapshots.xdmf"
CONNECTIVITY_FILE = "xdmf_connectivity.h5"


def _number_type(dtype):
    dt = np.dtype(dtype)
    if dt.kind == "f":
        return "Float", dt.itemsize
    if dt.kind == "u":
        return "UInt", dt.itemsize
    if dt.kind in "ib":
        return "Int", dt.itemsize
    return None, None


def snapshot_entry(path, snap=None) -> dict:
    """What the XDMF needs of one snapshot: file name, time, particle count, per-particle datasets (name, shape,
    dtype).  From the snapshot dict when given, else from the file's headers."""
    if snap is None:
        with h5py.File(path, "r") as f:
            time = float(f.attrs["time"])
            items = [(k, f[k].shape, f[k].dtype) for k in f.keys() if isinstance(f[k], h5py.Dataset)]
    else:
        time = float(snap["time"])
        items = [(k, v.shape, v.dtype) for k, v in snap.items() if isinstance(v, np.ndarray)]
    n = next(s[0] for k, s, _ in items if k == "x_full")
    fields = [(k, tuple(s), np.dtype(d)) for k, s, d in items
              if k in FIELD and FIELD[k].xdmf and len(s) in (1, 2) and s[0] == n and _number_type(d)[0] is not None]
    return {"file": os.path.basename(path), "time": time, "n": int(n), "fields": sorted(fields)}


def _data_item(file, dataset, shape, dtype):
    nt, prec = _number_type(dtype)
    dims = " ".join(str(s) for s in shape)
    return (f'<DataItem Dimensions="{dims}" NumberType="{nt}" Precision="{prec}" Format="HDF">'
            f'{escape(file)}:/{escape(dataset)}</DataItem>')


def ensure_connectivity(out_dir, n):
    """Dataset connectivity_N (0..N-1, int32) in out_dir/xdmf_connectivity.h5 (created or extended).  The file is
    built in memory and written in one piece (write_atomic): a full disk is an OutputError naming it, never a crash
    inside libhdf5 or a partial file."""
    path = os.path.join(out_dir, CONNECTIVITY_FILE)
    name = f"connectivity_{n}"
    have = {}
    if os.path.isfile(path):
        try:
            with h5py.File(path, "r") as f:
                if name in f:
                    return name
                have = {k: f[k][()] for k in f.keys()}
        except OSError:  # unreadable (an older crash): written anew below
            have = {}
    have[name] = np.arange(n, dtype=np.int32)
    with h5py.File(f"connectivity-{id(have)}.h5", "w", driver="core", backing_store=False) as f:
        for k, v in have.items():
            f.create_dataset(k, data=v)
        f.flush()
        image = f.id.get_file_image()
    _write(path, image)
    return name


def _write(path, data):
    """write_atomic, a failure (a full disk) an OutputError naming the file."""
    try:
        return write_atomic(path, data)
    except OSError as e:
        raise output_error(e, path, len(data)) from None


def xdmf_text(entries) -> str:
    lines = ['<?xml version="1.0" encoding="utf-8"?>', '<Xdmf Version="3.0">', "  <Domain>",
             '    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">']
    for e in entries:
        n = e["n"]
        lines += [f'      <Grid Name="{escape(os.path.splitext(e["file"])[0])}" GridType="Uniform">',
                  f'        <Time Value="{e["time"]!r}"/>',
                  f'        <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1">',
                  "          " + _data_item(CONNECTIVITY_FILE, f"connectivity_{n}", (n,), np.int32),
                  "        </Topology>",
                  '        <Geometry GeometryType="XYZ">',
                  "          " + _data_item(e["file"], "x_full", (n, 3), np.float32),
                  "        </Geometry>"]
        for name, shape, dtype in e["fields"]:
            if name == "x_full":
                continue
            kind = "Scalar" if len(shape) == 1 else ("Vector" if shape[1] == 3 else "Matrix")
            lines += [f'        <Attribute Name="{escape(name)}" AttributeType="{kind}" Center="Node">',
                      "          " + _data_item(e["file"], name, shape, dtype),
                      "        </Attribute>"]
        lines.append("      </Grid>")
    lines += ["    </Grid>", "  </Domain>", "</Xdmf>", ""]
    return "\n".join(lines)


class XdmfWriter:
    """Keeps snapshots.xdmf of a run folder up to date (rewritten atomically after each snapshot)."""

    def __init__(self, out_dir, scan=True):
        self.out_dir = out_dir
        self.entries = {}
        if scan and os.path.isdir(out_dir):  # a restart into the same folder keeps the earlier snapshots
            for f in sorted(os.listdir(out_dir)):
                if re.fullmatch(r"snapshot_\d+\.h5", f):
                    try:
                        self.entries[f] = snapshot_entry(os.path.join(out_dir, f))
                    except (OSError, KeyError, StopIteration):
                        pass  # not a readable snapshot: left out of the collection

    def add(self, path, snap=None):
        e = snapshot_entry(path, snap)
        self.entries[e["file"]] = e
        return self.write()

    def write(self):
        entries = sorted(self.entries.values(), key=lambda e: (e["time"], e["file"]))
        for n in sorted({e["n"] for e in entries}):
            ensure_connectivity(self.out_dir, n)
        path = os.path.join(self.out_dir, XDMF_NAME)
        return _write(path, xdmf_text(entries))
