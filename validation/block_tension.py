"""Homogeneous block in uniaxial tension: force against the analytic curve, for variants of the
boundary treatment and of the D^j term (the measurements behind docs/VALIDATION.md §2).

    python validation/block_tension.py --out results/block_tension

One eighth of an 8 x 8 x 12 mm block (dx = 1 mm), top face pulled at 10 or 20 m/s to 20% strain,
linear-hardening steel (tau0 = 300 MPa, H = 1.5 GPa: homogeneous tension stays stable). Writes
block_tension.csv: the largest |F / F_analytic - 1| for strains in [2%, 20%] per variant.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from tests.test_plastic_block import HARD, analytic_force  # noqa: E402
from warp_sph.runner import smoothstep_ramp  # noqa: E402


def run(plane_layer: bool, volume_dissipation: bool, speed: float, device: str) -> dict:
    dx, W, L = 1e-3, 4e-3, 6e-3
    body = ws.box((0, 0, 0), (W, W, L), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)], node_faces=[("z", L)],
                  plane_layer=plane_layer)  # fmt: skip
    v_top, u_top = smoothstep_ramp(speed, 20e-6)
    top = ws.PrescribedVelocity("top", lambda x: x[:, 2] > L - 1e-6, lambda t: (0, 0, v_top(t)), (False, False, True))
    sim = ws.Simulation(
        ws.Scene(body, HARD, prescribed=[top]), ws.SolverSettings(device=device, volume_dissipation=volume_dissipation)
    )
    strain, force = [], []

    def record(s):
        strain.append(u_top(s.t) / L)
        force.append(4 * s.reaction("top")[2])

    t0 = time.perf_counter()
    sim.run(end_time=20e-6 + (0.2 * L - u_top(20e-6)) / speed, callback=record, every=10)
    strain, force = np.array(strain), np.array(force)
    ref = analytic_force(1 + strain, (2 * W) ** 2, HARD)
    win = (strain > 0.02) & (strain <= 0.2)
    J = sim.state.J.numpy()
    detF = np.linalg.det(sim.state.F.numpy())
    return {
        "symmetry": "constrained layers" if plane_layer else "mirror images",
        "D_j": "on" if volume_dissipation else "off",
        "speed_m_per_s": speed,
        "max_force_error": float(np.max(np.abs(force[win] / ref[win] - 1))),
        "force_error_at_20pct": float(force[-1] / ref[-1] - 1),
        "max_abs_detF_minus_J": float(np.max(np.abs(detF - J))),
        "steps": sim.step_count,
        "wall_s": round(time.perf_counter() - t0, 1),
        "device": device,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--out", type=Path, default=Path("results/block_tension"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for plane_layer in (False, True):
        for dj in (False, True):
            for speed in (10.0, 20.0):
                rows.append(run(plane_layer, dj, speed, args.device))
                print(rows[-1], flush=True)
    with (args.out / "block_tension.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
