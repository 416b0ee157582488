"""The history of a job: its columns (SI units in their names) and the row of its monitors at a state: stroke, die
forces and prescribed reactions, presses, energies and heat, die loads, laps, cavity fill and flash."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

import warp_sph as ws
from warp_sph.errors import InputError
from warp_sph.job.schema import Job
from warp_sph.runner import ENERGY_COLUMNS, HEAT_COLUMNS, energy_row, heat_row

AXIS = {"x": 0, "y": 1, "z": 2}  # a symmetry plane's normal axis by name


def copies_along(symmetry: list[str], axis: np.ndarray) -> float:
    """How many images of the model add to a force along ``axis``: 2 for each plane the axis lies in."""
    return float(2 ** sum(1 for a in symmetry if abs(axis[AXIS[a]]) < 1e-12))


def history(
    job: Job, sim: ws.Simulation, dies: list, laws: list, plaws: list, geometry: dict[str, Any]
) -> tuple[list[str], Callable[[ws.Simulation], dict[str, float]], dict[str, Any]]:
    """The history columns (SI units in their names), the row function of a job's monitors and the cavity gauges:
    ``dies`` the solver's dies, ``laws`` and ``plaws`` the motion laws of the dies and prescribed sets, ``geometry``
    the STL dies' surfaces by name."""
    sym = job.symmetry
    copies = float(2 ** len(sym))
    moving = [(k, law) for k, law in enumerate(laws) if law.moving]
    pmoving = [(k, law) for k, law in enumerate(plaws) if law.moving]
    point0 = [np.array(p, dtype=float) for p in sim.die_points]
    x_ref = sim.scene.body.positions
    masks = [pv.mask(x_ref) for pv in sim.scene.prescribed]

    def stroke(s: ws.Simulation) -> float:
        if moving:
            k, law = moving[0]
            return float(law.travel(s.t)) if law.travel else float((s.die_points[k] - point0[k]) @ law.direction)
        k, law = pmoving[0]
        if law.travel:
            return float(law.travel(s.t))
        return float(np.mean((s.positions()[masks[k]] - x_ref[masks[k]]) @ law.direction))

    axes = {}
    for d, spec, law in zip(dies, job.dies, laws, strict=True):
        if spec.force_axis is not None:
            a = np.asarray(spec.force_axis, dtype=float)
        elif spec.kind == "flat":
            a = -np.asarray(d.normal)
        elif law.moving:
            a = -law.direction
        else:
            a = moving[0][1].direction if moving else np.array([0.0, 0.0, -1.0])
        axes[spec.name] = a / np.linalg.norm(a)
    forced = [m.die for m in job.monitors if m.kind == "die_force"] or [d.name for d in job.dies]
    cavities = {c.name: c for c in job.cavities}
    gauges: dict[str, Any] = {}
    for mon in job.monitors:
        if mon.kind == "die_force" and mon.die not in axes:
            raise InputError(f"monitors: die_force of '{mon.die}', which is not a die ({list(axes)}).")
        if mon.kind in ("fill", "flash"):
            if mon.cavity not in cavities:
                raise InputError(
                    f"monitors: {mon.kind} of cavity '{mon.cavity}', which the job does not declare in "
                    f"[[cavities]] ({list(cavities)})."
                )
            gauges.setdefault(mon.cavity, None)
    die_index = {d.name: k for k, d in enumerate(job.dies)}
    for name in gauges:
        c = cavities[name]
        for role in (c.top, c.bottom):
            if role not in geometry:
                raise InputError(f"cavity '{name}': '{role}' is not an STL die ({list(geometry)}).")
        if "z" in sym:
            raise InputError(f"cavity '{name}' lies between a top and a bottom die: no symmetry plane z with it.")
        from warp_sph.cavity import CavityGauge

        sector = "quarter" if "x" in sym else ("half" if "y" in sym else "full")
        top = dies[die_index[c.top]]
        gauges[name] = CavityGauge(
            geometry[c.top], geometry[c.bottom], top.offset, c.parting_radius, sector=sector, copies=copies
        )
    from warp_sph.die_loads import DieLoads
    from warp_sph.laps import LapDetector

    laps = None
    if job.output.laps:
        laps = LapDetector(sim.scene.body.made_positions, 2.0 * sim.h)
        sim.host_state["laps"] = laps
        sim.particle_fields["laps"] = laps.fields

    loads = []  # per-vertex loads of the STL dies
    for k, spec in enumerate(job.dies):
        if spec.kind == "stl" and spec.loads:
            radius = next((c.parting_radius for c in job.cavities if spec.name in (c.top, c.bottom)), None)
            gauge = DieLoads(spec.name, k, geometry[spec.name], -axes[spec.name], 3.0 * job.solver.dx,
                             spec.wear_coefficient, spec.hardness, radius, tuple(sym))  # fmt: skip
            sim.host_state[f"die_loads_{spec.name}"] = gauge
            sim.die_fields[spec.name] = gauge.point_data
            loads.append(gauge)
    columns = ["step", "time_s"] + (["stroke_m"] if moving or pmoving else [])
    columns += [f"force_{n}_N" for n in forced] + [f"reaction_{p.name}_N" for p in job.prescribed]
    presses = sim.presses  # the ram speed (process time) of each, and the capacity of those that have one
    limited = [n for n, p in presses.items() if math.isfinite(p.capacity(0.0))]
    columns += [f"ram_speed_{n}_m_s" for n in presses] + [f"press_capacity_{n}_N" for n in limited]
    columns += ["laps"] if laps is not None else []
    columns += ENERGY_COLUMNS + (HEAT_COLUMNS if sim.heat is not None else [])
    fills = [m.cavity for m in job.monitors if m.kind == "fill"]
    flashes = [m.cavity for m in job.monitors if m.kind == "flash"]
    columns += [f"fill_{c}" for c in fills] + [f"flash_{c}_m3" for c in flashes]
    for g in loads:
        columns += [f"die_fill_{g.name}", f"pressure_max_{g.name}_Pa", f"wear_max_{g.name}_m"]
    paxes = [law.direction if law.moving else np.array([0.0, 0.0, 1.0]) for law in plaws]

    def row(s: ws.Simulation) -> dict[str, float]:
        out: dict[str, float] = {"step": s.step_count, "time_s": s.t}
        if moving or pmoving:
            out["stroke_m"] = stroke(s)
        for n in forced:
            a = axes[n]
            out[f"force_{n}_N"] = copies_along(sym, a) * float(np.asarray(s.die_reaction(n)) @ a)
        for p, a in zip(job.prescribed, paxes, strict=True):
            out[f"reaction_{p.name}_N"] = copies_along(sym, a) * float(np.asarray(s.reaction(p.name)) @ a)
        for n, p in presses.items():
            out[f"ram_speed_{n}_m_s"] = p.speed(p.time_scale * s.t)
        for n in limited:
            out[f"press_capacity_{n}_N"] = presses[n].capacity(s.t)
        out.update(energy_row(s, copies))
        if s.heat is not None:
            out.update(heat_row(s, copies))
        for g in loads:
            out.update(g.update(s))
        if laps is not None and s.step_count > 0:  # (the lists exist from the first step on)
            out.update(laps.update(s, out.get("stroke_m", s.t)))
        elif laps is not None:
            out["laps"] = 0.0
        if fills or flashes:
            x, vol = s.positions(), s.volumes()
            for name in dict.fromkeys(fills + flashes):
                fill, flash = gauges[name].measure(x, vol, s.die_points[die_index[cavities[name].top]])
                if name in fills:
                    out[f"fill_{name}"] = fill
                if name in flashes:
                    out[f"flash_{name}_m3"] = flash
        return out

    return columns, row, gauges
