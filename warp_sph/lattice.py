"""Lattice points: the cell-centred particle sites that scenes, walls and inlet buffers are built from.

Its own module, below scene.py and open_boundary.py, so that both use it without importing each other."""
from __future__ import annotations

import math

import numpy as np


def lattice_box(lo, hi, dx, dim):
    """Cell-centred lattice points lo + (k + 1/2) dx strictly inside [lo, hi] (3-component, z = 0 in 2D)."""
    axes = []
    for a in range(dim):
        n = int(math.floor((hi[a] - lo[a]) / dx + 1e-6))
        axes.append(lo[a] + (np.arange(n) + 0.5) * dx)
    if dim == 2:
        X, Y = np.meshgrid(axes[0], axes[1], indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    else:
        X, Y, Z = np.meshgrid(*axes, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    return pts


def lattice_count(lo, hi, dx, dim) -> int:
    """How many points lattice_box(lo, hi, dx, dim) holds (computed without building them)."""
    return int(np.prod([math.floor((hi[a] - lo[a]) / dx + 1e-6) for a in range(dim)], dtype=float))
