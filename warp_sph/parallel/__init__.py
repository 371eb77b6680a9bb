"""Domain decomposition over MPI ranks: slabs along the longest axis, a ghost layer refreshed after every
RK stage, particle migration after every step, load balancing by particle count, global dt by allreduce.

mpi4py is optional (``pip install "warp-sph[mpi]"``) and imported only on the MPI path (comm.world()).
Modules: decomposition.py (slabs, halo width), halo.py (the Solver hook: exchanges), driver.py
(DistributedSimulation: the run loop, combined output on rank 0)."""
from .comm import world_size_from_env

__all__ = ["world_size_from_env"]
