"""Rigid dies (METHOD.md §6): shape, prescribed motion and friction."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from warp_sph.errors import InputError


def _check_friction(name: str, mu: float, m: float) -> None:
    if not (0.0 <= m <= 1.0):
        raise InputError(f"die '{name}': Tresca friction factor m = {m} must lie in [0, 1].")
    if not (mu >= 0 or math.isinf(mu)) or math.isnan(mu):
        raise InputError(f"die '{name}': friction coefficient mu = {mu} must be >= 0 (inf: sticking).")


def _check_heat(name: str, temperature: float | None, heat_transfer: float) -> None:
    if temperature is not None and not (temperature > 0 and math.isfinite(temperature)):
        raise InputError(f"die '{name}': temperature = {temperature} must be in kelvin, > 0 (e.g. 523.15 for 250 C).")
    if not (heat_transfer >= 0 and math.isfinite(heat_transfer)):
        raise InputError(
            f"die '{name}': heat_transfer = {heat_transfer} W/(m^2 K) must be >= 0 and finite "
            "(typical die contact: 5e3 to 5e4)."
        )


def _velocity(name: str, velocity: Sequence[float] | Callable[[float], Sequence[float]], t: float) -> np.ndarray:
    v = np.asarray(velocity(t) if callable(velocity) else velocity, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"die '{name}': velocity must give 3 finite numbers [m/s], got {v}.")
    return v


def at_rest(velocity: object) -> bool:
    """Whether a die's velocity is a constant zero: not a function of time, not a press."""
    if callable(velocity) or not isinstance(velocity, (tuple, list, np.ndarray)):
        return False
    return not np.any(np.asarray(velocity, dtype=float))


@dataclass
class FlatDie:
    """A flat rigid die: the half-space behind a plane.

    Attributes:
        name: Label; the die force is reported under it.
        point: A point on the die face at t = 0 [m].
        normal: Unit normal of the face, pointing from the die into the workpiece.
        velocity: Die velocity [m/s]: 3 numbers, or a function of time t [s] returning 3 numbers.
        mu: Coulomb friction coefficient [-]; 0 frictionless, ``math.inf`` sticking.
        friction_factor: Tresca friction factor m in [0, 1]: shear stress m k at the die with
            k = sigma_y / sqrt(3) of the particle's current yield stress; 0 (default) uses Coulomb.
        ghosts: Model the die by mirror ghosts instead of kinematic contact: the particles near the
            face see their mirror images across it (reflected stress, velocity mirrored about the
            die's), so their kernel sums have full support at the loaded face, as at a symmetry
            plane. The face must be normal to x, y or z, the die must move along its normal, and
            the contact is bonded (no lift-off); friction acts on the particles the ghosts press onto
            the face, up to min(mu p, k) (Coulomb capped at sticking: mu = inf is sticking, tau = k)
            or m k (Tresca) times their ghost normal force over their normal pressure p. The body's first
            particle layer belongs dx/2 from the face (a cell-centred lattice). The die force is
            the sum of the pair forces across the face (and of the friction).
        temperature: Die temperature [K] of a hot run (METHOD.md §11); None: the billet's initial temperature.
        heat_transfer: Contact heat-transfer coefficient h_c [W/(m^2 K)] between the die and the particles touching
            it (0: an insulated die).
    """

    name: str
    point: Sequence[float]
    normal: Sequence[float]
    velocity: Sequence[float] | Callable[[float], Sequence[float]] = (0.0, 0.0, 0.0)
    mu: float = 0.0
    friction_factor: float = 0.0
    ghosts: bool = False
    temperature: float | None = None
    heat_transfer: float = 0.0

    def __post_init__(self) -> None:
        _check_friction(self.name, self.mu, self.friction_factor)
        _check_heat(self.name, self.temperature, self.heat_transfer)
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.linalg.norm(n) > 0:
            raise InputError(f"die '{self.name}': normal must be 3 numbers, not all zero.")
        self.normal = n / np.linalg.norm(n)
        self.point = np.asarray(self.point, dtype=float)
        if self.point.shape != (3,):
            raise InputError(f"die '{self.name}': point must be 3 numbers [m].")
        if self.ghosts:
            if np.count_nonzero(np.abs(self.normal) > 1e-12) != 1:
                raise InputError(f"die '{self.name}': a ghost die's normal must be along x, y or z, not {self.normal}.")
        self.velocity_at(0.0)

    @property
    def ghost_axis(self) -> tuple[int, bool]:
        """(axis index, upper) of a ghost die: the face x_axis = point[axis]; upper if the die lies above the
        workpiece along the axis (normal pointing to -axis)."""
        i = int(np.argmax(np.abs(self.normal)))
        return i, bool(self.normal[i] < 0)

    def velocity_at(self, t: float) -> np.ndarray:
        """Die velocity [m/s] at time t [s]."""
        v = _velocity(self.name, self.velocity, t)
        if self.ghosts and np.linalg.norm(v - (v @ self.normal) * self.normal) > 1e-12 * max(np.linalg.norm(v), 1e-30):
            raise InputError(f"die '{self.name}': a ghost die must move along its normal; at t = {t:g} s v = {v} m/s.")
        return v

    def distance(self, x: np.ndarray, point: np.ndarray | None = None) -> np.ndarray:
        """Signed distance of points x (N, 3) [m] from the face, positive on the workpiece side."""
        p = self.point if point is None else point
        return (np.asarray(x) - p) @ self.normal


def velocity_table(times: Sequence[float], velocities: Sequence[Sequence[float]]) -> Callable[[float], np.ndarray]:
    """A die velocity [m/s] interpolated linearly in a table: times [s] (increasing), velocities (N, 3) [m/s].

    Before the first time and after the last the end values hold. Pass the result as a die's ``velocity``.
    """
    t = np.asarray(times, dtype=float)
    vel = np.asarray(velocities, dtype=float)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise InputError("velocity table: times must be at least two increasing values [s].")
    if vel.shape != (len(t), 3) or not np.all(np.isfinite(vel)):
        raise InputError(f"velocity table: velocities must be {len(t)} rows of 3 finite numbers [m/s].")

    def v(time: float) -> np.ndarray:
        return np.array([np.interp(time, t, vel[:, k]) for k in range(3)])

    return v


def box_surface(lo: Sequence[float], hi: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """A closed, outward-oriented box surface from corner ``lo`` to corner ``hi`` [m]: 8 points [m] and 12
    triangles, e.g. ``MeshDie("top", box_surface((-0.1, -0.1, 0.02), (0.1, 0.1, 0.05)))``, a flat-faced die."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pts = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return pts, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], dtype=np.int32)


@dataclass
class MeshDie:
    """A rigid die of any shape: a closed triangle surface (STL, OBJ, PLY... read by meshio), moved
    rigidly by translation.

    Attributes:
        name: Label; the die force is reported under it.
        surface: Path of the surface file, or a tuple (points (N, 3) [m], triangles (M, 3)). The
            surface must be closed (watertight) with its normals pointing out of the die solid.
        velocity: Die velocity [m/s]: 3 numbers, a function of time t [s], or ``velocity_table(...)``.
        mu: Coulomb friction coefficient [-]; 0 frictionless, ``math.inf`` sticking.
        friction_factor: Tresca friction factor m in [0, 1] (see :class:`FlatDie`).
        scale: Factor applied to the file's coordinates to get metres (e.g. 1e-3 for a file in mm).
        offset: Translation of the surface at t = 0 [m].
        ghosts: Model the die by mirror ghosts instead of kinematic contact: a particle within a support of
            the die surface has a tangent plane there (the nearest point and the normal at t_n), and the
            particles near it see its image across that plane (reflected stress, velocity mirrored about
            the die's), so kernel sums have full support at the die, as at a flat ghost die
            (:class:`FlatDie`). The contact is bonded (no lift-off) wherever particles are within a
            support of the surface; friction as for a flat ghost die. The die force is the sum of the
            pair forces across the surface (and of the friction). At most two ghost mesh dies, and no
            flat ghost die beside them.
        temperature: Die temperature [K] of a hot run; None: the billet's initial temperature.
        heat_transfer: Contact heat-transfer coefficient h_c [W/(m^2 K)] (0: an insulated die).
    """

    name: str
    surface: str | Path | tuple[np.ndarray, np.ndarray]
    velocity: Sequence[float] | Callable[[float], Sequence[float]] = (0.0, 0.0, 0.0)
    mu: float = 0.0
    friction_factor: float = 0.0
    scale: float = 1.0
    offset: Sequence[float] = (0.0, 0.0, 0.0)
    ghosts: bool = False
    temperature: float | None = None
    heat_transfer: float = 0.0

    def __post_init__(self) -> None:
        from warp_sph.particles import check_watertight, mesh_volume, read_surface

        _check_friction(self.name, self.mu, self.friction_factor)
        _check_heat(self.name, self.temperature, self.heat_transfer)
        if isinstance(self.surface, (str, Path)):
            pts, tri = read_surface(self.surface)
        else:
            pts, tri = (np.asarray(a) for a in self.surface)
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise InputError(f"die '{self.name}': scale = {self.scale} must be a positive number.")
        self.points = np.ascontiguousarray(pts, dtype=float).reshape(-1, 3) * self.scale
        self.triangles = np.ascontiguousarray(tri, dtype=np.int32).reshape(-1, 3)
        check_watertight(self.triangles, f"die '{self.name}'")
        vol = mesh_volume(self.points, self.triangles)
        if not vol > 0:
            raise InputError(
                f"die '{self.name}': the surface encloses volume {vol:.3e} m^3 <= 0: its normals point into "
                "the die; flip the triangle orientation (e.g. in the CAD export or with meshio)."
            )
        self.offset = np.asarray(self.offset, dtype=float)
        if self.offset.shape != (3,):
            raise InputError(f"die '{self.name}': offset must be 3 numbers [m].")
        self.point = self.offset  # the die's translation; integrated in time by the solver (solver/dies.py)
        self.velocity_at(0.0)

    def velocity_at(self, t: float) -> np.ndarray:
        """Die velocity [m/s] at time t [s]."""
        return _velocity(self.name, self.velocity, t)

    def surface_at(self, translation: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Points [m] and triangles of the die surface moved by ``translation`` (default: at t = 0)."""
        shift = self.offset if translation is None else np.asarray(translation)
        return self.points + shift, self.triangles

    def inside(self, x: np.ndarray, translation: np.ndarray | None = None, device: str = "cpu") -> np.ndarray:
        """Boolean mask of the points x (N, 3) [m] inside the die solid."""
        from warp_sph.particles import points_inside_surface

        pts, tri = self.surface_at(translation)
        return points_inside_surface(pts, tri, np.asarray(x, dtype=float), device=device)
