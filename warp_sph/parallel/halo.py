"""Halo rows of a decomposed run (docs/METHOD.md §13): read-only copies of other ranks' particles within reach of
this rank's, refreshed from their owners wherever a pass reads a neighbour's value that this rank cannot compute
for a halo row (its own neighbours lie partly outside the rank)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
import warp as wp

from warp_sph.kernels import reduce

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
        recv = [halo[owner[halo] == r] for r in range(comm.size)]
        asked = comm.alltoall([ids[rows] for rows in recv])
        # the rows of this rank each other rank asked for (global indices to rows: ids increase)
        send = [np.searchsorted(ids, wanted) for wanted in asked]
        for r, (rows, wanted) in enumerate(zip(send, asked, strict=True)):
            if len(wanted) and not np.array_equal(ids[np.minimum(rows, len(ids) - 1)], wanted):
                raise RuntimeError(f"rank {comm.rank} was asked by rank {r} for particles it does not hold")
        device = particles.x.device
        # one index array a peer, on the device: the messages are packed and unpacked there
        self.send_rows = [wp.array(rows.astype(np.int32), dtype=wp.int32, device=device) for rows in send]
        self.recv_rows = [wp.array(rows.astype(np.int32), dtype=wp.int32, device=device) for rows in recv]
        # every halo row, for the neighbour passes to skip (their results come from the owners)
        self.halo_rows = wp.array(halo.astype(np.int32), dtype=wp.int32, device=device)
        self.no_neighbours = wp.zeros(len(halo), dtype=wp.int32, device=device)
        self.bytes_sent = 0  # since this rank's last decomposition [B]
        self.exchanges = 0
        self.seconds = 0.0  # wall time in the exchanges (packing, messages, unpacking) [s]

    def skip_halo_rows(self, counts: wp.array) -> None:
        """Zero the neighbour counts (``counts``, one a row) of the halo rows after a build: the gradient, flux
        and conduction passes then do no work for rows whose results the exchanges overwrite."""
        if self.halo_rows.shape[0]:
            reduce.eval_scatter_rows(self.no_neighbours, self.halo_rows, counts)

    def exchange(self, names: tuple[str, ...], source: Any = None) -> None:
        """Copy the fields ``names`` of :class:`~warp_sph.kernels.particles.Particles` (or of the struct ``source``,
        e.g. the temperature field's) from each owner into the halo rows of every rank: per peer, the rows it needs
        gathered on the device into one buffer a field, one message, and the buffers it sends scattered into the
        halo rows."""
        start = time.perf_counter()
        fields = [getattr(self.particles if source is None else source, n) for n in names]
        out = []
        for rows in self.send_rows:
            part = []
            for f in fields:
                buf = wp.empty(rows.shape[0], dtype=f.dtype, device=f.device)
                if rows.shape[0]:
                    reduce.eval_gather_rows(f, rows, buf)
                part.append(buf.numpy())
            out.append(part)
        self.bytes_sent += sum(b.nbytes for part in out for b in part)
        self.exchanges += 1
        got = self.comm.alltoall(out)
        for rows, part in zip(self.recv_rows, got, strict=True):
            if rows.shape[0]:
                for f, values in zip(fields, part, strict=True):
                    reduce.eval_scatter_rows(wp.array(values, dtype=f.dtype, device=f.device), rows, f)
        self.seconds += time.perf_counter() - start
