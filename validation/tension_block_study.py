"""A block in uniaxial tension with the updated-Lagrangian kernel (reference renewed every step): where the plain
scheme tears, and what the artificial stress and the stretch-following kernel (METHOD.md §3) change
(docs/VALIDATION.md §3.7).

    python validation/tension_block_study.py --pull die --kernel-stretch 1 4 --eps 0 --out docs/necking   # ~4 min
    python validation/tension_block_study.py --pull face --out docs/necking --compression   # eps = 0, 0.3, 0.8
    python validation/tension_block_study.py --eps 0 0.5 --h-over-dx 1.3 2 --out /tmp/block

One eighth of an 8 x 8 x 12 mm block (dx = 1 mm) of a steel with linear hardening H = 3 GPa (stable in homogeneous
tension beyond 100% engineering strain: Considere's point at a true strain of 0.9) pulled at its end at 10 m/s to
100% engineering strain. ``--pull die``: by a frictionless ghost die bonded to its end face (a moving mirror plane:
the end layers keep full kernel support and contract freely, so the exact solution is uniform uniaxial tension);
``--pull face``: by a prescribed axial velocity of its end layer (7 layers in the half length, the end layer on the
face; that layer lacks support beyond it, and the strain gathers next to it, even with the reference kept, so this
setting measures the end as much as the tension). The analytic force is A0 tau(e) / lambda. Per history row: the
force against the analytic one, and the layer gap ratio: along each lattice column, the largest gap between
successive layers over their mean gap (1 in a uniform stretch; a layer pair parting makes it grow).
Writes tension_block.csv and tension_block.png.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.dies import FlatDie  # noqa: E402
from warp_sph.runner import smoothstep_ramp  # noqa: E402

STEEL = ws.Material(E=200e9, nu=0.3, rho0=7850.0, tau0=300e6, H=3e9, name="hardening-steel")
DX, W, L, SPEED, RAMP = 1e-3, 4e-3, 6e-3, 10.0, 20e-6


def analytic_force(stretch: float, area0: float, mat: ws.Material) -> float:
    """Uniaxial force [N]: A0 tau / lambda with |tau| = k(e), e = |ln(lambda)| - |tau| / E (Kirchhoff stress),
    negative in compression (lambda < 1)."""
    tau = mat.tau0
    for _ in range(50):
        tau = mat.yield_stress(max(abs(np.log(stretch)) - tau / mat.E, 0.0))
    return float(np.sign(np.log(stretch)) or 1.0) * area0 * tau / stretch


def layer_gap_ratio(x: np.ndarray, columns: list[np.ndarray]) -> float:
    """Largest over the lattice columns of (largest gap between successive layers) / (mean gap) [-]."""
    worst = 1.0
    for c in columns:
        gaps = np.diff(np.sort(x[c, 2]))
        worst = max(worst, float(gaps.max() / gaps.mean()))
    return worst


def run(
    eps: float, h_over_dx: float, strain: float, every: int, stretch: float = 1.0, pull: str = "face"
) -> list[dict[str, float]]:
    """History rows of one block run (artificial-stress factor ``eps``, smoothing length over spacing, the largest
    stretch the kernel follows), pulled (``pull``: "die" or "face", module docstring) to the engineering ``strain``
    (negative: pushed, uniaxial compression)."""
    speed = SPEED if strain > 0 else -SPEED
    v_top, u_top = smoothstep_ramp(speed, RAMP)
    settings = ws.SolverSettings(volume_dissipation=False, artificial_stress=eps, h_over_dx=h_over_dx,
                                 kernel_stretch=stretch)  # fmt: skip
    symmetry = [("x", 0.0), ("y", 0.0), ("z", 0.0)]
    if pull == "die":  # a cell-centred lattice, its end layer dx/2 below the die face at z = L
        body = ws.box((0, 0, 0), (W, W, L), DX, symmetry=symmetry)
        die = FlatDie("top", (0, 0, L), (0, 0, -1), velocity=lambda t: (0, 0, v_top(t)), ghosts=True)
        sim = ws.Simulation(ws.Scene(body, STEEL, dies=[die]), settings)

        def end_force(s: ws.Simulation) -> float:
            return -float(np.asarray(s.die_reaction("top"))[2])
    else:
        body = ws.box((0, 0, 0), (W, W, L), DX, symmetry=symmetry, node_faces=[("z", L)])
        top = ws.PrescribedVelocity("top", lambda x: x[:, 2] > L - 1e-6, lambda t: (0, 0, v_top(t)),
                                    (False, False, True))  # fmt: skip
        sim = ws.Simulation(ws.Scene(body, STEEL, prescribed=[top]), settings)

        def end_force(s: ws.Simulation) -> float:
            return float(s.reaction("top")[2])

    X0 = body.positions
    keys = np.round(X0[:, :2] / DX, 6)
    columns = [np.where((keys == k).all(axis=1))[0] for k in np.unique(keys, axis=0)]
    rows: list[dict[str, float]] = []

    def record(s: ws.Simulation) -> None:
        e = u_top(s.t) / L
        force = 4 * end_force(s)  # the full section 2W x 2W
        ref = analytic_force(1 + e, (2 * W) ** 2, STEEL)
        gap = layer_gap_ratio(s.positions(), columns)
        rows.append({"pull": pull, "eps": eps, "h_over_dx": h_over_dx, "kernel_stretch": stretch, "strain": e,
                     "force_N": force, "analytic_N": ref, "force_error": force / ref - 1,
                     "layer_gap_ratio": gap})  # fmt: skip

    sim.run(end_time=RAMP + (strain * L - u_top(RAMP)) / speed, callback=record, every=every)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eps", type=float, nargs="+", default=[0.0, 0.3, 0.8], help="artificial-stress factors")
    ap.add_argument("--h-over-dx", type=float, nargs="+", default=[1.3])
    ap.add_argument(
        "--kernel-stretch",
        type=float,
        nargs="+",
        default=[1.0],
        help="largest stretch the kernel follows (SolverSettings.kernel_stretch; 1: isotropic)",
    )
    ap.add_argument(
        "--pull",
        choices=["die", "face"],
        default="face",
        help="die: a bonded frictionless ghost die on the end face; face: the end layer's velocity",
    )
    ap.add_argument("--strain", type=float, default=1.0, help="engineering strain to pull to")
    ap.add_argument("--every", type=int, default=25, help="steps between rows")
    ap.add_argument("--out", type=Path, default=Path("results/tension_block"))
    ap.add_argument("--compression", action="store_true", help="also push each block to 10%% compression (printed)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for hdx, eps, stretch in [(h, e, k) for h in args.h_over_dx for e in args.eps for k in args.kernel_stretch]:
        rows += run(eps, hdx, args.strain, args.every, stretch, args.pull)
        with open(args.out / "tension_block.csv", "w", newline="") as fh:  # rewritten after each run
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    summarise(rows)
    plot(rows, args.out / "tension_block.png")
    if args.compression:
        for hdx, eps, stretch in [(h, e, k) for h in args.h_over_dx for e in args.eps for k in args.kernel_stretch]:
            last = run(eps, hdx, -0.1, args.every, stretch, args.pull)[-1]
            print(f"h/dx {hdx}, eps {eps}, kernel stretch {stretch}: compression to {-last['strain']:.1%}: force "
                  f"{last['force_N']:.6g} N, {last['force_error']:+.2%} off the analytic")  # fmt: skip


KEY = ("pull", "h_over_dx", "eps", "kernel_stretch")


def summarise(rows: list[dict[str, float]]) -> None:
    """Per run: the force error at 10% and 25% strain, the strain up to which it stays within 1%, the strain where
    the force falls below half the analytic one (torn) and the layer gap ratio at 25%."""
    for key in sorted({tuple(r[k] for k in KEY) for r in rows}):
        rs = [r for r in rows if tuple(r[k] for k in KEY) == key]
        e = np.array([r["strain"] for r in rs])
        err = np.array([r["force_error"] for r in rs])
        gap = np.array([r["layer_gap_ratio"] for r in rs])
        torn = e[(err < -0.5) & (e > 0.05)]
        off = e[(np.abs(err) > 0.01) & (e > 0.05)]
        within = f"within 1% to {off[0]:.0%}" if len(off) else "within 1% throughout"
        print(f"{key[0]} pull, kernel stretch {key[3]}: {within}")
        at = {s: int(np.argmin(np.abs(e - s))) for s in (0.1, 0.25)}
        print(f"h/dx {key[1]}, eps {key[2]}: force error {err[at[0.1]]:+.2%} at 10%, {err[at[0.25]]:+.2%} at 25%; "
              f"gap ratio {gap[at[0.25]]:.2f} at 25%; torn at {torn[0]:.0%}" if len(torn) else
              f"h/dx {key[1]}, eps {key[2]}: force error {err[at[0.1]]:+.2%} at 10%, {err[at[0.25]]:+.2%} at 25%, "
              f"largest {np.abs(err[e > 0.05]).max():.1%}; gap ratio {gap.max():.2f} at most; not torn")  # fmt: skip


def plot(rows: list[dict[str, float]], path: Path) -> None:
    """Force over the analytic force, and the layer gap ratio, against strain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for key in sorted({tuple(r[k] for k in KEY) for r in rows}):
        rs = [r for r in rows if tuple(r[k] for k in KEY) == key]
        e = [r["strain"] for r in rs]
        label = f"{key[0]} pull, h = {key[1]} dx, eps = {key[2]}" + (f", kernel stretch {key[3]}" if key[3] > 1 else "")
        a1.plot(e, [r["force_N"] / r["analytic_N"] for r in rs], label=label)
        a2.plot(e, [r["layer_gap_ratio"] for r in rs], label=label)
    a1.set(xlabel="engineering strain", ylabel="force / analytic", ylim=(0, 1.2))
    a2.set(xlabel="engineering strain", ylabel="largest / mean layer gap", yscale="log")
    a1.legend()
    a1.grid(alpha=0.3)
    a2.grid(alpha=0.3)
    fig.suptitle("block in uniaxial tension, updated-Lagrangian kernel, CPU")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
