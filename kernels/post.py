"""Post-processing kernels: SPH sampling onto a grid (the per-particle diagnostics: kernels/diagnostics.py).

    sample_grid   Shepard-normalised Q, |u| and the water colour function at grid nodes
    sample_points the same at arbitrary points (iso-surface vertices)

Conventions as in terms.py: V_j = m_j / rho_j.
"""
import warp as wp

from .kernel_fn import wendland_c2

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.func
def shepard_weight(r: float, h: float, alpha: float, V_j: float):
    # one term of the Shepard sum  sum_j W(x - x_j) V_j
    return wendland_c2(r, h, alpha) * V_j


# ---------------------------------------------------------------- grid sampling (fluid particles only)
@wp.func
def shepard_sums(grid: wp.uint64, xq: wp.vec3, x: wp.array(dtype=wp.vec3), vol: wp.array(dtype=float),
                 q_val: wp.array(dtype=float), speed: wp.array(dtype=float), water: wp.array(dtype=wp.int32),
                 h: float, alpha: float, R: float):
    # sums over the fluid particles j within R of xq: sum W V, sum Q W V, sum |u| W V, sum_(water) W V
    sw = float(0.0)
    sq = float(0.0)
    su = float(0.0)
    sc = float(0.0)
    q = wp.hash_grid_query(grid, xq, R)
    j = int(0)
    while wp.hash_grid_query_next(q, j):
        r = wp.length(x[j] - xq)
        if r < R:
            w = shepard_weight(r, h, alpha, vol[j])
            sw += w
            sq += q_val[j] * w
            su += speed[j] * w
            if water[j] != 0:
                sc += w
    return wp.vec4(sw, sq, su, sc)


@wp.func
def shepard_fields(s: wp.vec4):
    # Shepard-normalised Q and |u| (0 outside the fluid: sum W V < 1/2), and the colour function
    # c = sum_water W V / max(sum W V, 1): the water fraction inside the fluid, the plain kernel sum at a free surface
    Qn = float(0.0)
    un = float(0.0)
    if s[0] >= 0.5:
        Qn = s[1] / s[0]
        un = s[2] / s[0]
    return wp.vec3(Qn, un, s[3] / wp.max(s[0], 1.0))


@wp.kernel
def sample_grid(grid: wp.uint64, x: wp.array(dtype=wp.vec3), vol: wp.array(dtype=float),
                q_val: wp.array(dtype=float), speed: wp.array(dtype=float), water: wp.array(dtype=wp.int32),
                h: float, alpha: float, R: float, lower: wp.vec3, spacing: float, i_offset: int,
                Q_grid: wp.array3d(dtype=float), speed_grid: wp.array3d(dtype=float),
                colour_grid: wp.array3d(dtype=float)):
    # node (i + i_offset, j, k) of the grid with corner `lower` (slab i_offset.. of a chunked grid)
    i, j, k = wp.tid()
    xq = lower + wp.vec3(float(i + i_offset), float(j), float(k)) * spacing
    f = shepard_fields(shepard_sums(grid, xq, x, vol, q_val, speed, water, h, alpha, R))
    Q_grid[i, j, k] = f[0]
    speed_grid[i, j, k] = f[1]
    colour_grid[i, j, k] = f[2]


@wp.kernel
def sample_points(grid: wp.uint64, x: wp.array(dtype=wp.vec3), vol: wp.array(dtype=float),
                  q_val: wp.array(dtype=float), speed: wp.array(dtype=float), water: wp.array(dtype=wp.int32),
                  h: float, alpha: float, R: float, pts: wp.array(dtype=wp.vec3), speed_out: wp.array(dtype=float)):
    t = wp.tid()
    s = shepard_sums(grid, pts[t], x, vol, q_val, speed, water, h, alpha, R)
    un = float(0.0)
    if s[0] > 0.0:
        un = s[2] / s[0]  # |u| at a surface vertex: Shepard over whatever support there is
    speed_out[t] = un
