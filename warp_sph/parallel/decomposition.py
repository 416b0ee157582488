"""Spatial domain decomposition (docs/METHOD.md §13): slabs along the body's longest axis, sized by particle count,
and the halo each rank holds of the others' particles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warp_sph.errors import InputError


@dataclass(frozen=True)
class Slabs:
    """Slabs along ``axis``: rank r owns the particles with ``cuts[r] <= x[axis] < cuts[r + 1]`` (the first and the
    last slab open to -inf and +inf).

    Attributes:
        axis: 0, 1 or 2 (x, y, z).
        cuts: The slab boundaries [m], ranks + 1 values, the outer two infinite.
    """

    axis: int
    cuts: np.ndarray

    @property
    def ranks(self) -> int:
        """Number of slabs."""
        return len(self.cuts) - 1

    def owners(self, positions: np.ndarray) -> np.ndarray:
        """The rank owning each of ``positions`` (N, 3) [m]."""
        c = positions[:, self.axis]
        return np.clip(np.searchsorted(self.cuts, c, side="right") - 1, 0, self.ranks - 1)

    def halo(self, positions: np.ndarray, rank: int, width: float) -> np.ndarray:
        """Mask of the particles of other ranks within ``width`` [m] of slab ``rank`` along the axis (in reach of a
        particle of that slab)."""
        c = positions[:, self.axis]
        lo, hi = self.cuts[rank] - width, self.cuts[rank + 1] + width
        return (c >= lo) & (c < hi) & (self.owners(positions) != rank)


def slabs_by_count(positions: np.ndarray, ranks: int) -> Slabs:
    """Slabs along the longest axis of ``positions`` (N, 3) [m] with as equal particle counts as the cuts allow
    (each cut at the midpoint between two particles' coordinates). A slab may be thinner than the kernel support:
    its halo then reaches into the ranks beyond the next.

    Raises:
        InputError: Fewer particles than ranks, or a rank left without particles.
    """
    n = len(positions)
    if ranks < 1:
        raise InputError(f"{ranks} ranks: a decomposed run needs at least one.")
    if n < ranks:
        raise InputError(f"{n} particles on {ranks} ranks: use at most {n} ranks (mpiexec -n), or a finer dx.")
    extent = positions.max(axis=0) - positions.min(axis=0)
    axis = int(np.argmax(extent))
    c = np.sort(positions[:, axis])
    cuts = [-np.inf]
    for r in range(1, ranks):
        k = (r * n) // ranks
        cuts.append(0.5 * (c[k - 1] + c[k]))
    cuts.append(np.inf)
    slabs = Slabs(axis, np.array(cuts))
    counts = np.bincount(slabs.owners(positions), minlength=ranks)
    if np.any(counts == 0):
        raise InputError(
            f"the slabs leave rank(s) {np.flatnonzero(counts == 0).tolist()} without particles (many particles share "
            f"a coordinate along axis {'xyz'[axis]}, where the cuts fall): use fewer ranks."
        )
    return slabs
