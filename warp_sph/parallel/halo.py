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
        self._buffers: dict[tuple, tuple[list, list]] = {}  # per exchanged fields: send and receive buffers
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
        e.g. the temperature field's) from each owner into the halo rows of every rank: per peer and field, the rows
        it needs gathered on the device into a buffer, one message (staged through pinned host memory from a GPU),
        and the buffers received scattered into the halo rows. The buffers are allocated at the first exchange of
        these fields and kept for this decomposition."""
        start = time.perf_counter()
        fields = [getattr(self.particles if source is None else source, n) for n in names]
        key = (names, id(source))
        if key not in self._buffers:
            self._buffers[key] = self._allocate(fields)
        send, recv = self._buffers[key]
        staged = False
        for rows, part in zip(self.send_rows, send, strict=True):
            if rows.shape[0]:
                for f, (dev, host) in zip(fields, part, strict=True):
                    reduce.eval_gather_rows(f, rows, dev)
                    if host is not dev:
                        wp.copy(host, dev)
                        staged = True
        if staged:  # the copies into pinned memory are asynchronous
            wp.synchronize_device(fields[0].device)
        self.comm.exchange(
            [[h.numpy() for _, h in part] for part in send], [[h.numpy() for _, h in part] for part in recv]
        )
        self.bytes_sent += sum(h.capacity for part in send for _, h in part)
        self.exchanges += 1
        for rows, part in zip(self.recv_rows, recv, strict=True):
            if rows.shape[0]:
                for f, (dev, host) in zip(fields, part, strict=True):
                    if host is not dev:
                        wp.copy(dev, host)
                    reduce.eval_scatter_rows(dev, rows, f)
        self.seconds += time.perf_counter() - start

    def _allocate(self, fields: list[wp.array]) -> tuple[list, list]:
        """Per peer and field, (device buffer, host buffer) for the send and the receive side: on a GPU the host
        buffer is pinned memory, on the CPU it is the device buffer itself."""
        device = fields[0].device

        def pair(n: int, dtype: Any) -> tuple[wp.array, wp.array]:
            dev = wp.empty(n, dtype=dtype, device=device)
            return dev, (wp.empty(n, dtype=dtype, device="cpu", pinned=True) if device.is_cuda else dev)

        def side(rows_per_peer: list[wp.array]) -> list:
            return [[pair(rows.shape[0], f.dtype) for f in fields] for rows in rows_per_peer]

        return side(self.send_rows), side(self.recv_rows)
