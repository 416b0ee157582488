"""Complex-die (hub) forging resolution study (docs/VALIDATION.md §5): run the scene at several dx, then tabulate.

    python validation/complex_die_study.py run --device cuda:0 --dx 1e-3 5e-4 --out results/complex_die
    python validation/complex_die_study.py table --out results/complex_die     # CSV + plot from the runs

Each run goes to OUT/dx<micrometres>um (e.g. OUT/dx1000um); `table` also reads OUT/dx<micrometres>um_TAG folders as
variants of a spacing (e.g. dx1000um_one_plane), named by TAG in the table and the legend.
Writes OUT/complex_die_study.csv (one row per
resolution: particles, steps, wall time, the top-die force [MN], fill fraction and flash volume [mm^3] at the
die strokes of the paper's times t = 0.025, 0.05, 0.075, 0.1 s, and the robustness monitors: min neighbours,
max cond(L), min particle spacing / dx, max penetration / dx, energy balance error, max KE/IE after contact)
and OUT/complex_die_study.png (force against stroke; fill fraction and flash volume against stroke).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scenes"))
sys.path.insert(0, str(ROOT))

import complex_die_forging as cd  # noqa: E402

from warp_sph.columns import with_units  # noqa: E402
from warp_sph.io import read_history, run_wall_s  # noqa: E402
from warp_sph.job import load  # noqa: E402

RUN_NAME = re.compile(r"dx(\d+)um(?:_(\w+))?")  # a run folder: spacing in micrometres, optional variant tag
STROKE = load(cd.JOB).dies[1].motion.stroke  # [m] the hub dies close at 16.665 mm
STROKES = tuple(STROKE * f for f in cd.STROKE_SHARES)  # [m] 4.17, 8.33, 12.50, 16.665 mm


def run_dir(out: Path, dx: float) -> Path:
    """The folder of the run at spacing dx [m]."""
    return out / f"dx{round(dx * 1e6)}um"


def run(args: argparse.Namespace) -> None:
    """Run the scene at each --dx, one after the other (a failed run does not stop the others)."""
    for dx in args.dx:
        out = run_dir(args.out, dx)
        cmd = [sys.executable, str(ROOT / "scenes" / "complex_die_forging.py"), "--device", args.device]
        cmd += ["--dx", f"{dx:.6e}", "--time-scale", str(args.time_scale), "--mu", str(args.mu), "--out", str(out)]
        cmd += ["--frames", str(args.frames), "--quiet"]
        if args.resume and (out / "checkpoint.npz").is_file():
            cmd.append("--resume")
        print(" ".join(cmd), flush=True)
        subprocess.run(cmd, check=False)


def _at(h: dict[str, np.ndarray], key: str, s: float, scale: float = 1.0) -> float:
    """``key`` x scale at stroke s [m], NaN where the run did not get there."""
    st = h["stroke_m"]
    return float(np.interp(s, st, h[key])) * scale if st[-1] >= s * (1 - 1e-4) else math.nan


def table(args: argparse.Namespace) -> None:
    """Tabulate every OUT/dx<um>um[_TAG] run into OUT/complex_die_study.csv and plot OUT/complex_die_study.png
    (TAG, e.g. ``one_plane``, names a variant of the same spacing in the table and the legend)."""
    runs = sorted((p for p in args.out.glob("dx*um*") if RUN_NAME.fullmatch(p.name) and (p / "history.csv").is_file()),
                  key=lambda p: (-int(RUN_NAME.fullmatch(p.name)[1]), p.name))  # fmt: skip
    rows, curves = [], []
    for d in runs:
        h = with_units(read_history(d / "history.csv"))
        um, tag = RUN_NAME.fullmatch(d.name).groups()
        dx = 1e-6 * int(um)
        row: dict[str, object] = {"case": d.name, "dx_mm": 1e3 * dx}
        summary = d / "summary.json"
        if summary.is_file():
            s = json.loads(summary.read_text())
            row.update({"particles": s.get("particles"), "steps": s.get("steps"),
                        "wall_s": round(run_wall_s(s), 1), "device": s.get("device"), "status": s.get("status"),
                        "time_scale": s.get("time_scale"), "mu": s.get("mu")})  # fmt: skip
        row["final_stroke_mm"] = 1e3 * float(h["stroke_m"][-1])
        for s_mm, s in zip((f"{1e3 * v:.2f}" for v in STROKES), STROKES, strict=True):
            row[f"force_MN_at_{s_mm}mm"] = _at(h, "force_top_N", s, 1e-6)
        for s_mm, s in zip((f"{1e3 * v:.2f}" for v in STROKES), STROKES, strict=True):
            row[f"fill_at_{s_mm}mm"] = _at(h, "fill_hub", s)
        row["final_flash_mm3"] = 1e9 * float(h["flash_hub_m3"][-1])
        row["final_fill_fraction"] = float(h["fill_hub"][-1])
        row["min_neighbours"] = float(np.nanmin(h["min_neighbours"]))
        row["max_cond_L"] = float(np.nanmax(h["max_cond_L"]))
        row["min_spacing_over_dx"] = float(np.nanmin(h["min_spacing_m"]) / dx)
        row["max_penetration_over_dx"] = float(h["max_penetration_m"].max() / dx)
        row["final_energy_balance_error"] = float(h["energy_balance_error"][-1])
        touched = h["top_contacts"] > 0
        after = h["stroke_m"] > (h["stroke_m"][np.argmax(touched)] + 1e-3 if touched.any() else np.inf)
        row["max_ke_over_ie_after_contact"] = float(h["ke_over_ie"][after].max()) if after.any() else math.nan
        row["max_volume_change"] = float(np.abs(h["total_volume_m3"] / h["total_volume_m3"][0] - 1).max())
        rows.append(row)
        curves.append((f"dx = {1e3 * dx:g} mm" + (f" ({tag.replace('_', ' ')})" if tag else ""), dx, h))
    if not rows:
        print(f"no runs with a history.csv under {args.out}")
        return
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with (args.out / "complex_die_study.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a4, a2) = plt.subplots(1, 3, figsize=(15, 4.2))
    a3 = a2.twinx()
    for k, (name, _, h) in enumerate(curves):
        s = 1e3 * h["stroke_m"]
        a1.plot(s, 1e-6 * h["force_top_N"], f"C{k}-", label=name)
        a4.semilogy(s, 1e-6 * h["force_top_N"], f"C{k}-", label=name)
        a2.plot(s, h["fill_hub"], f"C{k}-", label=f"fill, {name}")
        a3.plot(s, 1e9 * h["flash_hub_m3"], f"C{k}--", label=f"flash, {name}")
    for s in STROKES:
        a1.axvline(1e3 * s, color="0.8", lw=0.6)
    a1.set_xlabel("stroke [mm]")
    a1.set_ylabel("top-die force, full part [MN]")
    a4.set_xlim(14.0, 1e3 * STROKE)
    a4.set_ylim(1.5, 30.0)
    a4.set_xlabel("stroke [mm]")
    a4.set_ylabel("top-die force near closure [MN] (log)")
    a4.grid(alpha=0.3, which="both")
    a4.legend(fontsize=8)
    a2.set_xlabel("stroke [mm]")
    a2.set_ylabel("fill fraction of the space between the dies [-]")
    a2.set_ylim(0, 1.05)
    a3.set_ylabel("flash volume, full part [mm^3] (dashed)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a1.legend(fontsize=8)
    h2, l2 = a2.get_legend_handles_labels()
    h3, l3 = a3.get_legend_handles_labels()
    a2.legend(h2 + h3, l2 + l3, fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out / "complex_die_study.png", dpi=120)
    plt.close(fig)
    for r in rows:
        print(r)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=["run", "table"])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--dx", type=float, nargs="+", default=[1e-3, 5e-4], help="particle spacings [m]")
    ap.add_argument("--time-scale", type=float, default=100.0, help="die speed = 166.65 mm/s x this")
    ap.add_argument("--mu", type=float, default=0.1, help="Coulomb friction coefficient on both dies")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--resume", action="store_true", help="continue runs that left a checkpoint")
    ap.add_argument("--out", type=Path, default=Path("results/complex_die"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    run(args) if args.action == "run" else table(args)


if __name__ == "__main__":
    main()
