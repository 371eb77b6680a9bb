"""wp.HashGrid sizing and build (docs/model.md#stage, step 1).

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


def default_max_neighbours(dim, radius_over_dx, safety=1.3):
    """List slots per particle: the lattice neighbours within R + s (pi r^2 or 4/3 pi r^3, r = (R + s)/dx), times a
    safety factor for compression and disorder, plus a few."""
    r = float(radius_over_dx)
    full = math.pi * r**2 if dim == 2 else 4.0 / 3.0 * math.pi * r**3
    return int(math.ceil(safety * full)) + 8


class NeighbourList:
    """Verlet neighbour list: the j within R + s of every particle, rebuilt on the device when some particle
    has moved more than s/2 since the last build (kernels/neighbours.py).  No host synchronisation: build() launches
    the displacement check, the conditional build and the flag reset; invalidate() forces the next build (after any
    host-side change of the particle arrays: reorder, open-boundary compaction, restore, load).  Overflow (a particle
    with more than max_n candidates) is recorded on the device and raised at the next host check(); until then the
    list is truncated (wrong sums), so the Simulation checks it at every host check."""

    def __init__(self, dim, periodic, R, skin, max_n, capacity, device):
        from warp_sph.kernels import neighbours as nk

        self.dim, self.periodic = int(dim), bool(periodic)
        self.R, self.skin = float(R), float(skin)
        self.radius = self.R + self.skin
        self.max_n = int(max_n)
        self.device = device
        n_chunks = (int(capacity) + nk.CHUNK - 1) // nk.CHUNK
        self.idx = wp.zeros((n_chunks, self.max_n, nk.CHUNK), dtype=wp.int32, device=device)
        self.count = wp.zeros(int(capacity), dtype=wp.int32, device=device)
        self.x_ref = wp.zeros(int(capacity), dtype=wp.vec3, device=device)
        self.flag = wp.ones(1, dtype=wp.int32, device=device)  # 1: rebuild at the next build()
        self.builds = wp.zeros(1, dtype=wp.int32, device=device)  # rebuilds so far (diagnostics, benchmarks)
        self.overflow = wp.zeros(2, dtype=wp.int32, device=device)
        self._build_kernel = nk.build_list_kernel(self.dim, self.periodic)
        self._nk = nk

    @property
    def nbytes(self):
        return sum(a.capacity for a in (self.idx, self.count, self.x_ref))

    def invalidate(self):
        self.flag.fill_(1)

    def build(self, grid_id, x, kind, prm, n):
        """Rebuild the list of the first n particles if flagged or if a particle moved more than s/2 (device)."""
        nk, dev = self._nk, self.device
        wp.launch(nk.verlet_displacement_check, n, [x, self.x_ref, (0.5 * self.skin) ** 2, self.flag], device=dev)
        wp.launch(self._build_kernel, n,
                  [grid_id, x, kind, prm, self.radius, self.max_n, self.flag, self.idx, self.count, self.x_ref,
                   self.overflow], device=dev)
        wp.launch(nk.verlet_flag_reset, 1, [self.flag, self.builds], device=dev)

    def overflowed(self):
        """(largest count seen above max_n, one such particle), or None: the host check of the device's record."""
        ov = self.overflow.numpy()
        return (int(ov[0]), int(ov[1])) if ov[0] > 0 else None

    def overflow_message(self, seen, particle):
        return (f"Verlet neighbour list overflow: particle #{particle} (current array order) had {seen} particles "
                f"within R + s = {self.radius:.4g} m, the list holds {self.max_n} per particle")

    def check(self):
        """Host check: raise CapacityError if a particle had more candidates than the list holds."""
        ov = self.overflowed()
        if ov is not None:
            from .errors import CapacityError

            raise CapacityError(self.overflow_message(*ov) + " (set a larger Performance(max_neighbours=...), a "
                                "smaller verlet_skin, or neighbour_list=False)")

    def grow(self, max_n):
        """Reallocate the list with max_n slots per particle (the old entries are dropped: the next build() rebuilds
        it); the overflow record is cleared.  Raises CapacityError where the device has not the memory."""
        from .errors import CapacityError

        n_chunks = self.idx.shape[0]
        old, self.idx = self.idx, None
        del old
        try:
            self.idx = wp.zeros((n_chunks, int(max_n), self._nk.CHUNK), dtype=wp.int32, device=self.device)
        except RuntimeError as e:  # the device's allocator: out of memory
            raise CapacityError(f"Verlet neighbour list: {n_chunks * self._nk.CHUNK * int(max_n) * 4 / 2**30:.2f} GiB "
                                f"for {max_n} slots per particle could not be allocated ({e}); set "
                                "Performance(neighbour_list=False) or a smaller verlet_skin") from None
        self.max_n = int(max_n)
        self.overflow.zero_()
        self.invalidate()

    def builds_count(self):
        return int(self.builds.numpy()[0])
