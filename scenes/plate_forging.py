"""Forging (upsetting) of a circular plate between flat dies (the paper's §3.2, VALIDATION.md §B).

A disc of radius 80 mm and height 32 mm of the Table 2 copper, a quarter model (mirror planes
x = 0 and y = 0) with the full height, on a fixed flat die; the upper die moves down at
100 mm/s for a 20 mm stroke (0.2 s), reaching that speed smoothly over the first 2% of the
stroke. Coulomb friction mu on both dies (default 0.1; 0 frictionless, inf sticking), or a
Tresca friction factor m (``--friction-factor``).

Dies: ghost dies (default): the faces as moving mirror planes (full kernel support at the loaded faces, a
cell-centred disc; friction min(mu p, k), or m k, from the ghost normal force), which carry the full
stroke, or ``--no-ghost-dies``: kinematic contact with a particle layer on each die face, where the
one-sided second layer is squeezed and the time step collapses (docs/VALIDATION.md §4).

Time scaling: ``--time-scale S`` multiplies the die speed by S and divides the end time by S
(the same stroke); inertia is negligible as long as kinetic/internal energy stays small, which
the history records (a warning is printed above 5%).

Writes OUT/history.csv (step,time,stroke,die_force,kinetic_energy,internal_energy,plastic_work,
external_work,contact_dissipation,numerical_dissipation,energy_balance_error,ke_over_ie; m, N, J;
force and energies for the full disc; the balance error a fraction of the work put in), ParaView frames
(OUT/particles.pvd), OUT/summary.json with the pressure checkerboard index, OUT/force_stroke.png
against the slab-method reference, and pressure / PEEQ snapshots at the paper's four times.

    python scenes/plate_forging.py --device cpu --dx 4e-3 --time-scale 100 --out results/plate
    python scenes/plate_forging.py --device cpu --dx 5e-3 --time-scale 100 --no-ghost-dies --out results/plate_contact
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.dies import FlatDie  # noqa: E402
from warp_sph.errors import InputError  # noqa: E402
from warp_sph.io import read_reference_csv  # noqa: E402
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

R0, H0 = 80e-3, 32e-3  # [m]
STROKE = 20e-3  # [m]
SPEED = 0.1  # [m/s] die speed of the paper
REFERENCE = Path(__file__).resolve().parent / "reference" / "plate_slab.csv"
COLUMNS = ["step", "time", "stroke", "die_force", *ENERGY_COLUMNS]
PAPER_TIMES = (0.05, 0.1, 0.15, 0.2)  # [s] the snapshots of Fig. 6


def parser():
    p = common_parser(__doc__.split("\n\n")[0], dx=4e-3, end_time=STROKE / SPEED)
    p.add_argument("--mu", type=float, default=0.1, help="Coulomb friction coefficient on both dies (inf: sticking)")
    p.add_argument(
        "--friction-factor",
        type=float,
        default=0.0,
        help="Tresca friction factor m in [0, 1] (shear m k, k = yield stress / sqrt 3); replaces --mu when > 0",
    )
    p.add_argument("--stroke", type=float, default=STROKE, help="die stroke [m]")
    p.add_argument("--no-volume-dissipation", action="store_true", help="switch the D^j term off")
    p.add_argument(
        "--ghost-dies",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="dies by mirror ghosts (full kernel support at the faces; a cell-centred disc; friction min(mu p, k) "
        "or m k on the particles the ghosts press on the faces); --no-ghost-dies: kinematic contact with a "
        "particle layer on each face (its second layer is squeezed and the time step collapses, VALIDATION §4)",
    )
    return p


def build(args):
    check_common(args)
    if not (args.mu >= 0) or math.isnan(args.mu):
        raise InputError(f"--mu {args.mu} must be >= 0 (inf for sticking).")
    if args.dx > H0 / 4:
        raise InputError(f"--dx {args.dx:g} m is too coarse for the 32 mm plate: use at most {H0 / 4:g} m.")
    speed = SPEED * args.time_scale
    ramp = 0.04 * args.stroke / speed
    v_die, u_die = smoothstep_ramp(speed, ramp)
    full_time = ramp + (args.stroke - u_die(ramp)) / speed
    if args.ghost_dies:  # a cell-centred disc (first layers dx/2 inside the faces), the ghost dies at the faces
        body = ws.cylinder(R0, (0.0, H0), args.dx, sector="quarter")
        gap = 0.0
    else:  # particle layers on both die faces (half volume), the dies dx/2 beyond them (METHOD.md §6 gap)
        body = ws.cylinder(R0, (0.0, H0), args.dx, sector="quarter", node_z=[0.0, H0])
        gap = 0.5 * args.dx
    fric = {"mu": args.mu, "friction_factor": args.friction_factor, "ghosts": args.ghost_dies}
    bottom = FlatDie("bottom", point=(0, 0, -gap), normal=(0, 0, 1), **fric)
    top = FlatDie("top", point=(0, 0, H0 + gap), normal=(0, 0, -1), velocity=lambda t: (0, 0, -v_die(t)), **fric)
    settings = ws.SolverSettings(
        device=args.device,
        volume_dissipation=not args.no_volume_dissipation,
        mass_scaling=args.mass_scaling,
        cfl_length_floor=args.cfl_floor,
        reorder_interval=args.reorder_every,
        neighbour_lanes=args.neighbour_lanes,
    )
    sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), dies=[bottom, top], name="plate_forging"), settings)

    def row(s: ws.Simulation) -> dict[str, float]:
        f_top = s.die_reaction("top")
        return {
            "step": s.step_count,
            "time": s.t,
            "stroke": u_die(s.t),
            "die_force": 4.0 * float(np.linalg.norm(f_top)),
            **energy_row(s, 4.0),
        }

    end_time = full_time if args.end_time is None else min(args.end_time, full_time)
    return sim, end_time, row


read_reference = read_reference_csv


def plot(hist: dict[str, np.ndarray], mu: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = read_reference(REFERENCE)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for col, style in (("F_mu0_MN", "k--"), ("F_mu0.1_MN", "k-."), ("F_mu0.3_MN", "k:"), ("F_m1.0_MN", "0.6")):
        ax.plot(ref["stroke_mm"], ref[col], style, label=f"slab {col[2:-3]}")
    ax.plot(1e3 * hist["stroke"], 1e-6 * hist["die_force"], "C0-", label=f"warp-sph, mu = {mu:g}")
    ax.set_xlabel("stroke [mm]")
    ax.set_ylabel("die force, full disc [MN]")
    ax.set_ylim(0, 1.1e-6 * max(hist["die_force"].max(), 1.0) + 10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    sim, end_time, row = build(args)
    warned = {"ke": False}

    def check(s, r):
        if r["ke_over_ie"] > 0.05 and r["stroke"] > 0.05 * args.stroke and not warned["ke"]:
            warned["ke"] = True
            sys.stderr.write(
                f"\nwarning: kinetic/internal energy {r['ke_over_ie']:.1%} > 5% at t = {s.t:.3e} s: "
                "the process is not quasi-static; lower --time-scale.\n"
            )

    info = {"mu": args.mu, "friction_factor": args.friction_factor, "time_scale": args.time_scale,
            "die_speed_m_per_s": SPEED * args.time_scale,
            "dies": "ghost" if args.ghost_dies else "contact"}  # fmt: skip
    hist = run_scene(sim, args.out, end_time, row, COLUMNS, on_record=check, summary=info, **run_options(args))
    cb = checkerboard_index(sim)
    out = Path(args.out)
    import json

    summary = json.loads((out / "summary.json").read_text())
    summary["pressure_checkerboard_index"] = cb
    x, x0 = sim.positions(), sim.scene.body.positions
    r = np.hypot(x[:, 0], x[:, 1])
    edge = 0.5 * args.dx if args.ghost_dies else 0.0  # the particle layers next to the dies
    faces = (x0[:, 2] < edge + 1e-6 * args.dx) | (x0[:, 2] > H0 - edge - 1e-6 * args.dx)
    last = {k: float(v[-1]) for k, v in hist.items()}
    summary.update(
        {
            "final_bulge_max_radius_m": float(r.max()),  # outermost particle (mid-height bulge)
            "final_face_radius_m": float(r[faces].max()),  # outermost particle on the die faces
            "final_die_force_N": last["die_force"],
            "energy_balance_error": last["energy_balance_error"],
            "numerical_dissipation_over_external_work": last["numerical_dissipation"] / last["external_work"],
            "contact_dissipation_over_external_work": last["contact_dissipation"] / last["external_work"],
            "max_ke_over_ie_after_5pct_stroke": float(hist["ke_over_ie"][hist["stroke"] > 0.05 * args.stroke].max()),
        }
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    plot(hist, args.mu, out / "force_stroke.png")
    print(f"stroke {1e3 * hist['stroke'][-1]:.2f} mm, die force {1e-6 * hist['die_force'][-1]:.3f} MN, "
          f"max KE/IE {hist['ke_over_ie'][5:].max() if len(hist['ke_over_ie']) > 5 else 0:.2e}, "
          f"checkerboard index {cb:.4f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
