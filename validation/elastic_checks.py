"""Free-free bar energy loss against resolution, with and without the upwind terms
(the measurements quoted in docs/VALIDATION.md §1).

    python validation/elastic_checks.py --out results/elastic

First longitudinal mode v = cos(pi x / L) of a copper bar L x 4 x 4 mm (dx = 1 mm) over five
periods; writes elastic_checks.csv with the fraction of the energy lost.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402


def energy_loss(length_mm: int, device: str, **settings) -> float:
    L = length_mm * 1e-3
    mat = ws.Material(E=117e9, nu=0.35, rho0=8930.0, name="copper-elastic")
    body = ws.box((0, 0, 0), (L, 4e-3, 4e-3), 1e-3)
    vel = lambda x: np.c_[np.cos(np.pi * x[:, 0] / L), 0 * x[:, :2]]  # noqa: E731
    sim = ws.Simulation(ws.Scene(body, mat, initial_velocity=vel), ws.SolverSettings(device=device, **settings))
    e0 = sum(sim.energies().values())
    sim.run(end_time=5 * 2 * L / np.sqrt(mat.E / mat.rho0))
    return 1 - sum(sim.energies().values()) / e0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--out", type=Path, default=Path("results/elastic"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    cases = [(10, {}), (20, {}), (40, {}), (10, {"momentum_dissipation": False}),
             (10, {"momentum_dissipation": False, "volume_dissipation": False})]  # fmt: skip
    rows = []
    for n, kw in cases:
        loss = energy_loss(n, args.device, **kw)
        rows.append({"particles_along": n, "settings": str(kw or "default"), "energy_lost": loss})
        print(rows[-1], flush=True)
    with (args.out / "elastic_checks.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
