"""From a :class:`~warp_sph.job.schema.Job` to a :class:`warp_sph.Simulation`: billet, material, dies, prescribed
sets, symmetry checks and end time (the history row of the monitors: history.py)."""

from __future__ import annotations

import dataclasses
import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import warp_sph as ws
from warp_sph.dies import FlatDie, MeshDie, velocity_table
from warp_sph.errors import InputError
from warp_sph.job.history import AXIS, copies_along, history
from warp_sph.job.schema import Billet, Die, Job, Motion, PressSpec
from warp_sph.presses import BlowPress, CrankPress, HydraulicPress, Press
from warp_sph.runner import smoothstep_ramp
from warp_sph.solver import resolve_device


@dataclass
class MotionLaw:
    """A motion resolved at a time scale: velocity v(t) [m/s] (3 numbers or a constant), travel u(t) [m] along the
    direction where known in closed form, and the time [s] at which the stroke is made (None without a stroke)."""

    velocity: Any
    travel: Callable[[float], float] | None
    end_time: float | None
    direction: np.ndarray
    moving: bool


def motion_law(m: Motion, time_scale: float, where: str) -> MotionLaw:
    """The motion ``m`` at ``time_scale``: speeds multiplied, times divided by it."""
    if m.table_times or m.table_velocities:
        if m.speed or m.stroke is not None or m.smooth_start:
            raise InputError(
                f"{where}: a velocity table replaces speed, stroke and smooth_start: give one or the other."
            )
        times = np.asarray(m.table_times, dtype=float) / time_scale
        vel = np.asarray(m.table_velocities, dtype=float) * time_scale
        try:
            law = velocity_table(times, vel)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from exc
        main = vel[np.argmax(np.linalg.norm(vel, axis=1))]
        d = main / np.linalg.norm(main) if np.linalg.norm(main) > 0 else np.array([0.0, 0.0, -1.0])
        return MotionLaw(law, None, None, d, bool(np.any(vel != 0)))
    d = np.asarray(m.direction, dtype=float)
    if not np.linalg.norm(d) > 0:
        raise InputError(f"{where}.direction = {list(m.direction)}: give a direction, not all zero.")
    d = d / np.linalg.norm(d)
    if m.speed == 0:
        if m.stroke is not None or m.smooth_start:
            raise InputError(f"{where}: a stroke or smooth_start needs a speed > 0 m/s.")
        return MotionLaw((0.0, 0.0, 0.0), lambda t: 0.0, None, d, False)
    speed = m.speed * time_scale
    if m.smooth_start > 0:
        if m.stroke is None:
            raise InputError(f"{where}.smooth_start is a share of the stroke time: give the stroke [m] too.")
        ramp = m.smooth_start * m.stroke / speed
        v, u = smoothstep_ramp(speed, ramp)
        full = ramp + (m.stroke - u(ramp)) / speed
        return MotionLaw(lambda t: d * v(t), u, full, d, True)
    full = None if m.stroke is None else m.stroke / speed
    return MotionLaw(lambda t: d * speed, lambda t: speed * t, full, d, True)


def press_law(p: PressSpec, job: Job, where: str) -> MotionLaw:
    """The press ``p`` of a die as its motion: the press object is the die's velocity (time scale and the symmetry
    images of its load set); the travel in closed form for a hydraulic and a crank press, the end at the hydraulic
    ram's ``stroke`` or the crank's bottom dead centre (a hammer or screw press ends the job itself)."""
    d = np.asarray(p.direction, dtype=float)
    if not np.linalg.norm(d) > 0:
        raise InputError(f"{where}.direction = {list(p.direction)}: give a direction, not all zero.")
    d = d / np.linalg.norm(d)
    for a in job.symmetry:
        if abs(d[AXIS[a]]) > 1e-12:
            raise InputError(
                f"{where}: the ram moves across the symmetry plane {a} = 0; a press drives the whole ram, so model "
                f"the part on both sides of that plane (drop '{a}' from symmetry)."
            )
    ts, name = job.solver.time_scale, where.split("'")[1]
    common = {"direction": tuple(d), "time_scale": ts, "name": name}
    cap = math.inf if p.capacity is None else p.capacity
    press: Press
    if p.kind == "hydraulic":
        if p.capacity is None:
            raise InputError(f"{where}: a hydraulic press needs its capacity [N] (the press force, 1e7 for 1000 t).")
        press = HydraulicPress(p.speed, cap, ramp_time=p.ramp_time, **common)
        end = None
        if p.stroke is not None:  # the time the ram makes its stroke (bisection on its travel)
            lo, hi = 0.0, (p.ramp_time + p.stroke / p.speed) / ts
            for _ in range(200):
                lo, hi = (0.5 * (lo + hi), hi) if press.travel(0.5 * (lo + hi)) < p.stroke else (lo, 0.5 * (lo + hi))
            end = hi
        travel = press.travel
    elif p.kind == "crank":
        if p.stroke is None:
            raise InputError(f"{where}: a crank press needs stroke [m], the ram's height above BDC at t = 0.")
        press = CrankPress(p.crank_radius, p.rod_length, p.strokes_per_minute, p.stroke, capacity=cap,
                           rated_distance=p.rated_distance, **common)  # fmt: skip
        end, travel = press.end_time, press.travel
    else:
        if job.end_time is None:
            raise InputError(
                f"{where}: a {p.kind} ends the job when its blows are spent; give end_time [s], the longest process "
                "time to run (e.g. 0.05)."
            )
        press = BlowPress(p.mass, p.blow_energy, efficiency=p.efficiency, blows=p.blows,
                          flywheel_inertia=p.flywheel_inertia, screw_pitch=p.screw_pitch, **common)  # fmt: skip
        if (press.kind == "screw") != (p.kind == "screw"):
            raise InputError(f"{where}: a screw press has a flywheel_inertia and a screw_pitch, a hammer neither.")
        end, travel = None, None
    press.load_factor = copies_along(job.symmetry, d)
    return MotionLaw(press, travel, end, d, True)


def die_law(d: Die, job: Job) -> MotionLaw:
    """A die's motion: its press if it has one, else its prescribed motion."""
    where = f"die '{d.name}'"
    if d.press.kind == "none":
        return motion_law(d.motion, job.solver.time_scale, f"{where} motion")
    m = d.motion
    if m.speed or m.stroke is not None or m.table_times or m.table_velocities:
        raise InputError(f"{where}: a press ([dies.press]) drives it; leave out [dies.motion].")
    return press_law(d.press, job, f"{where} press")


def material(job: Job) -> ws.Material:
    """The billet's material: the preset with the job's constants and laws in place of its own."""
    from warp_sph import alloys
    from warp_sph.flow_stress import TabulatedFlowStress

    spec = job.material
    given = {
        k: getattr(spec, k) for k in ("E", "nu", "rho0", "tau0", "H", "tinf", "delta") if getattr(spec, k) is not None
    }
    if spec.name:
        given["name"] = spec.name
    if spec.flow_stress == "table":
        if not spec.flow_table:
            raise InputError("material: flow_stress = 'table' needs flow_table, the CSV of the flow stress.")
        given["flow_stress"] = TabulatedFlowStress.from_csv(spec.flow_table)
    elif spec.flow_table:
        raise InputError("material: flow_table is read with flow_stress = 'table' only; set it, or drop the table.")
    presets = {
        "copper": ws.Material.copper,
        "necking_steel": lambda: ws.Material.necking_steel("classic"),
        "necking_steel_paper": lambda: ws.Material.necking_steel("paper"),
        "c45": alloys.c45,
        "aa6082": alloys.aa6082,
    }
    if spec.preset == "none":
        missing = [k for k in ("E", "nu", "rho0") if k not in given]
        if missing:
            raise InputError(f"material: preset = 'none' needs {', '.join('material.' + k for k in missing)}.")
        mat = ws.Material(**given)
    elif spec.preset == "c42crmo4":
        if "flow_stress" not in given:
            raise InputError("material: preset = 'c42crmo4' has no published hot flow stress here: give "
                             "flow_stress = 'table' and flow_table, a CSV of it.")  # fmt: skip
        mat = alloys.c42crmo4(given.pop("flow_stress"))
    else:
        mat = presets[spec.preset]()
    if spec.flow_stress == "saturation" and mat.flow_stress is not None:
        if "tau0" not in given:
            raise InputError(f"material: flow_stress = 'saturation' on preset '{spec.preset}' needs tau0 (and H, tinf, "
                             "delta) of the saturation law.")  # fmt: skip
        given["flow_stress"] = None
    if "flow_stress" in given and given["flow_stress"] is not None and "tau0" not in given:
        given["tau0"] = math.inf  # the law replaces the saturation hardening
    mat = dataclasses.replace(mat, **given) if given else mat
    changes = {k: getattr(spec, k) for k in ("conductivity", "specific_heat", "expansion", "taylor_quinney")}
    changes = {k: v for k, v in changes.items() if v is not None}
    if changes:
        thermal = mat.thermal
        if thermal is None:
            if not {"conductivity", "specific_heat"} <= set(changes):
                raise InputError(f"material '{mat.name}' has no thermal properties: give material.conductivity and "
                                 "material.specific_heat (or a hot-forging preset).")  # fmt: skip
            thermal = ws.ThermalProperties(changes["conductivity"], changes["specific_heat"])
        mat = dataclasses.replace(mat, thermal=dataclasses.replace(thermal, **changes))
    return mat


def heat_conditions(job: Job) -> ws.HeatConditions | None:
    """The heat conditions of a hot job (kelvin), None for an isothermal one."""
    h = job.heat
    if h.initial_temperature_C is None:
        hot = [d.name for d in job.dies if d.temperature_C is not None or d.heat_transfer > 0]
        if hot:
            raise InputError(
                f"dies {hot} have a temperature or heat_transfer but the job is isothermal: give "
                "heat.initial_temperature_C, the billet's temperature, to make it a hot job."
            )
        return None
    return ws.HeatConditions(
        initial_temperature=h.initial_temperature_C + 273.15,
        ambient_temperature=h.ambient_temperature_C + 273.15,
        air_film=h.air_film,
        emissivity=h.emissivity,
        friction_share=h.friction_share,
    )


def _kinematic(job: Job) -> bool:
    return any(d.contact == "kinematic" for d in job.dies)


def _face_layers(job: Job) -> str:
    b = job.billet
    if b.face_layers != "auto":
        return b.face_layers
    return "both" if _kinematic(job) else "none"


def _transformed_surface(path: str, scale: float, offset: tuple[float, float, float]) -> tuple[str, Any]:
    """The surface file itself, or a temporary copy of it scaled and moved [m]."""
    if scale == 1.0 and not any(offset):
        return path, None
    import meshio

    from warp_sph.particles import read_surface

    pts, tri = read_surface(path)
    tmp = tempfile.TemporaryDirectory()
    out = str(Path(tmp.name) / "billet.vtu")  # float64 coordinates (an STL file keeps float32)
    meshio.write(out, meshio.Mesh(pts * scale + np.asarray(offset), [("triangle", tri)]))
    return out, tmp


def billet_body(job: Job, dies: list[FlatDie | MeshDie], geometry: dict[str, Any]) -> ws.Body:
    """The billet's particles [m] (cylinders and rings on the z axis, the model on the positive side of the
    symmetry planes)."""
    b, dx, sym = job.billet, job.solver.dx, job.symmetry
    layers = _face_layers(job)
    if b.shape in ("cylinder", "ring"):
        return _cylinder(job, b, dx, sym, layers, dies, geometry)
    for name in ("taper_ratio", "grading_ratio"):
        if getattr(b, name) != 1.0:
            raise InputError(f"billet.{name} applies to a cylinder, not a {b.shape}.")
    if b.grip_layers or b.rest_on:
        raise InputError(f"billet.grip_layers and billet.rest_on apply to a cylinder or ring, not a {b.shape}.")
    planes = [(a, 0.0) for a in sym]
    if b.shape == "box":
        lo, hi = np.asarray(b.lo), np.asarray(b.hi)
        for a in sym:
            if lo[AXIS[a]] != 0.0:
                raise InputError(
                    f"symmetry plane {a} = 0: the box billet must start on it (billet.lo[{AXIS[a]}] = 0, "
                    f"the model being the part on its positive side), not at {lo[AXIS[a]]:g} m."
                )
        faces = {"none": [], "bottom": [("z", lo[2])], "top": [("z", hi[2])], "both": [("z", lo[2]), ("z", hi[2])]}
        node = [f for f in faces[layers] if not ("z" in sym and f[1] == 0.0)]
        return ws.box(lo, hi, dx, symmetry=planes, node_faces=node)
    if not b.file:
        raise InputError("billet.shape = 'stl' needs billet.file, the closed surface of the billet.")
    path, tmp = _transformed_surface(b.file, b.scale, b.offset)
    try:
        from warp_sph.particles import read_surface

        pts, _ = read_surface(path)
        for a in sym:
            if abs(pts[:, AXIS[a]].min()) > 1e-9 * dx:
                raise InputError(
                    f"symmetry plane {a} = 0: the STL billet must be the part on its positive side, its "
                    f"bounding box starting on it; it starts at {pts[:, AXIS[a]].min():g} m."
                )
        return ws.from_surface(path, dx, symmetry=planes, device=job.solver.device)
    finally:
        if tmp is not None:
            tmp.cleanup()


def _cylinder(job: Job, b: Billet, dx: float, sym: list[str], layers: str, dies, geometry) -> ws.Body:
    if not b.radius > 0 or not b.height > 0:
        raise InputError(f"billet: a {b.shape} needs radius > 0 m and height > 0 m (got {b.radius:g}, {b.height:g}).")
    if "x" in sym and "y" not in sym:
        raise InputError("symmetry ['x'] alone: a cylinder's half model is y >= 0; declare symmetry = ['y'] (or both).")
    sector = "quarter" if "x" in sym else ("half" if "y" in sym else "full")
    z0 = b.z0
    if b.rest_on:
        names = [d.name for d in job.dies]
        if b.rest_on not in names:
            raise InputError(f"billet.rest_on = '{b.rest_on}' names no die: the dies are {names}.")
        k = names.index(b.rest_on)
        if job.dies[k].kind != "stl":
            raise InputError(f"billet.rest_on = '{b.rest_on}': only an STL die (a flat die: set billet.z0).")
        from warp_sph.cavity import billet_base

        base = billet_base(geometry[b.rest_on], b.radius, sector)
        z0 = base + 0.5 * dx if job.dies[k].contact == "kinematic" else base
    z1 = z0 + b.height
    grading = None
    if b.grading_ratio != 1.0:
        if "z" not in sym or z0 != 0.0:
            raise InputError(
                "billet.grading_ratio refines the layers near z = 0: declare the symmetry plane z and "
                "put the billet on it (z0 = 0)."
            )
        grading = ws.AxialGrading(b.grading_ratio, b.grading_length, b.grading_ramp)
        if b.grading_length + b.grading_ramp > z1 - (b.grip_layers + 2) * dx:
            raise InputError(
                f"billet.grading_length + grading_ramp = {b.grading_length + b.grading_ramp:g} m reach "
                f"the top face: keep them below {z1 - (b.grip_layers + 2) * dx:g} m."
            )
    if b.grip_layers:
        if "z" not in sym or z0 != 0.0:
            raise InputError(
                "billet.grip_layers: the layers are counted from the symmetry plane z = 0; declare it "
                "and put the billet on it (z0 = 0)."
            )
        to_xi = (lambda z: z) if grading is None else (lambda z: float(grading.xi_of_z(z)))
        to_z = (lambda xi: xi) if grading is None else (lambda xi: float(grading.z_of_xi(xi)))
        dz = to_xi(z1) / (round(to_xi(z1) / dx - 0.5) + 0.5)  # a layer on the face z1, then the grip
        z1 = to_z(to_xi(z1) + b.grip_layers * dz)
    symmetry_z = []
    if "z" in sym:
        if z0 != 0.0:
            raise InputError(f"symmetry plane z = 0 must be the billet's bottom face: billet.z0 = {z0:g} m, not 0.")
        symmetry_z = [z0]
    faces = {"none": [], "bottom": [z0], "top": [z1], "both": [z0, z1]}[layers]
    node_z = [z for z in faces if z not in symmetry_z]
    radius: Any = b.radius
    if b.taper_ratio != 1.0:
        if not b.taper_length > 0:
            raise InputError("billet.taper_ratio < 1 needs billet.taper_length > 0 m.")
        r, ratio, length = b.radius, b.taper_ratio, b.taper_length
        radius = lambda z: r * (ratio + (1 - ratio) * np.clip((np.asarray(z) - z0) / length, 0.0, 1.0))  # noqa: E731
    if b.shape == "cylinder":
        return ws.cylinder(
            radius,
            (z0, z1),
            dx,
            sector=sector,
            symmetry_z=symmetry_z,
            node_z=node_z,
            section=b.section,
            z_grading=grading,
        )
    if not 0 < b.inner_radius < b.radius - 2 * dx:
        raise InputError(
            f"billet.inner_radius = {b.inner_radius:g} m: a ring needs 0 < inner_radius < radius - 2 dx "
            f"= {b.radius - 2 * dx:g} m."
        )
    full = ws.cylinder(
        radius, (z0, z1), dx, sector=sector, symmetry_z=symmetry_z, node_z=node_z, exact_volume=False, z_grading=grading
    )
    keep = np.hypot(full.positions[:, 0], full.positions[:, 1]) >= b.inner_radius
    share = {"full": 1.0, "half": 0.5, "quarter": 0.25}[sector]
    vol = full.volumes[keep]
    vol = vol * share * math.pi * (b.radius**2 - b.inner_radius**2) * b.height / vol.sum()
    return ws.Body(full.positions[keep], vol, dx, full.symmetry_planes, full.plane_layer)


def check_dx(job: Job) -> None:
    """InputError when the spacing leaves fewer than 3 particles across the billet's smallest dimension."""
    b, dx = job.billet, job.solver.dx
    if b.shape in ("cylinder", "ring"):
        size = min(b.radius - (b.inner_radius if b.shape == "ring" else 0.0), b.height)
    elif b.shape == "box":
        size = float(np.min(np.asarray(b.hi) - np.asarray(b.lo)))
    else:
        return  # an STL billet: its lattice fill refuses a spacing too large for it
    if dx > size / 3 * (1 + 1e-6):
        raise InputError(
            f"solver.dx = {dx:g} m is too coarse for the billet (smallest dimension {size:g} m): use at "
            f"most {size / 3:.4g} m, 3 particles across it."
        )


def make_die(d: Die, law: MotionLaw, dx: float) -> FlatDie | MeshDie:
    """The rigid die of a job table."""
    mu = {"sticking": math.inf, "tresca": 0.0}.get(d.friction, d.mu)  # tresca: the shear m k alone
    m = d.m if d.friction == "tresca" else 0.0
    if d.friction == "tresca" and not d.m > 0:
        raise InputError(f"die '{d.name}': friction = 'tresca' needs m in (0, 1].")
    fric = {"mu": mu, "friction_factor": m, "ghosts": d.contact == "ghost", "heat_transfer": d.heat_transfer}
    if d.temperature_C is not None:
        fric["temperature"] = d.temperature_C + 273.15
    if d.kind == "flat":
        n = np.asarray(d.normal, dtype=float)
        if not np.linalg.norm(n) > 0:
            raise InputError(f"die '{d.name}': normal must not be all zero.")
        n = n / np.linalg.norm(n)
        point = np.asarray(d.point, dtype=float)
        if d.contact == "kinematic":  # the contact gap: the billet's face layer on the given face
            point = point - 0.5 * dx * n
        return FlatDie(d.name, point=tuple(point), normal=d.normal, velocity=law.velocity, **fric)
    if not d.file:
        raise InputError(f"die '{d.name}': kind = 'stl' needs file, the die's closed surface.")
    return MeshDie(d.name, d.file, velocity=law.velocity, scale=d.scale, offset=d.offset, **fric)


def check_symmetry(job: Job, dies: list[FlatDie | MeshDie], laws: list[MotionLaw], geometry: dict) -> None:
    """InputError unless every die and its motion are symmetric about each declared plane (a die is its own mirror
    image, or a flat die facing the plane from the model's side, whose image is the die beyond it; the billet, its
    prescribed sets and initial velocity are the model's side, mirrored by the solver)."""
    for a in job.symmetry:
        i = AXIS[a]
        plane = f"symmetry plane {a} = 0"
        for spec, die, law in zip(job.dies, dies, laws, strict=True):
            # a flat die facing the plane from the model's side (normal -e_i, face at x_i > 0): its mirror image is
            # the die on the far side, which the plane implies; it may move along the axis (upsetting on a
            # mid-plane)
            facing = spec.kind == "flat" and die.normal[i] < -1 + 1e-12 and float(np.asarray(die.point)[i]) > 0
            if facing:
                continue
            if np.any(np.abs(law.direction[i]) > 1e-12) and law.moving:
                raise InputError(
                    f"{plane}: die '{spec.name}' moves along {np.round(law.direction, 6).tolist()}, "
                    f"across the plane; a die of a symmetric model moves parallel to it (or, a flat die, faces "
                    f"the plane from the model's side)."
                )
            if spec.kind == "flat":
                if abs(die.normal[i]) > 1e-12:
                    raise InputError(
                        f"{plane}: flat die '{spec.name}' has the normal {np.round(die.normal, 6).tolist()}"
                        f"; its mirror image is another die. Use a normal with no {a} component, or "
                        "model the full part without this plane."
                    )
                continue
            pts, tri = die.surface_at()
            cent = pts[tri].mean(axis=1)
            mirrored = cent.copy()
            mirrored[:, i] *= -1.0
            size = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
            phi = np.abs(geometry[spec.name].signed_distance(mirrored, die.offset))
            if phi.max() > max(0.05 * job.solver.dx, 1e-3 * size):  # facets of curved faces: chords
                raise InputError(
                    f"{plane}: STL die '{spec.name}' is not symmetric about it (a mirrored face centre lies "
                    f"{phi.max():.3g} m off the surface): give the full die, centred on the plane, or "
                    "model without this plane."
                )


@dataclass
class Built:
    """A job ready to run: the simulation, its end time [s], history columns and row function, and context."""

    sim: ws.Simulation
    end_time: float
    columns: list[str]
    row: Callable[[ws.Simulation], dict[str, float]]
    laws: dict[str, MotionLaw] = field(default_factory=dict)
    geometry: dict[str, Any] = field(default_factory=dict)
    gauges: dict[str, Any] = field(default_factory=dict)


def build(job: Job, end_time: float | None = None, body: ws.Body | None = None) -> Built:
    """The job's :class:`warp_sph.Simulation` and its history (no file is written). ``end_time`` [s], the process
    time of this run, replaces the job's (at most the job's when that is set by a stroke); ``body`` replaces the
    billet's lattice (a later operation's carried workpiece)."""
    s, dx = job.solver, job.solver.dx
    resolve_device(s.device)  # before any work: the device exists
    check_dx(job)
    names = [d.name for d in job.dies] + [p.name for p in job.prescribed]
    if len(set(names)) != len(names):
        raise InputError(f"die and prescribed-set names must be distinct: {names}.")
    laws = [die_law(d, job) for d in job.dies]
    plaws = [motion_law(p.motion, s.time_scale, f"prescribed '{p.name}' motion") for p in job.prescribed]
    dwell = job.heat.initial_temperature_C is not None and not job.dies and not any(job.billet.velocity)
    if s.time_scale != 1.0 and not dwell and not any(law.moving for law in laws + plaws):
        raise InputError(
            f"solver.time_scale = {s.time_scale:g}: nothing in this job moves at a prescribed speed (an impact, "
            "say: its wave speeds and inertia are the physics), so there is no process to speed up; leave it at 1 "
            "and set end_time instead."
        )
    dies = [make_die(d, law, dx) for d, law in zip(job.dies, laws, strict=True)]
    geometry: dict[str, Any] = {}
    if any(spec.kind == "stl" for spec in job.dies):
        from warp_sph.cavity import DieGeometry

        geometry = {
            d.name: DieGeometry(d, s.device, reach=4.0 * dx)
            for d, spec in zip(dies, job.dies, strict=True)
            if spec.kind == "stl"
        }
    check_symmetry(job, dies, laws, geometry)
    body = billet_body(job, dies, geometry) if body is None else body
    for d, spec in zip(dies, job.dies, strict=True):  # particles clear of the kinematic-contact STL dies
        if spec.kind == "stl" and spec.contact == "kinematic" and spec.name != job.billet.rest_on:
            clearance = float(geometry[spec.name].signed_distance(body.positions, d.offset).min())
            if clearance < 0.5 * dx * (1 - 1e-9):
                raise InputError(
                    f"the billet's particles come {clearance:.3e} m from die '{spec.name}' at t = 0, less "
                    f"than the contact gap dx/2 = {0.5 * dx:.3e} m: move the die or the billet apart."
                )
    prescribed = []
    for p, law in zip(job.prescribed, plaws, strict=True):
        lo, hi, tol = np.asarray(p.region_min), np.asarray(p.region_max), 1e-6 * dx
        x = body.positions
        sel = np.all((x > lo - tol) & (x < hi + tol), axis=1)
        comps = tuple(c in p.components for c in "xyz")
        prescribed.append(ws.PrescribedVelocity(p.name, sel, law.velocity, components=comps))
    v0 = None
    if any(job.billet.velocity):
        v0 = np.zeros_like(body.positions)
        v0[:] = np.asarray(job.billet.velocity, dtype=float)
    settings = ws.SolverSettings(
        device=s.device,
        h_over_dx=s.h_over_dx,
        cfl=s.cfl,
        momentum_dissipation=s.momentum_dissipation,
        volume_dissipation=s.volume_dissipation,
        reconstruction=s.reconstruction,
        cond_limit=s.cond_limit,
        dt_max=s.dt_max,
        health_check_interval=s.health_check_interval,
        reference_interval=s.reference_interval,
        mass_scaling=s.mass_scaling,
        cfl_length_floor=s.cfl_floor,
        verlet_skin=s.verlet_skin,
        reorder_interval=s.reorder_interval,
        graph=s.graph,
        neighbour_lanes=s.neighbour_lanes,
        compact_records=s.compact_records,
        time_scale=s.time_scale,
        artificial_stress=s.artificial_stress,
        artificial_stress_exponent=s.artificial_stress_exponent,
        kernel_stretch=s.kernel_stretch,
    )
    scene = ws.Scene(body, material(job), dies=dies, prescribed=prescribed, initial_velocity=v0, name=job.name,
                     heat=heat_conditions(job))  # fmt: skip
    sim = ws.Simulation(scene, settings)

    full = [law.end_time for law in laws + plaws if law.end_time is not None]
    if job.end_time is not None:
        t_end = job.end_time / s.time_scale
    elif full:
        t_end = max(full)
    else:
        raise InputError("the job has no end: give end_time [s], or a stroke [m] to a moving die or set.")
    if end_time is not None:
        t_end = min(end_time, t_end) if full and job.end_time is None else end_time
    columns, row, gauges = history(job, sim, dies, laws, plaws, geometry)
    return Built(sim, t_end, columns, row, dict(zip(names, laws + plaws, strict=True)), geometry, gauges)
