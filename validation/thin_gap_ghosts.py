"""A thin slab squeezed between two ghost dies: one mirror plane per particle (ghost mesh dies) against images across
both dies (flat ghost dies), at 2 to 6 particle layers across the gap (docs/VALIDATION.md §5, the hub's flash land).

A copper slab 1.5 mm thick (the hub's flash gap), 12 x 12 mm (a quarter model, mirror planes x = 0 and y = 0), between
a fixed bottom die at z = 0 and a top die at z = 1.5 mm moving down at 10 m/s (smoothstep ramp of 20 us), Coulomb
friction mu on both, squeezed by 20% of its thickness. The same dies are given two ways:
- flat ghost dies (``FlatDie(ghosts=True)``): mirror planes of the z axis, lower and upper; every particle sees the
  images across both dies;
- ghost mesh dies (``MeshDie(ghosts=True)``, boxes whose faces are the same planes): each particle carries a tangent
  plane on each die within a support (in this gap, thinner than two supports of 2.6 dx, a particle may be near both).
A single flat mesh die reproduces the flat ghost die to round-off (tests/test_ghost_mesh_dies.py), so the two agree to
round-off where the tangent planes cover both dies; with the plane of the nearest die only
the mesh dies read up to 15% less force here (docs/VALIDATION.md §5).

    python validation/thin_gap_ghosts.py --layers 2 3 4 6 --out results/thin_gap

Writes OUT/thin_gap_ghosts.csv (one row per layer count and die model: the top-die force [N] of the full slab at
5/10/15/20% reduction, mean contact pressure over the die area [Pa] at 20%) and OUT/thin_gap_ghosts.png.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warp_sph as ws  # noqa: E402
from warp_sph.dies import FlatDie, MeshDie, box_surface  # noqa: E402
from warp_sph.runner import smoothstep_ramp  # noqa: E402

GAP = 1.5e-3  # [m] the hub's flash land
HALF_WIDTH = 6.0e-3  # [m] of the quarter slab
SPEED = 10.0  # [m/s]
RAMP = 20e-6  # [s]
REDUCTIONS = (0.05, 0.10, 0.15, 0.20)


def squeeze(layers: int, model: str, mu: float, device: str) -> dict:
    """Squeeze the slab with ``layers`` particles across the gap, dies ``model`` ('flat' or 'mesh')."""
    dx = GAP / layers
    body = ws.box((0, 0, 0), (HALF_WIDTH, HALF_WIDTH, GAP), dx, symmetry=[("x", 0.0), ("y", 0.0)])
    v_die, u_die = smoothstep_ramp(SPEED, RAMP)

    def velocity(t: float) -> tuple[float, float, float]:
        return (0.0, 0.0, -v_die(t))

    far = 4.0 * HALF_WIDTH
    if model == "flat":
        dies = [FlatDie("bottom", point=(0, 0, 0), normal=(0, 0, 1), mu=mu, ghosts=True),
                FlatDie("top", point=(0, 0, GAP), normal=(0, 0, -1), velocity=velocity, mu=mu,
                        ghosts=True)]  # fmt: skip
    else:
        dies = [MeshDie("bottom", box_surface((-far, -far, -GAP), (far, far, 0.0)), mu=mu, ghosts=True),
                MeshDie("top", box_surface((-far, -far, GAP), (far, far, 2 * GAP)), velocity=velocity, mu=mu,
                        ghosts=True)]  # fmt: skip
    sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), dies=dies, name=f"thin-gap-{model}"),
                        ws.SolverSettings(device=device))  # fmt: skip
    marks = [RAMP / 2 + (r * GAP - u_die(RAMP / 2)) / SPEED for r in REDUCTIONS]  # u_die(t) = r * GAP
    forces, k, t0 = [], 0, time.perf_counter()
    while k < len(marks):
        sim.step()
        if sim.t >= marks[k]:
            forces.append(4.0 * abs(float(sim.die_reaction("top")[2])))  # the full slab [N]
            k += 1
    width = 2 * HALF_WIDTH
    final_width = 2 * float(sim.positions()[:, 0].max() + 0.5 * dx)
    return {"layers": layers, "dx_mm": 1e3 * dx, "model": model, "mu": mu, "particles": sim.n, "steps": sim.step_count,
            "wall_s": round(time.perf_counter() - t0, 1),
            **{f"force_N_at_{round(100 * r)}pct": f for r, f in zip(REDUCTIONS, forces, strict=True)},
            "mean_pressure_Pa_at_20pct": forces[-1] / final_width**2, "initial_width_m": width,
            "max_peeq": float(sim.fields()["peeq"].max())}  # fmt: skip


def plot(rows: list[dict], path: Path) -> None:
    """Mean die pressure at 20% squeeze against the layers across the gap, both die models."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for model, style in (("flat", "o-"), ("mesh", "s--")):
        sel = [r for r in rows if r["model"] == model]
        ax.plot([int(r["layers"]) for r in sel], [1e-6 * float(r["mean_pressure_Pa_at_20pct"]) for r in sel], style,
                label={"flat": "flat ghost dies (images across both dies)",
                       "mesh": "ghost mesh dies (a tangent plane on each die within a support)"}[model])  # fmt: skip
    ax.set_xlabel("particle layers across the 1.5 mm gap")
    ax.set_ylabel("mean die pressure at 20% squeeze [MPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--layers", type=int, nargs="+", default=[2, 3, 4, 6], help="particle layers across the gap")
    ap.add_argument("--mu", type=float, default=0.1, help="Coulomb friction coefficient on both dies")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--out", type=Path, default=Path("results/thin_gap"))
    ap.add_argument("--plot-only", action="store_true", help="no runs: redo the plot from OUT/thin_gap_ghosts.csv")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    table = args.out / "thin_gap_ghosts.csv"
    if args.plot_only:
        with table.open() as fh:
            plot(list(csv.DictReader(fh)), args.out / "thin_gap_ghosts.png")
        return
    rows = []
    for n in args.layers:
        for model in ("flat", "mesh"):
            rows.append(squeeze(n, model, args.mu, args.device))
            print(rows[-1], flush=True)
            with table.open("w", newline="") as fh:  # rewritten whole after each run
                w = csv.DictWriter(fh, fieldnames=list(rows[0]))
                w.writeheader()
                w.writerows(rows)
    plot(rows, args.out / "thin_gap_ghosts.png")


if __name__ == "__main__":
    main()
