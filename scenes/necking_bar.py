"""Necking of a circular bar (the paper's section 3.1): the job scenes/necking_bar.toml with the neck radius.

The job (one eighth of a tapered bar pulled by a grip) runs through the job layer, as ``warp-sph run`` does; this
script adds the case's measures to history.csv and its plots:
  neck_radius_m          the first particle layer's mean section radius (its volume over its thickness);
  neck_radius_stretch_m  the section on the mid-plane from the axial stretch there (the odd cubic z(Z) through
                         the two layers next to it); both read high once the neck is sharper than a layer;
  end_displacement_m     the pulled end's displacement (half bar), force_N the force on the full section.
Plots: OUT/neck_radius.png (r/r0 against the FE reference) and OUT/force_displacement.png.

    python scenes/necking_bar.py --time-scale 20 --out results/necking
    python scenes/necking_bar.py --device cuda:0 --dx 4.008125e-4 --time-scale 3 --midplane-refinement 0.125 \\
        --refined-length 3.2065e-3 --refinement-ramp 6.413e-3 --neighbour-lanes 4 --history-every 50 --out DIR
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.io import read_reference_csv  # noqa: E402
from warp_sph.job import commands as jobs  # noqa: E402
from warp_sph.runner import physics_options, scene_main  # noqa: E402

JOB = Path(__file__).with_suffix(".toml")
R0 = 6.413e-3  # [m] the job's billet radius
HALF = 0.026667  # [m] half length
GRIP_LAYERS = 3
REFERENCE = Path(__file__).resolve().parent / "reference" / "necking_fe_clamped.csv"
EXTRA = ["end_displacement_m", "neck_radius_m", "neck_radius_stretch_m", "force_N"]


def parser():
    p = jobs.parser("run", JOB, __doc__.split("\n\n")[0])
    p.add_argument("--end-condition", choices=["clamped", "free"], default="clamped",
                   help="radial displacement of the pulled end held (clamped) or free")  # fmt: skip
    p.add_argument("--material", choices=["classic", "paper"], default="classic",
                   help="elastic constants: classic 206.9 GPa, 0.29, or the paper's printed 117 GPa, 0.35")  # fmt: skip
    p.add_argument("--stroke", type=float, default=7e-3, help="end displacement of the half bar [m]")
    p.add_argument("--midplane-refinement", type=float, default=1.0, metavar="RATIO",
                   help="axial layer spacing near z = 0 over dx (billet.grading_ratio; 1: uniform)")  # fmt: skip
    p.add_argument("--refined-length", type=float, default=R0, help="half-length of the refined zone [m]")
    p.add_argument("--refinement-ramp", type=float, default=R0, help="length of the grading back to dx [m]")
    p.add_argument("--volume-dissipation", action="store_true", help="switch D^j on (off in the job)")
    p.add_argument("--no-momentum-dissipation", action="store_true", help="switch D^p off (a diagnostic)")
    p.add_argument("--h-over-dx", type=float, default=None, help="smoothing length over spacing (solver.h_over_dx)")
    return p


def settings(args) -> list[str]:
    """The script's options as job keys."""
    out = [f"prescribed.end.motion.stroke={args.stroke!r}"]
    if args.end_condition == "free":
        out.append('prescribed.end.components=["z"]')
    if args.material == "paper":
        out.append("material.preset=necking_steel_paper")
    if args.midplane_refinement != 1.0:
        out += [f"billet.grading_ratio={args.midplane_refinement!r}", f"billet.grading_length={args.refined_length!r}",
                f"billet.grading_ramp={args.refinement_ramp!r}"]  # fmt: skip
    if args.volume_dissipation:
        out.append("solver.volume_dissipation=true")
    if args.no_momentum_dissipation:
        out.append("solver.momentum_dissipation=false")
    if args.h_over_dx is not None:
        out.append(f"solver.h_over_dx={args.h_over_dx!r}")
    return out


def build(args) -> tuple[jobs.Built, jobs.Job, callable]:
    """The built job, the job, and the row function of the case's measures."""
    job = jobs.job_from_args(args, settings(args))
    b = job.build(args.end_time)
    sim = b.sim
    z0 = sim.scene.body.positions[:, 2]
    dx = job.solver.dx
    heights = np.unique(np.round(z0 / (1e-6 * dx)))[:2] * 1e-6 * dx
    first = [np.abs(z0 - zk) < 1e-5 * dx for zk in heights]  # the two layers next to the mid-plane
    sim.layer_ids = np.searchsorted(np.unique(z0), z0)  # for radius_profile (layers in the order of height)

    def extra(s: ws.Simulation) -> dict[str, float]:
        z, V = s.positions()[:, 2], s.volumes()
        zm = np.array([np.mean(z[first[k]]) for k in range(2)])
        vol = np.array([np.sum(V[first[k]]) for k in range(2)])
        return {
            "end_displacement_m": float(b.laws["end"].travel(s.t)),
            "neck_radius_m": float(np.sqrt(4.0 * vol[0] / (2.0 * zm[0]) / np.pi)),
            "neck_radius_stretch_m": midplane_radius(heights, zm, vol),
            "force_N": 4.0 * float(s.reaction("end")[2]),
        }

    return b, job, extra


def midplane_radius(z_ref: np.ndarray, z_now: np.ndarray, vol: np.ndarray) -> float:
    """Radius [m] of the mid-plane section from the two layers next to it: reference heights ``z_ref`` = (k + 1/2)
    dZ, current mean heights ``z_now`` [m] and quarter volumes ``vol`` [m^3]; the stretch there is c1 of the odd
    cubic z(Z) = c1 Z + c3 Z^3 through the two layers, the section vol[0] / (dZ c1)."""
    Z0, Z1 = float(z_ref[0]), float(z_ref[1])
    c1 = (z_now[0] * Z1**3 - z_now[1] * Z0**3) / (Z0 * Z1**3 - Z1 * Z0**3)
    return float(np.sqrt(4.0 * vol[0] / ((Z1 - Z0) * c1) / np.pi))


def radius_profile(sim: ws.Simulation) -> tuple[np.ndarray, np.ndarray]:
    """Current mean height [m] and equivalent radius sqrt(4 A / pi) [m] of each layer of the gauge length."""
    ids = sim.layer_ids
    z, V = sim.positions()[:, 2], sim.volumes()
    n = ids.max() + 1
    zm = np.array([z[ids == k].mean() for k in range(n)])
    vol = np.array([V[ids == k].sum() for k in range(n)])
    edges = np.concatenate([[0.0], 0.5 * (zm[1:] + zm[:-1]), [zm[-1] + 0.5 * (zm[-1] - zm[-2])]])
    radius = np.sqrt(4.0 * vol / np.diff(edges) / np.pi)
    gauge = zm < zm[-1] - (GRIP_LAYERS + 0.5) * (zm[-1] - zm[-2])  # not the grip nor the end layer
    return zm[gauge], radius[gauge]


read_reference = read_reference_csv


def plot(history: dict[str, np.ndarray], out: Path) -> None:
    """OUT/neck_radius.png and OUT/force_displacement.png: r/r0 and the force against the end displacement, each
    with the FE reference."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    u, ref = 1e3 * history["end_displacement_m"], read_reference(REFERENCE)
    for name, ours, fe, label in (
        ("neck_radius", history["neck_radius_m"] / R0, ref["r_over_r0"], "neck radius r / r0 [-]"),
        ("force_displacement", 1e-3 * history["force_N"], ref["force_kN"], "force on the full section [kN]"),
    ):
        fig, ax = plt.subplots(figsize=(6, 4.2))
        ax.plot(ref["end_displacement_mm"], fe, "k--", label="FE reference (clamped)")
        ax.plot(u, ours, "C0-", label="warp-sph")
        ax.set_xlabel("end displacement u [mm] (half bar)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / f"{name}.png", dpi=120)
        plt.close(fig)


def options(args) -> dict:
    """The script's solution-deciding options, kept in the checkpoints for --resume to check."""
    return {k: v for k, v in physics_options(args).items() if k != "overwrite"}


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    b, job, extra = build(args)
    out, resume = jobs.output_folder(args, job)
    _, hist = jobs.run(job, out, resume=resume, overwrite=args.overwrite, quiet=args.quiet, extra=extra,
                       extra_columns=EXTRA, built=b, options=options(args),
                       summary={"end_condition": args.end_condition})  # fmt: skip
    plot(hist, out)
    k = int(np.argmax(hist["force_N"]))
    print(
        f"final u = {1e3 * hist['end_displacement_m'][-1]:.3f} mm, r/r0 = {hist['neck_radius_m'][-1] / R0:.4f}, "
        f"peak force {1e-3 * hist['force_N'][k]:.2f} kN at u = {1e3 * hist['end_displacement_m'][k]:.2f} mm, "
        f"KE/W_p at the end = {hist['kinetic_energy_J'][-1] / max(hist['plastic_work_J'][-1], 1e-30):.2e}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
