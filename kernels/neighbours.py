"""The neighbour loop, written once, and the Verlet neighbour list it can run over.

A neighbour pass is a *pair function* plus an *accumulator struct*:

    @wp.func
    def pair(c: Ctx, a: Acc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3) -> Acc   # one neighbour j of i

``neighbour_loop(pair, Ctx, Acc, dim, periodic, use_list)`` returns a ``@wp.func``

    loop(nb: Neighbours, x, i, xi, prm, c, a) -> Acc

that visits the candidate neighbours j of particle i (x_ji = x_j - x_i, the periodic image applied) and folds
``pair`` over them; the pair function tests the distance itself (each pass keeps its own cut-off test, so that the
sums stay bitwise those of the loops this replaces).  The loop is fused into the kernel at compile time (the pair
function is a closure variable; nvcc inlines both), one specialisation per (pass, dim, periodic, use_list).

Two sources of candidates, chosen at compile time:

    hash grid     (use_list=False) the wp.HashGrid query of radius R, over the periodic images (the default path,
                  ~300 B/particle; in 3D the 27 cells of width R hold ~6.4 candidates per neighbour)
    Verlet list   (use_list=True) the j within R + s (skin s) of i when the list was built, stored in chunks of 32
                  particles: idx[i / 32, k, i % 32], so that the 32 threads of a warp reading their k-th neighbour read
                  one 128-byte line; count[i] entries (int32).  The list is rebuilt on the device when a particle
                  has moved more than s/2 since the last build (then no pair can have come within R unseen).  With
                  s = 0.1 R a pass tests ~1.33 candidates per neighbour.  Periodic axes: the nearest image of x_j - x_i
                  (the list stores no image; it needs periods > 2 (R + s), which the solver checks).

Build order = the hash-grid query order over the images, so a list rebuilt at every stage gives bitwise the sums of
the hash-grid path (the query of radius R + s visits the cells of the radius-R query in the same order).
"""
import warp as wp

from .params import SPHParams, is_wall, periodic_image, periodic_image_within

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})

CHUNK = 32  # particles per chunk of the list layout (one warp)


@wp.struct
class Neighbours:
    """Everything a neighbour loop reads: the hash grid, and (list path) the Verlet list."""

    grid: wp.uint64
    idx: wp.array3d(dtype=wp.int32)  # [i // CHUNK, k, i % CHUNK] = k-th neighbour of i
    count: wp.array(dtype=wp.int32)  # entries of i in idx


@wp.func
def nearest_image_shift(d: wp.vec3, prm: SPHParams):
    # the image offset o P (o in {-1, 0, 1} per periodic axis) that brings x_j - x_i nearest to zero: the same
    # shift as the image query that finds j within R (periods > 2 R), so x_j - x_i - shift is bitwise the same
    s = wp.vec3(0.0)
    for a in range(3):
        P = prm.period[a]
        if P > 0.0:
            s[a] = wp.round(d[a] / P) * P
    return s


def neighbour_loop(pair, Ctx, Acc, dim: int, periodic: bool, use_list: bool):
    """The neighbour loop of one pass: ``loop(nb, x, i, xi, prm, c, a)`` folds ``pair`` over the neighbours of i."""
    NIMG = 3**dim if periodic else 1
    IMG0 = 9 if dim == 2 else 0  # 2D images are the z-offset-0 slice of the 27

    if use_list:

        @wp.func(module="unique", inline=True)
        def loop(nb: Neighbours, x: wp.array(dtype=wp.vec3), i: int, xi: wp.vec3, prm: SPHParams, c: Ctx, a: Acc):
            n = nb.count[i]
            ch = i / 32
            lane = i % 32
            for k in range(n):
                j = nb.idx[ch, k, lane]
                xj = x[j]
                shift = wp.vec3(0.0)
                if wp.static(periodic):
                    shift = nearest_image_shift(xj - xi, prm)
                a = pair(c, a, prm, i, j, xj - xi - shift)
            return a

    else:

        @wp.func(module="unique", inline=True)
        def loop(nb: Neighbours, x: wp.array(dtype=wp.vec3), i: int, xi: wp.vec3, prm: SPHParams, c: Ctx, a: Acc):
            for img in range(wp.static(NIMG)):
                use = bool(True)
                shift = wp.vec3(0.0)
                if wp.static(periodic):
                    use, shift = periodic_image(img + wp.static(IMG0), xi, prm)
                if use:
                    q = wp.hash_grid_query(nb.grid, xi + shift, prm.R)
                    j = int(0)
                    while wp.hash_grid_query_next(q, j):
                        a = pair(c, a, prm, i, j, x[j] - xi - shift)
            return a

    return loop



# ---------------------------------------------------------------------------------------------- Verlet list upkeep
@wp.kernel
def verlet_displacement_check(x: wp.array(dtype=wp.vec3), x_ref: wp.array(dtype=wp.vec3), half_skin2: float,
                              flag: wp.array(dtype=wp.int32)):
    # flag := 1 when any particle moved more than s/2 since the list was built (concurrent writes store the same 1)
    i = wp.tid()
    d = x[i] - x_ref[i]
    if wp.dot(d, d) > half_skin2:
        flag[0] = 1


@wp.kernel
def verlet_flag_reset(flag: wp.array(dtype=wp.int32), builds: wp.array(dtype=wp.int32)):
    if flag[0] != 0:
        builds[0] = builds[0] + 1
    flag[0] = 0


def build_list_kernel(dim: int, periodic: bool):
    """Kernel that rebuilds the Verlet list of every particle when flag[0] != 0 (else returns at once)."""
    NIMG = 3**dim if periodic else 1
    IMG0 = 9 if dim == 2 else 0

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def build_verlet_list(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        kind: wp.array(dtype=wp.int32),
        prm: SPHParams,
        radius: float,  # R + s
        max_n: int,
        flag: wp.array(dtype=wp.int32),
        idx: wp.array3d(dtype=wp.int32),
        count: wp.array(dtype=wp.int32),
        x_ref: wp.array(dtype=wp.vec3),
        overflow: wp.array(dtype=wp.int32),  # [0] largest count seen above max_n, [1] one such particle
    ):
        i = wp.tid()
        if flag[0] == 0:
            return
        xi = x[i]
        # a wall particle's only neighbour pass (walls) reads its fluid and buffer neighbours: walls are left out
        wall_i = is_wall(kind[i])
        r2 = radius * radius
        ch = i / 32
        lane = i % 32
        n = int(0)
        for img in range(wp.static(NIMG)):
            use = bool(True)
            shift = wp.vec3(0.0)
            if wp.static(periodic):
                use, shift = periodic_image_within(img + wp.static(IMG0), xi, prm, radius)
            if use:
                q = wp.hash_grid_query(grid, xi + shift, radius)
                j = int(0)
                while wp.hash_grid_query_next(q, j):
                    if j != i:  # every pass leaves i out (r > 0 tests, j != i)
                        keep = bool(True)
                        if wall_i:
                            keep = not is_wall(kind[j])
                        if keep:
                            d = x[j] - xi - shift
                            if wp.dot(d, d) < r2:
                                if n < max_n:
                                    idx[ch, n, lane] = j
                                n += 1
        if n > max_n:
            old = wp.atomic_max(overflow, 0, n)
            if n > old:
                overflow[1] = i
            n = max_n
        count[i] = n
        x_ref[i] = xi

    return build_verlet_list
