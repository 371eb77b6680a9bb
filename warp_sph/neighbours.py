"""wp.HashGrid sizing and build (spec §9 step 1).

Warp's hash grid maps cells to buckets modulo its dimensions, so distant cells share buckets and a query returns a
superset of the neighbours: every kernel tests the distance.  The grid is sized to the domain (capped in cell count)
so that aliasing stays rare, and rebuilt at every RK stage.  Periodic axes use image queries (kernels/params.py).
"""
import math

import numpy as np
import warp as wp

MAX_CELLS = 1 << 24


def grid_dims(domain_lo, domain_hi, cell, dim, n_particles, max_cells=MAX_CELLS):
    """Cells per axis covering the domain with cells of width `cell` (>= support radius)."""
    ext = np.maximum(np.asarray(domain_hi) - np.asarray(domain_lo), cell)
    dims = [max(1, int(math.ceil(ext[a] / cell)) + 1) for a in range(3)]
    if dim == 2:
        dims[2] = 1
    cap = min(max_cells, max(64, 8 * n_particles))
    while dims[0] * dims[1] * dims[2] > cap and max(dims) > 1:
        # shrink the largest axes by 20% (at least one cell) until the cell count fits
        dims = [max(1, min(d - 1, int(math.ceil(d / 1.25)))) if d > 1 else 1 for d in dims]
    return tuple(dims)


class NeighbourGrid:
    """Owns the wp.HashGrid of one simulation."""

    def __init__(self, domain_lo, domain_hi, support_radius, dim, n_particles, device, cell_factor=1.0):
        # cell width = cell_factor x support radius: the query visits the cells overlapping [x - R, x + R], so
        # cells of R/2 visit 5^dim smaller cells and test ~40% fewer candidates in 3D than cells of R
        self.cell = float(support_radius) * float(cell_factor) * 1.0001
        self.dims = grid_dims(domain_lo, domain_hi, self.cell, dim, n_particles)
        self.grid = wp.HashGrid(*self.dims, device=device)
        self.grid.reserve(max(1, n_particles))

    @property
    def id(self):
        return self.grid.id

    def build(self, x):
        self.grid.build(x, self.cell)
