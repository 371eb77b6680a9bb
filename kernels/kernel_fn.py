"""Wendland C2 kernel, support 2h (docs/model.md#kernel).
Convention: grad returns grad_i W_ij, pointing from i towards j."""
import math

import warp as wp

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


def wendland_c2_alpha(dim: int, h: float) -> float:
    """Normalisation alpha_n of the Wendland C2 kernel: 7/(4 pi h^2) in 2D, 21/(16 pi h^3) in 3D."""
    if dim == 2:
        return 7.0 / (4.0 * math.pi * h * h)
    if dim == 3:
        return 21.0 / (16.0 * math.pi * h**3)
    raise ValueError(f"dim must be 2 or 3, got {dim}")


def wendland_c2_value(r: float, h: float, alpha: float) -> float:
    """Host (Python) twin of :func:`wendland_c2`, for set-up constants such as W(dx)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return alpha * t**4 * (2.0 * q + 1.0)


@wp.func
def wendland_c2(r: float, h: float, alpha: float):
    # W = alpha (1 - q/2)^4 (2q + 1)
    q = r / h
    w = float(0.0)
    if q < 2.0:
        t = 1.0 - 0.5 * q
        w = alpha * t * t * t * t * (2.0 * q + 1.0)
    return w


@wp.func
def wendland_c2_dwdr(r: float, h: float, alpha: float):
    # dW/dr = (alpha/h)(-5q)(1 - q/2)^3
    q = r / h
    d = float(0.0)
    if q < 2.0:
        t = 1.0 - 0.5 * q
        d = (alpha / h) * (-5.0 * q) * t * t * t
    return d


@wp.func
def wendland_c2_grad(x_ji: wp.vec3, r: float, h: float, alpha: float):
    # docs/model.md#notation: grad_i W_ij = W'(r) (r_i - r_j)/r = -W'(r) x_ji / r   (points from i towards j)
    g = wp.vec3(0.0)
    if r > 1.0e-12 * h:
        g = x_ji * (-wendland_c2_dwdr(r, h, alpha) / r)
    return g
