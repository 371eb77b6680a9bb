"""Tait equation of state (seed eq. 1, docs/model.md#eos).  Density is carried as rho' = rho - rho0 (float32 digits);
the EOS is evaluated in float64 because (1 + rho'/rho0)^gamma - 1 loses digits in float32."""
import warp as wp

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
