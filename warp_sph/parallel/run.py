"""A decomposed run behind the interface the runner drives (``warp-sph run`` under ``mpiexec``, docs/METHOD.md
§13): every rank calls the same methods in the same order; what reads the whole body gathers it; rank 0 writes."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from warp_sph.errors import InputError
from warp_sph.parallel.decomposed import DecomposedSimulation
from warp_sph.solver import checkpoint, diagnostics

# the variables an MPI launcher sets to the number of ranks and to this one's (MPICH's and Intel's hydra, Open MPI,
# MVAPICH, PMIx)
_WORLD_SIZE = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "MV2_COMM_WORLD_SIZE", "PMIX_SIZE")
_WORLD_RANK = ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "MV2_COMM_WORLD_RANK", "PMIX_RANK")


def _launcher_value(names: tuple[str, ...], default: int) -> int:
    for name in names:
        value = os.environ.get(name)
        if value and value.isdigit():
            return int(value)
    return default


def launched_ranks() -> int:
    """How many ranks the MPI launcher started this process among (1 outside ``mpiexec``)."""
    return _launcher_value(_WORLD_SIZE, 1)


def launched_rank() -> int:
    """This process's rank among them (0 outside ``mpiexec``)."""
    return _launcher_value(_WORLD_RANK, 0)


class ParallelRun:
    """The runner's view of a :class:`DecomposedSimulation`: the attributes of this rank's current
    :class:`~warp_sph.solver.simulation.Simulation` (a new one after each decomposition), with what concerns the
    whole body taken over all ranks.

    Args:
        run: This rank's part of the decomposed run.
    """

    def __init__(self, run: DecomposedSimulation) -> None:
        self.__dict__["_run"] = run

    def __getattr__(self, name: str) -> Any:
        return getattr(self._run.sim, name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in ("run_options", "wall_s"):  # kept by the current simulation (its snapshots) and the next ones
            setattr(self._run.sim, name, value)
        else:
            raise AttributeError(f"a decomposed run does not take '{name}'")

    # -- the ranks
    @property
    def is_root(self) -> bool:
        """True on the rank that writes the outputs."""
        return self._run.comm.rank == 0

    def any(self, flag: bool) -> bool:
        """Whether any rank's ``flag`` is set (so that every rank takes the same branch)."""
        return self._run.comm.any(flag)

    def bcast(self, value: Any) -> Any:
        """Rank 0's ``value`` on every rank."""
        return self._run.comm.allgather(value)[0]

    # -- stepping and state
    @property
    def n(self) -> int:
        """Particles of the whole body."""
        return self._run.body.count

    def step(self) -> None:
        self._run.step()

    def check_health(self) -> None:
        """NaN, J <= 0 or det F <= 0 on any rank stops every rank (SimulationError)."""
        from warp_sph.errors import SimulationError

        error = None
        try:
            self._run.sim.check_health()
        except SimulationError as err:
            error = err
        if self._run.comm.any(error is not None):
            raise error or SimulationError("another rank stopped the run (its message is in its output).")

    def snapshot(self) -> dict[str, object]:
        return self._run.snapshot()

    def checkpoint(self, path: str | Path, snapshot: dict[str, object] | None = None) -> None:
        """Write the whole run's checkpoint (or ``snapshot``, gathered earlier) from rank 0."""
        snap = self._run.snapshot() if snapshot is None else snapshot
        if self.is_root:
            checkpoint.write(path, snap)
        self._run.comm.allgather(None)

    def restore(self, path: str | Path) -> None:
        self._run.restore(path)

    # -- what reads the whole body (gathered in the body's order on every rank)
    def fields(self, original_order: bool = True) -> dict[str, np.ndarray]:
        return self._run.gather(self._run.sim.fields(original_order=False))

    def positions(self) -> np.ndarray:
        return self._run.gather({"x": self._run.sim.state.x_n.numpy()})["x"]

    def volumes(self) -> np.ndarray:
        s = self._run.sim.state
        return self._run.gather({"V": s.V0.numpy() * s.J.numpy() * s.j_n.numpy()})["V"]

    def reaction(self, name: str) -> np.ndarray:
        return self._run.reaction(name)

    def support_monitor(self) -> dict[str, float]:
        """:meth:`Simulation.support_monitor` over the owned rows of every rank (the regularised L counted on
        every rank's rows, halo rows included: an upper bound)."""
        run, sim = self._run, self._run.sim
        rows = run.owned_rows
        m = diagnostics.support_monitor(sim.count.numpy()[rows], sim.state.cond.numpy()[rows], sim.info.regularised)
        comm = run.comm
        return {
            "min_neighbours": int(comm.min(m["min_neighbours"] if m["unsupported_particles"] < len(rows) else 1e9)),
            "unsupported_particles": int(comm.sum(m["unsupported_particles"])),
            "max_cond_L": comm.max(m["max_cond_L"]),
            "regularised_L": int(comm.sum(m["regularised_L"])),
        }


def decomposed_run(sim: Any) -> ParallelRun:
    """``sim`` (a job's single-rank Simulation, built on every rank) split over the launcher's ranks.

    Raises:
        InputError: The job has monitors that do not run on several ranks yet (laps, die loads per vertex,
            cavity fill), with the keys that turn them off.
    """
    off = []
    if "laps" in sim.host_state:
        off.append("--set output.laps=false")
    off += [f"--set dies.{k[len('die_loads_') :]}.loads=false" for k in sim.host_state if k.startswith("die_loads_")]
    if off:
        raise InputError(
            "on several ranks the laps and the die loads per vertex are not computed yet: run on one rank, or turn "
            f"them off with {' '.join(off)}."
        )
    return ParallelRun(DecomposedSimulation(sim.scene, sim.settings))
