"""Taylor bar impact: the job scenes/taylor_bar.toml with the bar's length and foot radius (docs/VALIDATION.md §6).

The job runs through the job layer, as ``warp-sph run`` does; this script adds to history.csv (SI units, full bar)
length_m (largest minus smallest z, plus the gap c_L from the last layer to the free end at t = 0: exactly L0 at
t = 0), foot_radius_m (largest distance from the axis of the layer that started on z = 0, plus dx/2),
foot_radius_r0_m (the same plus c_R = r0 - max r at t = 0), total_energy_J, max_peeq and dt_s; and
OUT/taylor_history.png against the published final values, and PEEQ snapshots of the axial section.
``--face wall``: a rigid wall with lift-off (kinematic contact); ``--face fixed``: u_z = 0 held on the face layer.

    python scenes/taylor_bar.py --out results/taylor
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.io import write_json  # noqa: E402
from warp_sph.job import commands as jobs  # noqa: E402
from warp_sph.runner import physics_options, scene_main  # noqa: E402

JOB = Path(__file__).with_suffix(".toml")
R0, L0, SPEED = 3.2e-3, 32.4e-3, 227.0  # [m], [m], [m/s] of the job
REFERENCE = Path(__file__).resolve().parent / "reference" / "taylor_published.csv"
EXTRA = ["length_m", "foot_radius_m", "foot_radius_r0_m", "total_energy_J", "max_peeq", "dt_s"]
SNAPSHOT_TIMES = (20e-6, 40e-6, 80e-6)  # [s]
FIXED = 'prescribed=[{name = "face", region_max = [inf, inf, 0.0], components = ["z"]}]'


def parser():
    p = jobs.parser("run", JOB, __doc__.split("\n\n")[0])
    p.add_argument("--speed", type=float, default=SPEED, help="impact speed [m/s]")
    p.add_argument(
        "--face",
        choices=["wall", "fixed", "ghost"],
        default="ghost",
        help="impact face: ghost wall (the job), rigid wall with lift-off, or u_z = 0 held",
    )
    p.add_argument("--section", choices=["square", "rings", "rim"], default="square", help="cross-section layout")
    p.add_argument("--no-volume-dissipation", action="store_true", help="switch the D^j term off")
    p.add_argument("--h-over-dx", type=float, default=None, help="smoothing length over spacing")
    p.add_argument("--cond-limit", type=float, default=None, help="solver.cond_limit")
    p.add_argument("--no-snapshots", action="store_true", help="skip the PEEQ snapshots (pyvista, offscreen)")
    return p


def settings(args) -> list[str]:
    """The script's options as job keys."""
    out = [f"billet.velocity=[0.0, 0.0, {-args.speed!r}]", f"billet.section={args.section}"]
    if args.face == "wall":
        out += ["dies.wall.contact=kinematic", "billet.face_layers=bottom"]
    elif args.face == "fixed":
        out += ["dies=[]", "billet.face_layers=bottom", FIXED]
    out += ["solver.volume_dissipation=false"] if args.no_volume_dissipation else []
    out += [] if args.h_over_dx is None else [f"solver.h_over_dx={args.h_over_dx!r}"]
    out += [] if args.cond_limit is None else [f"solver.cond_limit={args.cond_limit!r}"]
    return out


def build(args):
    """The built job, the job, and the row function of the case's measures (``sim.taylor`` keeps their offsets)."""
    if not (args.speed > 0 and math.isfinite(args.speed)):
        raise ws.InputError(f"--speed {args.speed} must be a positive impact speed in m/s.")
    job = jobs.job_from_args(args, settings(args))
    b = job.build(args.end_time)
    sim, dx, ghost = b.sim, job.solver.dx, args.face == "ghost"
    x0 = sim.scene.body.positions
    z0 = x0[:, 2]
    foot = z0 < z0.min() + 1e-6 * dx  # the layer on the impact face
    c_length = L0 - float(z0.max() - (0.0 if ghost else z0.min()))
    c_radius = R0 - float(np.hypot(x0[foot, 0], x0[foot, 1]).max())
    sim.taylor = {"foot": foot, "c_length": c_length, "c_radius": c_radius, "dx": dx}

    def extra(s: ws.Simulation) -> dict[str, float]:
        x, e = s.positions(), s.energies()
        r = float(np.hypot(x[foot, 0], x[foot, 1]).max())
        return {"length_m": float(x[:, 2].max() - (0.0 if ghost else x[:, 2].min())) + c_length,
                "foot_radius_m": r + 0.5 * dx, "foot_radius_r0_m": r + c_radius,
                "total_energy_J": 4.0 * (e["kinetic"] + e["elastic"] + e["plastic"]),
                "max_peeq": float(s.fields()["peeq"].max()), "dt_s": s.info.dt}  # fmt: skip

    return b, job, extra


def initial_kinetic_energy(speed: float = SPEED) -> float:
    """Kinetic energy of the full bar at impact, 1/2 rho pi r0^2 L0 v^2 [J] (239.8 J at 227 m/s)."""
    return 0.5 * ws.Material.copper().rho0 * math.pi * R0**2 * L0 * speed**2


def read_published(path: Path = REFERENCE) -> list[dict[str, object]]:
    """Rows of scenes/reference/taylor_published.csv ('#' lines are comments); mm and -, empty fields as None."""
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


def finish_axes(length_ax, radius_ax, radius_label: str) -> None:
    """The published final length and foot radius [mm] as horizontal lines; labels, grids, legends."""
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


def plot(hist: dict[str, np.ndarray], path: Path, label: str = "warp-sph") -> None:
    """Length and foot radius against time, with the published final values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    t = 1e6 * hist["time_s"]
    a1.plot(t, 1e3 * hist["length_m"], "C0-", label=label)
    a2.plot(t, 1e3 * hist["foot_radius_m"], "C0-", label=f"{label} (max r + dx/2)")
    a2.plot(t, 1e3 * hist["foot_radius_r0_m"], "C0:", label=f"{label} (max r + c_R)")
    finish_axes(a1, a2, "radius of the impact face [mm]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    import json

    from warp_sph.render import render

    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    b, job, extra = build(args)
    out, resume = jobs.output_folder(args, job)
    opts = {k: v for k, v in physics_options(args).items() if k not in ("overwrite", "no_snapshots")}
    _, hist = jobs.run(job, out, resume=resume, overwrite=args.overwrite, quiet=args.quiet, extra=extra,
                       extra_columns=EXTRA, built=b, options=opts, summary={"face": args.face})  # fmt: skip
    ke0, total, peeq = initial_kinetic_energy(args.speed), hist["total_energy_J"], float(hist["max_peeq"][-1])
    summary = json.loads((out / "summary.json").read_text())
    last = {k: float(v[-1]) for k, v in hist.items()}
    summary.update({"final_length_m": last["length_m"], "final_foot_radius_m": last["foot_radius_m"],
                    "max_peeq": peeq, "final_total_over_initial": last["total_energy_J"] / ke0,
                    "published": read_published()})  # fmt: skip
    write_json(out / "summary.json", summary)
    plot(hist, out / "taylor_history.png")
    if not args.no_snapshots and job.output.frames > 0:
        try:
            for t in SNAPSHOT_TIMES:
                render(out, "peeq", time=t, out=out / f"snapshot_peeq_{1e6 * t:.0f}us.png", mirror="xy", view="xz",
                       section="y", dies=False, window=(700, 700), clim=(0.0, peeq))  # fmt: skip
        except Exception as exc:  # rendering is optional (no OpenGL context, no pyvista): say so, keep the run
            sys.stderr.write(f"warning: PEEQ snapshots not rendered ({exc!r}); use --no-snapshots to skip them.\n")
    print(
        f"t = {1e6 * b.sim.t:.1f} us: length {1e3 * last['length_m']:.3f} mm, foot radius "
        f"{1e3 * last['foot_radius_m']:.3f} mm, max PEEQ {peeq:.3f}, (KE + IE + W_p)/KE0 = {total[-1] / ke0:.4f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
