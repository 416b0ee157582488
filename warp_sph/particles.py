"""Particle generation on a cubic lattice of spacing dx (METHOD.md §6 for symmetry alignment).

A lattice layer can lie on a symmetry plane: particles on one plane carry half a cell of
volume, on two planes a quarter, on three an eighth, so totals (mass, forces, energies) refer
to the modelled part. With ``exact_volume`` the volumes are scaled so that their sum is the
exact volume of the shape (the lattice staircase otherwise misses up to a few per cent).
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
    """

    positions: np.ndarray
    volumes: np.ndarray
    dx: float
    symmetry_planes: list[SymmetryPlane] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float64).reshape(-1, 3)
        self.volumes = np.ascontiguousarray(self.volumes, dtype=np.float64).reshape(-1)
        if len(self.positions) == 0:
            raise InputError("the body has no particles: dx is too large for the shape; use a smaller dx.")
        if len(self.volumes) != len(self.positions):
            raise InputError("positions and volumes differ in length.")

    @property
    def count(self) -> int:
        """Number of particles."""
        return len(self.positions)

    @property
    def volume(self) -> float:
        """Total volume [m^3]."""
        return float(self.volumes.sum())


def _check_dx(dx: float, extent: float) -> None:
    if not (isinstance(dx, (int, float)) and dx > 0 and math.isfinite(dx)):
        raise InputError(f"dx = {dx!r} m must be a positive number of metres.")
    if dx > extent / 2:
        raise InputError(
            f"dx = {dx:g} m is too large for a body of smallest extent {extent:g} m: "
            f"use dx <= {extent / 4:g} m (at least 4 particles across)."
        )


def _axis_coordinates(lo: float, hi: float, dx: float, lo_plane: bool, hi_plane: bool) -> np.ndarray:
    """Lattice coordinates on [lo, hi]: a node on each symmetry plane, else cell-centred."""
    tol = 1e-9 * dx
    if lo_plane:
        start = lo
    elif hi_plane:
        n = int(math.floor((hi - lo) / dx + 0.5 + 1e-9))
        return hi - dx * np.arange(n, -1, -1) if n > 0 else np.array([hi])
    else:
        start = lo + 0.5 * dx
    stop = hi if hi_plane else hi - 0.5 * dx
    n = int(math.floor((stop - start + tol) / dx)) + 1
    return start + dx * np.arange(max(n, 0))


def _plane_share(points: np.ndarray, planes: Sequence[SymmetryPlane], dx: float) -> np.ndarray:
    """Volume share 1/2 per symmetry plane a particle lies on."""
    share = np.ones(len(points))
    for pl in planes:
        on = np.abs(points[:, AXES[pl.axis]] - pl.offset) < 1e-6 * dx
        share[on] *= 0.5
    return share


def _lattice(lo: Sequence[float], hi: Sequence[float], dx: float, planes: Sequence[SymmetryPlane]) -> np.ndarray:
    coords = []
    for i in range(3):
        lo_plane = any(AXES[p.axis] == i and abs(p.offset - lo[i]) < 1e-9 * dx for p in planes)
        hi_plane = any(AXES[p.axis] == i and abs(p.offset - hi[i]) < 1e-9 * dx for p in planes)
        coords.append(_axis_coordinates(lo[i], hi[i], dx, lo_plane, hi_plane))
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
) -> Body:
    """Lattice fill of the box [lo, hi] [m] with spacing dx [m].

    Faces listed in ``symmetry`` (e.g. ``[("x", 0.0)]``) get a particle layer on them. The
    volumes fill the box exactly when its edges are multiples of dx.
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    if np.any(hi <= lo):
        raise InputError(f"box: hi {hi.tolist()} must exceed lo {lo.tolist()} on every axis.")
    _check_dx(dx, float(np.min(hi - lo)))
    planes = _parse_planes(symmetry)
    for pl in planes:
        i = AXES[pl.axis]
        if not (abs(pl.offset - lo[i]) < 1e-9 * dx or abs(pl.offset - hi[i]) < 1e-9 * dx):
            raise InputError(f"symmetry plane {pl.axis} = {pl.offset} is not a face of the box.")
    pts = _lattice(lo, hi, dx, planes)
    vol = dx**3 * _plane_share(pts, planes, dx)
    return Body(pts, vol, dx, planes)


def cylinder(
    radius: float | Callable[[np.ndarray], np.ndarray],
    z_range: tuple[float, float],
    dx: float,
    sector: str = "full",
    symmetry_z: Sequence[float] = (),
    exact_volume: bool = True,
) -> Body:
    """Lattice fill of a cylinder around the z axis [m].

    Args:
        radius: Radius [m], or a function r(z) for a body of revolution (e.g. a tapered bar).
        z_range: (z0, z1) axial extent [m].
        dx: Spacing [m]; the lattice has a node on the axis.
        sector: ``"full"``, ``"half"`` (y >= 0, plane y = 0) or ``"quarter"`` (x, y >= 0, planes x = 0, y = 0).
        symmetry_z: z values of symmetry planes normal to the axis (must be z0 or z1).
        exact_volume: Scale volumes so their sum is the exact volume of the shape.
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
    for pl in planes:
        if not (abs(pl.offset - z0) < 1e-9 * dx or abs(pl.offset - z1) < 1e-9 * dx):
            raise InputError(f"symmetry plane z = {pl.offset} is not an end face of the cylinder.")
    if sector in ("half", "quarter"):
        planes.append(SymmetryPlane("y", 0.0))
    if sector == "quarter":
        planes.append(SymmetryPlane("x", 0.0))
    n = int(math.floor(rmax / dx + 1e-9))
    xs = dx * np.arange(0 if sector == "quarter" else -n, n + 1)
    ys = dx * np.arange(0 if sector != "full" else -n, n + 1)
    zc = _lattice([0, 0, z0], [1, 1, z1], dx, [p for p in planes if p.axis == "z"])[:, 2]
    zc = np.unique(zc)
    g = np.meshgrid(xs, ys, zc, indexing="ij")
    pts = np.stack([c.ravel() for c in g], axis=1)
    inside = np.hypot(pts[:, 0], pts[:, 1]) <= np.asarray(rfun(pts[:, 2])) + 1e-9 * dx
    pts = pts[inside]
    vol = dx**3 * _plane_share(pts, planes, dx)
    if exact_volume:
        frac = {"full": 1.0, "half": 0.5, "quarter": 0.25}[sector]
        exact = frac * math.pi * float(np.trapezoid(rs**2, zs))
        vol *= exact / vol.sum()
    return Body(pts, vol, dx, planes)


def mesh_volume(points: np.ndarray, triangles: np.ndarray) -> float:
    """Volume enclosed by a closed, outward-oriented triangle surface [m^3] (divergence theorem)."""
    a, b, c = (points[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def read_surface(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Points [m] and triangles of a surface file (STL, OBJ, PLY, ... via meshio)."""
    import meshio

    path = Path(path)
    if not path.is_file():
        raise InputError(f"surface mesh '{path}' not found: give the path of an STL/OBJ/PLY file.")
    mesh = meshio.read(path)
    tris = [c.data for c in mesh.cells if c.type == "triangle"]
    if not tris:
        raise InputError(f"surface mesh '{path}' has no triangles.")
    pts, tri = np.asarray(mesh.points, dtype=float)[:, :3], np.concatenate(tris).astype(np.int32)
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
    cand = _lattice(lo, hi, dx, planes)
    inside = points_inside_surface(pts, tri, cand, device=device)
    # points on a symmetry plane lie on the surface: keep them when the cell centre half a step inside is in
    if planes:
        shifted = cand.copy()
        for pl in planes:
            on = np.abs(cand[:, AXES[pl.axis]] - pl.offset) < 1e-6 * dx
            sgn = 1.0 if pl.offset <= 0.5 * (lo + hi)[AXES[pl.axis]] else -1.0
            shifted[on, AXES[pl.axis]] += sgn * 0.25 * dx
        inside |= points_inside_surface(pts, tri, shifted, device=device)
    cand = cand[inside]
    vol = dx**3 * _plane_share(cand, planes, dx)
    if exact_volume:
        vol *= abs(mesh_volume(pts, tri)) / vol.sum()
    return Body(cand, vol, dx, planes)


def points_inside_surface(
    points: np.ndarray, triangles: np.ndarray, queries: np.ndarray, device: str = "cpu"
) -> np.ndarray:
    """Boolean mask of the query points [m] inside the closed surface (generalised winding number)."""
    import warp as wp

    from kernels.geometry import inside_mesh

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
