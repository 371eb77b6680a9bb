"""The compile-time switches of the passes of one RK stage (docs/model.md#stage), and what they imply.

Every pass module (eos, walls, gradients, free_surface, vicinity, rhs) builds its kernel from a :class:`PassConfig`
with ``wp.static``, so that a term a scene switches off is not compiled; one kernel per distinct value, cached.
"""
from dataclasses import dataclass

from .neighbours import neighbour_loop

DIFFUSION_NONE = 0
DIFFUSION_CLASSICAL = 1
DIFFUSION_LES = 2
DIFFUSION_MOLTENI = 3  # classical delta h c0 with the un-renormalised psi (Molteni & Colagrossi 2009)


@dataclass(frozen=True)
class PassConfig:
    """Compile-time switches: one set of kernels is compiled per distinct value."""

    dim: int = 2
    periodic: bool = False  # any periodic axis (image queries)
    diffusion: int = DIFFUSION_LES
    viscous: bool = True  # laminar viscosity term
    smagorinsky: bool = True  # mu^T term
    sgs_sigma: bool = False  # mu^T from Nicoud's sigma model (sgs_rate) instead of Smagorinsky's ||D||
    tensile_switch: bool = True  # p_j + |p_i| (else p_j + p_i)
    surface_plus: bool = True  # in the free-surface band the plus form p_j + p_i (Sun 2018, decision 003), else the
    # switch as in the interior (the paper)
    surface_band_detected: bool = False  # the band is Marrone's detected surface + vicinity + splash particles
    # (Sun 2018's free-surface region) where the detection runs (pst and free_surface), else lambda_i < lambda_cand
    pst: bool = True  # Sun 2019 shifting velocity
    free_surface: bool = True  # Marrone detection + projection of du
    shifting_terms: bool = True  # M2 and (with shifting_c2) C2 (the consistent-PST terms)
    shifting_c2: bool = True  # C2, the shifting flux of the continuity equation
    shifting_m3: bool = False  # M3 = -rho u div(du)
    renormalise_gradients: bool = True  # L_i in grad u (docs/model.md#operators)
    viscous_morris: bool = False  # Morris 1997 Laplacian instead of eq. (4)
    surface_shift_zero: bool = True  # du = 0 for surface and vicinity particles (else projected)
    multiphase: bool = False  # phase-restricted sums, per-phase EOS, interface force (docs/model.md#sums)
    interface_pressure_weighted: bool = False  # cross-phase pairs: density-weighted p (else the switch, as the paper)
    interface_pressure_impedance: bool = False  # cross-phase pairs: impedance-weighted p* and C1 weight (docs/multiphase-step.md)
    switch_further_phases: bool = True  # the tensile switch also in phases >= 1 (else they take the plain sum)
    store_renormalisation: bool = False  # write L_i out (diagnostics and tests; 36 B per particle)
    surface_scatter: bool = True  # performance only: vicinity marked by the surface particles (see Performance)
    open_boundaries: bool = False  # inlet/outlet buffer particles act as fluid neighbours (docs/open-boundaries.md)
    neighbour_list: bool = False  # performance only: the loops run over the Verlet list (kernels/neighbours.py)

    # ------------------------------------------------------------------ what the switches imply
    @property
    def detection(self) -> bool:
        """Marrone's free-surface detection and the shift pass run (they need the shifting)."""
        return self.free_surface and self.pst

    @property
    def needs_grad_rho(self) -> bool:
        """<grad rho>^L is computed: the renormalised psi_ji of the delta-term (not Molteni's, not none)."""
        return self.diffusion != DIFFUSION_NONE and self.diffusion != DIFFUSION_MOLTENI

    @property
    def needs_strain_rate(self) -> bool:
        """||D|| is computed: nu^delta of the LES delta-term, or mu^T."""
        return self.diffusion == DIFFUSION_LES or self.smagorinsky

    @property
    def det_min(self) -> float:
        """Determinant below which M_i counts as singular (the guard of docs/model.md#operators)."""
        return 1.0e-3 if self.dim == 2 else 1.0e-4


def loop_of(cfg: PassConfig, pair, Ctx, Acc):
    """The neighbour loop of kernels/neighbours.py over ``pair``, for this configuration's dimension, periodicity and
    candidate source (hash grid or Verlet list)."""
    return neighbour_loop(pair, Ctx, Acc, cfg.dim, cfg.periodic, cfg.neighbour_list)
