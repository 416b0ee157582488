"""Forging of a circular plate between flat dies (the paper's section 3.2): the job scenes/plate_forging.toml with
the slab-method comparison.

The job runs through the job layer, as ``warp-sph run`` does; this script adds OUT/force_stroke.png (the top die's
force against the stroke, with the slab-method references of scenes/reference/plate_slab.csv), a warning when
kinetic/internal energy passes 5% (not quasi-static: lower --time-scale), and to summary.json the pressure
checkerboard index, the bulge and die-face radii and the energy shares.

    python scenes/plate_forging.py --time-scale 100 --out results/plate
    python scenes/plate_forging.py --dx 5e-3 --time-scale 100 --no-ghost-dies --out results/plate_contact
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from warp_sph.io import read_reference_csv, write_json  # noqa: E402
from warp_sph.job import commands as jobs  # noqa: E402
from warp_sph.metrics import checkerboard_index  # noqa: E402
from warp_sph.runner import physics_options, scene_main  # noqa: E402

JOB = Path(__file__).with_suffix(".toml")
H0 = 0.032  # [m] the job's plate height
REFERENCE = Path(__file__).resolve().parent / "reference" / "plate_slab.csv"


def parser():
    p = jobs.parser("run", JOB, __doc__.split("\n\n")[0])
    p.add_argument("--mu", type=float, default=None, help="Coulomb friction coefficient on both dies (dies.*.mu)")
    p.add_argument("--friction-factor", type=float, default=0.0,
                   help="Tresca friction factor m in (0, 1] on both dies, in place of mu")  # fmt: skip
    p.add_argument("--no-ghost-dies", action="store_true",
                   help="kinematic contact with a particle layer on each die face instead of ghost dies")  # fmt: skip
    return p


def settings(args) -> list[str]:
    """The script's options as job keys."""
    out = [] if args.mu is None else [f"dies.*.mu={args.mu!r}"]
    if args.friction_factor > 0:
        out += ["dies.*.friction=tresca", f"dies.*.m={args.friction_factor!r}"]
    if args.no_ghost_dies:
        out.append("dies.*.contact=kinematic")
    return out


def plot(hist: dict[str, np.ndarray], label: str, path: Path) -> None:
    """The top die's force against the stroke with the slab-method references."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = read_reference_csv(REFERENCE)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for col, style in (("F_mu0_MN", "k--"), ("F_mu0.1_MN", "k-."), ("F_mu0.3_MN", "k:"), ("F_m1.0_MN", "0.6")):
        ax.plot(ref["stroke_mm"], ref[col], style, label=f"slab {col[2:-3]}")
    ax.plot(1e3 * hist["stroke_m"], 1e-6 * hist["force_top_N"], "C0-", label=f"warp-sph, {label}")
    ax.set_xlabel("stroke [mm]")
    ax.set_ylabel("die force, full disc [MN]")
    ax.set_ylim(0, 1.1e-6 * max(hist["force_top_N"].max(), 1.0) + 10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def summarise(sim, hist: dict[str, np.ndarray], stroke: float, ghosts: bool) -> dict[str, float]:
    """Final figures of the forged plate (SI units, full disc)."""
    x, x0, dx = sim.positions(), sim.scene.body.positions, sim.dx
    r = np.hypot(x[:, 0], x[:, 1])
    edge = 0.5 * dx if ghosts else 0.0  # the particle layers next to the dies
    faces = (x0[:, 2] < edge + 1e-6 * dx) | (x0[:, 2] > H0 - edge - 1e-6 * dx)
    last = {k: float(v[-1]) for k, v in hist.items()}
    late = hist["stroke_m"] > 0.05 * stroke
    return {
        "pressure_checkerboard_index": checkerboard_index(sim),
        "final_bulge_max_radius_m": float(r.max()),
        "final_face_radius_m": float(r[faces].max()),
        "final_die_force_N": last["force_top_N"],
        "energy_balance_error": last["energy_balance_error"],
        "numerical_dissipation_over_external_work": last["numerical_dissipation_J"] / last["external_work_J"],
        "contact_dissipation_over_external_work": last["contact_dissipation_J"] / last["external_work_J"],
        "max_ke_over_ie_after_5pct_stroke": float(hist["ke_over_ie"][late].max()) if late.any() else 0.0,
    }


def main(argv: list[str] | None = None) -> int:
    import json

    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    job = jobs.job_from_args(args, settings(args))
    out, resume = jobs.output_folder(args, job)
    stroke = job.dies[1].motion.stroke
    warned = []

    def check(s, r):
        if r["ke_over_ie"] > 0.05 and r["stroke_m"] > 0.05 * stroke and not warned:
            warned.append(s.t)
            sys.stderr.write(f"\nwarning: kinetic/internal energy {r['ke_over_ie']:.1%} > 5% at t = {s.t:.3e} s: "
                             "the process is not quasi-static; lower --time-scale.\n")  # fmt: skip

    opts = {k: v for k, v in physics_options(args).items() if k != "overwrite"}
    b, hist = jobs.run(job, out, end_time=args.end_time, resume=resume, overwrite=args.overwrite, quiet=args.quiet,
                       on_record=check, options=opts)  # fmt: skip
    ghosts = job.dies[0].contact == "ghost"
    summary = json.loads((out / "summary.json").read_text())
    summary.update(summarise(b.sim, hist, stroke, ghosts))
    write_json(out / "summary.json", summary)
    d = job.dies[1]
    plot(hist, f"m = {d.m:g}" if d.friction == "tresca" else f"mu = {d.mu:g}", out / "force_stroke.png")
    print(f"stroke {1e3 * hist['stroke_m'][-1]:.2f} mm, die force {1e-6 * hist['force_top_N'][-1]:.3f} MN, "
          f"checkerboard index {summary['pressure_checkerboard_index']:.4f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
