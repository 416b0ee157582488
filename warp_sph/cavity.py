"""Geometric queries on mesh dies for the job monitors: signed distance, die-face heights, and the fill fraction
and flash volume of a cavity between a top and a bottom height-field die (docs/JOBS.md, ``[[cavities]]``)."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from warp_sph.dies import MeshDie
from warp_sph.errors import InputError

wp.set_module_options({"enable_backward": False})

SECTOR_ANGLE = {"full": 2.0 * math.pi, "half": math.pi, "quarter": 0.5 * math.pi}


@wp.func
def closest_point_on_triangle(p: wp.vec3d, a: wp.vec3d, b: wp.vec3d, c: wp.vec3d) -> wp.vec3d:
    """The point of triangle abc nearest to p, in float64 (Voronoi regions of vertices, edges, face)."""
    ab = b - a
    ac = c - a
    ap = p - a
    d1 = wp.dot(ab, ap)
    d2 = wp.dot(ac, ap)
    zero = wp.float64(0.0)
    if d1 <= zero and d2 <= zero:
        return a
    bp = p - b
    d3 = wp.dot(ab, bp)
    d4 = wp.dot(ac, bp)
    if d3 >= zero and d4 <= d3:
        return b
    vc = d1 * d4 - d3 * d2
    if vc <= zero and d1 >= zero and d3 <= zero:
        return a + (d1 / (d1 - d3)) * ab
    cp = p - c
    d5 = wp.dot(ab, cp)
    d6 = wp.dot(ac, cp)
    if d6 >= zero and d5 <= d6:
        return c
    vb = d5 * d2 - d1 * d6
    if vb <= zero and d2 >= zero and d6 <= zero:
        return a + (d2 / (d2 - d6)) * ac
    va = d3 * d6 - d5 * d4
    if va <= zero and (d4 - d3) >= zero and (d5 - d6) >= zero:
        return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)
    denom = wp.float64(1.0) / (va + vb + vc)
    return a + (vb * denom) * ab + (vc * denom) * ac


@wp.kernel
def _signed_distance(
    mesh: wp.uint64,
    points: wp.array(dtype=wp.vec3d),
    triangles: wp.array(dtype=wp.int32),
    offset: wp.vec3d,
    reach: wp.float32,
    x: wp.array(dtype=wp.vec3d),
    phi: wp.array(dtype=wp.float64),
):
    """phi[a]: signed distance [m] of x[a] from the die surface translated by ``offset``, negative inside
    (sign by winding number, the nearest point recomputed in float64); 1e30 beyond ``reach``."""
    a = wp.tid()
    xl = x[a] - offset
    q = wp.mesh_query_point_sign_winding_number(mesh, wp.vec3(xl), reach, 2.0, 0.5)
    if not q.result:
        phi[a] = wp.float64(1.0e30)
        return
    t = 3 * q.face
    c = closest_point_on_triangle(xl, points[triangles[t]], points[triangles[t + 1]], points[triangles[t + 2]])
    d = wp.length(xl - c)
    if q.sign < 0.0:
        d = -d
    phi[a] = d


@wp.kernel
def _face_height(
    mesh: wp.uint64,
    points: wp.array(dtype=wp.vec3d),
    triangles: wp.array(dtype=wp.int32),
    xy: wp.array(dtype=wp.vec2d),
    z_start: wp.float64,
    direction: wp.float64,
    z: wp.array(dtype=wp.float64),
    hit: wp.array(dtype=wp.int32),
):
    """z[i]: height [m] where a vertical ray from (x, y, z_start), going up (direction +1) or down (-1),
    first meets the mesh (in its own frame): the face of a height-field die facing the other die. The
    float32 BVH finds the triangle; the height is that of its plane over (x, y) in float64."""
    i = wp.tid()
    p = xy[i]
    start = wp.vec3(wp.float32(p[0]), wp.float32(p[1]), wp.float32(z_start))
    q = wp.mesh_query_ray(mesh, start, wp.vec3(0.0, 0.0, wp.float32(direction)), 1.0e3)
    if q.result:
        t = 3 * q.face
        p0 = points[triangles[t]]
        n = wp.cross(points[triangles[t + 1]] - p0, points[triangles[t + 2]] - p0)
        zi = z_start + direction * wp.float64(q.t)
        if wp.abs(n[2]) > wp.float64(1.0e-9) * wp.length(n):  # not a vertical wall
            zi = p0[2] - (n[0] * (p[0] - p0[0]) + n[1] * (p[1] - p0[1])) / n[2]
        z[i] = zi
        hit[i] = 1
    else:
        hit[i] = 0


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
            _signed_distance,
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
            _face_height,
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
