"""Taylor bar impact: a copper bar strikes a rigid frictionless wall (issue 9, docs/TAYLOR.md).

A bar of radius r0 = 3.2 mm and length L0 = 32.4 mm of the Table 2 copper (``ws.Material.copper()``:
rho 8930 kg/m^3, E 117 GPa, nu 0.35, tau0 0.4 GPa, linear hardening H 0.1 GPa) moves at 227 m/s
against a rigid frictionless wall and is followed for 80 microseconds. Quarter model: mirror
planes x = 0 and y = 0. By default the wall is a ghost die (mirror images across z = 0: full kernel
support at the face, bonded and frictionless, the FE references' condition; the first particle layer
dx/2 above it) and the kernel works on the undeformed bar (total Lagrangian, ``--reference-interval 0``):
the foot of a Taylor bar stretches 2.2-2.9 times along the hoop, more than the updated-Lagrangian support
2h = 2.6 dx holds, and the updated-Lagrangian foot grows past the published radius with resolution while the
total-Lagrangian one converges to it (docs/VALIDATION.md §6). ``--reference-interval 1 --face wall`` is the
paper's updated-Lagrangian scheme with kinematic contact: a particle layer (half volume) on the impact face
z = 0, the wall dx/2 below it (the contact gap of METHOD.md §6), in contact from t = 0.

Definitions (those of the published values: the outline of the deformed bar, docs/TAYLOR.md):
  length       largest minus smallest z of the particles, plus the distance c_L from the last
               particle layer to the free end face at t = 0 (c_L = L0 - (z_max - z_min) at t = 0:
               dx/2 when L0/dx is a half integer, as at the default dx = r0/4), so that the
               length is exactly L0 at t = 0. The impact layer lies on the face, so nothing is
               added at that end.
  foot_radius  largest distance sqrt(x^2 + y^2) from the axis of the particles of the layer that
               started on z = 0, plus dx/2 (the half spacing from the outermost particle centre to
               the outline); foot_radius_r0 in the history is the same with the offset
               c_R = r0 - max r at t = 0 instead, so that it is exactly r0 at t = 0.
  energies     of the full bar (4 x the quarter): kinetic, internal (stored elastic) energy and
               plastic work; their sum can only fall below the initial kinetic energy (the contact
               and the upwind terms dissipate), never rise above it.

--time-scale is accepted (every scene takes it) but refused unless 1: an impact has no slow
process whose speed could be scaled; change the impact speed with --speed instead.

Writes OUT/history.csv (step,time,length,foot_radius,foot_radius_r0,kinetic_energy,internal_energy,
plastic_work,total_energy,max_peeq,wall_force,... ; SI units), ParaView frames (OUT/particles.pvd),
OUT/summary.json (final length, foot radius, max PEEQ, energies), OUT/taylor_history.png against the
published final values, and PEEQ snapshots of the axial section OUT/snapshot_peeq_*.png (pyvista, offscreen;
--no-snapshots to skip).

    python scenes/taylor_bar.py --device cpu --out results/taylor
"""

from __future__ import annotations

import csv
import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.dies import FlatDie  # noqa: E402
from warp_sph.errors import InputError  # noqa: E402
from warp_sph.io import write_json  # noqa: E402
from warp_sph.runner import check_common, common_parser, run_options, run_scene, scene_main  # noqa: E402

R0 = 3.2e-3  # bar radius [m]
L0 = 32.4e-3  # bar length [m]
SPEED = 227.0  # impact speed [m/s]
END_TIME = 80e-6  # [s]
REFERENCE = Path(__file__).resolve().parent / "reference" / "taylor_published.csv"
COLUMNS = ["step", "time", "length", "foot_radius", "foot_radius_r0", "kinetic_energy", "internal_energy",
           "plastic_work", "total_energy", "max_peeq", "wall_force", "contact_dissipation", "numerical_dissipation",
           "dt"]  # fmt: skip
SNAPSHOT_TIMES = (20e-6, 40e-6, 80e-6)  # [s] PEEQ snapshots


def parser():
    p = common_parser(__doc__.split("\n\n")[0], dx=R0 / 4, end_time=END_TIME)
    for action in p._actions:  # the common option, with what it means here
        if "--time-scale" in action.option_strings:
            action.help = "accepted as every scene takes it, but it must be 1: an impact cannot be sped up"
    p.add_argument("--speed", type=float, default=SPEED, help="impact speed [m/s] (the benchmark: 227)")
    p.add_argument("--no-volume-dissipation", action="store_true", help="switch the D^j term off")
    p.add_argument(
        "--reference-interval",
        type=int,
        default=0,
        help="steps between reference updates (0, the default here: total Lagrangian, the kernel of the undeformed "
        "bar; 1: the paper's updated Lagrangian)",
    )
    p.add_argument("--h-over-dx", type=float, default=1.3, help="smoothing length over particle spacing")
    p.add_argument(
        "--face",
        choices=["wall", "fixed", "ghost"],
        default="ghost",
        help="impact face: 'wall' a rigid frictionless wall (unilateral kinematic contact, the face may lift "
        "off); 'fixed' u_z = 0 held on the particle layer of the face, radial motion free (the condition of "
        "the FE references: Simo 1992, Foulk et al. 2021); 'ghost' the wall as a ghost die (mirror images: "
        "full kernel support at the face, bonded and frictionless, the FE condition; a cell-centred bar)",
    )
    p.add_argument(
        "--section",
        choices=["square", "rings", "rim"],
        default="square",
        help="cross-section layout of the particles: a square lattice cut by the circle; rings (the rim a ring "
        "of hoop neighbours; with the ghost wall it went unstable at 8 or more particles across the radius); rim (the "
        "square lattice inside r0 - 2 dx, two rings outside it); docs/VALIDATION.md section 6",
    )
    p.add_argument(
        "--cond-limit",
        type=float,
        default=ws.SolverSettings.cond_limit,
        help="condition number of a particle's correction matrix above which it is regularised (SolverSettings."
        "cond_limit); in the crushed impact layer a near-singular one blew up the ring-section runs",
    )
    p.add_argument("--no-snapshots", action="store_true", help="skip the PEEQ snapshots (pyvista, offscreen)")
    return p


def build(args) -> tuple[ws.Simulation, float, Callable[[ws.Simulation], dict[str, float]]]:
    """The simulation, its end time [s] and the history-row function."""
    check_common(args)
    if args.time_scale != 1.0:
        raise InputError(
            f"--time-scale {args.time_scale:g}: an impact has no process speed to scale (the wave speeds and "
            "inertia are the physics); leave it at 1 and change the impact speed with --speed or the duration "
            "with --end-time."
        )
    if args.dx > R0 / 3 * (1 + 1e-6):
        raise InputError(f"--dx {args.dx:g} m is too coarse for r0 = {R0:g} m: use at most {R0 / 3:.3g} m.")
    if not (args.speed > 0 and math.isfinite(args.speed)):
        raise InputError(f"--speed {args.speed} must be a positive impact speed in m/s.")
    ghost = args.face == "ghost"
    body = ws.cylinder(R0, (0.0, L0), args.dx, sector="quarter", node_z=[] if ghost else [0.0], section=args.section)
    x0 = body.positions
    z0 = x0[:, 2]
    foot = z0 < z0.min() + 1e-6 * args.dx  # the layer on the impact face
    v0 = np.zeros_like(x0)
    v0[:, 2] = -args.speed
    if args.face == "wall":  # the wall dx/2 below the face layer (the contact gap): in contact from t = 0
        dies, held = [FlatDie("wall", point=(0.0, 0.0, -0.5 * args.dx), normal=(0.0, 0.0, 1.0), mu=0.0)], []
    elif ghost:  # the first layer dx/2 above the wall, which is the bar's end face
        dies, held = [FlatDie("wall", point=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), ghosts=True)], []
    else:  # u_z = 0 on the face layer from t = 0 (its initial v_z is set to 0 by the constraint)
        dies, held = [], [ws.PrescribedVelocity("face", foot, (0.0, 0.0, 0.0), components=(False, False, True))]
    settings = ws.SolverSettings(
        device=args.device,
        volume_dissipation=not args.no_volume_dissipation,
        reference_interval=args.reference_interval,
        h_over_dx=args.h_over_dx,
        mass_scaling=args.mass_scaling,
        cfl_length_floor=args.cfl_floor,
        reorder_interval=args.reorder_every,
        neighbour_lanes=args.neighbour_lanes,
        cond_limit=args.cond_limit,
    )
    scene = ws.Scene(body, ws.Material.copper(), dies=dies, prescribed=held, initial_velocity=v0, name="taylor_bar")
    sim = ws.Simulation(scene, settings)

    r_foot0 = float(np.hypot(x0[foot, 0], x0[foot, 1]).max())
    # last layer to the free end face [m]; with the ghost wall the length runs from the wall (z = 0)
    c_length = L0 - float(z0.max() - (0.0 if ghost else z0.min()))
    c_radius = R0 - r_foot0  # outermost foot particle to the outline at t = 0 [m]
    sim.taylor = {"foot": foot, "c_length": c_length, "c_radius": c_radius, "dx": args.dx}

    def wall_force(s: ws.Simulation) -> float:
        """Force of the full bar on the wall [N], positive pressing (over the last step)."""
        if args.face in ("wall", "ghost"):
            return -4.0 * float(s.die_reaction("wall")[2])
        return 4.0 * float(s.reaction("face")[2])

    def row(s: ws.Simulation) -> dict[str, float]:
        x = s.positions()
        r = float(np.hypot(x[foot, 0], x[foot, 1]).max())
        e = s.energies()
        ke, ie, wp_ = 4.0 * e["kinetic"], 4.0 * e["elastic"], 4.0 * e["plastic"]
        return {
            "step": s.step_count,
            "time": s.t,
            "length": float(x[:, 2].max() - (0.0 if ghost else x[:, 2].min())) + c_length,
            "foot_radius": r + 0.5 * args.dx,
            "foot_radius_r0": r + c_radius,
            "kinetic_energy": ke,
            "internal_energy": ie,
            "plastic_work": wp_,
            "total_energy": ke + ie + wp_,
            "max_peeq": float(s.state.e_p.numpy().max()),
            "wall_force": wall_force(s),
            # the energy ledger of the stepper, where it has one (NaN otherwise)
            "contact_dissipation": 4.0 * e.get("contact_dissipation", math.nan),
            "numerical_dissipation": 4.0 * e.get("numerical_dissipation", math.nan),
            "dt": s.info.dt,
        }

    end_time = END_TIME if args.end_time is None else args.end_time
    return sim, end_time, row


def initial_kinetic_energy(speed: float = SPEED) -> float:
    """Kinetic energy of the full bar at impact, 1/2 rho pi r0^2 L0 v^2 [J] (239.8 J at 227 m/s)."""
    return 0.5 * ws.Material.copper().rho0 * math.pi * R0**2 * L0 * speed**2


def read_published(path: Path = REFERENCE) -> list[dict[str, object]]:
    """Rows of scenes/reference/taylor_published.csv (lines starting with '#' are comments); numbers in
    mm (length, radius) and -, empty fields as None."""
    lines = [ln for ln in Path(path).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    rows = []
    for rec in csv.DictReader(lines):
        out: dict[str, object] = dict(rec)
        for key in ("final_length_mm", "final_foot_radius_mm", "max_peeq"):
            out[key] = float(rec[key]) if rec[key].strip() else None
        rows.append(out)
    return rows


def published_range(key: str, path: Path = REFERENCE) -> tuple[float, float] | None:
    """(smallest, largest) published value of a column [mm or -], or None when none was found."""
    vals = [r[key] for r in read_published(path) if r[key] is not None]
    return (min(vals), max(vals)) if vals else None


def plot(hist: dict[str, np.ndarray], path: Path, label: str = "warp-sph") -> None:
    """Length and foot radius against time, with the published final values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    t = 1e6 * hist["time"]
    a1.plot(t, 1e3 * hist["length"], "C0-", label=label)
    a2.plot(t, 1e3 * hist["foot_radius"], "C0-", label=f"{label} (max r + dx/2)")
    a2.plot(t, 1e3 * hist["foot_radius_r0"], "C0:", label=f"{label} (max r + c_R)")
    finish_axes(a1, a2, "radius of the impact face [mm]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def finish_axes(length_ax, radius_ax, radius_label: str) -> None:
    """Draw the published final length and foot radius [mm] as horizontal lines on the two axes of a
    length / foot-radius against time [us] figure, and label, grid and legend both."""
    for k, r in enumerate(read_published()):
        style = {"color": f"0.{2 + k}", "linestyle": ["--", "-.", ":"][k % 3], "linewidth": 1}
        if r["final_length_mm"] is not None:
            length_ax.axhline(r["final_length_mm"], label=str(r["label"]), **style)
        if r["final_foot_radius_mm"] is not None:
            radius_ax.axhline(r["final_foot_radius_mm"], label=str(r["label"]), **style)
    length_ax.set_ylabel("length of the bar [mm]")
    radius_ax.set_ylabel(radius_label)
    for a in (length_ax, radius_ax):
        a.set_xlabel("time [us]")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)


def snapshots(out: Path, times: tuple[float, ...] = SNAPSHOT_TIMES, peeq_max: float | None = None) -> list[Path]:
    """PEEQ snapshots at the frames nearest ``times``: the axial section of the bar (the particle layer next to
    the symmetry plane y = 0, mirrored in x) seen along y, without the wall, so that the plastic zone inside the
    foot shows; one colour range, [0, peeq_max], for all when given."""
    from warp_sph.render import render

    return [render(out, "peeq", time=t, out=out / f"snapshot_peeq_{1e6 * t:.0f}us.png", mirror="xy", view="xz",
                   section="y", dies=False, window=(700, 700), clim=None if peeq_max is None else (0.0, peeq_max))
            for t in times]  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    sim, end_time, row = build(args)
    ke0 = initial_kinetic_energy(args.speed)
    info = {"impact_speed_m_per_s": args.speed, "time_scale": args.time_scale, "initial_kinetic_energy_J": ke0,
            "face": args.face}  # fmt: skip
    hist = run_scene(sim, args.out, end_time, row, COLUMNS, summary=info, **run_options(args))
    out = Path(args.out)
    import json

    summary = json.loads((out / "summary.json").read_text())
    total = hist["total_energy"]
    summary.update(
        {
            "final_length_m": float(hist["length"][-1]),
            "final_foot_radius_m": float(hist["foot_radius"][-1]),
            "final_foot_radius_r0_offset_m": float(hist["foot_radius_r0"][-1]),
            "max_peeq": float(sim.state.e_p.numpy().max()),
            "final_kinetic_energy_J": float(hist["kinetic_energy"][-1]),
            "final_internal_energy_J": float(hist["internal_energy"][-1]),
            "final_plastic_work_J": float(hist["plastic_work"][-1]),
            "max_total_over_initial": float(total.max() / ke0),
            "final_total_over_initial": float(total[-1] / ke0),
            "definitions": {
                "length": f"max z - min z + {sim.taylor['c_length']:.6e} m (the last layer to the free end at t = 0)",
                "foot_radius": "max sqrt(x^2+y^2) over the layer that started on z = 0, + dx/2",
                "foot_radius_r0": f"the same + {sim.taylor['c_radius']:.6e} m (so that it is r0 at t = 0)",
                "energies": "full bar (4 x quarter)",
            },
            "published": read_published(),
        }
    )
    write_json(out / "summary.json", summary)
    plot(hist, out / "taylor_history.png")
    if not args.no_snapshots and args.frames > 0:
        try:
            snapshots(out, peeq_max=float(sim.state.e_p.numpy().max()))
        except Exception as exc:  # rendering is optional (no OpenGL context, no pyvista): say so, keep the run
            sys.stderr.write(f"warning: PEEQ snapshots not rendered ({exc!r}); use --no-snapshots to skip them.\n")
    print(
        f"t = {1e6 * sim.t:.1f} us: length {1e3 * hist['length'][-1]:.3f} mm, foot radius "
        f"{1e3 * hist['foot_radius'][-1]:.3f} mm (r0 offset: {1e3 * hist['foot_radius_r0'][-1]:.3f} mm), "
        f"max PEEQ {summary['max_peeq']:.3f}, (KE + IE + W_p)/KE0 = {total[-1] / ke0:.4f} "
        f"(max {total.max() / ke0:.6f})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
