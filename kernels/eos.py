"""Tait equation of state (seed eq. 1, docs/model.md#eos).  Density is carried as rho' = rho - rho0 (float32 digits);
the EOS is evaluated in float64 because (1 + rho'/rho0)^gamma - 1 loses digits in float32.  The eos pass of the stage
(``eos_kernel``, ``launch_eos``) applies it to every fluid particle."""
from functools import cache

import warp as wp

from .fields import Particles
from .params import FLUID, INLET, SPHParams
from .pass_config import PassConfig

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.func
def tait_pressure(rhop: float, rho0: float, c0: float, gamma: float):
    # eq. (1): p = rho0 c0^2 / gamma [ (rho/rho0)^gamma - 1 ]
    ratio = wp.float64(1.0) + wp.float64(rhop) / wp.float64(rho0)
    g = wp.float64(gamma)
    b = wp.float64(rho0) * wp.float64(c0) * wp.float64(c0) / g
    return float(b * (wp.pow(ratio, g) - wp.float64(1.0)))


@wp.func
def tait_density_perturbation(p: float, rho0: float, c0: float, gamma: float):
    # inverse of eq. (1): rho - rho0 = rho0 [ (1 + gamma p / (rho0 c0^2))^(1/gamma) - 1 ]
    g = wp.float64(gamma)
    arg = wp.float64(1.0) + g * wp.float64(p) / (wp.float64(rho0) * wp.float64(c0) * wp.float64(c0))
    arg = wp.max(arg, wp.float64(1.0e-6))
    return float(wp.float64(rho0) * (wp.pow(arg, wp.float64(1.0) / g) - wp.float64(1.0)))


# ---------------------------------------------------------------------------------------------- the eos pass
@cache
def eos_kernel(cfg: PassConfig):
    """p_i = f_chi(rho_i) for fluid (and, with open boundaries, buffer) particles (docs/model.md#eos)."""
    MULTI = cfg.multiphase
    OPEN = cfg.open_boundaries

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def eos(pa: Particles, prm: SPHParams, p_out: wp.array(dtype=float)):
        i = wp.tid()
        fl = pa.kind[i] == FLUID
        if wp.static(OPEN):
            fl = fl or pa.kind[i] >= INLET  # buffer particles: p from their prescribed density
        if fl:
            if wp.static(MULTI):
                c = pa.phase[i]  # per-phase Tait EOS (docs/model.md#eos)
                p_out[i] = tait_pressure(pa.rhop[i], prm.ph_rho0[c], prm.ph_c0[c], prm.ph_gamma[c])
            else:
                p_out[i] = tait_pressure(pa.rhop[i], prm.rho0, prm.c0, prm.gamma)

    return eos


def launch_eos(kernel: wp.Kernel, n: int, pa: Particles, prm: SPHParams, device) -> None:
    """Reads kind, phase and rhop; writes the fluid's pressure into pa.p."""
    wp.launch(kernel, n, inputs=[pa, prm], outputs=[pa.p], device=device)
