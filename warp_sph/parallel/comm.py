"""The ranks of a decomposed run and what they say to each other, through MPI (mpi4py; the optional extra
``warp-sph[mpi]``). Every combination of numbers from several ranks runs in rank order, so that each rank gets the
same bits and a run is deterministic for a given number of ranks."""

from __future__ import annotations

from typing import Any

import numpy as np

from warp_sph.errors import InputError


class Comm:
    """One rank's view of the world: its rank, the number of ranks, and the collective operations the decomposed
    run needs (each rank calls each of them in the same order).

    Args:
        mpi_comm: An mpi4py communicator (default: ``MPI.COMM_WORLD``).
    """

    def __init__(self, mpi_comm: Any = None) -> None:
        if mpi_comm is None:
            try:
                from mpi4py import MPI
            except ImportError as err:  # pragma: no cover - the extra is not installed
                raise InputError(
                    "a decomposed run needs mpi4py and an MPI library: pip install 'warp-sph[mpi]'."
                ) from err
            mpi_comm = MPI.COMM_WORLD
        self.mpi = mpi_comm
        self.rank: int = mpi_comm.Get_rank()
        self.size: int = mpi_comm.Get_size()
        # this rank's place among the ranks of its host (which GPU it takes)
        from mpi4py import MPI

        self.local_rank: int = mpi_comm.Split_type(MPI.COMM_TYPE_SHARED).Get_rank()

    def device(self, device: str) -> str:
        """The Warp device of this rank: ``cuda`` alone becomes ``cuda:<local rank>`` (one GPU a rank, cycling over
        the host's GPUs); any other name stays as it is."""
        if device != "cuda":
            return device
        import warp as wp

        count = wp.get_cuda_device_count()
        if count == 0:
            raise InputError("device 'cuda': this host has no CUDA GPU; use device 'cpu'.")
        return f"cuda:{self.local_rank % count}"

    def allgather(self, value: Any) -> list[Any]:
        """Every rank's ``value``, in rank order."""
        return self.mpi.allgather(value)

    def alltoall(self, values: list[Any]) -> list[Any]:
        """``values[r]`` goes to rank r; returns what each rank sent to this one, in rank order."""
        return self.mpi.alltoall(values)

    def exchange(self, send: list[list[np.ndarray]], recv: list[list[np.ndarray]]) -> None:
        """Point-to-point messages without pickling: ``send[r][i]`` (a contiguous host array) goes to rank r and
        arrives in rank r's ``recv[this rank][i]``, which must have its size; empty arrays are not sent (both
        sides agree on the sizes). All receives are posted first, then the sends, then both are waited for."""
        requests = []
        for r, bufs in enumerate(recv):
            requests += [self.mpi.Irecv(b, source=r, tag=i) for i, b in enumerate(bufs) if b.size and r != self.rank]
        for r, bufs in enumerate(send):
            requests += [self.mpi.Isend(b, dest=r, tag=i) for i, b in enumerate(bufs) if b.size and r != self.rank]
        if requests:
            from mpi4py import MPI

            MPI.Request.Waitall(requests)

    def min(self, value: float) -> float:
        """The smallest ``value`` of all ranks (exact in any order)."""
        return float(min(self.allgather(float(value))))

    def max(self, value: float) -> float:
        """The largest ``value`` of all ranks."""
        return float(max(self.allgather(float(value))))

    def any(self, flag: bool) -> bool:
        """Whether any rank's ``flag`` is set."""
        return any(self.allgather(bool(flag)))

    def sum(self, value: float | np.ndarray) -> float | np.ndarray:
        """The ranks' ``value`` added in rank order (the same bits on every rank)."""
        parts = self.allgather(value)
        total = parts[0]
        for p in parts[1:]:
            total = total + p
        return total
