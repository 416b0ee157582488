"""Runs decomposed over several ranks through MPI (docs/METHOD.md §13; the optional extra ``warp-sph[mpi]``)."""

from warp_sph.parallel.comm import Comm
from warp_sph.parallel.decomposed import DecomposedSimulation
from warp_sph.parallel.decomposition import Slabs, slabs_by_count

__all__ = ["Comm", "DecomposedSimulation", "Slabs", "slabs_by_count"]
