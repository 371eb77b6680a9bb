"""The snapshot: ONE table of what a snapshot holds, used by everything that writes, reads or moves one.

A snapshot is a dict: the per-particle arrays of FIELDS plus the scalars and small arrays of ATTRS (HDF5 attributes
in the files, io/hdf5.py).  Simulation assembles it from the table (fields() below), io/hdf5.py writes and checks its
datasets against it, a restart reads the fields marked `restart`, the XDMF index (io/xdmf.py) lists the per-particle
fields of rank <= 2, and the MPI gather (parallel/driver.py) concatenates exactly the FIELDS entries over the ranks.
Adding a field means adding one FieldSpec here (and, for a run field, where Simulation takes it from: `source`).

Shapes are written with N (all particles, id order: fluid first, then walls, then inlet buffers) and dim (2 or 3)."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .model import Model
from .open_boundary_setup import OpenBoundary
from .particle_set import ParticleSet

FORMAT_VERSION = 1


@dataclass(frozen=True)
class FieldSpec:
    """One per-particle dataset of a snapshot.

    shape: of "N", "dim" and numbers; dtype: numpy dtype name; fluid_only: 0 at wall (and buffer) particles;
    restart: a restart reads it (ParticleSet attribute `pset`); written_by: "run" (every snapshot of a run), "open"
    (runs with open boundaries), "post" (added by `warp-sph post`); source: where Simulation takes a run field from
    ("state.<array>" / "scratch.<array>" of the Solver, or "derived": computed in Simulation.snapshot)."""

    name: str
    shape: tuple
    dtype: str
    unit: str
    fluid_only: bool = False
    restart: bool = False
    written_by: str = "run"
    source: str = "derived"
    pset: str | None = None
    doc: str = ""

    def dims(self, n: int, dim: int) -> tuple:
        """The shape for n particles in dim dimensions."""
        return tuple(n if s == "N" else dim if s == "dim" else int(s) for s in self.shape)

    @property
    def xdmf(self) -> bool:
        """Listed as a ParaView attribute: rank <= 2 (x_full is the geometry, x its dim-component copy)."""
        return len(self.shape) <= 2 and self.name != "x"


N, DIM = "N", "dim"
FIELDS = (
    FieldSpec("x", (N, DIM), "float32", "m", doc="positions"),
    FieldSpec("x_full", (N, 3), "float32", "m", restart=True, pset="x", doc="all three position components"),
    FieldSpec("v", (N, DIM), "float32", "m/s", restart=True, source="state.v", pset="v", doc="velocity"),
    FieldSpec("rho", (N,), "float64", "kg/m^3", doc="density rho0(phase) + rho_perturbation"),
    FieldSpec("rho_perturbation", (N,), "float32", "kg/m^3", restart=True, source="state.rhop", pset="rhop",
              doc="rho - rho0, the integrated variable"),
    FieldSpec("p", (N,), "float32", "Pa", source="state.p", doc="pressure"),
    FieldSpec("mass", (N,), "float32", "kg", restart=True, source="state.mass", pset="mass"),
    FieldSpec("kind", (N,), "int32", "", restart=True, source="state.kind", pset="kind",
              doc="particle kind (warp_sph.Kind)"),
    FieldSpec("id", (N,), "int32", "", restart=True, source="state.id", pset="id", doc="particle id"),
    FieldSpec("phase", (N,), "int32", "", restart=True, source="state.phase", pset="phase", doc="phase id"),
    FieldSpec("lambda", (N,), "float32", "", fluid_only=True, source="scratch.lam",
              doc="min eigenvalue of the renormalisation matrix M_i"),
    FieldSpec("free_surface", (N,), "int32", "", fluid_only=True, source="scratch.fs",
              doc="free-surface class (warp_sph.SurfaceClass)"),
    FieldSpec("norm_D", (N,), "float32", "1/s", fluid_only=True, source="scratch.norm_D",
              doc="||D|| = sqrt(2 D:D)"),
    FieldSpec("shift_velocity", (N, DIM), "float32", "m/s", fluid_only=True, source="scratch.du",
              doc="particle-shifting velocity"),
    FieldSpec("Q", (N,), "float32", "1/s^2", fluid_only=True, doc="Q criterion (seed eq. 7; kernels/diagnostics.py)"),
    FieldSpec("vorticity", (N, 3), "float32", "1/s", fluid_only=True),
    FieldSpec("velocity_gradient", (N, DIM, DIM), "float32", "1/s", fluid_only=True,
              doc="G[a, b] = du_a/dx_b, renormalised"),
    FieldSpec("obid", (N,), "int32", "", restart=True, written_by="open", source="state.obid", pset="obid",
              doc="open boundary of a buffer particle (-1: none)"),
    FieldSpec("ftle", (N,), "float32", "1/s", written_by="post",
              doc="forward FTLE (NaN where undefined; warp-sph post --ftle T > 0)"),
    FieldSpec("ftle_backward", (N,), "float32", "1/s", written_by="post",
              doc="backward FTLE (warp-sph post --ftle T < 0)"),
)
FIELD = {f.name: f for f in FIELDS}

# snapshot entries stored as HDF5 attributes: (name, unit, what); "model" (JSON of warp_sph.Model) and
# "format_version" are written by io/hdf5.py itself
ATTRS = (
    ("time", "s", ""), ("step", "", ""), ("dim", "", ""), ("dx", "m", ""), ("h", "m", ""), ("scene", "", "name"),
    ("domain_lo", "m", ""), ("domain_hi", "m", ""), ("period", "m", "0 = not periodic"), ("gravity", "m/s^2", ""),
    ("n_fluid", "", ""), ("n_wall", "", ""),
    ("output_index", "", "number k of snapshot_k.h5; in last_good.h5 the last k written; a restart numbers its "
                         "snapshots from output_index + 1"),
    ("open_boundaries", "", "JSON list of warp_sph.OpenBoundary"), ("mass_in_total", "kg", "open boundaries"),
    ("mass_out_total", "kg", ""), ("mass_back_total", "kg", ""), ("mass_deleted_total", "kg", ""),
    ("mass_in_by_phase", "kg", "the same per phase id"), ("mass_out_by_phase", "kg", ""), ("mass_back_by_phase", "kg", ""),
    ("mass_deleted_by_phase", "kg", ""),
    ("ftle_window", "s", "warp-sph post --ftle: the actual t1 - t0"), ("ftle_backward_window", "s", ""),
    ("output_every", "s", "run: what a restart or resume continues with"), ("t_end", "s", ""),
    ("dt_last", "s", "the last step as the host saw it at the last check"), ("dt_last_nonzero", "s", ""),
    ("next_id", "", "id of the next spawned particle"),
    ("scene_arguments", "", "JSON of what warp_sph.scenes.load built the scene from"),
)
ATTR_NAMES = tuple(a[0] for a in ATTRS)


def schema_text() -> str:
    """The table as text (io/hdf5.py appends it to its docstring)."""
    lines = ["  datasets (N = all particles, fluid first):"]
    for f in FIELDS:
        shape = "(" + ", ".join(map(str, f.shape)) + (",)" if len(f.shape) == 1 else ")")
        flags = ", ".join(x for x in (("0 at walls" if f.fluid_only else ""), ("restart reads it" if f.restart else ""),
                                      ("" if f.written_by == "run" else f"written by: {f.written_by}")) if x)
        unit = f" [{f.unit}]" if f.unit else ""
        lines.append(f"    {f.name} {shape} {f.dtype}{unit}" + (f"  {f.doc}" if f.doc else "")
                     + (f"  ({flags})" if flags else ""))
    lines.append("  attributes: format_version, model (JSON of warp_sph.Model), "
                 + ", ".join(f"{n} [{u}]" if u else n for n, u, _ in ATTRS))
    return "\n".join(lines) + "\n"


def check_fields(snap: dict):
    """ValueError naming a per-particle array of `snap` that is not in FIELDS or has another dtype (what
    io/hdf5.py writes is exactly the table)."""
    for k, v in snap.items():
        if isinstance(v, np.ndarray) and k not in ATTR_NAMES:
            spec = FIELD.get(k)
            if spec is None:
                raise ValueError(f"snapshot array {k!r} is not a field of warp_sph.snapshot.FIELDS")
            if v.dtype != np.dtype(spec.dtype):
                raise ValueError(f"snapshot field {k!r} has dtype {v.dtype}, the table says {spec.dtype}")


def bytes_per_particle(dim: int, open_boundaries: bool = False) -> int:
    """Bytes of one particle's datasets in a snapshot a run writes (the FIELDS written by every run, and with open
    boundaries theirs): what a run's output costs on disk, before HDF5's own overhead."""
    written = ("run", "open") if open_boundaries else ("run",)
    return sum(np.dtype(f.dtype).itemsize * math.prod(f.dims(1, dim)) for f in FIELDS if f.written_by in written)


def per_particle(snap: dict) -> list:
    """Names of the FIELDS entries a snapshot holds (what the MPI gather concatenates over the ranks)."""
    return [f.name for f in FIELDS if f.name in snap]


def particleset_from_snapshot(snap: dict, path=None) -> ParticleSet:
    """The ParticleSet a restart (or `warp-sph post`) continues from: the `restart` fields and the attributes."""
    try:
        return _particleset(snap)
    except (KeyError, IndexError, TypeError, ValueError) as e:
        if isinstance(e, ConfigError):
            raise
        what = f"snapshot {path}" if path is not None else "the snapshot"
        raise ConfigError(f"{what} is incomplete or inconsistent ({type(e).__name__}: {e})") from None


def _particleset(snap: dict) -> ParticleSet:
    optional = ("id", "obid")  # older files lack id; obid only with open boundaries
    arrays = {f.pset: np.asarray(snap[f.name], f.dtype) for f in FIELDS
              if f.restart and (f.name in snap or f.pset not in optional)}
    arrays["v"] = _full3(arrays["v"])
    return ParticleSet(
        **arrays,
        dim=int(snap["dim"]),
        dx=float(snap["dx"]),
        h=float(snap["h"]),
        domain_lo=np.asarray(snap["domain_lo"], float),
        domain_hi=np.asarray(snap["domain_hi"], float),
        period=np.asarray(snap["period"], float),
        model=Model.from_dict(snap["model"]),
        gravity=np.asarray(snap["gravity"], float),
        name=str(snap.get("scene", "custom")),
        open_boundaries=[OpenBoundary.from_dict(d) for d in json.loads(snap.get("open_boundaries", "[]"))],
    )


def _full3(a):
    a = np.asarray(a)
    if a.shape[1] == 3:
        return a
    return np.concatenate([a, np.zeros((len(a), 3 - a.shape[1]), a.dtype)], axis=1)
