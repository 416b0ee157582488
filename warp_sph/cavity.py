"""Geometric queries on mesh dies for the job monitors: signed distance, die-face heights, and the fill fraction
and flash volume of a cavity between a top and a bottom height-field die (docs/JOBS.md, ``[[cavities]]``)."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from warp_sph.dies import MeshDie
from warp_sph.errors import InputError
from warp_sph.kernels import geometry

SECTOR_ANGLE = {"full": 2.0 * math.pi, "half": math.pi, "quarter": 0.5 * math.pi}


class DieGeometry:
    """Host-side queries on a mesh die [m]: signed distance, face height; its own wp.Mesh (winding numbers)."""

    def __init__(self, die: MeshDie, device: str, reach: float | None = None) -> None:
        self.die, self.device = die, device
        self.points = wp.array(die.points, dtype=wp.vec3d, device=device)
        self.triangles = wp.array(die.triangles.reshape(-1), dtype=wp.int32, device=device)
        self._p32 = wp.array(die.points.astype(np.float32), dtype=wp.vec3, device=device)
        self.mesh = wp.Mesh(points=self._p32, indices=self.triangles, support_winding_number=True)
        self.lo, self.hi = die.points.min(axis=0), die.points.max(axis=0)
        self.reach = float(2.0 * np.max(self.hi - self.lo)) if reach is None else float(reach)

    def signed_distance(self, x: np.ndarray, translation: np.ndarray) -> np.ndarray:
        """Signed distance [m] of the points x (N, 3) from the die translated by ``translation`` (negative inside)."""
        xa = wp.array(np.ascontiguousarray(x, dtype=float), dtype=wp.vec3d, device=self.device)
        phi = wp.zeros(len(x), dtype=wp.float64, device=self.device)
        wp.launch(
            geometry.signed_distance,
            dim=len(x),
            inputs=[self.mesh.id, self.points, self.triangles, wp.vec3d(*translation), self.reach, xa],
            outputs=[phi],
            device=self.device,
        )
        return phi.numpy()

    def face_height(self, xy: np.ndarray, upward: bool) -> tuple[np.ndarray, np.ndarray]:
        """Heights [m] (in the die's file frame) of the die face over the points xy (N, 2) [m], seen from
        below (``upward``: a top die) or from above (a bottom die), and the mask of rays that hit."""
        margin = 0.01 * float(np.max(self.hi - self.lo))  # start just outside the mesh: float32 ray parameter
        z_start = float(self.lo[2] - margin) if upward else float(self.hi[2] + margin)
        n = len(xy)
        xa = wp.array(np.ascontiguousarray(xy, dtype=float), dtype=wp.vec2d, device=self.device)
        z = wp.zeros(n, dtype=wp.float64, device=self.device)
        hit = wp.zeros(n, dtype=wp.int32, device=self.device)
        wp.launch(
            geometry.face_height,
            dim=n,
            inputs=[self.mesh.id, self.points, self.triangles, xa, z_start, 1.0 if upward else -1.0],
            outputs=[z, hit],
            device=self.device,
        )
        return z.numpy(), hit.numpy().astype(bool)


class CavityGauge:
    """Fill fraction and flash volume of a symmetric model between a top and a bottom height-field die.

    The cavity at time t is the space inside the parting-line radius ``radius`` [m] between the bottom
    die's face and the top die's face (translated by the top die's z travel since t = 0). Its volume is a
    midpoint quadrature in polar coordinates over the model's sector of the disc (exact in r), of the face heights
    from vertical ray casts on the meshes. ``sector`` is the model's share of the part (``"quarter"``: x, y >= 0;
    ``"half"``: y >= 0; ``"full"``); volumes are reported for the full part (``copies`` times the model's).
    """

    def __init__(
        self,
        top: DieGeometry,
        bottom: DieGeometry,
        top_translation0: np.ndarray,
        radius: float,
        n_r: int = 800,
        n_theta: int = 200,
        sector: str = "quarter",
        copies: float = 4.0,
    ) -> None:
        self.top, self.bottom, self.radius, self.copies = top, bottom, radius, float(copies)
        self.t0 = np.asarray(top_translation0, dtype=float)
        dr, dth = radius / n_r, SECTOR_ANGLE[sector] / n_theta
        r = (np.arange(n_r) + 0.5) * dr
        th = (np.arange(n_theta) + 0.5) * dth
        R, TH = np.meshgrid(r, th, indexing="ij")
        xy = np.c_[(R * np.cos(TH)).ravel(), (R * np.sin(TH)).ravel()]
        z_top, z_bot = self._faces(xy, self.t0)
        weight = (R * dr * dth).ravel()  # sum = the sector's area exactly
        self.area = float(weight.sum())  # [m^2] the model's sector of the disc
        self.gap_integral0 = float(np.dot(z_top - z_bot, weight))  # [m^3] the model's, at t = 0
        if not np.all(z_top > z_bot):
            raise InputError("the top die's face dips below the bottom die's face inside the parting radius at t = 0.")

    def _faces(self, xy: np.ndarray, translation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Top and bottom face heights [m] over xy (N, 2) [m], the top die translated by ``translation``."""
        zt, ht = self.top.face_height(xy - translation[:2], upward=True)
        zb, hb = self.bottom.face_height(xy - self.bottom.die.offset[:2], upward=False)
        if not (ht.all() and hb.all()):
            raise InputError(
                "a vertical line inside the parting radius misses a die: the dies must cover the parting "
                "radius (give a parting radius within the dies' footprint)."
            )
        return zt + translation[2], zb + self.bottom.die.offset[2]

    def volume(self, top_translation: np.ndarray) -> float:
        """Volume [m^3] between the die faces inside the parting radius, full part (``copies`` x the model's)."""
        dz = float(top_translation[2] - self.t0[2])
        return self.copies * (self.gap_integral0 + dz * self.area)

    def inside(self, x: np.ndarray, top_translation: np.ndarray) -> np.ndarray:
        """Mask of the points x (N, 3) [m] in the cavity: r < the parting radius, between the die faces."""
        inner = np.hypot(x[:, 0], x[:, 1]) < self.radius
        z_top, z_bot = self._faces(x[inner, :2], np.asarray(top_translation, dtype=float))
        mask = np.zeros(len(x), dtype=bool)
        mask[np.flatnonzero(inner)] = (x[inner, 2] > z_bot) & (x[inner, 2] < z_top)
        return mask

    def measure(self, x: np.ndarray, vol: np.ndarray, top_translation: np.ndarray) -> tuple[float, float]:
        """(fill fraction [-], flash volume [m^3]) of particles x (N, 3) [m] with volumes vol [m^3]."""
        filled = self.copies * float(np.sum(vol[self.inside(x, top_translation)]))
        outer = np.hypot(x[:, 0], x[:, 1]) >= self.radius
        return filled / self.volume(top_translation), self.copies * float(np.sum(vol[outer]))


def billet_base(bottom: DieGeometry, radius: float, sector: str = "quarter") -> float:
    """Highest point [m] of the bottom die's face over the model's sector of the disc r <= radius [m] around the
    z axis (a billet resting on it): over the face vertices in the disc and a fine sampling of its rim and inside
    (the maximum of a piecewise linear face over a disc lies at a vertex or on the rim)."""
    pts = bottom.die.points + bottom.die.offset
    r = np.hypot(pts[:, 0], pts[:, 1])
    th = np.linspace(0.0, SECTOR_ANGLE[sector], 721)
    rr = np.linspace(0.0, radius, 241)
    R, TH = np.meshgrid(rr, th, indexing="ij")
    xy = np.c_[(R * np.cos(TH)).ravel(), (R * np.sin(TH)).ravel()]
    z, hit = bottom.face_height(xy - bottom.die.offset[:2], upward=False)
    if not hit.all():
        raise InputError("the bottom die does not cover the billet's footprint.")
    z_face = z.max() + bottom.die.offset[2]
    # vertices of the face in the footprint, no higher than the face found by the rays (not the side walls)
    cand = pts[(r <= radius) & (pts[:, 2] <= z_face + 1e-6 * radius)]
    return float(max(z_face, cand[:, 2].max() if len(cand) else -np.inf))
