"""warp-sph: a delta-LES-SPH weakly-compressible SPH solver written as NVIDIA Warp kernels.

    import warp_sph as ws
    from warp_sph import scenes              # the scene registry: a layer above this core, imported on its own
    scene = scenes.load("dam_break_2d", resolution=40)
    sim = ws.Simulation(scene, device="cpu")
    sim.run(t_end=1.0)
    snap = sim.snapshot()

The facade imports no scene: the scenes are written with it (warp_sph.scenes imports warp_sph).
"""
from warp_sph.kernels.enums import Kind, SurfaceClass

from .errors import CapacityError, ConfigError, SimulationBlowUp, WarpSPHError
from .lattice import lattice_box
from .model import Model, Phase
from .particle_set import ParticleSet
from .performance import Performance
from .scene import Scene
from .simulation import Simulation

__all__ = ["Model", "Phase", "Performance", "Scene", "ParticleSet", "lattice_box", "Simulation", "Kind", "SurfaceClass", "CapacityError", "ConfigError", "SimulationBlowUp", "WarpSPHError"]
__version__ = "0.1.0"


def __getattr__(name):
    """`ws.scenes` before warp_sph.scenes was imported: say how to import it (it is not part of the facade)."""
    if name == "scenes":
        raise AttributeError("warp_sph.scenes (the scene registry) is not imported by `import warp_sph`: "
                             "use `from warp_sph import scenes`")
    raise AttributeError(f"module 'warp_sph' has no attribute {name!r}")
