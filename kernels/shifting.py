"""Renormalisation-matrix algebra, Marrone 2010 free-surface detection and Sun 2019 particle shifting
(docs/model.md#operators, docs/model.md#shifting)."""
import warp as wp

from .enums import SurfaceClass

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})

# free-surface classes: the numbers of kernels/enums.py SurfaceClass
FS_INTERIOR = wp.constant(int(SurfaceClass.INTERIOR))
FS_VICINITY = wp.constant(int(SurfaceClass.VICINITY))
FS_SURFACE = wp.constant(int(SurfaceClass.SURFACE))
FS_SPLASH = wp.constant(int(SurfaceClass.SPLASH))


@wp.func
def min_eigenvalue_2d(M: wp.mat33):
    # lambda_i = min eigenvalue of the symmetric 2x2 block of M_i (docs/model.md#operators)
    a = M[0, 0]
    d = M[1, 1]
    b = 0.5 * (M[0, 1] + M[1, 0])
    tr = 0.5 * (a + d)
    disc = wp.sqrt(wp.max(0.25 * (a - d) * (a - d) + b * b, 0.0))
    return tr - disc


@wp.func
def min_eigenvalue_3d(M: wp.mat33):
    # lambda_i = min eigenvalue of the symmetrised 3x3 M_i (docs/model.md#operators)
    S = 0.5 * (M + wp.transpose(M))
    Q = wp.mat33()
    d = wp.vec3()
    wp.eig3(S, Q, d)
    return wp.min(d[0], wp.min(d[1], d[2]))


@wp.func
def completed_min_eigenvalue(M: wp.mat33, dim: int):
    # 2D: M_i has no z row or column; completed with M[2, 2] = 1 its inverse and its eigenvalues are the 2x2 block's
    # (docs/model.md#operators).  Returns (the completed M, lambda_i = its smallest eigenvalue)
    Mc = M
    lam = float(0.0)
    if dim == 2:
        Mc[2, 2] = 1.0
        lam = min_eigenvalue_2d(Mc)
    else:
        lam = min_eigenvalue_3d(Mc)
    return Mc, lam


@wp.func
def guarded_inverse(M: wp.mat33, lam: float, det_min: float, lam_min: float):
    # L_i = M_i^-1, or I when M_i is near-singular (the guard of docs/model.md#operators)
    L = wp.identity(n=3, dtype=float)
    if wp.abs(wp.determinant(M)) > det_min and lam > lam_min:
        L = wp.inverse(M)
    return L


@wp.func
def sun2019_shift_term(W: float, W_dx: float, R_pst: float, n_pst: float, gW: wp.vec3, V_j: float):
    # docs/model.md#shifting: [1 + R (W_ij / W(dx))^n] grad_i W_ij V_j   (summed, then times -Ma (2h) c0)
    return gW * ((1.0 + R_pst * wp.pow(W / W_dx, n_pst)) * V_j)


@wp.func
def shift_limiter(du: wp.vec3, du_max: float):
    # docs/model.md#shifting, limiter: |du| <= U_max / 2
    n = wp.length(du)
    out = du
    if n > du_max:
        out = du * (du_max / n)
    return out


@wp.func
def shift_free_surface_projection(du: wp.vec3, n: wp.vec3, fs_class: int):
    # docs/model.md#shifting-near-surface ("project"): splash -> 0; surface/vicinity with n . du >= 0 -> (I - n n) du;
    # else unchanged
    out = du
    if fs_class == FS_SPLASH:
        out = wp.vec3(0.0)
    elif fs_class == FS_SURFACE or fs_class == FS_VICINITY:
        dn = wp.dot(n, du)
        if dn >= 0.0:
            out = du - n * dn
    return out


@wp.func
def marrone_scan_region_blocks(x_ji: wp.vec3, r: float, n: wp.vec3, s: float, dim: int):
    # docs/model.md#free-surface: scan-region ("umbrella") test: True if neighbour j lies in the cone/cap region above
    # particle i, which proves i is not on the free surface.  T = r_i + s n, tested with y = r_j - T.
    y = x_ji - n * s
    blocks = bool(False)
    if r >= 1.41421356 * s:
        if wp.length(y) < s:
            blocks = True
    else:
        yn = wp.dot(n, y)
        yt = wp.length(y - n * yn)
        if wp.abs(yn) + yt < s:
            blocks = True
    return blocks


@wp.func
def shift_wall_projection(du: wp.vec3, wall_dir: wp.vec3):
    # docs/model.md#shifting, wall projection: remove the wall-normal part of du when it points into a wall.
    # wall_dir = sum over wall neighbours of grad_i W V_j, which points from i towards the walls.
    out = du
    ln = wp.length(wall_dir)
    if ln > 0.0:
        nw = wall_dir / ln
        dn = wp.dot(du, nw)
        if dn > 0.0:
            out = du - nw * dn
    return out


@wp.func
def shift_interface_projection(du: wp.vec3, other_dir: wp.vec3):
    # docs/model.md#shifting-near-surface (multiphase): remove the part of du that points into the other phase;
    # other_dir = sum over other-phase neighbours of grad_i W V_j, which points from i towards them (0 away from the
    # interface)
    return shift_wall_projection(du, other_dir)
