"""Cut a thin slab of fluid particles out of a snapshot, small enough to come back from the GPU machine (
the seed's mid-plane slices drawn on any machine from the run's own Q, vorticity and velocity).

    python benchmarks/gpu/slab.py SNAP.h5 OUT.h5 [--axis y] [--at MID] [--half-width W]

Keeps every per-particle dataset of the fluid particles with |x_axis - at| < W (default: the domain's middle and
two kernel supports) and the snapshot's attributes; float64 datasets are stored as float32, gzip-compressed.
"""
import argparse

import h5py
import numpy as np

from warp_sph import Kind

AXES = {"x": 0, "y": 1, "z": 2}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot")
    ap.add_argument("out")
    ap.add_argument("--axis", choices=tuple(AXES), default="y")
    ap.add_argument("--at", type=float, help="slab centre [m] (default: the middle of the domain)")
    ap.add_argument("--half-width", type=float, help="slab half-width [m] (default: 2 kernel supports, 4 h)")
    a = ap.parse_args(argv)
    ax = AXES[a.axis]
    with h5py.File(a.snapshot, "r") as f, h5py.File(a.out, "w") as g:
        attrs = dict(f.attrs)
        lo, hi = np.asarray(attrs["domain_lo"]), np.asarray(attrs["domain_hi"])
        at = 0.5 * (lo[ax] + hi[ax]) if a.at is None else a.at
        hw = 4.0 * float(attrs["h"]) if a.half_width is None else a.half_width
        kind = f["kind"][()]
        x = f["x_full"][()]
        keep = (kind == Kind.FLUID) & (np.abs(x[:, ax] - at) < hw)
        n = len(kind)
        for k, v in attrs.items():
            g.attrs[k] = v
        g.attrs["slab_axis"], g.attrs["slab_at"], g.attrs["slab_half_width"] = a.axis, at, hw
        for k in f.keys():
            d = f[k]
            if d.shape[:1] != (n,):
                continue
            arr = d[()][keep]
            if arr.dtype == np.float64:
                arr = arr.astype(np.float32)
            g.create_dataset(k, data=arr, compression="gzip", compression_opts=4)
    print(f"{a.out}: {int(keep.sum())} of {n} particles, |{a.axis} - {at:.3f}| < {hw:.3f} m")


if __name__ == "__main__":
    main()
