"""Particle generation on a cubic lattice of spacing dx (METHOD.md §6 for symmetry alignment).

Symmetry planes are treated in one of two ways (METHOD.md §6):
- mirror images (default, ``plane_layer=False``): the lattice is offset by dx/2 from the plane
  and the neighbours are reflected across it, so particles near the plane have full support;
- a particle layer on the plane (``plane_layer=True``), constrained to x.n = offset, v.n = 0:
  particles on one plane carry half a cell of volume, on two a quarter, on three an eighth.
Totals (mass, forces, energies) refer to the modelled part either way. With ``exact_volume``
the volumes are scaled so that their sum is the exact volume of the shape (the lattice
staircase otherwise misses up to a few per cent).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from warp_sph.errors import InputError

AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class SymmetryPlane:
    """The plane x_axis = offset [m]; particles on it keep x.n = offset and v.n = 0."""

    axis: str
    offset: float = 0.0

    def __post_init__(self) -> None:
        if self.axis not in AXES:
            raise InputError(f"symmetry plane axis '{self.axis}' unknown: use 'x', 'y' or 'z'.")

    @property
    def normal(self) -> np.ndarray:
        """Unit normal of the plane."""
        n = np.zeros(3)
        n[AXES[self.axis]] = 1.0
        return n


@dataclass
class Body:
    """Particles of one body.

    Attributes:
        positions: Reference positions [m], shape (N, 3).
        volumes: Reference volumes [m^3], shape (N,).
        dx: Lattice spacing [m].
        symmetry_planes: Planes the lattice was aligned with.
        plane_layer: True if a particle layer lies on each symmetry plane (constraint method),
            False if the lattice is offset by dx/2 from them (mirror images).
        kernel_positions: For a graded lattice (:class:`AxialGrading`), the uniform lattice of spacing dx the
            positions were mapped from [m], shape (N, 3): the smoothing kernel is evaluated there, so that it
            spans about the same number of neighbours everywhere and shrinks with the spacing. None (default):
            a uniform lattice, the kernel on the positions.
        kernel_stretch: For a graded lattice, the map's local spacing ratios dX/dK along x, y, z [-], shape (N, 3)
            (required with ``kernel_positions``); the cells in kernel coordinates follow from it
            (:attr:`kernel_volumes`).
        min_spacing: The finest spacing of the lattice [m] (dx if uniform; set by the graded generators).
        origin: Where the particles were when the workpiece was made [m], shape (N, 3), for a body carried from an
            earlier operation (displacements and flow lines count from there); None: ``positions``.
    """

    positions: np.ndarray
    volumes: np.ndarray
    dx: float
    symmetry_planes: list[SymmetryPlane] = field(default_factory=list)
    plane_layer: bool = False
    kernel_positions: np.ndarray | None = None
    kernel_stretch: np.ndarray | None = None
    min_spacing: float | None = None
    origin: np.ndarray | None = None

    @property
    def made_positions(self) -> np.ndarray:
        """Where the particles were when the workpiece was made [m] (:attr:`origin`, else :attr:`positions`)."""
        return self.positions if self.origin is None else self.origin

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float64).reshape(-1, 3)
        self.volumes = np.ascontiguousarray(self.volumes, dtype=np.float64).reshape(-1)
        if len(self.positions) == 0:
            raise InputError("the body has no particles: dx is too large for the shape; use a smaller dx.")
        if len(self.volumes) != len(self.positions):
            raise InputError("positions and volumes differ in length.")
        if self.kernel_positions is not None:
            self.kernel_positions = np.ascontiguousarray(self.kernel_positions, dtype=np.float64).reshape(-1, 3)
            if len(self.kernel_positions) != len(self.positions):
                raise InputError("kernel_positions and positions differ in length.")
            if self.kernel_stretch is None:
                raise InputError("a graded lattice needs kernel_stretch (dX/dK per axis) with its kernel_positions.")
            self.kernel_stretch = np.ascontiguousarray(self.kernel_stretch, dtype=np.float64).reshape(-1, 3)
            if len(self.kernel_stretch) != len(self.positions) or not np.all(self.kernel_stretch > 0):
                raise InputError("kernel_stretch must be three positive ratios dX/dK per particle, shape (N, 3).")
        elif self.kernel_stretch is not None:
            raise InputError("kernel_stretch was given without kernel_positions: give both (graded) or neither.")
        if self.min_spacing is None:
            self.min_spacing = float(self.dx)

    @property
    def count(self) -> int:
        """Number of particles."""
        return len(self.positions)

    @property
    def kernel_volumes(self) -> np.ndarray | None:
        """For a graded lattice, the particles' cells in kernel coordinates [m^3], shape (N,): the volumes over
        the product of the stretches (the weights of the kernel sums); None on a uniform lattice."""
        return None if self.kernel_stretch is None else self.volumes / np.prod(self.kernel_stretch, axis=1)

    @property
    def volume(self) -> float:
        """Total volume [m^3]."""
        return float(self.volumes.sum())

    def reordered(self, order: np.ndarray) -> Body:
        """The same particles in the order ``order`` (a permutation of 0..N-1): particle k of the result is
        particle order[k] of this body."""
        order = np.asarray(order)
        if order.shape != (self.count,) or not np.array_equal(np.sort(order), np.arange(self.count)):
            raise InputError(f"reordered: the order must be a permutation of the {self.count} particle indices.")
        kernel = None if self.kernel_positions is None else self.kernel_positions[order]
        kst = None if self.kernel_stretch is None else self.kernel_stretch[order]
        return Body(self.positions[order], self.volumes[order], self.dx, list(self.symmetry_planes), self.plane_layer,
                    kernel, kst, self.min_spacing)  # fmt: skip

    def subset(self, rows: np.ndarray) -> Body:
        """The particles ``rows`` (indices, increasing) of this body, with every per-particle field (a rank's share of
        a decomposed run)."""
        rows = np.asarray(rows, dtype=np.int64)
        if rows.size == 0 or np.any(np.diff(rows) <= 0) or rows[0] < 0 or rows[-1] >= self.count:
            raise InputError(f"subset: the rows must be increasing indices of the {self.count} particles.")

        def pick(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[rows]

        return Body(self.positions[rows], self.volumes[rows], self.dx, list(self.symmetry_planes), self.plane_layer,
                    pick(self.kernel_positions), pick(self.kernel_stretch), self.min_spacing,
                    pick(self.origin))  # fmt: skip

    def in_spatial_order(self, cell: float | None = None) -> Body:
        """The particles sorted along a Z-order (Morton) curve of cubic cells of size ``cell`` [m] (default dx),
        so that particles near each other in space are near each other in memory. The generators of this
        module already give a lattice order; use this for point sets read from elsewhere (a mesh's nodes, a
        shuffled or merged set), before building the selections of the scene on the body."""
        return self.reordered(morton_order(self.positions, self.dx if cell is None else cell))


def _spread_bits(v: np.ndarray) -> np.ndarray:
    """Put the lower 21 bits of each value two zero bits apart (for a 63-bit Morton code)."""
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):  # fmt: skip
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def morton_order(positions: np.ndarray, cell: float) -> np.ndarray:
    """Permutation sorting the points [m] by the Morton (Z-order) index of their cubic cell of size ``cell``
    [m]; ties keep their order. Raises InputError for a cell that is not positive or so small that an axis
    needs more than 2^21 cells."""
    x = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    if not cell > 0.0:
        raise InputError(f"morton_order: the cell size must be positive [m], got {cell}.")
    q = np.floor((x - x.min(axis=0)) / cell)
    if q.size and q.max() >= 2**21:
        raise InputError(f"morton_order: cell {cell} m is too small for the extent of the points (2^21 cells/axis).")
    code = _spread_bits(q[:, 0]) | (_spread_bits(q[:, 1]) << np.uint64(1)) | (_spread_bits(q[:, 2]) << np.uint64(2))
    return np.argsort(code, kind="stable")


@dataclass(frozen=True)
class AxialGrading:
    """A lattice finer along z near the plane z = 0: the layers ``ratio`` dx apart for |z| < ``fine_length``
    [m], their spacing growing smoothly to dx over the next ``ramp_length`` [m], dx beyond (local refinement
    where a neck or a band forms, as a finite-element mesh would be refined there).

    The map z(xi) from the lattice coordinate xi (spacing dx) is odd, with dz/dxi = ``ratio`` for
    |xi| < xi_1 = fine_length / ratio, a smoothstep 3t^2 - 2t^3 up to 1 over the next w = 2 ramp_length /
    (1 + ratio), and 1 beyond; the kernel is evaluated on xi (:attr:`Body.kernel_positions`), so its support
    shrinks along z with the spacing and keeps its count of neighbours.
    """

    ratio: float
    fine_length: float
    ramp_length: float

    def __post_init__(self) -> None:
        if not (0.0 < self.ratio <= 1.0):
            raise InputError(f"AxialGrading ratio = {self.ratio!r} must lie in (0, 1] (fine spacing over dx).")
        for name in ("fine_length", "ramp_length"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise InputError(f"AxialGrading {name} = {value!r} m must be a non-negative length.")

    @property
    def _xi1(self) -> float:
        return self.fine_length / self.ratio

    @property
    def _w(self) -> float:
        return 2.0 * self.ramp_length / (1.0 + self.ratio)

    def slope(self, xi: np.ndarray) -> np.ndarray:
        """dz/dxi [-] at the lattice coordinates ``xi`` [m]."""
        t = np.clip((np.abs(np.asarray(xi, dtype=float)) - self._xi1) / max(self._w, 1e-300), 0.0, 1.0)
        return self.ratio + (1.0 - self.ratio) * t * t * (3.0 - 2.0 * t)

    def z_of_xi(self, xi: np.ndarray) -> np.ndarray:
        """Positions z [m] of the lattice coordinates ``xi`` [m] (odd in xi)."""
        xi = np.asarray(xi, dtype=float)
        a, r, w = np.abs(xi), self.ratio, self._w
        t = np.clip((a - self._xi1) / max(w, 1e-300), 0.0, 1.0)
        z = r * np.minimum(a, self._xi1) + r * w * t + (1.0 - r) * w * (t**3 - 0.5 * t**4)
        z = z + np.maximum(a - self._xi1 - w, 0.0)
        return np.sign(xi) * z

    def xi_of_z(self, z: np.ndarray) -> np.ndarray:
        """The inverse map [m] (Newton's method on the monotone z(xi), to round-off)."""
        z = np.asarray(z, dtype=float)
        xi = z / self.ratio
        for _ in range(60):
            step = (self.z_of_xi(xi) - z) / self.slope(xi)
            xi = xi - step
            if np.all(np.abs(step) <= 1e-15 * np.maximum(np.abs(xi), 1e-300)):
                break
        return xi


def _check_dx(dx: float, extent: float) -> None:
    if not (isinstance(dx, (int, float)) and dx > 0 and math.isfinite(dx)):
        raise InputError(f"dx = {dx!r} m must be a positive number of metres.")
    if dx > extent / 2:
        raise InputError(
            f"dx = {dx:g} m is too large for a body of smallest extent {extent:g} m: "
            f"use dx <= {extent / 4:g} m (at least 4 particles across)."
        )


def _axis_coordinates(lo: float, hi: float, dx: float, lo_kind: str, hi_kind: str) -> np.ndarray:
    """Lattice coordinates on [lo, hi] for face kinds "node" (a layer on the face), "mirror"
    (a symmetry plane half a spacing away) or "free" (a free surface, cell-centred).

    Between two non-free faces the spacing is adjusted (by at most dx / 2n) so both fit exactly.
    """
    off = {"node": 0.0, "mirror": 0.5, "free": 0.5}
    length = hi - lo
    if lo_kind != "free" and hi_kind != "free":
        n = max(0, int(round(length / dx - off[lo_kind] - off[hi_kind])))
        span = n + off[lo_kind] + off[hi_kind]
        dz = length / span if span > 0 else dx
        return lo + dz * (off[lo_kind] + np.arange(n + 1))
    tol = 1e-9 * dx
    if hi_kind != "free":  # build down from the fixed face
        n = int(math.floor((length - off[hi_kind] * dx - 0.5 * dx + tol) / dx))
        return np.sort(hi - dx * (off[hi_kind] + np.arange(max(n, 0) + 1)))
    start = lo + off[lo_kind] * dx
    n = int(math.floor((hi - 0.5 * dx - start + tol) / dx))
    return start + dx * np.arange(max(n, 0) + 1)


def _plane_share(points: np.ndarray, planes: Sequence[SymmetryPlane], dx: float) -> np.ndarray:
    """Volume share 1/2 per symmetry plane a particle lies on."""
    share = np.ones(len(points))
    for pl in planes:
        on = np.abs(points[:, AXES[pl.axis]] - pl.offset) < 1e-6 * dx
        share[on] *= 0.5
    return share


def _face_kind(axis: int, offset: float, dx: float, layers: Sequence[SymmetryPlane], mirrors: Sequence[SymmetryPlane]):
    def on(planes: Sequence[SymmetryPlane]) -> bool:
        return any(AXES[p.axis] == axis and abs(p.offset - offset) < 1e-9 * dx for p in planes)

    return "node" if on(layers) else "mirror" if on(mirrors) else "free"


def _lattice(
    lo: Sequence[float],
    hi: Sequence[float],
    dx: float,
    layers: Sequence[SymmetryPlane],
    mirrors: Sequence[SymmetryPlane] = (),
) -> np.ndarray:
    coords = []
    for i in range(3):
        lo_kind = _face_kind(i, lo[i], dx, layers, mirrors)
        hi_kind = _face_kind(i, hi[i], dx, layers, mirrors)
        coords.append(_axis_coordinates(lo[i], hi[i], dx, lo_kind, hi_kind))
    g = np.meshgrid(*coords, indexing="ij")
    return np.stack([c.ravel() for c in g], axis=1)


def _parse_planes(symmetry: Sequence[SymmetryPlane | tuple[str, float]] | None) -> list[SymmetryPlane]:
    out = []
    for s in symmetry or ():
        out.append(s if isinstance(s, SymmetryPlane) else SymmetryPlane(*s))
    return out


def box(
    lo: Sequence[float],
    hi: Sequence[float],
    dx: float,
    symmetry: Sequence[SymmetryPlane | tuple[str, float]] | None = None,
    node_faces: Sequence[tuple[str, float]] | None = None,
    exact_volume: bool = True,
    plane_layer: bool = False,
) -> Body:
    """Lattice fill of the box [lo, hi] [m] with spacing dx [m].

    Faces listed in ``symmetry`` (e.g. ``[("x", 0.0)]``) are symmetry planes (mirror images, or a
    constrained layer with ``plane_layer``); faces in ``node_faces`` get a particle layer (half
    volume) without a constraint, e.g. an end face driven by a prescribed velocity. A node layer
    on one face and a free opposite face cover (n + 1/2) dx, so with ``exact_volume`` (default)
    the volumes are scaled to the box volume: loads and masses refer to the true cross-section.
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    if np.any(hi <= lo):
        raise InputError(f"box: hi {hi.tolist()} must exceed lo {lo.tolist()} on every axis.")
    _check_dx(dx, float(np.min(hi - lo)))
    planes = _parse_planes(symmetry)
    layers = (planes if plane_layer else []) + _parse_planes(node_faces)
    for pl in planes + layers:
        i = AXES[pl.axis]
        if not (abs(pl.offset - lo[i]) < 1e-9 * dx or abs(pl.offset - hi[i]) < 1e-9 * dx):
            raise InputError(f"plane {pl.axis} = {pl.offset} is not a face of the box.")
    pts = _lattice(lo, hi, dx, layers, [] if plane_layer else planes)
    vol = dx**3 * _plane_share(pts, layers, dx)
    if exact_volume:
        vol *= float(np.prod(hi - lo)) / vol.sum()
    return Body(pts, vol, dx, planes, plane_layer)


def cylinder(
    radius: float | Callable[[np.ndarray], np.ndarray],
    z_range: tuple[float, float],
    dx: float,
    sector: str = "full",
    symmetry_z: Sequence[float] = (),
    node_z: Sequence[float] = (),
    exact_volume: bool = True,
    plane_layer: bool = False,
    section: str = "square",
    z_grading: AxialGrading | None = None,
) -> Body:
    """Lattice fill of a cylinder around the z axis [m].

    Args:
        radius: Radius [m], or a function r(z) for a body of revolution (e.g. a tapered bar): the
            lattice of the largest radius is scaled radially to r(z) layer by layer (spacing and
            volumes follow the shape, so a small taper is exact; keep r(z) within a few per cent of
            its maximum).
        z_range: (z0, z1) axial extent [m].
        dx: Spacing [m]; the lattice has a node on the axis.
        sector: ``"full"``, ``"half"`` (y >= 0, plane y = 0) or ``"quarter"`` (x, y >= 0, planes x = 0, y = 0).
        symmetry_z: z values of symmetry planes normal to the axis (must be z0 or z1).
        node_z: End faces (z0 or z1) that get a particle layer without a constraint (driven ends).
        exact_volume: Scale volumes so their sum is the exact volume of the shape.
        plane_layer: Put a constrained particle layer on the symmetry planes instead of offsetting
            the lattice by dx/2 from them (mirror images).
        section: Cross-section layout: ``"square"`` (a square lattice cut by the circle) or ``"rings"``
            (rings at radii (i + 1/2) dr, dr ~ dx, each with particles ~dx apart along the hoop and
            equal shares of the ring's area: the outline is a ring of neighbours, where a square
            lattice leaves the rim as separate corner points), or ``"rim"`` (the square lattice inside
            radius - 2 dx and two such rings of width dx outside it).
        z_grading: Layers finer near z = 0 (:class:`AxialGrading`; the body then carries the uniform lattice as
            its kernel positions). Symmetry planes normal to the axis only at z = 0, mirror images only.
    """
    rfun = radius if callable(radius) else (lambda z, r=float(radius): np.full_like(z, r))
    z0, z1 = map(float, z_range)
    if z1 <= z0:
        raise InputError(f"cylinder: z_range {z_range} must be increasing.")
    if sector not in ("full", "half", "quarter"):
        raise InputError(f"cylinder sector '{sector}' unknown: use 'full', 'half' or 'quarter'.")
    zs = np.linspace(z0, z1, 2001)
    rs = np.asarray(rfun(zs), dtype=float)
    if np.any(rs <= 0):
        raise InputError("cylinder radius must be positive along the whole length.")
    rmax = float(rs.max())
    _check_dx(dx, min(2 * float(rs.min()), z1 - z0))
    planes = [SymmetryPlane("z", z) for z in symmetry_z]
    end_layers = [SymmetryPlane("z", z) for z in node_z]
    for pl in planes + end_layers:
        if not (abs(pl.offset - z0) < 1e-9 * dx or abs(pl.offset - z1) < 1e-9 * dx):
            raise InputError(f"plane z = {pl.offset} is not an end face of the cylinder.")
    if sector in ("half", "quarter"):
        planes.append(SymmetryPlane("y", 0.0))
    if sector == "quarter":
        planes.append(SymmetryPlane("x", 0.0))
    if section not in ("square", "rings", "rim"):
        raise InputError(f"cylinder section '{section}' unknown: use 'square', 'rings' or 'rim'.")
    if section != "square" and plane_layer:
        raise InputError(f"cylinder section '{section}' needs mirror-image symmetry planes: leave plane_layer off.")
    if section == "rim" and rmax < 3.0 * dx:
        raise InputError(f"cylinder section 'rim' needs a radius of at least 3 dx (radius {rmax:g} m, dx {dx:g} m).")
    layers = (planes if plane_layer else []) + end_layers
    zmirrors = [] if plane_layer else [p for p in planes if p.axis == "z"]
    g = z_grading
    if g is not None and (plane_layer or any(abs(p.offset) > 1e-9 * dx for p in planes if p.axis == "z")):
        raise InputError("cylinder z_grading: symmetry planes normal to the axis only at z = 0, as mirror images "
                         "(plane_layer off): the graded map is mirror-symmetric about z = 0 only.")  # fmt: skip
    to_xi = (lambda z: z) if g is None else (lambda z: float(g.xi_of_z(z)))
    kinds = [_face_kind(2, z, dx, layers, zmirrors) for z in (z0, z1)]
    zc = _axis_coordinates(to_xi(z0), to_xi(z1), dx, *kinds)  # lattice coordinates xi (z itself if uniform)
    slope = np.ones(len(zc)) if g is None else g.slope(zc)
    zk = zc if g is None else g.z_of_xi(zc)
    if section == "rings":
        xy, area = _ring_section(rmax, dx, sector)
    else:
        n = int(math.floor(rmax / dx + 1e-9))
        shift = 0.0 if plane_layer else 0.5  # mirror images: the lattice sits dx/2 off the planes
        xs = dx * (np.arange(0, n + 1) + shift) if sector == "quarter" else dx * np.arange(-n, n + 1)
        ys = dx * (np.arange(0, n + 1) + shift) if sector != "full" else dx * np.arange(-n, n + 1)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        xy = np.stack([gx.ravel(), gy.ravel()], axis=1)
        if section == "rim":  # the square core inside r0 - 2 dx (its area exact), two rings of dx outside it
            core = np.hypot(xy[:, 0], xy[:, 1]) <= rmax - 2.0 * dx + 1e-9 * dx
            frac = {"full": 1.0, "half": 0.5, "quarter": 0.25}[sector]
            area = np.full(int(core.sum()), frac * math.pi * (rmax - 2.0 * dx) ** 2 / core.sum())
            ring_xy, ring_area = _ring_section(rmax, dx, sector, rings=2)
            xy, area = np.concatenate([xy[core], ring_xy]), np.concatenate([area, ring_area])
        else:
            xy = xy[np.hypot(xy[:, 0], xy[:, 1]) <= rmax + 1e-9 * dx]
            area = np.full(len(xy), dx * dx)
    pts = np.concatenate([np.column_stack([xy, np.full(len(xy), z)]) for z in zk])
    area = np.tile(area, len(zc)) * np.repeat(slope, len(xy))  # a layer's thickness: slope dx
    # one cross-section lattice of the largest radius for every layer, then each layer scaled
    # radially to r(z) (volumes by (r/rmax)^2): a taper far smaller than dx (the necking
    # imperfection) is represented exactly instead of being lost to the staircase of a lattice
    scale = np.asarray(rfun(pts[:, 2]), dtype=float) / rmax
    pts[:, :2] *= scale[:, None]
    vol = dx * area * _plane_share(pts, layers, dx) * scale**2
    if exact_volume:
        frac = {"full": 1.0, "half": 0.5, "quarter": 0.25}[sector]
        exact = frac * math.pi * float(np.trapezoid(rs**2, zs))
        vol *= exact / vol.sum()
    if g is None:
        return Body(pts, vol, dx, planes, plane_layer)
    kernel = pts.copy()
    kernel[:, 2] = np.repeat(zc, len(xy))
    finest = float(min(dx, np.diff(zk).min())) if len(zk) > 1 else dx
    stretch = np.ones((len(pts), 3))
    stretch[:, 2] = np.repeat(slope, len(xy))
    return Body(pts, vol, dx, planes, plane_layer, kernel, stretch, finest)


def _ring_section(radius: float, dx: float, sector: str, rings: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Cross-section points (x, y) [m] on rings, and their areas [m^2]: the whole disc of ``radius``
    (``rings`` None: round(radius / dx) rings, dr = radius / that) or its outer annulus of ``rings``
    rings of width dr = dx.

    Ring i lies at r_in + (i + 1/2) dr and carries m_i ~ 2 pi r_i / dx points of the full circle at
    equal angles, each with an equal share of its annulus; in a half or quarter sector the points sit
    at half steps from the planes y = 0 and x = 0, so that their mirror images complete the full
    ring with the same spacing."""
    n_rings = max(1, round(radius / dx)) if rings is None else rings
    dr = radius / n_rings if rings is None else dx
    r_in = radius - n_rings * dr
    share = {"full": 1, "half": 2, "quarter": 4}[sector]
    span = 2.0 * math.pi / share
    xy, area = [], []
    for i in range(n_rings):
        r = r_in + (i + 0.5) * dr
        m = max(1, round(2.0 * math.pi * r / dx / share))  # points in the sector
        offset = 0.0 if sector == "full" else 0.5
        theta = span * (np.arange(m) + offset) / m
        xy.append(np.column_stack([r * np.cos(theta), r * np.sin(theta)]))
        area.append(np.full(m, 0.5 * span * ((r_in + (i + 1) * dr) ** 2 - (r_in + i * dr) ** 2) / m))
    return np.concatenate(xy), np.concatenate(area)


def mesh_volume(points: np.ndarray, triangles: np.ndarray) -> float:
    """Volume enclosed by a closed, outward-oriented triangle surface [m^3] (divergence theorem)."""
    a, b, c = (points[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def read_surface(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Points [m] and triangles of a surface file (STL, OBJ, PLY, ... via meshio).

    Raises:
        InputError: The file is missing, is not a surface file meshio can read (its format from the suffix), holds
            no triangles, or has coordinates that are not finite numbers; the message names the file and what
            is wrong.
    """
    import warnings

    import meshio

    path = Path(path)
    if not path.is_file():
        raise InputError(f"surface mesh '{path}' not found: give the path of an STL/OBJ/PLY file.")
    fmt = path.suffix.lstrip(".").upper() or "surface"
    try:
        with warnings.catch_warnings():  # (meshio's overflow warnings on a corrupt binary STL header)
            warnings.simplefilter("ignore")
            mesh = meshio.read(path)
    except Exception as exc:  # meshio raises ReadError, ValueError, UnicodeDecodeError, struct.error, ...
        what = (
            "neither an ASCII STL nor a binary STL whose size matches its triangle count"
            if fmt == "STL"
            else "not a file of the format its suffix names"
        )
        reason = str(exc).strip() or type(exc).__name__
        raise InputError(
            f"surface mesh '{path}' cannot be read as {fmt}: it is {what} ({type(exc).__name__}: {reason[:160]}); "
            "the file is damaged or of another format: export it again as an ASCII or binary STL (or OBJ/PLY)."
        ) from exc
    tris = [c.data for c in mesh.cells if c.type == "triangle"]
    if not tris:
        kinds = ", ".join(sorted({c.type for c in mesh.cells})) or "no cells at all"
        raise InputError(
            f"surface mesh '{path}' has no triangles ({kinds}, {len(mesh.points)} points): give a closed triangle "
            "surface (triangulate quads or polygons when exporting it)."
        )
    with np.errstate(invalid="ignore", over="ignore"):  # (a damaged file's NaN; refused next)
        pts = np.asarray(mesh.points, dtype=float)[:, :3]
    if not np.all(np.isfinite(pts)):
        raise InputError(
            f"surface mesh '{path}' has {int(np.sum(~np.isfinite(pts).all(axis=1)))} points with coordinates that are "
            "not finite numbers (NaN or inf): the file is damaged; export it again."
        )
    tri = np.concatenate(tris).astype(np.int32)
    if tri.size and (tri.min() < 0 or tri.max() >= len(pts)):
        raise InputError(f"surface mesh '{path}' has triangles that refer to points it does not hold: it is damaged.")
    # merge duplicate vertices (STL stores each triangle's corners separately)
    uniq, inv = np.unique(np.round(pts, 12), axis=0, return_inverse=True)
    return uniq, inv.reshape(-1)[tri].astype(np.int32)


def check_watertight(triangles: np.ndarray, name: str = "mesh") -> None:
    """Raise InputError unless every edge is shared by exactly two triangles."""
    e = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    if np.any(counts != 2):
        raise InputError(
            f"surface '{name}' is not watertight ({int(np.sum(counts != 2))} open or non-manifold edges): "
            "close the surface (e.g. with a mesh repair tool) before filling or using it as a die."
        )


def from_surface(
    path: str | Path,
    dx: float,
    symmetry: Sequence[SymmetryPlane | tuple[str, float]] | None = None,
    exact_volume: bool = True,
    device: str = "cpu",
    plane_layer: bool = False,
) -> Body:
    """Lattice fill of the inside of a closed triangle surface [m] (winding number, wp.Mesh).

    Symmetry planes must be axis-aligned faces of the surface's bounding box, where the
    lattice then has a layer.
    """
    pts, tri = read_surface(path)
    check_watertight(tri, str(path))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    _check_dx(dx, float(np.min(hi - lo)))
    planes = _parse_planes(symmetry)
    layers = planes if plane_layer else []
    cand = _lattice(lo, hi, dx, layers, [] if plane_layer else planes)
    inside = points_inside_surface(pts, tri, cand, device=device)
    # points on a symmetry plane lie on the surface: keep them when the cell centre half a step inside is in
    if layers:
        shifted = cand.copy()
        for pl in planes:
            on = np.abs(cand[:, AXES[pl.axis]] - pl.offset) < 1e-6 * dx
            sgn = 1.0 if pl.offset <= 0.5 * (lo + hi)[AXES[pl.axis]] else -1.0
            shifted[on, AXES[pl.axis]] += sgn * 0.25 * dx
        inside |= points_inside_surface(pts, tri, shifted, device=device)
    cand = cand[inside]
    vol = dx**3 * _plane_share(cand, layers, dx)
    if exact_volume:
        vol *= abs(mesh_volume(pts, tri)) / vol.sum()
    return Body(cand, vol, dx, planes, plane_layer)


def points_inside_surface(
    points: np.ndarray, triangles: np.ndarray, queries: np.ndarray, device: str = "cpu"
) -> np.ndarray:
    """Boolean mask of the query points [m] inside the closed surface (generalised winding number)."""
    import warp as wp

    from warp_sph.kernels.geometry import inside_mesh

    mesh = wp.Mesh(
        points=wp.array(points.astype(np.float32), dtype=wp.vec3, device=device),
        indices=wp.array(triangles.reshape(-1).astype(np.int32), dtype=wp.int32, device=device),
        support_winding_number=True,
    )
    q = wp.array(queries.astype(np.float32), dtype=wp.vec3, device=device)
    out = wp.zeros(len(queries), dtype=wp.int32, device=device)
    extent = float(np.max(points.max(0) - points.min(0)))
    wp.launch(inside_mesh, dim=len(queries), inputs=[mesh.id, q, 2.0 * extent], outputs=[out], device=device)
    return out.numpy().astype(bool)
