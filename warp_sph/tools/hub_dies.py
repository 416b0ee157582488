"""Closed dies for the paper's "forging with complex dies" case (§3.3): a copper hub.

The paper does not publish its die geometry; this is a closed-die part a forging engineer would
recognise: a thin web of diameter 80 mm with a central boss (above and below) and four radial
ribs on the top face, 6 degree draft on every boss and rib wall, 1 mm 45 degree chamfers in the
concave corners (where the walls meet the web), and a flash land (1.5 mm gap, 6 mm wide) around
the web that opens into a flash gutter in the top die. Both dies are square blocks with the
cavity cut into their faces; the part is four-fold (in fact eight-fold) symmetric, so a quarter
model with symmetry planes x = 0 and y = 0 works.

Coordinates [m]: z up, the part axis on x = y = 0, the ribs along +-x and +-y. The bottom die's
parting face (its flash land) is the plane z = 0. In the closed position the top die's land is at
z = flash_gap and the web occupies z_web_bottom .. z_web_top, symmetric about the flash mid-plane
z = flash_gap / 2. The bottom die is fixed; the top die moves down (-z) at ``speed`` for
``duration``: its STL is written at the start of the stroke, ``stroke`` above the closed position.

Every die face is a height field z = f(x, y) made of planes and cones meeting at straight lines
(constant y along the ribs) and circles; the mesh is a polar grid whose rings and spokes follow
those lines, so the STL surfaces reproduce the analytic faces (up to the polygons of the circles
and the small rib-boss and rib-end corners). Each solid is closed with four side walls and a
flat back face.

API for a scene (all SI units; ``d`` is a :class:`HubDesign`, default :data:`DESIGN`):

* ``load_geometry()`` - the dict of ``dies/hub_geometry.json``;
* ``top_face_z(x, y, d, offset)``, ``bottom_face_z(x, y, d)`` - die faces (closed: offset 0);
* ``cavity_height(x, y, d)`` - local gap between the closed dies;
* ``cavity_volume(d)`` - closed cavity volume inside the parting-line diameter;
* ``top_die_offset(t, d)``, ``open_cavity_volume(t, d)`` - top die height above closed, and the
  volume between the dies inside the parting diameter, at process time t;
* ``in_cavity(points, t, d)``, ``fill_fraction(points, volumes, t, d, copies)`` - fill measures;
* ``fill_probes(d)`` - the cavity corners that fill last;
* ``build_dies(d)`` / ``write_dies(out_dir, d)`` - the meshes and files.

    python -m warp_sph.tools.hub_dies             # writes scenes/dies/*.stl, *.json and docs/img/hub_dies*.png
    python -m warp_sph.tools.hub_dies --no-render
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]  # the repository (the dies live in scenes/dies, the figures in docs/img)
DIE_DIR = ROOT / "scenes" / "dies"
TOP_STL = DIE_DIR / "hub_top.stl"
BOTTOM_STL = DIE_DIR / "hub_bottom.stl"
GEOMETRY_JSON = DIE_DIR / "hub_geometry.json"
IMG_DIR = ROOT / "docs" / "img"


@dataclass(frozen=True)
class HubDesign:
    """Dimensions of the hub dies [m], angles [deg], die motion [m/s, s].

    Attributes:
        parting_diameter: Diameter of the web at the parting line (the flash mid-plane) [m].
        web_thickness: Web thickness at the end of the stroke [m].
        boss_diameter: Boss diameter where its drafted wall meets the web face (chamfer excluded) [m].
        boss_height_top: Boss height above the web's top face [m].
        boss_height_bottom: Boss height below the web's bottom face [m] (0: none).
        rib_width: Rib width at its root, where the drafted walls meet the web face [m].
        rib_height: Rib height above the web's top face [m].
        rib_end_radius: Radius of the root of the rib's end wall (an arc about the axis) [m].
        draft_deg: Draft of boss, rib and web-edge walls from the press direction [deg].
        chamfer: Leg of the 45 degree chamfers where boss and rib walls meet the web [m].
        flash_gap: Gap between the die lands in the closed position [m].
        land_width: Radial width of the flash land outside the parting diameter [m].
        gutter_depth: Depth of the flash gutter in the top die, beyond the land face [m].
        gutter_floor_width: Radial width of the gutter's flat floor [m].
        gutter_wall_deg: Slope of the gutter walls from the die face [deg].
        block_size: Side of the square die blocks [m].
        block_thickness: Thickness of each die block, land face to back face [m].
        speed: Top-die speed, downwards [m/s].
        duration: Stroke time [s].
        billet_radius: Radius of the cylindrical billet [m].
        billet_height: Height of the billet, which rests on the bottom die's web floor [m].
    """

    parting_diameter: float = 80e-3
    web_thickness: float = 4e-3
    boss_diameter: float = 24e-3
    boss_height_top: float = 11e-3
    boss_height_bottom: float = 6e-3
    rib_width: float = 6e-3
    rib_height: float = 8e-3
    rib_end_radius: float = 34e-3
    draft_deg: float = 6.0
    chamfer: float = 1e-3
    flash_gap: float = 1.5e-3
    land_width: float = 6e-3
    gutter_depth: float = 4e-3
    gutter_floor_width: float = 3e-3
    gutter_wall_deg: float = 45.0
    block_size: float = 120e-3
    block_thickness: float = 30e-3
    speed: float = 166.65e-3
    duration: float = 0.1
    billet_radius: float = 24e-3
    billet_height: float = 18e-3

    # ---- derived levels [m] ------------------------------------------------------------------
    @property
    def stroke(self) -> float:
        """Top-die travel [m]."""
        return self.speed * self.duration

    @property
    def tan_draft(self) -> float:
        """tan of the draft angle [-]."""
        return math.tan(math.radians(self.draft_deg))

    @property
    def parting_radius(self) -> float:
        """Radius of the parting line [m]."""
        return 0.5 * self.parting_diameter

    @property
    def z_land_bottom(self) -> float:
        """Bottom die's parting (land) face [m]."""
        return 0.0

    @property
    def z_land_top(self) -> float:
        """Top die's land face, closed [m]."""
        return self.flash_gap

    @property
    def z_mid(self) -> float:
        """Web and flash mid-plane, closed [m]."""
        return 0.5 * self.flash_gap

    @property
    def z_web_bottom(self) -> float:
        """Web's bottom face (the bottom die's web floor) [m]."""
        return self.z_mid - 0.5 * self.web_thickness

    @property
    def z_web_top(self) -> float:
        """Web's top face, closed [m]."""
        return self.z_mid + 0.5 * self.web_thickness

    @property
    def web_edge_inner_radius(self) -> float:
        """Radius where the drafted web-edge walls meet the web faces [m]."""
        return self.parting_radius - 0.5 * (self.web_thickness - self.flash_gap) * self.tan_draft

    @property
    def gutter_radii(self) -> tuple[float, float, float, float]:
        """Gutter: inner wall from land to floor, floor, outer wall back to the face [m]."""
        r0 = self.parting_radius + self.land_width
        run = self.gutter_depth / math.tan(math.radians(self.gutter_wall_deg))
        return r0, r0 + run, r0 + run + self.gutter_floor_width, r0 + 2 * run + self.gutter_floor_width

    @property
    def z_back_bottom(self) -> float:
        """Back face of the bottom die [m]."""
        return self.z_land_bottom - self.block_thickness

    @property
    def z_back_top(self) -> float:
        """Back face of the top die, closed [m]."""
        return self.z_land_top + self.block_thickness

    def validate(self) -> None:
        """Raise ValueError on inconsistent dimensions."""
        t = self.tan_draft
        rb, c = 0.5 * self.boss_diameter, self.chamfer
        rib_edge = 0.5 * self.rib_width + c  # outer edge of the rib's root chamfer
        checks = {
            "web thicker than the flash gap": self.web_thickness > self.flash_gap > 0,
            "chamfer smaller than the rib and boss heights": (0 <= c < min(self.rib_height, self.boss_height_top)),
            "rib tip width positive": self.rib_width - 2 * self.rib_height * t > 0,
            "rib lower than the boss": self.rib_height < self.boss_height_top,
            "boss top wider than the rib root": 0.85 * (rb - self.boss_height_top * t) > rib_edge,
            "rib longer than the boss root": rb + c < self.rib_end_radius - self.rib_height * t,
            "rib ends inside the web": self.rib_end_radius + c < self.web_edge_inner_radius,
            "gutter inside the block": self.gutter_radii[3] < 0.5 * self.block_size - 1e-3,
            "bottom boss inside the bottom block": self.boss_height_bottom - self.z_web_bottom < self.block_thickness,
            "top boss inside the top block": self.z_web_top + self.boss_height_top < self.z_back_top,
            "billet inside the web floor": 0 < self.billet_radius < self.web_edge_inner_radius,
            "billet clear of the top die at t = 0": (
                self.z_web_bottom + self.billet_height < self.z_web_top + self.stroke
            ),
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise ValueError("inconsistent hub design: " + "; ".join(bad))


DESIGN = HubDesign()


# ---- analytic die faces ------------------------------------------------------------------------
def wall_profile(s: np.ndarray, height: float, tan_draft: float, chamfer: float) -> np.ndarray:
    """Height [m] of a drafted wall with a 45 degree root chamfer, against s [m], the outward
    distance from the wall's nominal root line (where the drafted wall meets the floor, chamfer
    ignored): ``height`` for s <= -height tan(draft), the drafted wall down to the chamfer at
    (-chamfer tan(draft), chamfer), the chamfer down to the floor at s = chamfer, 0 beyond."""
    xs = [-height * tan_draft, -chamfer * tan_draft, chamfer]
    return np.interp(s, xs, [height, chamfer, 0.0])


def _fold(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates in the wedge 0 <= v <= u of the eight-fold symmetry (the rib on +u)."""
    ax, ay = np.abs(x), np.abs(y)
    return np.maximum(ax, ay), np.minimum(ax, ay)


def upper_depth(x: np.ndarray, y: np.ndarray, d: HubDesign = DESIGN) -> np.ndarray:
    """Depth [m] of the upper cavity (boss and rib pockets) above the web's top face."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    r = np.hypot(x, y)
    t = d.tan_draft
    boss = wall_profile(r - 0.5 * d.boss_diameter, d.boss_height_top, t, d.chamfer)
    u, v = _fold(x, y)
    side = wall_profile(v - 0.5 * d.rib_width, d.rib_height, t, d.chamfer)
    end = wall_profile(r - d.rib_end_radius, d.rib_height, t, d.chamfer)
    rib = np.where(u > 0, np.minimum(side, end), 0.0)
    return np.maximum(boss, rib)


def lower_depth(x: np.ndarray, y: np.ndarray, d: HubDesign = DESIGN) -> np.ndarray:
    """Depth [m] of the lower cavity (boss pocket) below the web's bottom face."""
    r = np.hypot(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    if d.boss_height_bottom <= 0:
        return np.zeros_like(r)
    return wall_profile(r - 0.5 * d.boss_diameter, d.boss_height_bottom, d.tan_draft, d.chamfer)


def _edge(r: np.ndarray, d: HubDesign) -> np.ndarray:
    """0 inside the web, rising linearly to 1 across the drafted web-edge wall (r up to the parting radius)."""
    return np.interp(r, [d.web_edge_inner_radius, d.parting_radius], [0.0, 1.0])


def top_face_z(x: np.ndarray, y: np.ndarray, d: HubDesign = DESIGN, offset: float = 0.0) -> np.ndarray:
    """z [m] of the top die's face above (x, y) [m], ``offset`` [m] above its closed position."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    r = np.hypot(x, y)
    g = d.gutter_radii
    gutter = np.interp(r, g, [0.0, d.gutter_depth, d.gutter_depth, 0.0])
    z = d.z_web_top + upper_depth(x, y, d) - (d.z_web_top - d.z_land_top) * _edge(r, d) + gutter
    return z + offset


def bottom_face_z(x: np.ndarray, y: np.ndarray, d: HubDesign = DESIGN) -> np.ndarray:
    """z [m] of the (fixed) bottom die's face below (x, y) [m]."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    r = np.hypot(x, y)
    return d.z_web_bottom - lower_depth(x, y, d) + (d.z_land_bottom - d.z_web_bottom) * _edge(r, d)


def cavity_height(x: np.ndarray, y: np.ndarray, d: HubDesign = DESIGN) -> np.ndarray:
    """Local gap [m] between the closed dies above (x, y) [m]: the part's thickness inside the
    parting diameter, the flash gap on the land, land gap plus gutter depth in the gutter."""
    return top_face_z(x, y, d) - bottom_face_z(x, y, d)


def cavity_volume(d: HubDesign = DESIGN, n_r: int = 8000, n_theta: int = 1200, radius: float | None = None) -> float:
    """Closed cavity volume [m^3] inside the parting-line diameter (or ``radius`` [m]): the
    integral of :func:`cavity_height` by the midpoint rule in polar coordinates over the wedge
    0 <= theta <= 45 degrees, times 8. With the defaults the quadrature error is below 1e-6."""
    R = d.parting_radius if radius is None else radius
    dr, dth = R / n_r, 0.25 * math.pi / n_theta
    r = (np.arange(n_r) + 0.5) * dr
    total = 0.0
    for th in (np.arange(n_theta) + 0.5) * dth:
        total += float(np.dot(cavity_height(r * math.cos(th), r * math.sin(th), d), r))
    return 8.0 * total * dr * dth


def top_die_offset(t: float, d: HubDesign = DESIGN) -> float:
    """Height [m] of the top die above its closed position at process time t [s] (stroke at t = 0)."""
    return d.stroke - d.speed * min(max(t, 0.0), d.duration)


def open_cavity_volume(t: float, d: HubDesign = DESIGN, closed_volume: float | None = None) -> float:
    """Volume [m^3] between the dies inside the parting diameter at time t [s]."""
    v = cavity_volume(d) if closed_volume is None else closed_volume
    return v + top_die_offset(t, d) * math.pi * d.parting_radius**2


def in_cavity(points: np.ndarray, t: float | None = None, d: HubDesign = DESIGN) -> np.ndarray:
    """Mask of points (N, 3) [m] inside the parting diameter between the die faces at time t [s]
    (default: the end of the stroke, dies closed)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    off = 0.0 if t is None else top_die_offset(t, d)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    inside_r = np.hypot(x, y) < d.parting_radius
    return inside_r & (z > bottom_face_z(x, y, d)) & (z < top_face_z(x, y, d, off))


def fill_fraction(
    points: np.ndarray,
    volumes: np.ndarray,
    t: float | None = None,
    d: HubDesign = DESIGN,
    copies: int = 1,
    closed_volume: float | None = None,
) -> float:
    """Fraction [-] of the volume between the dies inside the parting diameter at time t [s]
    (default: closed) that the material occupies: ``copies`` (4 for a quarter model) times the
    particle volume [m^3] of the points [m] :func:`in_cavity`, over :func:`open_cavity_volume`."""
    mask = in_cavity(points, t, d)
    tt = d.duration if t is None else t
    return copies * float(np.sum(np.asarray(volumes)[mask])) / open_cavity_volume(tt, d, closed_volume)


def fill_probes(d: HubDesign = DESIGN) -> dict[str, tuple[float, float, float]]:
    """Points [m] of the closed cavity that fill last (in the quarter x, y >= 0), 0.25 mm inside its
    corners: boss top edge and web edge (on the diagonal, between ribs), rib end (top corner, on
    the rib axis), bottom boss end edge."""
    t = d.tan_draft
    e = 0.25e-3
    zt = d.z_web_top
    return {
        "boss_top_edge": (
            (0.5 * d.boss_diameter - d.boss_height_top * t - e) / math.sqrt(2),
            (0.5 * d.boss_diameter - d.boss_height_top * t - e) / math.sqrt(2),
            zt + d.boss_height_top - e,
        ),
        "rib_end_top": (d.rib_end_radius - d.rib_height * t - e, 0.0, zt + d.rib_height - e),
        "bottom_boss_edge": (
            0.5 * d.boss_diameter - d.boss_height_bottom * t - e,
            0.0,
            d.z_web_bottom - d.boss_height_bottom + e,
        ),
        "web_edge": (
            (d.web_edge_inner_radius - e) / math.sqrt(2),
            (d.web_edge_inner_radius - e) / math.sqrt(2),
            d.z_mid,
        ),
    }


def billet_volume(d: HubDesign = DESIGN) -> float:
    """Billet volume [m^3]."""
    return math.pi * d.billet_radius**2 * d.billet_height


def billet_z(d: HubDesign = DESIGN) -> tuple[float, float]:
    """Bottom and top z [m] of the billet, resting on the bottom die's web floor."""
    return d.z_web_bottom, d.z_web_bottom + d.billet_height


# ---- meshes ------------------------------------------------------------------------------------
def _ring_radii(d: HubDesign) -> tuple[np.ndarray, float]:
    """Radii [m] of the polar grid's circular rings (every circular crease of both die faces, with
    refinement at the rib-boss and rib-end corners), and the radius below which spokes are radial."""
    t, c = d.tan_draft, d.chamfer
    rb, re = 0.5 * d.boss_diameter, d.rib_end_radius
    boss_top = rb - d.boss_height_top * t
    r_radial = 0.85 * boss_top
    creases = [
        boss_top,
        rb - c * t,
        rb + c,
        re - d.rib_height * t,
        re - c * t,
        re + c,
        d.web_edge_inner_radius,
        d.parting_radius,
        *d.gutter_radii,
    ]
    if d.boss_height_bottom > 0:
        creases.append(rb - d.boss_height_bottom * t)
    knots = sorted(set(np.round(creases, 9)))

    def fill(a: float, b: float, h: float) -> np.ndarray:
        n = max(1, math.ceil((b - a) / h - 1e-9))
        return np.linspace(a, b, n + 1)

    parts = [fill(0.0, r_radial, 2.0e-3)[1:], fill(r_radial, knots[0], 1.0e-3)]
    eps = 1e-9
    for a, b in zip(knots[:-1], knots[1:], strict=True):
        fine = (a > boss_top - eps and b < rb + c + eps) or (a > re - d.rib_height * t - eps and b < re + c + eps)
        h = 0.25e-3 if fine else (1.5e-3 if b < d.parting_radius + eps else 2.0e-3)
        parts.append(fill(a, b, h))
    parts.append(fill(knots[-1], 0.5 * d.block_size - 1e-3, 2.0e-3))
    radii = np.unique(np.round(np.concatenate(parts), 12))
    return radii[radii > 0], r_radial


def _spokes(d: HubDesign, radii: np.ndarray, r_radial: float, n_web: int = 16) -> np.ndarray:
    """Angles theta (n_rings, M) [rad] of the grid's spokes on each ring, counter-clockwise over
    [0, 2 pi). In the wedge 0..45 degrees: spokes at constant y along the rib (its axis, tip edge,
    chamfer start and end, and one across the flat tip), then ``n_web`` spokes spread to 45
    degrees; mirrored about 45 degrees and repeated in the four quadrants. Inside r_radial (flat
    boss top) the spokes are radial."""
    t, c = d.tan_draft, d.chamfer
    y_tip = 0.5 * d.rib_width - d.rib_height * t
    ys = np.array([0.0, 0.5 * y_tip, y_tip, 0.5 * d.rib_width - c * t, 0.5 * d.rib_width + c])
    rr = np.maximum(radii, r_radial)[:, None]
    rib = np.arcsin(ys[None, :] / rr)
    u = np.arange(1, n_web + 1) / n_web
    web = rib[:, -1:] + (0.25 * math.pi - rib[:, -1:]) * u[None, :]
    wedge = np.concatenate([rib, web], axis=1)  # 0 .. pi/4 inclusive
    quarter = np.concatenate([wedge, 0.5 * math.pi - wedge[:, -2:0:-1]], axis=1)  # [0, pi/2)
    return np.concatenate([quarter + k * 0.5 * math.pi for k in range(4)], axis=1)


def face_grid(d: HubDesign = DESIGN) -> tuple[np.ndarray, np.ndarray, int]:
    """(x, y) [m] of the die-face grid vertices (centre first, then ring by ring, the last rings
    morphing from a circle onto the square block outline), the face triangles (counter-clockwise
    seen from +z) and the number of spokes M (the outline is the last M vertices, counter-clockwise)."""
    radii, r_radial = _ring_radii(d)
    theta = _spokes(d, radii, r_radial)
    n_ring, m = theta.shape
    xy = np.stack([radii[:, None] * np.cos(theta), radii[:, None] * np.sin(theta)], axis=-1)
    # morph the outermost circle onto the square outline (the face is flat there)
    half = 0.5 * d.block_size
    th = theta[-1]
    square = (half / np.maximum(np.abs(np.cos(th)), np.abs(np.sin(th))))[:, None] * np.c_[np.cos(th), np.sin(th)]
    morph = [xy[-1] + s * (square - xy[-1]) for s in (1 / 3, 2 / 3)] + [square]
    xy = np.concatenate([xy, np.stack(morph)], axis=0)
    n_ring = xy.shape[0]
    pts = np.concatenate([np.zeros((1, 2)), xy.reshape(-1, 2)])

    def vid(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return 1 + i * m + (j % m)

    j = np.arange(m)
    tris = [np.stack([np.zeros(m, dtype=int), vid(0, j), vid(0, j + 1)], axis=1)]
    for i in range(n_ring - 1):
        a, b, cc, dd = vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)
        tris += [np.stack([a, b, cc], axis=1), np.stack([a, cc, dd], axis=1)]
    return pts, np.concatenate(tris).astype(np.int64), m


def height_field_solid(
    xy: np.ndarray, face_tris: np.ndarray, m: int, face_z: np.ndarray, back_z: float
) -> tuple[np.ndarray, np.ndarray]:
    """Closed, outward-oriented solid between a height-field face z = face_z over the grid xy [m]
    (outline: its last m vertices, counter-clockwise) and a flat back face at back_z [m], which
    may lie below (a bottom die) or above (a top die) the face."""
    n = len(xy)
    outline = np.arange(n - m, n)
    face = np.c_[xy, face_z]
    back_ring = np.c_[xy[outline], np.full(m, back_z)]
    back_centre = np.array([[0.0, 0.0, back_z]])
    pts = np.concatenate([face, back_ring, back_centre])
    b0, bc = n, n + m
    j = np.arange(m)
    jn = (j + 1) % m
    f0, f1 = outline[j], outline[jn]
    g0, g1 = b0 + j, b0 + jn
    side = np.concatenate([np.stack([f0, g0, g1], 1), np.stack([f0, g1, f1], 1)])
    back = np.stack([np.full(m, bc), g1, g0], 1)
    tris = np.concatenate([face_tris, side, back])
    if back_z > float(np.max(face_z)):  # back above the face: the same surface seen from the other side
        tris = tris[:, ::-1]
    return pts, np.ascontiguousarray(tris, dtype=np.int32)


def build_dies(d: HubDesign = DESIGN) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{"top": (points, triangles), "bottom": (...)} of the two die solids [m]; the top die at the
    start of the stroke (``d.stroke`` above its closed position)."""
    d.validate()
    xy, tris, m = face_grid(d)
    x, y = xy[:, 0], xy[:, 1]
    top = height_field_solid(xy, tris, m, top_face_z(x, y, d, d.stroke), d.z_back_top + d.stroke)
    bottom = height_field_solid(xy, tris, m, bottom_face_z(x, y, d), d.z_back_bottom)
    return {"top": top, "bottom": bottom}


def write_stl(path: str | Path, points: np.ndarray, triangles: np.ndarray) -> None:
    """Binary STL of a triangle surface [m]; facet normals from the vertex order (outward)."""
    import meshio

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    meshio.write(str(path), meshio.Mesh(points, [("triangle", triangles)]), file_format="stl", binary=True)


def mesh_cavity_volume(
    top: tuple[np.ndarray, np.ndarray],
    bottom: tuple[np.ndarray, np.ndarray],
    top_offset: float,
    radius: float,
) -> float:
    """Volume [m^3] between two height-field die meshes inside ``radius`` [m], the top mesh
    lowered by ``top_offset`` [m]: over the face triangles (those facing the other die, with their
    centroid inside the radius), the sum of projected area times mean z, top minus bottom."""

    def integral(pts: np.ndarray, tri: np.ndarray, facing: float) -> tuple[float, float]:
        a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
        area = 0.5 * np.cross(b - a, c - a)[:, 2]  # signed projected area
        cen = (a + b + c) / 3.0
        keep = (np.sign(area) == facing) & (np.hypot(cen[:, 0], cen[:, 1]) < radius)
        return float(np.sum(np.abs(area[keep]) * cen[keep, 2])), float(np.sum(np.abs(area[keep])))

    zt, area_top = integral(*top, -1.0)
    zb, _ = integral(*bottom, 1.0)
    return zt - top_offset * area_top - zb


def geometry_record(d: HubDesign = DESIGN, volume: float | None = None) -> dict:
    """The content of hub_geometry.json: every dimension [m], the levels, the billet, the cavity
    volume [m^3], the stroke and the die positions."""
    v = cavity_volume(d) if volume is None else volume
    zb0, zb1 = billet_z(d)
    t = d.tan_draft
    return {
        "description": "Closed dies for a copper hub (boss, four radial ribs, thin web, flash land and gutter); "
        "paper section 3.3. SI units (m, m^3, m/s, s); angles in degrees. Generated by "
        "python -m warp_sph.tools.hub_dies.",
        "coordinates": "z up, part axis x = y = 0, ribs along +-x and +-y; bottom die parting (land) face z = 0; "
        "closed: top die land at z = flash_gap, web mid-plane z = flash_gap / 2. The bottom die is fixed; "
        "hub_top.stl is at the start of the stroke (closed position + stroke in z) and moves by "
        "(0, 0, -speed) for duration.",
        "symmetry": "eight-fold (mirror planes x = 0, y = 0, x = +-y): a quarter model with symmetry planes "
        "x = 0 and y = 0 works",
        "design": asdict(d),
        "derived": {
            "stroke": d.stroke,
            "top_die_velocity": [0.0, 0.0, -d.speed],
            "top_die_stl_offset_from_closed": [0.0, 0.0, d.stroke],
            "z_land_bottom": d.z_land_bottom,
            "z_land_top_closed": d.z_land_top,
            "z_web_mid": d.z_mid,
            "z_web_bottom": d.z_web_bottom,
            "z_web_top_closed": d.z_web_top,
            "z_boss_top_closed": d.z_web_top + d.boss_height_top,
            "z_rib_top_closed": d.z_web_top + d.rib_height,
            "z_boss_bottom": d.z_web_bottom - d.boss_height_bottom,
            "z_back_bottom": d.z_back_bottom,
            "z_back_top_closed": d.z_back_top,
            "boss_top_diameter": d.boss_diameter - 2 * d.boss_height_top * t,
            "bottom_boss_end_diameter": d.boss_diameter - 2 * d.boss_height_bottom * t,
            "rib_tip_width": d.rib_width - 2 * d.rib_height * t,
            "rib_tip_end_radius": d.rib_end_radius - d.rib_height * t,
            "web_edge_inner_radius": d.web_edge_inner_radius,
            "land_outer_radius": d.gutter_radii[0],
            "gutter_radii": list(d.gutter_radii),
            "gutter_gap_closed": d.flash_gap + d.gutter_depth,
        },
        "cavity_volume": v,
        "cavity_volume_method": "midpoint rule in polar coordinates of cavity_height(x, y) over r < parting_radius",
        "web_disc_volume": math.pi * d.parting_radius**2 * d.web_thickness,
        "billet": {
            "radius": d.billet_radius,
            "height": d.billet_height,
            "z_bottom": zb0,
            "z_top": zb1,
            "centre": [0.0, 0.0, 0.5 * (zb0 + zb1)],
            "volume": billet_volume(d),
            "volume_over_cavity": billet_volume(d) / v,
            "clearance_to_top_die_at_t0": d.z_web_top + d.stroke - zb1,
            "first_contact_time": (d.z_web_top + d.stroke - zb1) / d.speed,
        },
        "flash": {
            "excess_volume": billet_volume(d) - v,
            "land_ring_volume": math.pi * (d.gutter_radii[0] ** 2 - d.parting_radius**2) * d.flash_gap,
            "gutter_capacity": cavity_volume(d, n_r=4000, n_theta=2, radius=d.gutter_radii[3])
            - cavity_volume(d, n_r=4000, n_theta=2, radius=d.gutter_radii[0]),
            "note": "volume between the closed dies on the land (r = parting radius .. land outer radius) and "
            "from the land to the gutter's outer edge",
        },
        "material": {"name": "copper (paper Table 2)", "rho0": 8930.0, "billet_mass": 8930.0 * billet_volume(d)},
        "files": {"top": TOP_STL.name, "bottom": BOTTOM_STL.name, "format": "binary STL, metres, outward normals"},
    }


def write_dies(out_dir: str | Path = DIE_DIR, d: HubDesign = DESIGN) -> dict:
    """Write hub_top.stl, hub_bottom.stl and hub_geometry.json to out_dir; return the record."""
    out_dir = Path(out_dir)
    dies = build_dies(d)
    write_stl(out_dir / TOP_STL.name, *dies["top"])
    write_stl(out_dir / BOTTOM_STL.name, *dies["bottom"])
    rec = geometry_record(d)
    rec["mesh"] = {
        k: {
            "vertices": len(p),
            "triangles": len(t),
            "bytes": (out_dir / f"hub_{k}.stl").stat().st_size,
            "volume": _volume(p, t),
        }
        for k, (p, t) in dies.items()
    }
    rec["mesh_cavity_volume"] = mesh_cavity_volume(dies["top"], dies["bottom"], d.stroke, d.parting_radius)
    (out_dir / GEOMETRY_JSON.name).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


def _volume(points: np.ndarray, triangles: np.ndarray) -> float:
    """Enclosed volume [m^3] (divergence theorem), as warp_sph.particles.mesh_volume."""
    a, b, c = (points[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def load_geometry(path: str | Path = GEOMETRY_JSON) -> dict:
    """The geometry record written by :func:`write_dies`."""
    return json.loads(Path(path).read_text())


def main(argv: list[str] | None = None) -> None:
    """Write the STL files and the JSON record (and the pictures unless --no-render)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out-dir", default=str(DIE_DIR), help="folder of the STL and JSON files")
    p.add_argument("--img-dir", default=str(IMG_DIR), help="folder of the PNG pictures")
    p.add_argument("--no-render", action="store_true", help="skip the pictures")
    args = p.parse_args(argv)
    rec = write_dies(args.out_dir)
    b = rec["billet"]
    print(
        f"cavity volume {rec['cavity_volume'] * 1e9:.0f} mm^3 (from the meshes {rec['mesh_cavity_volume'] * 1e9:.0f})"
    )
    gap0 = b["clearance_to_top_die_at_t0"] * 1e3
    print(f"billet R {b['radius'] * 1e3:g} mm x H {b['height'] * 1e3:g} mm: {b['volume'] * 1e9:.0f} mm^3")
    print(f"  = {b['volume_over_cavity']:.4f} x cavity; clearance to the top die at t = 0 {gap0:.3f} mm")
    for k, m in rec["mesh"].items():
        print(f"{k}: {m['triangles']} triangles, {m['bytes'] / 1e6:.2f} MB, volume {m['volume'] * 1e9:.0f} mm^3")
    if not args.no_render:
        from warp_sph.tools.hub_dies_figures import draw_sections, render_dies

        print(render_dies(Path(args.img_dir) / "hub_dies.png"))
        print(draw_sections(Path(args.img_dir) / "hub_dies_section.png"))


if __name__ == "__main__":
    main()
