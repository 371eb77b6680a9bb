"""Performance settings (docs/performance.md).  None of them changes the model: results differ only by summation order."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ConfigError


@dataclass(frozen=True)
class Performance:
    """reorder_every: permute the particle arrays into hash-grid cell order every this many steps (at the next host
    check; 0 = never; None = every check on CUDA, never on the CPU, where it buys little and a run stays bitwise
    reproducible across restarts).  cuda_graph: replay each step as one captured CUDA graph (None = on for CUDA).
    surface_scatter: surface particles mark their neighbours as free-surface vicinity (a loop over the few surface
    particles) instead of every particle searching its neighbours for a surface one; interior particles skip the
    free-surface scan.

    Neighbour search.  neighbour_list: every neighbour pass of the four RK stages runs over a Verlet list
    (the j within R + s, s = verlet_skin R), rebuilt on the device when a particle has moved more than s/2 since the
    last build (None = on for CUDA, off on the CPU); max_neighbours list slots per particle (None: from the kernel
    support, ~1.3 x 4/3 pi ((R + s)/dx)^3; 200 in 3D at h = 1.5 dx: 800 B/particle), overflow raises CapacityError at
    the next host check.  False: the hash-grid query in every pass (the lean path, ~300 B/particle).
    verlet_skip_grid: build the hash grid only when the list is rebuilt (wp.capture_if, a conditional node in the
    CUDA graph; experimental).  An earlier version of the kernels is timed from its commit's tree
    (benchmarks/speed/ab_step.sh, docs/performance.md#ab)."""

    reorder_every: int | None = None
    cuda_graph: bool | None = None
    surface_scatter: bool = True
    grid_cell_factor: float = 1.0  # hash-grid cell width / support radius (0.5: fewer candidate tests per query)
    block_dim: int | None = None  # CUDA threads per block of the two heavy passes (None: 128, measured; Warp's is 256)
    neighbour_list: bool | None = None
    verlet_skin: float = 0.1  # skin s / R
    max_neighbours: int | None = None
    verlet_skip_grid: bool = False

    @classmethod
    def reference(cls) -> Performance:
        """The unoptimised reference path the benchmarks compare against."""
        return cls(reorder_every=0, cuda_graph=False, surface_scatter=False, grid_cell_factor=1.0, block_dim=256,
                   neighbour_list=False)

    def __post_init__(self):
        r = self.reorder_every
        if r is not None and (not isinstance(r, (int, np.integer)) or isinstance(r, bool) or r < 0):
            raise ConfigError(f"Performance.reorder_every must be an integer >= 0 (0 = never) or None, got {r!r}")
        if self.cuda_graph not in (None, True, False):
            raise ConfigError(f"Performance.cuda_graph must be True, False or None, got {self.cuda_graph!r}")
        f = self.grid_cell_factor
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not 0.2 <= f <= 1.0:
            raise ConfigError(f"Performance.grid_cell_factor must be a number in [0.2, 1], got {f!r}")
        b = self.block_dim
        if b is not None and (isinstance(b, bool) or not isinstance(b, (int, np.integer)) or b not in (32, 64, 128, 256, 512, 1024)):
            raise ConfigError(f"Performance.block_dim must be None or a power of two in [32, 1024], got {b!r}")
        if self.surface_scatter not in (True, False):
            raise ConfigError(f"Performance.surface_scatter must be True or False, got {self.surface_scatter!r}")
        if self.neighbour_list is not None and not isinstance(self.neighbour_list, bool):
            raise ConfigError(f"Performance.neighbour_list must be True, False or None, got {self.neighbour_list!r}")
        s = self.verlet_skin
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0.0 <= s <= 1.0:
            raise ConfigError(f"Performance.verlet_skin must be a number in [0, 1] (skin / support radius), got {s!r}")
        m = self.max_neighbours
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 1 <= m <= 4096):
            raise ConfigError(f"Performance.max_neighbours must be None or an integer in [1, 4096], got {m!r}")
        if not isinstance(self.verlet_skip_grid, bool):
            raise ConfigError(f"Performance.verlet_skip_grid must be True or False, got {self.verlet_skip_grid!r}")

    def resolved(self, device, check_every: int) -> Performance:
        """The settings with the device defaults filled in."""
        r = self.reorder_every if self.reorder_every is not None else (check_every if device.is_cuda else 0)
        g = bool(device.is_cuda) if self.cuda_graph is None else (self.cuda_graph and device.is_cuda)
        nl = bool(device.is_cuda) if self.neighbour_list is None else bool(self.neighbour_list)
        return Performance(reorder_every=int(r), cuda_graph=g, surface_scatter=self.surface_scatter,
                           grid_cell_factor=float(self.grid_cell_factor),
                           block_dim=None if self.block_dim is None else int(self.block_dim),
                           neighbour_list=nl, verlet_skin=float(self.verlet_skin),
                           max_neighbours=None if self.max_neighbours is None else int(self.max_neighbours),
                           verlet_skip_grid=bool(self.verlet_skip_grid))
