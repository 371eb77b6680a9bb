"""The free-surface pass: Marrone et al. 2010 detection (docs/model.md#free-surface).

    lambda_i < lambda_surface                 surface
    lambda_surface <= lambda_i < lambda_cand  candidate: surface unless a neighbour lies in the scan region
                                              ("umbrella") of radius R/3 above i along n_i
    lambda_i < lambda_splash or few neighbours splash

The vicinity class (within R of a surface or splash particle) is set by the shift pass (kernels/vicinity.py).
"""
from functools import cache

import warp as wp

from .fields import Gradients, Particles
from .neighbours import Neighbours
from .params import FLUID, SPHParams
from .pass_config import PassConfig, loop_of
from .shifting import FS_INTERIOR, FS_SPLASH, FS_SURFACE, marrone_scan_region_blocks

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.struct
class ScanAcc:
    ni: wp.vec3
    s: float
    test: int  # still a candidate: no neighbour found in the scan region yet
    cls: int


def free_surface_pair(cfg: PassConfig):
    """One neighbour j of candidate i: does it lie in i's scan region?"""
    DIM = cfg.dim

    @wp.func(inline=True)
    def pair(c: Particles, a: ScanAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
        r = wp.length(x_ji)
        if a.test != 0 and r < prm.R and r > 1.0e-9 * prm.h:
            if marrone_scan_region_blocks(x_ji, r, a.ni, a.s, wp.static(DIM)):
                a.cls = FS_INTERIOR
                a.test = 0
        return a

    return pair


@cache
def free_surface_kernel(cfg: PassConfig):
    SCATTER = cfg.surface_scatter
    free_surface_loop = loop_of(cfg, free_surface_pair(cfg), Particles, ScanAcc)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def free_surface(nb: Neighbours, pa: Particles, g: Gradients, prm: SPHParams, fs_out: wp.array(dtype=wp.int32)):
        i = wp.tid()
        if pa.kind[i] != FLUID:
            return
        li = g.lam[i]
        a = ScanAcc()
        a.ni = g.nrm[i]
        a.s = prm.R / 3.0
        a.cls = FS_INTERIOR
        a.test = 0
        if li < prm.lam_fs:
            a.cls = FS_SURFACE
        elif li < prm.lam_cand:
            a.cls = FS_SURFACE
            a.test = 1
        scan = bool(True)
        if wp.static(SCATTER):
            scan = a.test != 0  # only candidates need the scan (the reference path visits every neighbour anyway)
        if scan:
            a = free_surface_loop(nb, pa.x, i, pa.x[i], prm, pa, a)
        cls = a.cls
        if li < prm.lam_splash or g.nneigh[i] < prm.n_min_neigh:
            cls = FS_SPLASH
        fs_out[i] = cls

    return free_surface


def launch_free_surface(kernel: wp.Kernel, n: int, nb: Neighbours, pa: Particles, grads: Gradients, prm: SPHParams,
                        fs: wp.array, device) -> None:
    """Reads x, kind and the gradients pass's lambda, normal and neighbour count; writes the class fs (interior,
    surface or splash)."""
    wp.launch(kernel, n, inputs=[nb, pa, grads, prm], outputs=[fs], device=device)
