"""FTLE iso-surfaces for ``warp-sph post RUN_DIR --ftle T --ftle-iso S``: the drawing half of the FTLE.

The FTLE itself (the flow map between snapshots, the datasets ftle / ftle_backward) is computed by
warp_sph/post/ftle_run.py; with iso set (3D runs) this adds usd/ftle_K.usdc, the mesh of the FTLE = iso surface
(grid sampling of warp_sph/post/sampling.py and render/iso.py's marching cubes on the fluid's FTLE,
Shepard-normalised; particles without an FTLE are left out of the sums): a closed sheet around the region
sigma > iso, so a thin ridge appears as two sheets hugging it.
"""
from __future__ import annotations

import os

import h5py
import numpy as np

from warp_sph.errors import ConfigError
from warp_sph.io.run_dir import snapshot_paths
from warp_sph.kernels.enums import Kind
from warp_sph.post.ftle_run import add_ftle, check_ftle_args, dataset_name
from warp_sph.post.sampling import ParticleField, fluid_images, periodic_box

from .iso import IsoMesh, iso_surfaces

FTLE_COLOUR = (0.6, 0.1, 0.7)


def ftle_surface(snap: dict, sigma: np.ndarray, level: float, spacing=None, device="cpu") -> IsoMesh:
    """Iso-surface sigma = level [1/s] of a 3D snapshot's per-particle FTLE (NaN entries left out)."""
    if int(snap["dim"]) != 3:
        raise ConfigError(f"--ftle-iso: iso-surfaces need a 3D run, this snapshot is {snap['dim']}D")
    k, x, vol, v = fluid_images(snap)
    fluid = np.asarray(snap["kind"]) == Kind.FLUID
    s = np.asarray(sigma, np.float32)[fluid][k]
    ok = np.isfinite(s)
    pf = ParticleField(x[ok], vol[ok], float(snap["h"]), device, Q=s[ok], speed=np.linalg.norm(v[ok], axis=1))
    if pf.n:
        pf.lo, pf.hi = periodic_box(snap, pf.lo, pf.hi)
    sp = float(snap["dx"]) if spacing is None else float(spacing)
    return iso_surfaces(pf, sp, {"ftle": ("Q", float(level))})["ftle"]


def write_mesh_usd(mesh: IsoMesh, path: str, name="FTLE", colour=FTLE_COLOUR, up="Z"):
    """One-mesh USD stage (/World/<name>, metres, upAxis `up`), written atomically."""
    from pxr import Usd, UsdGeom

    from .usd import _write_mesh, export_atomic

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if up == "Z" else UsdGeom.Tokens.y)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    _write_mesh(stage, f"/World/{name}", mesh, colour, Usd.TimeCode.Default())
    export_atomic(stage.GetRootLayer(), path)


def ftle_run(run_dir: str, window: float, paths, device="cpu", iso=None, spacing=None, quiet=True) -> dict:
    """Add the FTLE over `window` [s] (< 0: backward) to the snapshots `paths` [(k, path)] of run_dir
    (warp_sph.post.ftle_run.add_ftle) and, with iso set, write the iso-surface of each as usd/<dataset>_K.usdc."""
    check_ftle_args(window, iso)
    if iso is not None:
        with h5py.File(snapshot_paths(run_dir)[0][1], "r") as f:
            if int(f.attrs.get("dim", 3)) != 3:
                raise ConfigError(f"--ftle-iso: iso-surfaces need a 3D run, {run_dir} is {int(f.attrs['dim'])}D")
    meshes = []

    def draw(k, snap0, sig):
        mesh = ftle_surface(snap0, sig, iso, spacing=spacing, device=device)
        out = os.path.join(run_dir, "usd", f"{dataset_name(window)}_{k}.usdc")
        write_mesh_usd(mesh, out)
        meshes.append({"frame": k, "faces": mesh.n_faces, "path": out})

    out = add_ftle(run_dir, window, paths, device=device, on_frame=draw if iso is not None else None, quiet=quiet)
    return dict(out, ftle_meshes=meshes)
