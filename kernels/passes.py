"""The passes of one RK stage (docs/model.md#stage), composed for one configuration.

Each pass is a module of its own, holding its pair functions, its kernel factory over the one neighbour loop of
kernels/neighbours.py and its launcher (typed structs in, named outputs out: kernels/fields.py):

    eos           eos.py           p_i = f_chi(rho_i) for fluid particles                      (eq. 1, #eos)
    walls         walls.py         Adami 2012 extrapolation of p, rho, u onto wall particles   (#walls)
    gradients     gradients.py     M_i, L_i, lambda_i, normals, <grad rho>^L, grad u -> ||D||, (#operators, #shifting)
                                   raw PST du*
    free_surface  free_surface.py  Marrone's scan-region test (free-surface class)             (#free-surface)
    shift         vicinity.py      vicinity class, surface treatment, projections, limiter     (#shifting-near-surface)
    rhs           rhs.py           d rho/dt and du/dt: C1-C3, M1-M3, F^v, F^int, gravity       (eq. 2-6)

``build_passes(cfg)`` returns the kernels of one :class:`PassConfig` (each specialised with ``wp.static``, so that a
term a scene switches off is not compiled), cached: one kernel set per distinct configuration.
"""
from dataclasses import dataclass
from functools import cache

import warp as wp

from .eos import eos_kernel
from .free_surface import free_surface_kernel
from .gradients import gradients_kernel
from .pass_config import PassConfig
from .rhs import rhs_kernel
from .vicinity import mark_vicinity_kernel, shift_kernel
from .walls import walls_kernel


@dataclass(frozen=True)
class Passes:
    """The kernels of one stage for one configuration; mark_vicinity is None without PassConfig.surface_scatter."""

    cfg: PassConfig
    eos: wp.Kernel
    walls: wp.Kernel
    gradients: wp.Kernel
    free_surface: wp.Kernel
    mark_vicinity: wp.Kernel | None
    shift: wp.Kernel
    rhs: wp.Kernel


@cache
def build_passes(cfg: PassConfig) -> Passes:
    return Passes(cfg=cfg, eos=eos_kernel(cfg), walls=walls_kernel(cfg), gradients=gradients_kernel(cfg),
                  free_surface=free_surface_kernel(cfg),
                  mark_vicinity=mark_vicinity_kernel(cfg) if cfg.surface_scatter else None,
                  shift=shift_kernel(cfg), rhs=rhs_kernel(cfg))
