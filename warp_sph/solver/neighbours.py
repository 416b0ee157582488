"""Neighbour search (METHOD.md §1): the hash grid, fixed-capacity N x K lists grown on overflow, the Verlet skin's
candidate lists, and the Z-order reordering of the particle rows."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import warp as wp

from warp_sph.kernels import neighbours, reduce
from warp_sph.kernels.mirror import MirrorPlanes
from warp_sph.kernels.neighbour_list import NeighbourList
from warp_sph.particles import morton_order
from warp_sph.settings import SolverSettings
from warp_sph.solver.device import on_device


def lattice_capacity(radius: float, dx: float) -> int:
    """A list width for the lattice count in the sphere of ``radius`` [m] on a lattice of spacing dx [m], with
    margin."""
    r = radius / dx
    return int(math.ceil(1.3 * 4.0 / 3.0 * math.pi * r**3)) + 8


def neighbour_major() -> bool:
    """Memory order of the neighbour lists on the current device: neighbour-major on a GPU, particle-major on the
    CPU."""
    return wp.get_device().is_cuda


def new_list(n: int, capacity: int) -> NeighbourList:
    """An empty (N, capacity) list on the current device, indexed [a, k]: neighbour-major in memory on a GPU (a
    strided view: a warp reads consecutive words at each k), particle-major on the CPU (a thread walks its own
    row)."""
    nl = NeighbourList()
    if neighbour_major():
        nl.entries = wp.zeros((capacity, n), dtype=wp.int32).transpose()
    else:
        nl.entries = wp.zeros((n, capacity), dtype=wp.int32)
    nl.count = wp.zeros(n, dtype=wp.int32)
    nl.capacity = capacity
    return nl


def grid_dimension(kernel_positions: np.ndarray, support: float, given: int = 0) -> int:
    """Cells of the hash grid per axis for a body of ``kernel_positions`` [m] and the kernel ``support`` [m] (the
    grid's table size; with the cell size, it sets the order in which a query meets the particles), or ``given``."""
    extent = kernel_positions.max(axis=0) - kernel_positions.min(axis=0)
    return given or int(np.clip(np.ceil(extent.max() / support) + 4, 8, 128))


class NeighbourSearch:
    """The neighbour lists of the reference configuration (on the current device).

    Args:
        n: Number of particles.
        support: Support radius 2h [m].
        dx: Lattice spacing [m].
        kernel_positions: Positions the kernel is evaluated on at t = 0 [m], (N, 3) (the grid's extent).
        settings: Capacity, grid size and Verlet skin.
        chunk: Rows of a chunk of the deterministic displacement reduction.
    """

    def __init__(
        self, n: int, support: float, dx: float, kernel_positions: np.ndarray, settings: SolverSettings, chunk: int
    ) -> None:
        self.n, self.support, self.dx, self.chunk = n, support, dx, chunk
        self.device = wp.get_device()  # the current one: the lists live there
        self.capacity = settings.neighbour_capacity or lattice_capacity(support, dx)
        self.generation = 0  # counts the reallocations of the lists (a captured step refers to one generation)
        self.lists = new_list(n, self.capacity)
        dim = grid_dimension(kernel_positions, support, settings.grid_dim)
        self.grid = wp.HashGrid(dim, dim, dim, dtype=wp.float64)
        self.max_count = wp.zeros(1, dtype=wp.int32)
        # the build's inputs of the stretch-following kernel, where the kernel is isotropic (unread)
        self._unused_metric = wp.zeros(1, dtype=wp.mat33d)
        self._unused_reach = wp.zeros(1, dtype=wp.float64)
        # Verlet skin: candidate lists of radius support + skin, built at the first update
        self.candidate_builds = 0
        self.skin = settings.verlet_skin * dx
        self.candidates_stale = True
        if self.skin > 0:
            self.candidates = new_list(n, lattice_capacity(support + self.skin, dx))
            self.X_built = wp.zeros(n, dtype=wp.vec3d)
            self.minus_displacement = wp.zeros(n, dtype=wp.float64)
            self.max_candidates = wp.zeros(1, dtype=wp.int32)
            self.partial_displacement = wp.zeros(-(-n // chunk), dtype=wp.float64)

    @on_device
    def allocate(self, capacity: int) -> None:
        """New, empty lists of ``capacity`` entries a row."""
        self.capacity = capacity
        self.lists = new_list(self.n, capacity)
        self.generation += 1

    @on_device
    def update(
        self,
        K: wp.array,
        planes: MirrorPlanes,
        extend: Callable[[wp.uint64, NeighbourList, wp.array], None],
        derive: Callable[[NeighbourList], None],
        metric: wp.array | None = None,
        minus_reach: wp.array | None = None,
    ) -> tuple[int, int]:
        """Lists of the particles within the support of the kernel coordinates K [m], with their mirror images.

        ``extend(grid, lists, max_count)`` adds entries after the build (the ghost mesh dies' images); ``derive(lists)``
        queues what the lists give (L_a, dt) before the one host synchronisation, the read of the overflow flag. On
        an overflow the capacity grows and the passes are redone (the lists never overflow their rows, see
        kernels/neighbours.py). With a Verlet skin the lists are selected from candidate lists (support + skin)
        that are rebuilt only once some particle has moved more than half the skin since they were built (checked
        at the same synchronisation; then the passes are redone on fresh candidates).

        With the stretch-following kernel, ``metric`` holds the kernel metrics T and ``minus_reach[0]`` minus the
        largest stretch of any particle (on the device): the grid is searched within that many supports and a pair
        kept within the support of its metric (kernels/kernel_stretch.py).

        Returns:
            The largest neighbour count and the number of regrowths.
        """
        skin = self.skin > 0
        if not skin:
            self.grid.build(K, self.support)
        regrowths = 0
        while True:
            self.max_count.zero_()
            if skin:
                if self.candidates_stale:
                    self._build_candidates(K, planes)
                neighbours.eval_select_neighbours(K, self.X_built, self.support, planes, self.candidates, self.lists,
                                                  self.max_count, self.minus_displacement)  # fmt: skip
            else:
                stretched = metric is not None
                neighbours.eval_neighbour_list(self.grid.id, K, self.support, planes, self.lists, self.max_count,
                                               metric if stretched else self._unused_metric,
                                               minus_reach if stretched else self._unused_reach,
                                               stretched)  # fmt: skip
            extend(self.grid.id, self.lists, self.max_count)
            derive(self.lists)
            max_count = int(self.max_count.numpy()[0])  # the step's host synchronisation
            if skin and self._largest_displacement() > 0.5 * self.skin:
                self.candidates_stale = True  # a pair may have entered the support unseen: fresh candidates
                continue
            if max_count <= self.capacity:
                return max_count, regrowths
            self.allocate(int(math.ceil(1.25 * max_count)))  # grow and redo: never truncate
            regrowths += 1

    def _build_candidates(self, K: wp.array, planes: MirrorPlanes) -> None:
        """Hash grid and candidate lists of radius support + skin at the kernel coordinates K (grown on overflow)."""
        radius = self.support + self.skin
        self.grid.build(K, radius)
        while True:
            self.max_candidates.zero_()
            neighbours.eval_neighbour_list(self.grid.id, K, radius, planes, self.candidates, self.max_candidates,
                                           self._unused_metric, self._unused_reach)  # fmt: skip
            most = int(self.max_candidates.numpy()[0])
            if most <= self.candidates.capacity:
                break
            self.candidates = new_list(self.n, int(math.ceil(1.25 * most)))
        wp.copy(self.X_built, K)
        self.candidates_stale = False
        self.candidate_builds += 1

    @on_device
    def candidates_due(self, K: wp.array) -> bool:
        """Whether the next build will rebuild the Verlet candidates (some particle of the kernel coordinates K [m]
        more than half the skin from where they were built), decided as the build decides it."""
        if self.skin <= 0 or self.candidates_stale:
            return self.skin > 0
        neighbours.eval_displacement_since_build(K, self.X_built, self.minus_displacement)
        return self._largest_displacement() > 0.5 * self.skin

    def _largest_displacement(self) -> float:
        """max_a |X_a - X_built[a]| [m] (a deterministic chunked reduction)."""
        reduce.eval_chunk_min(self.minus_displacement, self.chunk, self.partial_displacement)
        return -float(np.min(self.partial_displacement.numpy()))


class RowOrder:
    """The order of the particle rows on the device: the original particle (the body's order) of each row, and the
    permutation of every per-particle array along a Z-order curve (neighbours near each other in memory)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.order: np.ndarray | None = None  # original particle of each row (None: the body's order)
        self._scratch: dict[object, wp.array] = {}  # one row buffer per dtype

    @property
    def particle_ids(self) -> np.ndarray:
        """The original index (the body's order) of the particle in each row of the device arrays."""
        return np.arange(self.n) if self.order is None else self.order.copy()

    def z_order(self, x: np.ndarray, cell: float) -> np.ndarray | None:
        """The Z-order of positions x (N, 3) [m] in cells of ``cell`` [m]; None if the rows are in it already."""
        order = morton_order(x, cell)
        return None if np.array_equal(order, np.arange(self.n)) else order

    def permute(self, order: np.ndarray, rows: list[wp.array]) -> None:
        """Move row order[i] of every array of ``rows`` to row i (on the current device)."""
        idx = wp.array(np.asarray(order, dtype=np.int32), dtype=wp.int32)
        for arr in rows:
            tmp = self._scratch.get(arr.dtype)
            if tmp is None:
                tmp = self._scratch[arr.dtype] = wp.empty(self.n, dtype=arr.dtype)
            reduce.eval_gather_rows(arr, idx, tmp)
            wp.copy(arr, tmp)
        self.order = np.asarray(order) if self.order is None else self.order[order]
        if np.array_equal(self.order, np.arange(self.n)):
            self.order = None

    def original(self, a: np.ndarray) -> np.ndarray:
        """Rows of a per-particle host array put back into the original particle order."""
        if self.order is None:
            return a
        out = np.empty_like(a)
        out[self.order] = a
        return out
