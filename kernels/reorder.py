"""Physical reordering of the particle arrays by hash-grid cell (docs/performance.md): after it, the particles of one cell, and
of neighbouring cells along x, sit next to each other in memory, so the neighbour loops read contiguous lines.
wp.HashGrid sorts only an index list; these kernels apply that order to the arrays themselves."""
import warp as wp

from .params import FLUID

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.kernel
def grid_order(grid: wp.uint64, perm: wp.array(dtype=wp.int32)):
    # perm[k] = index of the particle at position k of the grid's cell-sorted list
    k = wp.tid()
    perm[k] = wp.hash_grid_point_id(grid, k)


@wp.kernel
def fluid_flags(perm0: wp.array(dtype=wp.int32), kind: wp.array(dtype=wp.int32), flags: wp.array(dtype=wp.int32)):
    k = wp.tid()
    flags[k] = wp.where(kind[perm0[k]] == FLUID, 1, 0)


@wp.kernel
def fluid_first(perm0: wp.array(dtype=wp.int32), flags: wp.array(dtype=wp.int32), pos: wp.array(dtype=wp.int32),
                n: int, perm: wp.array(dtype=wp.int32)):
    # stable partition of the cell order: fluid particles first, then walls (each in cell order), so that a warp
    # of fluid threads does not idle on wall particles in the fluid passes.  pos = exclusive scan of flags.
    k = wp.tid()
    n_fluid = pos[n - 1] + flags[n - 1]
    if flags[k] != 0:
        perm[pos[k]] = perm0[k]
    else:
        perm[n_fluid + k - pos[k]] = perm0[k]


@wp.kernel
def gather_vec3(src: wp.array(dtype=wp.vec3), perm: wp.array(dtype=wp.int32), dst: wp.array(dtype=wp.vec3)):
    k = wp.tid()
    dst[k] = src[perm[k]]


@wp.kernel
def gather_float(src: wp.array(dtype=float), perm: wp.array(dtype=wp.int32), dst: wp.array(dtype=float)):
    k = wp.tid()
    dst[k] = src[perm[k]]


@wp.kernel
def gather_int(src: wp.array(dtype=wp.int32), perm: wp.array(dtype=wp.int32), dst: wp.array(dtype=wp.int32)):
    k = wp.tid()
    dst[k] = src[perm[k]]
