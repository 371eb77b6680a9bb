"""ParticleSet: the host-side particle arrays of a built scene (Scene.build), of a restart snapshot, or of one rank's
slab under MPI: what a Solver is made from."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from warp_sph.kernels.enums import Kind

from .model import Model


@dataclass
class ParticleSet:
    """Host-side particle arrays of a built scene (float32/int32, positions always 3-component)."""

    x: np.ndarray
    v: np.ndarray
    rhop: np.ndarray  # rho - rho0
    mass: np.ndarray
    kind: np.ndarray
    phase: np.ndarray
    dim: int
    dx: float
    h: float
    domain_lo: np.ndarray
    domain_hi: np.ndarray
    period: np.ndarray  # box length along periodic axes, 0 elsewhere
    model: Model
    gravity: np.ndarray
    name: str = "custom"
    # wall particles: offset to the mirror image of the particle through the wall surface (r_I = r_w + mirror),
    # used for the no-slip velocity (docs/model.md#no-slip); 0 where unknown (then Adami's Shepard velocity is used)
    wall_mirror: np.ndarray = None
    # open boundaries (docs/open-boundaries.md): their descriptions, and per particle the boundary of a buffer particle
    open_boundaries: list = field(default_factory=list)
    obid: np.ndarray = None
    capacity: int | None = None  # particle slots on the device (open boundaries change the count)
    id: np.ndarray = None  # particle ids (None: 0..n-1); a restart keeps those of the run

    @property
    def n(self):
        return len(self.kind)

    @property
    def n_fluid(self):
        return int(np.count_nonzero(self.kind == Kind.FLUID))

    @property
    def n_wall(self):
        return int(np.count_nonzero((self.kind == Kind.WALL_FREE_SLIP) | (self.kind == Kind.WALL_NO_SLIP)))
