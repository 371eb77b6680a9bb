"""The shift pass: the vicinity class and the treatment of du* near the free surface, walls and interfaces
(docs/model.md#shifting-near-surface, #shifting).

    vicinity      interior fluid particles within R of a surface or splash particle
    du_i          splash: 0; surface/vicinity: 0 ("zero", decision 005) or (I - n n) du* where n . du* >= 0
                  ("project"); then the interface and wall projections, the limiter |du| <= U_max / 2 and, with open
                  boundaries, the ramp near the buffers

Two ways to the vicinity class, chosen at compile time (PassConfig.surface_scatter): the surface particles mark
their interior neighbours (``mark_vicinity``, a loop over the few surface particles; the default) or every interior
particle searches its neighbours for a surface one (inside ``shift``).  Both give the same set.
"""
from functools import cache

import warp as wp

from .fields import Gradients, Particles
from .neighbours import Neighbours
from .params import FLUID, SPHParams
from .pass_config import PassConfig, loop_of
from .shifting import (
    FS_INTERIOR,
    FS_SPLASH,
    FS_SURFACE,
    FS_VICINITY,
    shift_free_surface_projection,
    shift_interface_projection,
    shift_limiter,
    shift_wall_projection,
)

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.struct
class ClassCtx:
    kind: wp.array(dtype=wp.int32)
    fs: wp.array(dtype=wp.int32)


@wp.struct
class ClassAcc:
    cls: int


@wp.func(inline=True)
def mark_vicinity_pair(c: ClassCtx, a: ClassAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
    if j != i and c.kind[j] == FLUID:
        if c.fs[j] == FS_INTERIOR:
            if wp.length(x_ji) < prm.R:
                c.fs[j] = FS_VICINITY
    return a


@wp.func(inline=True)
def vicinity_pair(c: ClassCtx, a: ClassAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
    if c.kind[j] == FLUID and j != i:
        cj = c.fs[j]
        if cj == FS_SURFACE or cj == FS_SPLASH:
            if wp.length(x_ji) < prm.R:
                a.cls = FS_VICINITY
    return a


@cache
def mark_vicinity_kernel(cfg: PassConfig):
    mark_vicinity_loop = loop_of(cfg, mark_vicinity_pair, ClassCtx, ClassAcc)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def mark_vicinity(nb: Neighbours, pa: Particles, prm: SPHParams, fs: wp.array(dtype=wp.int32)):
        # a surface or splash particle marks its interior fluid neighbours as vicinity (the same set as the
        # neighbour search of the shift kernel without the scatter).  Concurrent writes store the same value, and a
        # thread reading its own class only asks "surface or splash?", which INTERIOR -> VICINITY never changes.
        i = wp.tid()
        if pa.kind[i] != FLUID:
            return
        ci = fs[i]
        if ci != FS_SURFACE and ci != FS_SPLASH:
            return
        c = ClassCtx()
        c.kind = pa.kind
        c.fs = fs
        a = ClassAcc()
        a.cls = ci
        a = mark_vicinity_loop(nb, pa.x, i, pa.x[i], prm, c, a)

    return mark_vicinity


@cache
def shift_kernel(cfg: PassConfig):
    SCATTER = cfg.surface_scatter
    SURF_SHIFT_ZERO = cfg.surface_shift_zero
    MULTI = cfg.multiphase
    OPEN = cfg.open_boundaries
    vicinity_loop = loop_of(cfg, vicinity_pair, ClassCtx, ClassAcc)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def shift(nb: Neighbours, pa: Particles, g: Gradients, shift_scale: wp.array(dtype=float), prm: SPHParams,
              fs: wp.array(dtype=wp.int32), du: wp.array(dtype=wp.vec3)):
        i = wp.tid()
        if pa.kind[i] != FLUID:
            return
        cls = fs[i]
        # surface particles project along the truncation direction -sum grad W V: du* is dominated by exactly
        # that vector there, and the renormalised (Marrone) normal, a few degrees off it, left a large spurious
        # tangential shift (measured: corner vortices in the hydrostatic tank)
        n = g.nrm_raw[i]
        if cls == FS_INTERIOR and wp.static(not SCATTER):
            c = ClassCtx()
            c.kind = pa.kind
            c.fs = fs
            a = ClassAcc()
            a.cls = cls
            a = vicinity_loop(nb, pa.x, i, pa.x[i], prm, c, a)
            cls = a.cls
            # vicinity particles too: the <grad lambda> normal left the same spurious tangential shift one to three
            # layers below a flat surface (docs/decisions/005-no-shifting-at-the-surface.md), so it is not computed
        dui = shift_free_surface_projection(du[i], n, cls)
        if wp.static(SURF_SHIFT_ZERO):
            if cls != FS_INTERIOR:
                # no shifting within one support of the free surface (TrixiParticles' variant,
                # docs/decisions/005-no-shifting-at-the-surface.md)
                dui = wp.vec3(0.0)
        if wp.static(MULTI):
            dui = shift_interface_projection(dui, g.other_dir[i])
        dui = shift_limiter(shift_wall_projection(dui, g.wall_dir[i]), prm.du_max)
        if wp.static(OPEN):
            dui = dui * shift_scale[i]  # ramped off near the buffers (docs/open-boundaries.md#shifting-ramp)
        du[i] = dui
        # neighbours only test fs for SURFACE/SPLASH, which this write (INTERIOR -> VICINITY) never sets: no race
        fs[i] = cls

    return shift


def launch_shift(mark_vicinity: wp.Kernel | None, shift: wp.Kernel, n: int, nb: Neighbours, pa: Particles,
                 grads: Gradients, shift_scale: wp.array, prm: SPHParams, fs: wp.array, device) -> None:
    """Reads the class fs of the free-surface pass, the normals and directions of the gradients pass (and the
    buffers' shift_scale); adds the vicinity class to fs and writes the final du (grads.du, in place).
    ``mark_vicinity`` None: the shift kernel searches for the vicinity itself (surface_scatter off)."""
    if mark_vicinity is not None:
        wp.launch(mark_vicinity, n, inputs=[nb, pa, prm], outputs=[fs], device=device)
    wp.launch(shift, n, inputs=[nb, pa, grads, shift_scale, prm], outputs=[fs, grads.du], device=device)
