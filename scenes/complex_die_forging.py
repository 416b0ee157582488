"""Forging a copper billet between two dies of complex shape (the paper's §3.3, issue 5, docs/COMPLEX_DIE.md).

The dies are the closed hub dies of docs/HUB_DIES.md (scenes/dies/hub_top.stl, hub_bottom.stl: a web of
diameter 80 mm with a boss above and below, four radial ribs on the top face, a 1.5 mm flash land and a
gutter), or any pair of closed STL dies (``--top-die``, ``--bottom-die``). The bottom die is fixed; the top
die moves down at 166.65 mm/s (times --time-scale) for 0.1 s (divided by --time-scale): a 16.665 mm
stroke that closes the hub dies. It reaches its speed smoothly (C1) over the first 4% of the stroke, and
the end time is lengthened by half the ramp so that the full stroke is made. Coulomb friction mu on both
dies (default 0.1), or a Tresca friction factor m (``--friction-factor``). Copper of the paper's Table 2.

Quarter model: mirror planes x = 0 and y = 0 (the hub is eight-fold symmetric). The billet (hub:
diameter 48 mm, height 18 mm, 1.052 x the cavity volume) is a lattice cylinder with a particle layer
(half volume) on each end face, as in the plate scene: its bottom layer sits dx/2 (the contact gap of
METHOD.md section 6) above the highest point of the bottom die under the billet (the hub's web floor,
z = -1.25 mm) and its top layer the billet height above that, so that no particle starts inside or
within dx/2 of the top die. Forces, volumes and energies in the outputs are of the full part (4 x).

Definitions (docs/COMPLEX_DIE.md):
  die_force        z-force of the part on the top die [N] (+ pressing; the bottom die's in bottom_force).
  fill_fraction    4 x the volume J V0 [m^3] of the particles inside the cavity at time t (r < the
                   parting-line radius R_p and between the two die faces, from ray casts on the die meshes)
                   over the volume between the die faces inside R_p at time t (1 when the closed cavity is
                   full). Lumped particle volumes: resolution error about (2 pi R_p t_web dx/2) / V_cavity
                   (+-1.6% at dx = 1 mm for the hub).
  flash_volume     4 x the volume J V0 of the particles outside the parting-line radius [m^3].
  min_neighbours   smallest neighbour count of a particle; max_cond_L the largest condition number of the
                   correction matrices L_a; max_penetration the largest depth [m] of a particle inside a die
                   (signed distance to the die mesh, sign by winding number: independent of the contact's
                   normal-based sign), which must stay below dx/2.
For user dies the fill fraction and flash volume need --parting-radius (else NaN): the cavity is the space
between the two die faces (height fields in the press direction, as drafted forging dies are) inside R_p.

Writes OUT/history.csv (step,time,stroke,die_force + the energy columns + fill_fraction,flash_volume,
min_neighbours,max_cond_L,max_penetration,bottom_force,total_volume,top_contacts,bottom_contacts; SI
units, every --history-every steps), ParaView frames (OUT/particles.pvd), OUT/summary.json,
OUT/force_stroke.png (force, fill fraction and flash volume against the stroke) and displacement and PEEQ
snapshots with the dies in section (OUT/snapshot_{displacement,peeq}_t<paper time>s.png) at the die strokes
of the paper's times t = 0.025, 0.05, 0.075, 0.1 s (x stroke / 0.1 s; with the ramp they come half the ramp
time later; --no-snapshots to skip them).

    python scenes/complex_die_forging.py --device cpu --dx 1e-3 --time-scale 100 --out results/complex_die
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import make_hub_dies as hub  # noqa: E402

import warp_sph as ws  # noqa: E402
from warp_sph.dies import MeshDie  # noqa: E402
from warp_sph.errors import InputError  # noqa: E402
from warp_sph.io import write_json  # noqa: E402
from warp_sph.kernels.contact import closest_point_on_triangle  # noqa: E402
from warp_sph.metrics import checkerboard_index  # noqa: E402
from warp_sph.runner import (  # noqa: E402
    ENERGY_COLUMNS,
    check_common,
    common_parser,
    energy_row,
    run_options,
    run_scene,
    scene_main,
    smoothstep_ramp,
)

D = hub.DESIGN
SPEED = D.speed  # [m/s] top-die speed of the paper, 166.65 mm/s
DURATION = D.duration  # [s] 0.1 s
STROKE = D.stroke  # [m] 16.665 mm
PAPER_TIMES = (0.025, 0.05, 0.075, 0.1)  # [s] the snapshots of the paper (at 166.65 mm/s)
RAMP_SHARE = 0.04  # share of the stroke over which the die speeds up
COPIES = 4.0  # quarter model
COLUMNS = ["step", "time", "stroke", "die_force", *ENERGY_COLUMNS, "fill_fraction", "flash_volume", "min_neighbours",
           "max_cond_L", "max_penetration", "bottom_force", "total_volume", "top_contacts",
           "bottom_contacts", "min_spacing", "dt"]  # fmt: skip

wp.set_module_options({"enable_backward": False})


# ---- geometric queries on the die meshes -------------------------------------------------------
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
    """Fill fraction and flash volume of a quarter model between a top and a bottom height-field die.

    The cavity at time t is the space inside the parting-line radius ``radius`` [m] between the bottom
    die's face and the top die's face (translated by the top die's z travel since t = 0). Its volume is a
    midpoint quadrature in polar coordinates over the quarter disc (exact in r), of the face heights from
    vertical ray casts on the meshes.
    """

    def __init__(
        self,
        top: DieGeometry,
        bottom: DieGeometry,
        top_translation0: np.ndarray,
        radius: float,
        n_r: int = 800,
        n_theta: int = 200,
    ) -> None:
        self.top, self.bottom, self.radius = top, bottom, radius
        self.t0 = np.asarray(top_translation0, dtype=float)
        dr, dth = radius / n_r, 0.5 * math.pi / n_theta
        r = (np.arange(n_r) + 0.5) * dr
        th = (np.arange(n_theta) + 0.5) * dth
        R, TH = np.meshgrid(r, th, indexing="ij")
        xy = np.c_[(R * np.cos(TH)).ravel(), (R * np.sin(TH)).ravel()]
        z_top, z_bot = self._faces(xy, self.t0)
        weight = (R * dr * dth).ravel()  # sum = pi R^2 / 4 exactly
        self.area = float(weight.sum())  # [m^2] quarter disc
        self.gap_integral0 = float(np.dot(z_top - z_bot, weight))  # [m^3] quarter, at t = 0
        if not np.all(z_top > z_bot):
            raise InputError("the top die's face dips below the bottom die's face inside the parting radius at t = 0.")

    def _faces(self, xy: np.ndarray, translation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Top and bottom face heights [m] over xy (N, 2) [m], the top die translated by ``translation``."""
        zt, ht = self.top.face_height(xy - translation[:2], upward=True)
        zb, hb = self.bottom.face_height(xy - self.bottom.die.offset[:2], upward=False)
        if not (ht.all() and hb.all()):
            raise InputError(
                "a vertical line inside the parting radius misses a die: the dies must cover the parting "
                "radius (give --parting-radius within the dies' footprint)."
            )
        return zt + translation[2], zb + self.bottom.die.offset[2]

    def volume(self, top_translation: np.ndarray) -> float:
        """Volume [m^3] between the die faces inside the parting radius, full part (4 x the quarter)."""
        dz = float(top_translation[2] - self.t0[2])
        return COPIES * (self.gap_integral0 + dz * self.area)

    def inside(self, x: np.ndarray, top_translation: np.ndarray) -> np.ndarray:
        """Mask of the points x (N, 3) [m] in the cavity: r < the parting radius, between the die faces."""
        inner = np.hypot(x[:, 0], x[:, 1]) < self.radius
        z_top, z_bot = self._faces(x[inner, :2], np.asarray(top_translation, dtype=float))
        mask = np.zeros(len(x), dtype=bool)
        mask[np.flatnonzero(inner)] = (x[inner, 2] > z_bot) & (x[inner, 2] < z_top)
        return mask

    def measure(self, x: np.ndarray, vol: np.ndarray, top_translation: np.ndarray) -> tuple[float, float]:
        """(fill fraction [-], flash volume [m^3]) of particles x (N, 3) [m] with volumes vol [m^3]."""
        filled = COPIES * float(np.sum(vol[self.inside(x, top_translation)]))
        outer = np.hypot(x[:, 0], x[:, 1]) >= self.radius
        return filled / self.volume(top_translation), COPIES * float(np.sum(vol[outer]))


# ---- the scene ---------------------------------------------------------------------------------
def parser():
    p = common_parser(__doc__.split("\n\n")[0], dx=1e-3, end_time=DURATION, history_every=20)
    p.add_argument("--mu", type=float, default=0.1, help="Coulomb friction coefficient on both dies (inf: sticking)")
    p.add_argument(
        "--friction-factor",
        type=float,
        default=0.0,
        help="Tresca friction factor m in [0, 1] (shear m k, k = yield stress / sqrt 3); replaces --mu when > 0",
    )
    p.add_argument("--top-die", type=Path, default=hub.TOP_STL, help="closed STL of the top die at t = 0")
    p.add_argument("--bottom-die", type=Path, default=hub.BOTTOM_STL, help="closed STL of the (fixed) bottom die")
    p.add_argument("--die-scale", type=float, default=1.0, help="factor from the STL units to metres (1e-3: mm)")
    p.add_argument(
        "--parting-radius",
        type=float,
        default=None,
        help="parting-line radius [m] for the fill fraction and flash volume (hub dies: 0.04; user dies: NaN "
        "unless given)",
    )
    p.add_argument("--billet-radius", type=float, default=D.billet_radius, help="billet radius [m]")
    p.add_argument("--billet-height", type=float, default=D.billet_height, help="billet height [m]")
    p.add_argument("--stroke", type=float, default=STROKE, help="top-die travel [m] (the hub dies close at 16.665 mm)")
    p.add_argument(
        "--volume-dissipation",
        action="store_true",
        help="switch the D^j term on (off by default here: with it on, particle pairs collapse on the die faces "
        "and the time step falls 100-fold, docs/COMPLEX_DIE.md)",
    )
    p.add_argument("--h-over-dx", type=float, default=1.3, help="smoothing length over particle spacing")
    p.add_argument(
        "--ghost-dies",
        action="store_true",
        help="model both dies by mirror ghosts across the particles' die tangent planes (MeshDie(ghosts=True): "
        "full kernel support at the dies, bonded within a support) instead of kinematic contact",
    )
    p.add_argument("--no-snapshots", action="store_true", help="skip the displacement and PEEQ snapshots (pyvista)")
    p.add_argument(
        "--post",
        action="store_true",
        help="no run: redo summary figures, plot and snapshots from --out's history.csv and checkpoint.npz (e.g. of "
        "an interrupted run; the state's figures and a snapshot_stopped.npz are of the checkpoint)",
    )
    return p


def is_hub(args) -> bool:
    """True when both dies are the hub dies of scenes/dies (the fill fraction then has a default parting radius)."""
    return Path(args.top_die).resolve() == hub.TOP_STL.resolve() and (
        Path(args.bottom_die).resolve() == hub.BOTTOM_STL.resolve()
    )


def billet_base(bottom: DieGeometry, radius: float) -> float:
    """Highest point [m] of the bottom die's face over the disc r <= radius [m] (the billet rests on it):
    over the face vertices in the disc and a fine sampling of its rim and inside (the maximum of a
    piecewise linear face over a disc lies at a vertex or on the rim)."""
    pts = bottom.die.points + bottom.die.offset
    r = np.hypot(pts[:, 0], pts[:, 1])
    th = np.linspace(0.0, 0.5 * math.pi, 721)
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


def stroke_times(stroke: float, speed: float, ramp: float) -> tuple[Callable[[float], float], Callable, float]:
    """(v(t) [m/s], u(t) [m], the time [s] at which u = stroke) of the ramped die motion."""
    v, u = smoothstep_ramp(speed, ramp)
    return v, u, ramp + (stroke - u(ramp)) / speed


def time_at_stroke(s: float, speed: float, ramp: float) -> float:
    """Process time [s] at which the ramped die has travelled s [m] (s beyond the ramp's travel)."""
    _, u = smoothstep_ramp(speed, ramp)
    if s >= u(ramp):
        return ramp + (s - u(ramp)) / speed
    lo, hi = 0.0, ramp
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if u(mid) < s else (lo, mid)
    return 0.5 * (lo + hi)


def build(args):
    """The simulation, its end time [s], the history-row function and the scene's context (a dict)."""
    check_common(args)
    if not (args.mu >= 0) or math.isnan(args.mu):
        raise InputError(f"--mu {args.mu} must be >= 0 (inf for sticking).")
    for name in ("billet_radius", "billet_height", "stroke", "die_scale"):
        val = getattr(args, name)
        if not (val > 0 and math.isfinite(val)):
            raise InputError(f"--{name.replace('_', '-')} {val} must be a positive number.")
    if args.dx > args.billet_height / 4 or args.dx > args.billet_radius / 4:
        lim = min(args.billet_height, args.billet_radius) / 4
        raise InputError(f"--dx {args.dx:g} m is too coarse for the billet: use at most {lim:g} m.")
    hub_dies = is_hub(args)
    if args.parting_radius is not None and not args.parting_radius > 0:
        raise InputError(f"--parting-radius {args.parting_radius} must be a positive radius in metres.")
    parting = args.parting_radius if args.parting_radius is not None else (D.parting_radius if hub_dies else None)

    speed = SPEED * args.time_scale
    ramp = RAMP_SHARE * args.stroke / speed
    v_die, u_die, full_time = stroke_times(args.stroke, speed, ramp)
    end_time = full_time if args.end_time is None else min(args.end_time, full_time)
    if hub_dies:  # the particle centres keep dx/2 from each die: the flash land must leave them room
        land_gap = D.flash_gap + STROKE - u_die(end_time)
        if land_gap <= args.dx:
            raise InputError(
                f"--dx {args.dx:g} m: at the end of this run the hub's flash land is {1e3 * land_gap:.3g} mm high, "
                "and the particle centres keep dx/2 from each die, so no particle fits in it; use dx < "
                f"{land_gap:.3g} m (dx <= 1e-3 for the full stroke; 2 layers in the 1.5 mm land need dx <= 0.75e-3)."
            )
    fric = {"mu": args.mu, "friction_factor": args.friction_factor, "ghosts": args.ghost_dies}
    bottom = MeshDie("bottom", args.bottom_die, scale=args.die_scale, **fric)
    top = MeshDie("top", args.top_die, velocity=lambda t: (0.0, 0.0, -v_die(t)), scale=args.die_scale, **fric)
    # the monitors look 4 dx deep (a particle moves far less than dx between two history rows)
    geo_top, geo_bot = (DieGeometry(d, args.device, reach=4.0 * args.dx) for d in (top, bottom))

    gap = 0.5 * args.dx  # the contact gap of the stepper (METHOD.md section 6)
    base = billet_base(geo_bot, args.billet_radius)
    z0 = base + gap
    z1 = z0 + args.billet_height
    if args.ghost_dies:  # a cell-centred billet on the floor (first layer dx/2 above it), full support there
        z0, z1 = base, base + args.billet_height
        body = ws.cylinder(args.billet_radius, (z0, z1), args.dx, sector="quarter")
    else:  # a particle layer (half volume) on each end face, the bottom one at the contact gap above the floor
        body = ws.cylinder(args.billet_radius, (z0, z1), args.dx, sector="quarter", node_z=[z0, z1])
    clearance = float(geo_top.signed_distance(body.positions, top.offset).min())
    if clearance < gap:
        raise InputError(
            f"the billet's particles come {clearance:.3e} m from the top die at t = 0, less than the contact gap "
            f"dx/2 = {gap:.3e} m: lower --billet-height or raise the top die."
        )
    settings = ws.SolverSettings(
        device=args.device,
        volume_dissipation=args.volume_dissipation,
        h_over_dx=args.h_over_dx,
        mass_scaling=args.mass_scaling,
        cfl_length_floor=args.cfl_floor,
        reorder_interval=args.reorder_every,
        neighbour_lanes=args.neighbour_lanes,
    )
    scene = ws.Scene(body, ws.Material.copper(), dies=[bottom, top], name="complex_die_forging")
    sim = ws.Simulation(scene, settings)  # refuses particles inside a die
    sim.update_neighbours()  # neighbours and L_a of t = 0 for the first history row (the first step redoes them)
    gauge = CavityGauge(geo_top, geo_bot, top.offset, parting) if parting is not None else None

    def monitors(s: ws.Simulation, x: np.ndarray) -> dict[str, float]:
        phi_b = geo_bot.signed_distance(x, s.die_points[0])
        phi_t = geo_top.signed_distance(x, s.die_points[1])
        tol = gap * (1 + 1e-3)
        return {
            "min_neighbours": float(s.count.numpy().min()),
            "max_cond_L": float(s.state.cond.numpy().max()),
            "max_penetration": float(max(0.0, -phi_b.min(), -phi_t.min())),
            "top_contacts": float(np.sum(phi_t < tol)),
            "bottom_contacts": float(np.sum(phi_b < tol)),
            "min_spacing": float(s.state.min_distance.numpy().min()),
            "dt": s.info.dt,
        }

    def row(s: ws.Simulation) -> dict[str, float]:
        x, vol = s.positions(), s.volumes()
        fill, flash = gauge.measure(x, vol, s.die_points[1]) if gauge is not None else (math.nan, math.nan)
        return {
            "step": s.step_count,
            "time": s.t,
            "stroke": float(top.offset[2] - s.die_points[1][2]),
            "die_force": COPIES * float(s.die_reaction("top")[2]),
            **energy_row(s, COPIES),
            "fill_fraction": fill,
            "flash_volume": flash,
            **monitors(s, x),
            "bottom_force": -COPIES * float(s.die_reaction("bottom")[2]),
            "total_volume": COPIES * float(vol.sum()),
        }

    snap = [(t, time_at_stroke(args.stroke * t / DURATION, speed, ramp)) for t in PAPER_TIMES]
    ctx = {
        "top": top, "bottom": bottom, "geo_top": geo_top, "geo_bottom": geo_bot, "gauge": gauge, "hub": hub_dies,
        "parting_radius": parting, "speed": speed, "ramp_time": ramp, "full_time": full_time, "base": base,
        "billet_z": (z0, z1), "snapshot_times": snap, "u_die": u_die,
    }  # fmt: skip
    return sim, end_time, row, ctx


# ---- snapshots ---------------------------------------------------------------------------------
def save_snapshot(s: ws.Simulation, ctx: dict, path: Path, paper_time: float) -> Path:
    """Save positions [m], |u| [m], PEEQ, time [s], stroke [m], die translations [m] and dx [m] of the state
    at t_n to ``path`` (.npz), for :func:`render_snapshot`; ``paper_time`` [s] labels it."""
    f = s.fields()
    np.savez(
        path,
        position=f["position"], displacement=np.linalg.norm(f["displacement"], axis=1), peeq=f["peeq"],
        time=s.t, paper_time=paper_time, stroke=float(ctx["top"].offset[2] - s.die_points[1][2]),
        die_points=np.array(s.die_points), dx=s.dx,
    )  # fmt: skip
    return path


def snapshot_recorder(out: Path, ctx: dict) -> Callable[[ws.Simulation], None]:
    """An on_step callback saving OUT/snapshot_t<paper time>s.npz (positions, |u|, PEEQ, die translations) in
    the step that crosses each snapshot time (resume-safe: a crossing happens in one step only)."""

    def on_step(s: ws.Simulation) -> None:
        for t_paper, t in ctx["snapshot_times"]:
            if s.t - s.info.dt < t * (1 - 1e-12) <= s.t:
                save_snapshot(s, ctx, out / f"snapshot_t{t_paper:g}s.npz", t_paper)

    return on_step


def _polydata(points: np.ndarray, triangles: np.ndarray):
    """pyvista PolyData of a triangle surface [m], in mm."""
    import pyvista as pv

    faces = np.hstack([np.full((len(triangles), 1), 3), triangles]).astype(np.int64).ravel()
    return pv.PolyData(points * 1e3, faces)


FIELD_LABELS = {"displacement": ("|u| [mm]", 1e3), "peeq": ("PEEQ [-]", 1.0)}
SECTIONS = {"A-A": (1.0, 0.0), "B-B": (math.sqrt(0.5), math.sqrt(0.5))}  # directions in the x-y plane


def section_band(x: np.ndarray, direction: tuple[float, float], width: float) -> tuple[np.ndarray, np.ndarray]:
    """Particles of the quarter model x (N, 3) [m] within ``width`` [m] of the vertical plane through the axis
    along ``direction``, as (distance along the plane [m], mask); the other half of the section is their
    mirror image (the part is symmetric about the axis in both sections)."""
    e = np.array([direction[0], direction[1]])
    n = np.array([-e[1], e[0]])
    along, off = x[:, :2] @ e, x[:, :2] @ n
    return along, np.abs(off) < width


def draw_section(ax, data, field: str, geos: list[DieGeometry], name: str, vmax: float, dx: float):
    """One section of a snapshot (matplotlib): particles within dx/2 (A-A: within dx, the first layer lies
    dx/2 off the mirror plane) of the plane, mirrored about the axis, coloured by ``field``; the dies cut by
    the plane from their meshes (vertical ray casts) at the snapshot's translations, grey. Returns the scatter."""
    label, scale = FIELD_LABELS[field]
    x = np.asarray(data["position"])
    vals = np.asarray(data[field]) * scale
    direction = SECTIONS[name]
    along, sel = section_band(x, direction, dx if name == "A-A" else 0.5 * dx)
    die_pts = np.asarray(data["die_points"])
    reach = max(60e-3, 1.15 * float(np.abs(along[sel]).max()) + 5e-3)
    s = np.linspace(-reach, reach, 1201)
    xy = np.c_[s * direction[0], s * direction[1]]
    for k, (geo, upward) in enumerate(zip(geos, (False, True), strict=True)):
        z, hit = geo.face_height(xy - die_pts[k][:2], upward=upward)
        z = np.where(hit, z + die_pts[k][2], np.nan)
        back = (geo.hi[2] if upward else geo.lo[2]) + die_pts[k][2]
        ax.fill_between(1e3 * s, 1e3 * z, 1e3 * back, color="#c9ced3", lw=0)
        ax.plot(1e3 * s, 1e3 * z, color="0.25", lw=0.8)
    order = np.argsort(vals[sel])
    pts = np.r_[along[sel][order], -along[sel][order]] * 1e3
    zz = np.r_[x[sel, 2][order], x[sel, 2][order]] * 1e3
    cc = np.r_[vals[sel][order], vals[sel][order]]
    zlo, zhi = float(zz.min()) - 6.0, float(zz.max()) + 6.0
    ax.set_xlim(-1e3 * reach, 1e3 * reach)
    ax.set_ylim(zlo, zhi)
    ax.set_aspect("equal")
    fig = ax.figure
    fig.canvas.draw()
    width_pt = ax.get_window_extent().width * 72.0 / fig.dpi
    size = (0.9 * 1e3 * dx * width_pt / (2e3 * reach)) ** 2
    sc = ax.scatter(pts, zz, c=cc, s=size, cmap="viridis", vmin=0.0, vmax=vmax, linewidths=0)
    ax.set_title(f"section {name} ({'through the ribs, y = 0' if name == 'A-A' else 'between the ribs, x = y'})",
                 fontsize=9)  # fmt: skip
    ax.set_xlabel("distance from the axis in the section [mm]")
    ax.set_ylabel("z [mm]")
    return sc


def iso_image(data, field: str, dies: list[MeshDie], window=(900, 700)) -> np.ndarray:
    """pyvista (offscreen) isometric picture of the full part (4 x the quarter) on the bottom die, as an RGB array."""
    import pyvista as pv

    pv.OFF_SCREEN = True
    label, scale = FIELD_LABELS[field]
    x = np.asarray(data["position"]) * 1e3
    vals = np.asarray(data[field]) * scale
    full = np.vstack([x * [sx, sy, 1.0] for sx in (1, -1) for sy in (1, -1)])
    cloud = pv.PolyData(full)
    cloud[label] = np.tile(vals, 4)
    die_pts = np.asarray(data["die_points"])
    p = pv.Plotter(off_screen=True, window_size=list(window))
    p.set_background("white")
    size = max(2, int(0.9 * window[1] * float(data["dx"]) * 1e3 / max(np.ptp(full[:, 0]), 1.0)))
    p.add_mesh(cloud, scalars=label, cmap="viridis", clim=[0.0, max(float(vals.max()), 1e-9)],
               render_points_as_spheres=True, point_size=size, show_scalar_bar=False)  # fmt: skip
    bottom = _polydata(*dies[0].surface_at(die_pts[0]))
    p.add_mesh(bottom.clip_box((-60, 60, -60, 60, -12, 10), invert=False), color="#9aa4ad", opacity=0.5)
    p.camera_position = [(130.0, -160.0, 140.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    img = p.screenshot(return_img=True)
    p.close()
    return img


def render_snapshot(npz: Path, field: str, dies: list[MeshDie], out: Path, iso: bool = True) -> Path:
    """A snapshot PNG: sections A-A (through a rib) and B-B (between ribs) with the dies cut from their meshes
    (matplotlib), and, with ``iso``, an isometric view of the full part on the bottom die (pyvista, offscreen;
    left out with a warning where pyvista cannot render)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.load(npz)
    dx = float(data["dx"])
    label, scale = FIELD_LABELS[field]
    vmax = max(float(np.asarray(data[field]).max()) * scale, 1e-9)
    geos = [DieGeometry(d, "cpu") for d in dies]
    image = None
    if iso:
        try:
            image = iso_image(data, field, dies)
        except Exception as exc:  # no OpenGL context or no pyvista: the sections alone
            sys.stderr.write(f"warning: isometric view not rendered ({exc!r}).\n")
    ncol = 3 if image is not None else 2
    fig, axes = plt.subplots(1, ncol, figsize=(5.6 * ncol, 3.4), gridspec_kw={"width_ratios": [1.0] * ncol})
    for ax, name in zip(axes[:2], SECTIONS, strict=True):
        sc = draw_section(ax, data, field, geos, name, vmax, dx)
    fig.colorbar(sc, ax=axes[:2], label=label, shrink=0.8)
    if image is not None:
        axes[2].imshow(image)
        axes[2].set_axis_off()
        axes[2].set_title("full part (4 x the quarter) on the bottom die", fontsize=9)
    when = f"t = {float(data['time']):.4g} s (paper t = {float(data['paper_time']):.4g} s)"
    fig.suptitle(f"{label.split(' ')[0]}: {when}, stroke {1e3 * float(data['stroke']):.2f} mm, dx = {1e3 * dx:g} mm",
                 fontsize=10)  # fmt: skip
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return Path(out)


def snapshot_grid(out: Path, dies: list[MeshDie], path: Path) -> Path | None:
    """One PNG of every snapshot: a row per time, section A-A coloured by |u| and by PEEQ, section B-B by PEEQ."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = sorted([*Path(out).glob("snapshot_t*s.npz"), *Path(out).glob("snapshot_stopped.npz")],
                   key=lambda f: float(np.load(f)["paper_time"]))  # fmt: skip
    if not files:
        return None
    geos = [DieGeometry(d, "cpu") for d in dies]
    data = [np.load(f) for f in files]
    vmax = {f: max(max(float(np.asarray(d[f]).max()) * FIELD_LABELS[f][1] for d in data), 1e-9) for f in FIELD_LABELS}
    fig, axes = plt.subplots(len(data), 3, figsize=(17.0, 3.3 * len(data)), squeeze=False)
    for i, d in enumerate(data):
        dx = float(d["dx"])
        for j, (field, name) in enumerate((("displacement", "A-A"), ("peeq", "A-A"), ("peeq", "B-B"))):
            sc = draw_section(axes[i, j], d, field, geos, name, vmax[field], dx)
            axes[i, j].set_title(f"{FIELD_LABELS[field][0].split(' ')[0]}, section {name}: paper t = "
                                 f"{float(d['paper_time']):.4g} s, stroke {1e3 * float(d['stroke']):.2f} mm",
                                 fontsize=9)  # fmt: skip
            if i == len(data) - 1 and j < 2:
                fig.colorbar(sc, ax=axes[:, j if j == 0 else slice(1, 3)], label=FIELD_LABELS[field][0],
                             shrink=0.5, location="bottom")  # fmt: skip
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def snapshots(out: Path, dies: list[MeshDie]) -> list[Path]:
    """Render every OUT/snapshot_*.npz to displacement and PEEQ PNGs, and all of them into OUT/snapshots.png."""
    made = []
    for npz in sorted([*Path(out).glob("snapshot_t*s.npz"), *Path(out).glob("snapshot_stopped.npz")]):
        for field in ("displacement", "peeq"):
            png = npz.with_name(npz.stem.replace("snapshot_", f"snapshot_{field}_") + ".png")
            made.append(render_snapshot(npz, field, dies, png))
    grid = snapshot_grid(out, dies, Path(out) / "snapshots.png")
    return made + ([grid] if grid else [])


# ---- plots and summary -------------------------------------------------------------------------
def plot(hist: dict[str, np.ndarray], path: Path, label: str = "warp-sph") -> None:
    """Die force against stroke (top and bottom die) and fill fraction / flash volume against stroke."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = 1e3 * hist["stroke"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    a1.plot(s, 1e-6 * hist["die_force"], "C0-", label=f"{label}: top die")
    a1.plot(s, 1e-6 * hist["bottom_force"], "C1:", label=f"{label}: bottom die")
    a1.set_xlabel("stroke [mm]")
    a1.set_ylabel("die force, full part [MN]")
    a2.plot(s, hist["fill_fraction"], "C2-", label="fill fraction")
    a2.set_ylabel("fill fraction of the space between the dies [-]")
    a2.set_ylim(0, 1.05)
    a3 = a2.twinx()
    a3.plot(s, 1e9 * hist["flash_volume"], "C3--", label="flash volume")
    a3.set_ylabel("flash volume, full part [mm^3]")
    a2.set_xlabel("stroke [mm]")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a1.legend(fontsize=8)
    h2, l2 = a2.get_legend_handles_labels()
    h3, l3 = a3.get_legend_handles_labels()
    a2.legend(h2 + h3, l2 + l3, fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def at_strokes(hist: dict[str, np.ndarray], key: str, strokes: tuple[float, ...]) -> dict[str, float]:
    """``key`` interpolated at the given strokes [m] (NaN beyond the run)."""
    s = hist["stroke"]
    return {f"{1e3 * v:.2f}mm": float(np.interp(v, s, hist[key])) if s[-1] >= v * (1 - 1e-6) else math.nan
            for v in strokes}  # fmt: skip


def face_gap_fill(sim: ws.Simulation, ctx: dict) -> dict[str, float]:
    """The dx/2 stand-off of the billet's end-face layers: those particles carry half a cell (V0 = dx^3/2)
    and keep dx/2 from the die they touch, so the slab between them and the die, of about their own
    volume J V0, holds no material. Returns that slab volume (full part) [m^3] for the face particles in the
    cavity within the contact gap of a die, and the fill fraction the cavity would read with it filled."""
    x, vol = sim.positions(), sim.volumes()
    z0 = sim.scene.body.positions[:, 2]
    face = (z0 < z0.min() + 1e-6 * sim.dx) | (z0 > z0.max() - 1e-6 * sim.dx)
    tol = 0.5 * sim.dx * (1 + 1e-3)
    touching = (ctx["geo_bottom"].signed_distance(x, sim.die_points[0]) < tol) | (
        ctx["geo_top"].signed_distance(x, sim.die_points[1]) < tol
    )
    gauge = ctx["gauge"]
    sel = face & touching & gauge.inside(x, sim.die_points[1])
    if getattr(sim.scene.dies[0], "ghosts", False):  # cell-centred billet (--ghost-dies): its cells reach the dies
        sel[:] = False
    slab = COPIES * float(vol[sel].sum())
    fill, _ = gauge.measure(x, vol, sim.die_points[1])
    return {
        "face_layer_gap_volume_m3": slab,
        "final_fill_fraction_with_face_gaps": fill + slab / gauge.volume(sim.die_points[1]),
    }


def summarise(sim: ws.Simulation, hist: dict[str, np.ndarray], ctx: dict, args) -> dict:
    """Final figures for summary.json (SI units; forces, volumes and energies of the full part)."""
    last = {k: float(v[-1]) for k, v in hist.items()}
    touched = hist["top_contacts"] > 0
    first_contact = float(hist["stroke"][np.argmax(touched)]) if touched.any() else math.inf
    contact = hist["stroke"] > first_contact + 1e-3  # 1 mm after the top die first touches the billet
    strokes = tuple(SPEED * t for t in PAPER_TIMES)
    v0 = float(sim.scene.body.volume) * COPIES
    out = {
        "final_stroke_m": last["stroke"],
        "first_contact_stroke_m": first_contact,
        "final_die_force_N": last["die_force"],
        "final_bottom_force_N": last["bottom_force"],
        "max_die_force_N": float(hist["die_force"].max()),
        "final_fill_fraction": last["fill_fraction"],
        "final_flash_volume_m3": last["flash_volume"],
        "fill_fraction_at_stroke": at_strokes(hist, "fill_fraction", strokes),
        "flash_volume_at_stroke_m3": at_strokes(hist, "flash_volume", strokes),
        "die_force_at_stroke_N": at_strokes(hist, "die_force", strokes),
        "min_neighbours": float(hist["min_neighbours"].min()),
        "max_cond_L": float(hist["max_cond_L"].max()),
        "min_spacing_over_dx": float(hist["min_spacing"].min() / args.dx),
        "min_time_step_s": float(hist["dt"].min()),
        "pressure_checkerboard_index": checkerboard_index(sim),
        "max_penetration_m": float(hist["max_penetration"].max()),
        "max_penetration_over_dx": float(hist["max_penetration"].max() / args.dx),
        "energy_balance_error": last["energy_balance_error"],
        "max_abs_energy_balance_error": float(np.abs(hist["energy_balance_error"]).max()),
        "max_ke_over_ie_after_contact": float(hist["ke_over_ie"][contact].max()) if contact.any() else math.nan,
        "external_work_J": last["external_work"],
        "plastic_work_over_external_work": last["plastic_work"] / last["external_work"] if last["external_work"] else 0,
        "contact_dissipation_over_external_work": last["contact_dissipation"] / last["external_work"]
        if last["external_work"] else 0.0,
        "numerical_dissipation_over_external_work": last["numerical_dissipation"] / last["external_work"]
        if last["external_work"] else 0.0,
        "billet_volume_m3": v0,
        "max_volume_change": float(np.abs(hist["total_volume"] / v0 - 1).max()),
        "max_peeq": float(sim.state.e_p.numpy().max()),
        "billet_z_m": list(ctx["billet_z"]),
        "billet_base_m": ctx["base"],
        "ramp_time_s": ctx["ramp_time"],
        "parting_radius_m": ctx["parting_radius"],
    }  # fmt: skip
    if ctx["gauge"] is not None:
        out["closed_cavity_volume_m3"] = ctx["gauge"].volume(ctx["top"].offset - np.array([0.0, 0.0, args.stroke]))
        out.update(face_gap_fill(sim, ctx))
    if ctx["hub"]:
        x = sim.positions()
        full = np.vstack([x * [sx, sy, 1.0] for sx in (1, -1) for sy in (1, -1)])
        out["corner_nearest_particle_m"] = {
            k: float(np.linalg.norm(full - np.asarray(p), axis=1).min()) for k, p in hub.fill_probes(D).items()
        }
        out["hub_cavity_volume_m3"] = hub.load_geometry()["cavity_volume"]
    out["definitions"] = {
        "die_force": "z-force of the part on the top die over the last step, 4 x the quarter [N]",
        "fill_fraction": "4 x sum of J V0 of particles with r < R_p between the die faces, over the volume between "
        "the die faces inside R_p at time t (the closed cavity at full stroke)",
        "flash_volume": "4 x sum of J V0 of particles with r >= R_p [m^3]",
        "max_penetration": "largest depth of a particle inside a die mesh (winding-number sign) [m]",
        "final_fill_fraction_with_face_gaps": "fill fraction + the volume of the dx/2 slabs between the billet's "
        "end-face particles (half cells) and the dies they touch, over the cavity volume",
        "corner_nearest_particle_m": "distance from the cavity corners that fill last (0.25 mm inside them, "
        "make_hub_dies.fill_probes) to the nearest particle centre; centres keep dx/2 from the dies",
    }
    return out


def run(args) -> tuple[ws.Simulation, dict[str, np.ndarray], dict]:
    """Build and run the scene with its outputs (history, frames, summary, plot, snapshots); returns the
    simulation, the history columns and the scene's context."""
    sim, end_time, row, ctx = build(args)
    out = Path(args.out)
    warned = {"ke": False}

    def check(s, r):
        if r["ke_over_ie"] > 0.05 and r["die_force"] > 0 and r["stroke"] > 0.25 * args.stroke and not warned["ke"]:
            warned["ke"] = True
            sys.stderr.write(
                f"\nwarning: kinetic/internal energy {r['ke_over_ie']:.1%} > 5% at t = {s.t:.3e} s: "
                "the process is not quasi-static; lower --time-scale.\n"
            )

    if ctx["parting_radius"] is None:
        sys.stderr.write("warning: user dies without --parting-radius: fill_fraction and flash_volume are NaN.\n")
    info = {"mu": args.mu, "friction_factor": args.friction_factor, "time_scale": args.time_scale,
            "die_speed_m_per_s": ctx["speed"], "top_die": str(args.top_die), "bottom_die": str(args.bottom_die),
            "hub_dies": ctx["hub"]}  # fmt: skip
    on_step = snapshot_recorder(out, ctx) if not args.no_snapshots else None
    hist = run_scene(sim, out, end_time, row, COLUMNS, summary=info,
                     on_record=check, on_step=on_step, **run_options(args))  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    summary.update(summarise(sim, hist, ctx, args))
    write_json(out / "summary.json", summary)
    plot(hist, out / "force_stroke.png")
    if not args.no_snapshots:
        try:
            snapshots(out, [ctx["bottom"], ctx["top"]])
        except Exception as exc:  # rendering is optional (no OpenGL context, no pyvista): say so, keep the run
            sys.stderr.write(f"warning: snapshots not rendered ({exc!r}); use --no-snapshots to skip them.\n")
    return sim, hist, ctx


def post(args) -> tuple[ws.Simulation, dict[str, np.ndarray], dict]:
    """Outputs of a run in --out from its files, without stepping: the history's figures, the state's (summary
    figures, a snapshot ``snapshot_stopped.npz`` when the run stopped short) from checkpoint.npz."""
    from warp_sph.io import read_history

    out = Path(args.out)
    if not (out / "checkpoint.npz").is_file() or not (out / "history.csv").is_file():
        raise InputError(f"--post: '{out}' holds no history.csv and checkpoint.npz of a run.")
    args.resume = False
    sim, end_time, _, ctx = build(args)
    sim.restore(out / "checkpoint.npz")
    hist = {k: np.asarray(v, dtype=float) for k, v in read_history(out / "history.csv").items()}
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").is_file() else {}
    summary.update(summarise(sim, hist, ctx, args))
    summary["state_figures_time_s"] = sim.t  # max_peeq, face gaps, corners, checkerboard: of the checkpoint
    write_json(out / "summary.json", summary)
    plot(hist, out / "force_stroke.png")
    if not args.no_snapshots:
        if sim.t < end_time * (1 - 1e-9):
            save_snapshot(sim, ctx, out / "snapshot_stopped.npz", sim.t * args.time_scale)
        snapshots(out, [ctx["bottom"], ctx["top"]])
    return sim, hist, ctx


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    sim, hist, ctx = post(args) if args.post else run(args)
    print(
        f"stroke {1e3 * hist['stroke'][-1]:.3f} mm: die force {1e-6 * hist['die_force'][-1]:.3f} MN, fill fraction "
        f"{hist['fill_fraction'][-1]:.4f}, flash {1e9 * hist['flash_volume'][-1]:.0f} mm^3, min neighbours "
        f"{hist['min_neighbours'].min():.0f}, max cond(L) {hist['max_cond_L'].max():.3g}, max penetration "
        f"{1e3 * hist['max_penetration'].max():.4f} mm, energy balance error {hist['energy_balance_error'][-1]:.2e}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
