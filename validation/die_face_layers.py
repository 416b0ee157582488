"""The die-face boundary layer of the plate forging, measured layer by layer (docs/VALIDATION.md §4).

Frictionless upsetting of the plate is homogeneous in the continuum: every layer carries the same
plastic strain ln(H0/h) and the die force is the analytic F = sigma_f(e) A0 H0 / h. This script
presses the quarter plate (dx = 4 mm, 8-9 layers, time scale 100) to a given stroke with two
particle layouts at the dies and writes, per layer of the inner disc (r < 60 mm), the mean von Mises
stress, pressure, PEEQ and vertical velocity, plus the die force against the analytic one:

- ``node``: a half-volume particle layer on each die face, the dies dx/2 beyond it (the scenes' layout);
- ``cell``: a cell-centred lattice (first layer dx/2 inside the faces), the dies at the faces;
- ``ghost``: the cell-centred lattice with ghost dies (``FlatDie(ghosts=True)``: mirror images across the faces).

    python validation/die_face_layers.py --stroke 3e-3 --out results/die_face_layers

Writes OUT/die_face_layers.csv and prints a table. CPU: about 2 minutes per layout.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.dies import FlatDie  # noqa: E402
from warp_sph.runner import smoothstep_ramp  # noqa: E402

R0, H0 = 80e-3, 32e-3  # [m]


def press(layout: str, dx: float, stroke: float, speed: float, device: str) -> tuple[list[dict], dict]:
    """Frictionless upsetting to ``stroke`` [m]; (rows per layer, totals)."""
    ramp = 0.04 * 20e-3 / speed
    v_die, u_die = smoothstep_ramp(speed, ramp)
    if layout == "node":
        body, gap = ws.cylinder(R0, (0.0, H0), dx, sector="quarter", node_z=[0.0, H0]), 0.5 * dx
    else:
        body, gap = ws.cylinder(R0, (0.0, H0), dx, sector="quarter"), 0.0
    ghosts = layout == "ghost"
    bottom = FlatDie("bottom", point=(0, 0, -gap), normal=(0, 0, 1), mu=0.0, ghosts=ghosts)
    top = FlatDie("top", point=(0, 0, H0 + gap), normal=(0, 0, -1), velocity=lambda t: (0, 0, -v_die(t)), mu=0.0,
                  ghosts=ghosts)  # fmt: skip
    sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), dies=[bottom, top]), ws.SolverSettings(device=device))
    end = ramp + (stroke - u_die(ramp)) / speed
    forces = []
    while sim.t < end:
        sim.step()
        if u_die(sim.t) > stroke - 0.3e-3:  # mean over the last 0.3 mm: the load rings at this speed
            forces.append(4.0 * float(np.linalg.norm(sim.die_reaction("top"))))
    f, x0 = sim.fields(), body.positions
    s = u_die(sim.t)
    e = math.log(H0 / (H0 - s))
    analytic = (400e6 + 100e6 * e) * math.pi * R0**2 * H0 / (H0 - s)  # sigma_f of Table 2 copper, full disc [N]
    inner = np.hypot(x0[:, 0], x0[:, 1]) < 60e-3
    rows = []
    for z in np.unique(np.round(x0[:, 2], 9)):
        m = (np.abs(x0[:, 2] - z) < 1e-9) & inner
        rows.append({
            "layout": layout, "z0_mm": 1e3 * z, "von_mises_MPa": 1e-6 * f["von_mises"][m].mean(),
            "pressure_MPa": 1e-6 * f["pressure"][m].mean(), "peeq": f["peeq"][m].mean(), "peeq_uniform": e,
            "vz_m_per_s": f["velocity"][m, 2].mean(),
        })  # fmt: skip
    spacing = float(sim.state.min_distance.numpy().min() / dx)
    totals = {"layout": layout, "stroke_mm": 1e3 * s, "die_force_MN": 1e-6 * np.mean(forces),
              "analytic_MN": 1e-6 * analytic, "min_spacing_over_dx": spacing}  # fmt: skip
    return rows, totals


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--device", default="cpu")
    p.add_argument("--dx", type=float, default=4e-3, help="particle spacing [m]")
    p.add_argument("--stroke", type=float, default=3e-3, help="die stroke [m]")
    p.add_argument("--speed", type=float, default=10.0, help="die speed [m/s] (time scale 100)")
    p.add_argument("--layouts", nargs="+", default=["node", "cell"], choices=["node", "cell", "ghost"])
    p.add_argument("--out", type=Path, default=Path("results/die_face_layers"))
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows, totals = [], []
    for layout in args.layouts:
        r, t = press(layout, args.dx, args.stroke, args.speed, args.device)
        rows += r
        totals.append(t)
        print(f"{layout}: stroke {t['stroke_mm']:.2f} mm, die force {t['die_force_MN']:.3f} MN (analytic "
              f"{t['analytic_MN']:.3f}, {100 * (t['die_force_MN'] / t['analytic_MN'] - 1):+.1f}%), min spacing "
              f"{t['min_spacing_over_dx']:.3f} dx")  # fmt: skip
        for row in r:
            print(f"  z0 {row['z0_mm']:5.1f} mm: von Mises {row['von_mises_MPa']:6.1f} MPa, "
                  f"p {row['pressure_MPa']:6.1f} MPa, PEEQ {row['peeq']:.4f} (uniform {row['peeq_uniform']:.4f}), "
                  f"v_z {row['vz_m_per_s']:7.3f} m/s")  # fmt: skip
    with open(args.out / "die_face_layers.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with open(args.out / "die_face_totals.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(totals[0]))
        w.writeheader()
        w.writerows(totals)
    return 0


if __name__ == "__main__":
    sys.exit(main())
