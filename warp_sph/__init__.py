"""warp-sph: a delta-LES-SPH weakly-compressible SPH solver written as NVIDIA Warp kernels.

    import warp_sph as ws
    scene = ws.scenes.load("dam_break_2d", resolution=40)
    sim = ws.Simulation(scene, device="cpu")
    sim.run(t_end=1.0)
    snap = sim.snapshot()
"""
from warp_sph.kernels.enums import Kind, SurfaceClass

from .errors import CapacityError, ConfigError, SimulationBlowUp, WarpSPHError
from .lattice import lattice_box
from .model import Model, Phase
from .performance import Performance
from .scene import ParticleSet, Scene
from .simulation import Simulation

# isort: split
# last: the scenes (warp_sph.scenes, installed from scenes/) import this facade
from . import scenes

__all__ = ["Model", "Phase", "Performance", "Scene", "ParticleSet", "lattice_box", "Simulation", "Kind", "SurfaceClass", "CapacityError", "ConfigError", "SimulationBlowUp", "WarpSPHError", "scenes"]
__version__ = "0.1.0"
