"""Plate forging study (docs/VALIDATION.md §4): tabulate and plot runs of scenes/plate_forging.py.

    python validation/plate_study.py RUN_DIR [RUN_DIR ...] --out docs/plate/plate_study

Each RUN_DIR holds a run's ``history.csv`` and ``summary.json`` (any device, resolution, friction, time
scale). Writes OUT.csv, one row per run: dx [mm], mu, friction factor, time scale, device, reached stroke
[mm], the die force at the end of the stroke [MN] beside the slab-method values of
``scenes/reference/plate_slab.csv`` (the same friction law, frictionless, sticking), the force error
against the reference curve of its friction as the mean over 1 mm of stroke at 2, 4, ..., 18 and 19.5 mm
[%] and its largest magnitude over the stroke from 1 mm on, final bulge radii [mm], the checkerboard
index, the largest KE/IE after 5% of the stroke, the energy balance error over the external work [%],
the friction and upwind shares of the external work [%], particles, steps and wall time [s]; and
OUT.png: force against stroke, one panel per friction, with the slab curves.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from warp_sph.columns import with_units  # noqa: E402
from warp_sph.io import read_history, read_reference_csv, run_wall_s  # noqa: E402

REFERENCE = ROOT / "scenes" / "reference" / "plate_slab.csv"
STATIONS_MM = (2, 4, 6, 8, 10, 12, 14, 16, 18, 19.5)


def reference_column(mu: float, m: float) -> str:
    """The slab curve of a run's friction law: Tresca m, else Coulomb mu capped at sticking."""
    if m > 0:
        return f"F_m{m:.1f}_MN"
    if mu == 0:
        return "F_mu0_MN"
    if np.isinf(mu):
        return "F_m1.0_MN"
    return f"F_mu{mu:g}_MN"


def window_mean(s_mm: np.ndarray, f: np.ndarray, at: float) -> float:
    """Mean of f over the millimetre of stroke centred on ``at`` (the last one: 19-20 mm) [same unit as f]."""
    lo, hi = (19.0, 20.0 + 1e-6) if at > 19 else (at - 0.5, at + 0.5)
    m = (s_mm > lo) & (s_mm <= hi)
    return float(np.mean(f[m])) if m.any() else float("nan")


def analyse(run: Path, ref: dict[str, np.ndarray]) -> dict[str, object]:
    """One row of the table for the run in ``run``."""
    h = with_units(read_history(run / "history.csv"))
    s = json.loads((run / "summary.json").read_text())
    mu, m = float(s.get("mu", 0.0)), float(s.get("friction_factor", 0.0))
    col = reference_column(mu, m)
    s_mm, f_mn = 1e3 * h["stroke_m"], 1e-6 * h["force_top_N"]
    f_ref = np.interp(s_mm, ref["stroke_mm"], ref[col])
    row: dict[str, object] = {
        "run": run.name,
        "dx_mm": 1e3 * s["dx_m"],
        "mu": mu,
        "friction_factor": m,
        "time_scale": s.get("time_scale"),
        "dies": s.get("dies", "contact"),
        "device": s["device"],
        "status": s["status"],
        "stroke_mm": float(s_mm[-1]),
        "F_end_MN": float(f_mn[-1]),
        "F_ref_end_MN": float(f_ref[-1]),
        "F_frictionless_end_MN": float(np.interp(s_mm[-1], ref["stroke_mm"], ref["F_mu0_MN"])),
        "F_sticking_end_MN": float(np.interp(s_mm[-1], ref["stroke_mm"], ref["F_m1.0_MN"])),
        "reference": col,
    }
    for at in STATIONS_MM:
        row[f"err_{at:g}mm_pct"] = 100 * (window_mean(s_mm, f_mn, at) / window_mean(s_mm, f_ref, at) - 1)
    means = [window_mean(s_mm, f_mn, a) / window_mean(s_mm, f_ref, a) - 1 for a in np.arange(1.5, s_mm[-1] - 0.5, 0.5)]
    row["max_abs_err_1mm_mean_pct"] = 100 * float(np.nanmax(np.abs(means))) if means else float("nan")
    w = float(h["external_work_J"][-1])
    row.update(
        bulge_max_radius_mm=1e3 * s.get("final_bulge_max_radius_m", float("nan")),
        face_radius_mm=1e3 * s.get("final_face_radius_m", float("nan")),
        checkerboard_index=s.get("pressure_checkerboard_index"),
        max_ke_over_ie_after_5pct=s.get("max_ke_over_ie_after_5pct_stroke"),
        energy_balance_error_pct=100 * float(h["energy_balance_error"][-1]),  # the history's is relative
        friction_share_pct=100 * float(h["contact_dissipation_J"][-1]) / w if w else float("nan"),
        upwind_share_pct=100 * float(h["numerical_dissipation_J"][-1]) / w if w else float("nan"),
        particles=s["particles"],
        steps=s["steps"],
        wall_s=run_wall_s(s),
    )
    return row


def plot(runs: list[tuple[dict[str, object], dict[str, np.ndarray]]], ref: dict[str, np.ndarray], path: Path) -> None:
    """Force against stroke, one panel per friction law, with the slab curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    laws = sorted({str(r["reference"]) for r, _ in runs}, key=lambda c: ref[c][-1])
    fig, axes = plt.subplots(1, len(laws), figsize=(4.6 * len(laws), 4.0), squeeze=False)
    for ax, law in zip(axes[0], laws, strict=True):
        ax.plot(ref["stroke_mm"], ref["F_mu0_MN"], "k--", lw=1, label="analytic, frictionless")
        if law != "F_mu0_MN":
            ax.plot(ref["stroke_mm"], ref[law], "k-.", lw=1, label=f"slab ({law[2:-3]})")
        ax.plot(ref["stroke_mm"], ref["F_m1.0_MN"], color="0.6", lw=1, label="slab, sticking")
        for r, h in runs:
            if r["reference"] == law:
                lab = f"dx {r['dx_mm']:g} mm, ts {r['time_scale']:g} ({r['device']})"
                if str(r["run"]).endswith("_before_cap"):  # a run without the friction cap at k
                    lab += ", no cap at k"
                ax.plot(1e3 * h["stroke_m"], 1e-6 * h["force_top_N"], lw=1.2, label=lab)
        top = max(1e-6 * h["force_top_N"].max() for r, h in runs if r["reference"] == law)
        ax.set_ylim(0, 1.15 * max(top, ref[law][-1]))
        ax.set_xlabel("stroke [mm]")
        ax.set_ylabel("die force, full disc [MN]")
        ax.set_title(law[2:-3].replace("mu", "mu = ").replace("m1.0", "sticking"))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", type=Path, help="run folders of scenes/plate_forging.py")
    p.add_argument("--out", type=Path, required=True, help="output path without suffix (OUT.csv, OUT.png)")
    args = p.parse_args(argv)
    for r in args.runs:
        if not (r / "history.csv").is_file() or not (r / "summary.json").is_file():
            p.error(f"'{r}' holds no history.csv and summary.json of a plate run")
    ref = read_reference_csv(REFERENCE)
    runs = [(analyse(r, ref), with_units(read_history(r / "history.csv"))) for r in args.runs]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(runs[0][0]))
        w.writeheader()
        for r, _ in runs:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    plot(runs, ref, args.out.with_suffix(".png"))
    for r, _ in runs:
        errs = " ".join(f"{r[f'err_{a:g}mm_pct']:+.1f}" for a in STATIONS_MM)
        end = f"F(end) {r['F_end_MN']:.2f} MN ({r['reference']} {r['F_ref_end_MN']:.2f})"
        print(f"{r['run']}: {end}; 1-mm means [%] {errs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
