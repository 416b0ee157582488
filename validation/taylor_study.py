"""Taylor bar resolution study (docs/VALIDATION.md §6): run the scene at several dx, then tabulate.

    python validation/taylor_study.py run --device cuda:0 --radius-counts 4 8 16 --out results/taylor
    python validation/taylor_study.py table --out results/taylor     # CSV + plot from the runs

Each run goes to OUT/n<N> (dx = r0/N, N particles across the radius r0 = 3.2 mm). ``table`` writes
OUT/taylor_study.csv (one row per published value, then one per resolution: final length and foot radius
[mm], max PEEQ, energies [J] and their fractions of the initial kinetic energy, particles, steps, wall
time [s], device, status) and OUT/taylor_study.png (length and foot radius against time, with the
published final values as horizontal lines, and the energy history: kinetic energy, plastic work and upwind
dissipation over the initial kinetic energy).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scenes"))
sys.path.insert(0, str(ROOT))

import taylor_bar  # noqa: E402

from warp_sph.columns import with_units  # noqa: E402
from warp_sph.io import read_history, run_wall_s  # noqa: E402

# the reference of the error columns: converged radius (Foulk et al. 2021 via Mota), finest length (Mota)
REFERENCE_RADIUS_MM = 7.22
REFERENCE_LENGTH_MM = 21.4304


def run(args: argparse.Namespace) -> None:
    """One scene run per resolution, one after the other (each its own process)."""
    for n in args.radius_counts:
        dx = taylor_bar.R0 / n
        out = args.out / f"n{n}"
        cmd = [sys.executable, str(ROOT / "scenes" / "taylor_bar.py"), "--device", args.device]
        cmd += ["--dx", f"{dx:.9e}", "--out", str(out), "--frames", str(args.frames), "--quiet"]
        cmd += ["--face", args.face, "--reference-interval", str(args.reference_interval)]
        if args.no_snapshots:
            cmd.append("--no-snapshots")
        if args.resume and (out / "checkpoint.npz").is_file():
            cmd.append("--resume")
        print(" ".join(cmd), flush=True)
        subprocess.run(cmd, check=False)


def published_rows() -> list[dict]:
    rows = []
    for r in taylor_bar.read_published():
        rows.append({"case": f"published: {r['label']}", "final_length_mm": r["final_length_mm"],
                     "final_foot_radius_mm": r["final_foot_radius_mm"], "max_peeq": r["max_peeq"],
                     "source": r["source"], "method": r["method"], "certainty": r["certainty"]})  # fmt: skip
    return rows


def run_row(d: Path) -> tuple[dict, dict[str, np.ndarray]] | None:
    """The table row and the history of one run folder OUT/n<N>, or None when it has no history yet."""
    if not (d / "history.csv").exists():
        return None
    h = with_units(read_history(d / "history.csv"))
    n = int(d.name[1:])
    ke0 = taylor_bar.initial_kinetic_energy()
    length, radius = 1e3 * h["length_m"][-1], 1e3 * h["foot_radius_m"][-1]
    row = {
        "case": f"warp-sph r0/{n}",
        "particles_across_radius": n,
        "dx_mm": 1e3 * taylor_bar.R0 / n,
        "time_us": 1e6 * h["time_s"][-1],
        "final_length_mm": length,
        "final_foot_radius_mm": radius,
        "foot_radius_r0_offset_mm": 1e3 * h["foot_radius_r0_m"][-1],
        "foot_radius_centre_mm": radius - 0.5e3 * taylor_bar.R0 / n,
        "max_peeq": float(h["max_peeq"][-1]),
        "length_error": (length - REFERENCE_LENGTH_MM) / REFERENCE_LENGTH_MM,
        "radius_error": (radius - REFERENCE_RADIUS_MM) / REFERENCE_RADIUS_MM,
        "kinetic_energy_J": float(h["kinetic_energy_J"][-1]),
        "internal_energy_J": float(h["internal_energy_J"][-1]),
        "plastic_work_J": float(h["plastic_work_J"][-1]),
        "total_over_KE0": float(h["total_energy_J"][-1] / ke0),
        "max_total_over_KE0": float(h["total_energy_J"].max() / ke0),
        "contact_dissipation_over_KE0": float(h["contact_dissipation_J"][-1] / ke0),
        "numerical_dissipation_over_KE0": float(h["numerical_dissipation_J"][-1] / ke0),
    }
    row = {k: float(v) if isinstance(v, np.floating) else v for k, v in row.items()}
    summary = d / "summary.json"
    if summary.exists():
        s = json.loads(summary.read_text())
        row.update({"particles": s.get("particles"), "steps": s.get("steps"), "wall_s": round(run_wall_s(s), 1),
                    "device": s.get("device"), "status": s.get("status")})  # fmt: skip
        if "max_peeq" in s:
            row["max_peeq"] = s["max_peeq"]
    return row, h


def table(args: argparse.Namespace) -> None:
    rows = published_rows()
    curves = []
    runs = [p for p in args.out.glob("n*") if p.is_dir() and p.name[1:].isdigit()]
    for d in sorted(runs, key=lambda p: int(p.name[1:])):
        got = run_row(d)
        if got is not None:
            rows.append(got[0])
            curves.append((int(d.name[1:]), got[1]))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with (args.out / "taylor_study.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows([{k: ("" if r.get(k) is None else r.get(k)) for k in keys} for r in rows])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(16, 4.2))
    ke0 = taylor_bar.initial_kinetic_energy()
    for k, (n, h) in enumerate(curves):
        t, c = 1e6 * h["time_s"], f"C{k}"
        a1.plot(t, 1e3 * h["length_m"], c, label=f"warp-sph, {n} particles across r0")
        a2.plot(t, 1e3 * h["foot_radius_m"], c, label=f"warp-sph, {n} across r0")
        a3.plot(t, h["kinetic_energy_J"] / ke0, c + "-", label=f"{n}: kinetic")
        a3.plot(t, h["plastic_work_J"] / ke0, c + "--", label=f"{n}: plastic work")
        a3.plot(t, h["numerical_dissipation_J"] / ke0, c + ":", label=f"{n}: upwind dissipation")
    taylor_bar.finish_axes(a1, a2, "radius of the impact face [mm] (max r + dx/2)")
    a3.set_xlabel("time [us]")
    a3.set_ylabel("energy of the full bar / initial kinetic energy")
    a3.grid(alpha=0.3)
    a3.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(args.out / "taylor_study.png", dpi=120)
    plt.close(fig)
    for r in rows:
        print({k: v for k, v in r.items() if k not in ("source", "certainty")})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=["run", "table"])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--radius-counts", type=int, nargs="+", default=[4, 8, 16], help="particles across r0")
    ap.add_argument("--frames", type=int, default=16)
    ap.add_argument("--face", choices=["ghost", "wall", "fixed"], default="ghost",
                    help="impact-face condition of the scene (its default: ghost)")  # fmt: skip
    ap.add_argument(
        "--reference-interval",
        type=int,
        default=0,
        help="reference interval of the scene (0: total Lagrangian, the default; 1: every step)",
    )
    ap.add_argument("--no-snapshots", action="store_true", help="pass --no-snapshots to the scene")
    ap.add_argument("--resume", action="store_true", help="continue runs that have a checkpoint")
    ap.add_argument("--out", type=Path, default=Path("results/taylor"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    run(args) if args.action == "run" else table(args)


if __name__ == "__main__":
    main()
