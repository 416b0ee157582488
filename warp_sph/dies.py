"""Rigid dies (METHOD.md §6): shape, prescribed motion and friction."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from warp_sph.errors import InputError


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
    """

    name: str
    point: Sequence[float]
    normal: Sequence[float]
    velocity: Sequence[float] | Callable[[float], Sequence[float]] = (0.0, 0.0, 0.0)
    mu: float = 0.0
    friction_factor: float = 0.0

    def __post_init__(self) -> None:
        if not (0.0 <= self.friction_factor <= 1.0):
            raise InputError(
                f"die '{self.name}': Tresca friction factor m = {self.friction_factor} must lie in [0, 1]."
            )
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.linalg.norm(n) > 0:
            raise InputError(f"die '{self.name}': normal must be 3 numbers, not all zero.")
        self.normal = n / np.linalg.norm(n)
        self.point = np.asarray(self.point, dtype=float)
        if self.point.shape != (3,):
            raise InputError(f"die '{self.name}': point must be 3 numbers [m].")
        if not (self.mu >= 0 or math.isinf(self.mu)) or math.isnan(self.mu):
            raise InputError(f"die '{self.name}': friction coefficient mu = {self.mu} must be >= 0 (inf: sticking).")
        self.velocity_at(0.0)

    def velocity_at(self, t: float) -> np.ndarray:
        """Die velocity [m/s] at time t [s]."""
        v = np.asarray(self.velocity(t) if callable(self.velocity) else self.velocity, dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise InputError(f"die '{self.name}': velocity must give 3 finite numbers [m/s], got {v}.")
        return v

    def distance(self, x: np.ndarray, point: np.ndarray | None = None) -> np.ndarray:
        """Signed distance of points x (N, 3) [m] from the face, positive on the workpiece side."""
        p = self.point if point is None else point
        return (np.asarray(x) - p) @ self.normal
