"""Halo rows of a decomposed run (docs/METHOD.md §13): read-only copies of other ranks' particles within reach of
this rank's, refreshed from their owners wherever a pass reads a neighbour's value that this rank cannot compute
for a halo row (its own neighbours lie partly outside the rank)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from warp_sph.kernels.particles import Particles
    from warp_sph.parallel.comm import Comm


class HaloExchange:
    """Which rows of this rank are copies of whose, and the copy itself.

    Args:
        comm: The ranks.
        particles: This rank's particle arrays (owned and halo rows, in global order).
        ids: The global particle index of each row, increasing.
        owner: The rank owning each row (``comm.rank`` for this rank's own rows).
    """

    def __init__(self, comm: Comm, particles: Particles, ids: np.ndarray, owner: np.ndarray) -> None:
        self.comm, self.particles = comm, particles
        halo = np.flatnonzero(owner != comm.rank)
        # the rows this rank receives from each owner, and the global indices it asks for
        self.recv_rows = [halo[owner[halo] == r] for r in range(comm.size)]
        asked = comm.alltoall([ids[rows] for rows in self.recv_rows])
        # the rows of this rank each other rank asked for (global indices to rows: ids increase)
        self.send_rows = [np.searchsorted(ids, wanted) for wanted in asked]
        for r, (rows, wanted) in enumerate(zip(self.send_rows, asked, strict=True)):
            if len(wanted) and not np.array_equal(ids[np.minimum(rows, len(ids) - 1)], wanted):
                raise RuntimeError(f"rank {comm.rank} was asked by rank {r} for particles it does not hold")
        self.bytes_sent = 0  # over the run [B]

    def exchange(self, names: tuple[str, ...]) -> None:
        """Copy the fields ``names`` of :class:`~warp_sph.kernels.particles.Particles` from each owner into the
        halo rows of every rank (one message between each pair of ranks)."""
        arrays = [getattr(self.particles, n) for n in names]
        host = [a.numpy() for a in arrays]
        out = [[h[rows] for h in host] for rows in self.send_rows]
        self.bytes_sent += sum(b.nbytes for part in out for b in part)
        got = self.comm.alltoall(out)
        for k, (a, h) in enumerate(zip(arrays, host, strict=True)):
            for rows, part in zip(self.recv_rows, got, strict=True):
                if len(rows):
                    h[rows] = part[k]
            if a.device.is_cuda:  # a host copy: back to the device (on the CPU, .numpy() is the array itself)
                a.assign(h)
