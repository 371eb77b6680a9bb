"""The integer codes the kernels and the host share, defined once: particle kinds (ParticleState.kind,
the snapshot's `kind`), free-surface classes (scratch fs, the snapshot's `free_surface`) and open-boundary kinds.

Python code compares with the IntEnum members (`snap["kind"] == Kind.FLUID`; an IntEnum equals its int, so numpy
comparisons work unchanged); the kernels use the wp.constant of the same number (kernels/params.py FLUID, ...,
kernels/shifting.py FS_*, kernels/open_boundary.py OB_*), built from these members: the numbers appear only here."""
from enum import IntEnum


class Kind(IntEnum):
    """Particle kind.  Walls are mirrored (free slip) or no-slip (docs/model.md#boundaries); inlet/outlet buffer
    particles move with a prescribed velocity (docs/open-boundaries.md); DEAD marks a deleted particle until the
    compaction removes it."""

    FLUID = 0
    WALL_FREE_SLIP = 1
    WALL_NO_SLIP = 2
    INLET = 3
    OUTLET = 4
    DEAD = 7


class SurfaceClass(IntEnum):
    """Free-surface class of a fluid particle (Marrone 2010 detection, kernels/shifting.py)."""

    INTERIOR = 0
    VICINITY = 1
    SURFACE = 2
    SPLASH = 3


class BoundaryKind(IntEnum):
    """Kind of an open boundary (OpenBoundaries.kind on the device)."""

    INLET = 0
    OUTLET = 1


WALL_KINDS = (Kind.WALL_FREE_SLIP, Kind.WALL_NO_SLIP)
KIND_NAMES = {int(k): k.name.lower() for k in Kind if k is not Kind.DEAD}  # by code, for reports
SURFACE_NAMES = tuple(c.name.lower() for c in SurfaceClass)  # by code, for reports
