"""Forging with complex dies (the paper's section 3.3): the job scenes/complex_die_forging.toml with its monitors.

The job (a copper billet resting on the bottom hub die, the top die moving down for its stroke, the fill fraction
and flash volume of the cavity 'hub') runs through the job layer, as ``warp-sph run`` does; this script adds to
history.csv the contact monitors (SI units, full part):
  min_neighbours, max_cond_L   the smallest neighbour count and the largest condition number of L_a;
  max_penetration_m            the largest depth of a particle inside a die mesh (winding-number sign), < dx/2;
  top_contacts, bottom_contacts  particles within the contact gap dx/2 of each die;
  total_volume_m3, dt_s        sum of J V0 and the time step;
and OUT/force_stroke.png (die forces, fill fraction and flash volume against the stroke), section snapshots
(warp_sph.tools.die_sections) at 25, 50, 75 and 100% of the stroke, and final figures in summary.json.
Other dies: ``--top-die``, ``--bottom-die`` (closed STL files) with ``--parting-radius`` for the fill monitors.

    python scenes/complex_die_forging.py --time-scale 100 --out results/hub
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.io import write_json  # noqa: E402
from warp_sph.job import commands as jobs  # noqa: E402
from warp_sph.runner import physics_options, scene_main  # noqa: E402
from warp_sph.tools import die_sections  # noqa: E402

JOB = Path(__file__).with_suffix(".toml")
EXTRA = [
    "min_neighbours",
    "max_cond_L",
    "max_penetration_m",
    "top_contacts",
    "bottom_contacts",
    "total_volume_m3",
    "dt_s",
]
STROKE_SHARES = (0.25, 0.5, 0.75, 1.0)  # snapshots at these shares of the stroke


def parser():
    p = jobs.parser("run", JOB, __doc__.split("\n\n")[0])
    p.add_argument("--mu", type=float, default=None, help="Coulomb friction coefficient on both dies")
    p.add_argument("--friction-factor", type=float, default=0.0, help="Tresca friction factor m in place of mu")
    p.add_argument("--top-die", type=Path, default=None, help="closed STL of the top die at t = 0")
    p.add_argument("--bottom-die", type=Path, default=None, help="closed STL of the fixed bottom die")
    p.add_argument("--die-scale", type=float, default=None, help="factor from the STL units to metres")
    p.add_argument("--parting-radius", type=float, default=None, help="parting-line radius [m] of the cavity")
    p.add_argument("--billet-radius", type=float, default=None, help="billet radius [m]")
    p.add_argument("--billet-height", type=float, default=None, help="billet height [m]")
    p.add_argument("--stroke", type=float, default=None, help="top-die travel [m]")
    p.add_argument("--volume-dissipation", action="store_true", help="switch D^j on (off in the job)")
    p.add_argument("--h-over-dx", type=float, default=None, help="smoothing length over spacing")
    p.add_argument("--ghost-dies", action="store_true", help="both dies by mirror ghosts instead of kinematic contact")
    p.add_argument("--no-snapshots", action="store_true", help="skip the section snapshots")
    return p


def settings(args) -> list[str]:
    """The script's options as job keys."""
    out = [] if args.mu is None else [f"dies.*.mu={args.mu!r}"]
    out += ["dies.*.friction=tresca", f"dies.*.m={args.friction_factor!r}"] if args.friction_factor > 0 else []
    for name, path in (("top", args.top_die), ("bottom", args.bottom_die)):
        out += [] if path is None else [f'dies.{name}.file="{Path(path).resolve()}"']
    if (args.top_die or args.bottom_die) and args.parting_radius is None:  # no cavity of the hub's with user dies
        out += ["cavities=[]", "monitors=[]"]
    out += [] if args.parting_radius is None else [f"cavities.hub.parting_radius={args.parting_radius!r}"]
    out += [] if args.die_scale is None else [f"dies.*.scale={args.die_scale!r}"]
    for key, v in (
        ("billet.radius", args.billet_radius),
        ("billet.height", args.billet_height),
        ("dies.top.motion.stroke", args.stroke),
        ("solver.h_over_dx", args.h_over_dx),
    ):
        out += [] if v is None else [f"{key}={v!r}"]
    out += ["solver.volume_dissipation=true"] if args.volume_dissipation else []
    out += ["dies.*.contact=ghost"] if args.ghost_dies else ["dies.*.contact=kinematic"]
    return out


def build(args):
    """The built job, the job, and the row function of the contact monitors."""
    job = jobs.job_from_args(args, settings(args))
    b = job.build(args.end_time)
    b.sim.update_neighbours()  # neighbours and L_a of t = 0 for the first row's monitors
    geo_bot, geo_top, gap = b.geometry["bottom"], b.geometry["top"], 0.5 * job.solver.dx

    def extra(s: ws.Simulation) -> dict[str, float]:
        x = s.positions()
        phi_b, phi_t = geo_bot.signed_distance(x, s.die_points[0]), geo_top.signed_distance(x, s.die_points[1])
        tol, m = gap * (1 + 1e-3), s.support_monitor()
        return {"min_neighbours": float(m["min_neighbours"]), "max_cond_L": float(m["max_cond_L"]),
                "max_penetration_m": float(max(0.0, -phi_b.min(), -phi_t.min())),
                "top_contacts": float(np.sum(phi_t < tol)), "bottom_contacts": float(np.sum(phi_b < tol)),
                "total_volume_m3": 4.0 * float(s.volumes().sum()), "dt_s": s.info.dt}  # fmt: skip

    return b, job, extra


def time_at_stroke(law, s: float, end: float) -> float:
    """Process time [s] at which a die's travel u(t) reaches s [m] (bisection on [0, end])."""
    lo, hi = 0.0, end
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if law.travel(mid) < s else (lo, mid)
    return 0.5 * (lo + hi)


def plot(hist: dict[str, np.ndarray], path: Path, cavity: str | None) -> None:
    """Die forces against stroke and, with a cavity, its fill fraction and flash volume."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = 1e3 * hist["stroke_m"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    a1.plot(s, 1e-6 * hist["force_top_N"], "C0-", label="top die")
    a1.plot(s, 1e-6 * hist["force_bottom_N"], "C1:", label="bottom die")
    a1.set_ylabel("die force, full part [MN]")
    if cavity is not None:
        a2.plot(s, hist[f"fill_{cavity}"], "C2-", label=f"fill fraction of '{cavity}'")
        a2.set_ylim(0, 1.05)
        a3 = a2.twinx()
        a3.plot(s, 1e9 * hist[f"flash_{cavity}_m3"], "C3--", label="flash volume")
        a3.set_ylabel("flash volume, full part [mm^3]")
        a2.legend(fontsize=8, loc="upper left")
    for a in (a1, a2):
        a.set_xlabel("stroke [mm]")
        a.grid(alpha=0.3)
    a1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args):
    """Build and run the job with the script's outputs; returns the built job, the job and the history."""
    b, job, extra = build(args)
    out, resume = jobs.output_folder(args, job)
    law, stroke = b.laws["top"], job.dies[1].motion.stroke
    times = [time_at_stroke(law, f * stroke, b.end_time * 1.5) for f in STROKE_SHARES]
    on_step = None if args.no_snapshots else die_sections.snapshot_recorder(out, times, job.solver.time_scale, 1)
    opts = {k: v for k, v in physics_options(args).items() if k not in ("overwrite", "no_snapshots")}
    _, hist = jobs.run(job, out, resume=resume, overwrite=args.overwrite, quiet=args.quiet, extra=extra,
                       extra_columns=EXTRA, built=b, options=opts, on_step=on_step)  # fmt: skip
    cavity = job.cavities[0].name if job.cavities and job.monitors else None
    last = {k: float(v[-1]) for k, v in hist.items()}
    summary = json.loads((out / "summary.json").read_text())
    summary.update({f"final_{k}": v for k, v in last.items() if k.startswith(("force_", "fill_", "flash_"))})
    vol = hist["total_volume_m3"]
    summary.update({"max_penetration_over_dx": float(hist["max_penetration_m"].max() / job.solver.dx),
                    "min_neighbours": float(hist["min_neighbours"].min()), "min_time_step_s": float(hist["dt_s"].min()),
                    "max_volume_change": float(np.abs(vol / vol[0] - 1).max())})  # fmt: skip
    write_json(out / "summary.json", summary)
    plot(hist, out / "force_stroke.png", cavity)
    if not args.no_snapshots:
        try:
            die_sections.snapshots(out, list(b.sim.scene.dies))
        except Exception as exc:  # rendering is optional (no OpenGL context, no pyvista): say so, keep the run
            sys.stderr.write(f"warning: snapshots not rendered ({exc!r}); use --no-snapshots to skip them.\n")
    return b, job, hist


def main(argv: list[str] | None = None) -> int:
    b, job, hist = run(parser().parse_args(sys.argv[1:] if argv is None else argv))
    cavity = job.cavities[0].name if job.cavities and job.monitors else None
    last = {k: float(v[-1]) for k, v in hist.items()}
    fill = f", fill {last[f'fill_{cavity}']:.4f}, flash {1e9 * last[f'flash_{cavity}_m3']:.0f} mm^3" if cavity else ""  # noqa: E501
    depth = 1e3 * hist["max_penetration_m"].max()
    print(f"stroke {1e3 * last['stroke_m']:.3f} mm: die force {1e-6 * last['force_top_N']:.3f} MN{fill}, max "
          f"penetration {depth:.4f} mm, energy balance error {last['energy_balance_error']:.2e}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
