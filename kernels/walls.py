"""The walls pass: Adami, Hu & Adams 2012 extrapolation of p, rho and u onto the dummy wall particles
(docs/model.md#walls).

    p_w = sum_f (p_f + rho_f (g - a_w) . r_wf) W_wf / sum_f W_wf    (fixed walls: a_w = 0; clamped at p_wall_min)
    u~_w = sum_f u_f W_wf / sum_f W_wf;  no-slip walls show 2 u_w - u~_w, free-slip walls u~_w  (v_ext)

With several phases each wall carries phase 0's p_w (ParticleState.p) and the phases >= 1's (p_wall_other), so that
each phase sees its own wall pressure.
"""
from functools import cache

import warp as wp

from .eos import tait_density_perturbation
from .fields import Particles
from .kernel_fn import wendland_c2
from .neighbours import Neighbours
from .params import FLUID, INLET, WALL_NO_SLIP, SPHParams, is_wall
from .pass_config import PassConfig, loop_of

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.struct
class WallsAcc:
    sw: float
    sp: float
    sw1: float  # multiphase: the same sums over phases >= 1, so that each phase sees its own p_w
    sp1: float
    su: wp.vec3


def walls_pair(cfg: PassConfig):
    """One fluid neighbour f of wall particle w: its share of the Shepard sums."""
    MULTI = cfg.multiphase
    OPEN = cfg.open_boundaries

    @wp.func(inline=True)
    def pair(c: Particles, a: WallsAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
        fl_j = c.kind[j] == FLUID
        if wp.static(OPEN):
            fl_j = fl_j or c.kind[j] >= INLET
        if fl_j:
            r = wp.length(x_ji)
            if r < prm.R:
                W = wendland_c2(r, prm.h, prm.alpha)
                rho_j = prm.rho0 + c.rhop[j]
                other = bool(False)
                if wp.static(MULTI):
                    rho_j = prm.ph_rho0[c.phase[j]] + c.rhop[j]
                    other = c.phase[j] != 0
                # r_wf = r_w - r_f = -x_ji; fixed walls: a_w = 0, so g - a_w = g
                pj = (c.p[j] - rho_j * wp.dot(prm.gravity, x_ji)) * W
                if other:
                    a.sp1 += pj
                    a.sw1 += W
                else:
                    a.sp += pj
                    a.sw += W
                a.su += c.v[j] * W
        return a

    return pair


@cache
def walls_kernel(cfg: PassConfig):
    MULTI = cfg.multiphase
    walls_loop = loop_of(cfg, walls_pair(cfg), Particles, WallsAcc)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def walls(
        nb: Neighbours,
        pa: Particles,
        prm: SPHParams,
        p_out: wp.array(dtype=float),
        rhop_out: wp.array(dtype=float),
        v_ext_out: wp.array(dtype=wp.vec3),
        p_wall_other_out: wp.array(dtype=float),
    ):
        i = wp.tid()
        ki = pa.kind[i]
        if not is_wall(ki):
            return
        a = WallsAcc()
        a.sw = float(0.0)
        a.sp = float(0.0)
        a.sw1 = float(0.0)
        a.sp1 = float(0.0)
        a.su = wp.vec3(0.0)
        a = walls_loop(nb, pa.x, i, pa.x[i], prm, pa, a)
        sw = a.sw
        sw1 = a.sw1
        if wp.static(MULTI):
            pw1 = float(0.0)
            if sw1 > 1.0e-6 * prm.alpha:
                pw1 = wp.max(a.sp1 / sw1, prm.p_wall_min)
            p_wall_other_out[i] = pw1
        swu = sw + sw1
        if swu > 1.0e-6 * prm.alpha:
            pw = float(0.0)
            if sw > 1.0e-6 * prm.alpha:
                pw = wp.max(a.sp / sw, prm.p_wall_min)
            p_out[i] = pw
            rhop_out[i] = tait_density_perturbation(pw, prm.rho0, prm.c0, prm.gamma)
            ut = a.su / swu
            if ki == WALL_NO_SLIP:
                v_ext_out[i] = 2.0 * pa.v[i] - ut
            else:
                v_ext_out[i] = ut
        else:
            p_out[i] = 0.0
            rhop_out[i] = 0.0
            v_ext_out[i] = pa.v[i]

    return walls


def launch_walls(kernel: wp.Kernel, n: int, nb: Neighbours, pa: Particles, prm: SPHParams,
                 p_wall_other: wp.array, device) -> None:
    """Reads the fluid's x, v, rhop, p and phase; writes the walls' p, rhop and v_ext (into pa) and, with several
    phases, p_wall_other."""
    wp.launch(kernel, n, inputs=[nb, pa, prm], outputs=[pa.p, pa.rhop, pa.v_ext, p_wall_other], device=device)
