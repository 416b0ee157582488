"""Necking-bar resolution study (docs/VALIDATION.md §3): run the scene at several dx, then tabulate.

    python validation/necking_study.py run --device cuda:0 --radius-counts 8 12 16 --out results/necking
    python validation/necking_study.py table --out results/necking     # CSV + plot from the runs

Writes OUT/necking_study.csv (one row per resolution: r/r0 at u = 2, 4, 5, 6, 7 mm, peak force
and where it occurs, with the FE reference in the first row; where the history has them, the upwind
dissipation over the plastic work put in between 4-5, 5-6 and 6-7 mm; the force's error against FE at 6, 6.5 and 7 mm),
OUT/necking_study.png, and
OUT/necking_acceptance.csv: the acceptance criteria for every family of three or more runs to 7 mm (the same time
scale and mid-plane grading at several particle counts across r0; and the same time scale and count at several
gradings): the finest member's error at 7 mm (within 3%?) and over the curve (within 5%?), and whether its two
finest members are closer at 7 mm than its two coarsest.

    python validation/necking_study.py compare --pairs A.csv B.csv [C.csv D.csv ...] --out DIR

compares histories of one run made on two devices (or by two versions of the code) pair by pair, at the steps both
wrote: OUT/necking_devices.csv gets, for each pair, the rows compared, the last common step, and per column the largest
difference relative to that column's largest magnitude (0 where every common row is bitwise the same).
"""

from __future__ import annotations

import argparse
import csv
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scenes"))
sys.path.insert(0, str(ROOT))

import necking_bar  # noqa: E402

from warp_sph.columns import with_units  # noqa: E402
from warp_sph.io import read_history, run_wall_s  # noqa: E402

U_MM = (2.0, 4.0, 5.0, 6.0, 7.0)


def run(args: argparse.Namespace) -> None:
    for n in args.radius_counts:
        dx = necking_bar.R0 / n
        out = args.out / f"n{n}"
        cmd = [sys.executable, str(ROOT / "scenes" / "necking_bar.py"), "--device", args.device]
        cmd += ["--dx", f"{dx:.6e}", "--time-scale", str(args.time_scale), "--out", str(out)]
        cmd += ["--frames", str(args.frames), "--quiet"]
        print(" ".join(cmd), flush=True)
        subprocess.run(cmd, check=False)


def row_of(label: str, u_mm: np.ndarray, r_ratio: np.ndarray, force_kn: np.ndarray, extra: dict) -> dict:
    k = int(np.argmax(force_kn))
    row = {"case": label, **extra}
    for u in U_MM:
        row[f"r_over_r0_at_{u:g}mm"] = float(np.interp(u, u_mm, r_ratio)) if u_mm.max() >= u - 1e-9 else np.nan
    row["peak_force_kN"] = float(force_kn[k])
    row["peak_at_mm"] = float(u_mm[k])
    return row


def family_checks(rows: list[dict]) -> list[dict]:
    """The acceptance criteria (7 mm within 3% of FE, the curve within 5%, the two finest closer than the two
    coarsest) for each family in ``rows`` (rows of :func:`table` with r/r0 at 7 mm): runs of one time scale and
    grading ordered by particles across r0 ("across"), and runs of one time scale and particle count ordered by
    layers per r0 at the mid-plane ("layers"); families of fewer than three members are skipped."""
    done = [r for r in rows if "particles_across_radius" in r and np.isfinite(r.get("r_over_r0_at_7mm", np.nan))]
    fe = next(r for r in rows if r["case"] == "FE reference")["r_over_r0_at_7mm"]
    groups: dict[tuple, list[dict]] = {}
    for r in done:
        tag = r.get("tag", "")
        groups.setdefault(("across", r["time_scale"], r["midplane_refinement"], tag), []).append(r)
        groups.setdefault(("layers", r["time_scale"], r["particles_across_radius"], tag), []).append(r)
    out = []
    for (kind, ts, fixed, tag), members in groups.items():
        key = "particles_across_radius" if kind == "across" else "layers_per_r0_at_midplane"
        members = sorted(members, key=lambda r: r[key])
        if len({r[key] for r in members}) < 3:
            continue
        r7 = [r["r_over_r0_at_7mm"] for r in members]
        finest = members[-1]
        err7 = r7[-1] / fe - 1.0
        coarse, fine = abs(r7[1] - r7[0]), abs(r7[-1] - r7[-2])
        out.append({
            "family": f"{kind}: time scale {ts:g}, " + (f"ratio {fixed:g}" if kind == "across" else f"r0/{fixed}")
            + (f", {tag}" if tag else ""),
            "members": " / ".join(f"{r[key]:g}" for r in members),
            "r_over_r0_at_7mm": " / ".join(f"{v:.4f}" for v in r7),
            "finest": finest["case"],
            "finest_error_at_7mm": err7,
            "finest_max_curve_error": finest["max_curve_error"],
            "coarsest_pair_difference": coarse,
            "finest_pair_difference": fine,
            "seven_mm_within_3pct": abs(err7) <= 0.03,
            "curve_within_5pct": finest["max_curve_error"] <= 0.05,
            "finest_pair_closer": fine < coarse,
        })  # fmt: skip
    return out


def table(args: argparse.Namespace) -> None:
    ref = necking_bar.read_reference(necking_bar.REFERENCE)
    rows = [row_of("FE reference", ref["end_displacement_mm"], ref["r_over_r0"], ref["force_kN"], {"dx_mm": 0})]
    curves = []
    # folders n<N> (the run action's), n<N>_ts<S> (a time scale S of other runs), n<N>_ts<S>_graded<R> (layers R dx
    # apart near the mid-plane: --midplane-refinement R), each optionally followed by _<TAG> (other options, e.g.
    # paper_clamped for --material paper; the tag goes into the label, and families are of one tag)
    runs = {}
    for p in args.out.iterdir():
        m = re.fullmatch(r"n(\d+)(?:_ts([\d.]+))?(?:_graded([\d.]+))?(?:_([A-Za-z]\w*))?", p.name)
        if p.is_dir() and m and (p / "history.csv").exists():
            ts = float(m.group(2)) if m.group(2) else None
            runs[p] = (ts, int(m.group(1)), float(m.group(3) or 1.0), m.group(4) or "")
    key = lambda kv: (kv[1][3], -(kv[1][0] or 0), -kv[1][2], kv[1][1])  # noqa: E731
    for d, (ts, n, ratio, tag) in sorted(runs.items(), key=key):
        h = with_units(read_history(d / "history.csv"))
        u, r, f = 1e3 * h["end_displacement_m"], h["neck_radius_m"] / necking_bar.R0, 1e-3 * h["force_N"]
        extra = {"dx_mm": 1e3 * necking_bar.R0 / n, "particles_across_radius": n, "time_scale": ts,
                 "midplane_refinement": ratio, "layers_per_r0_at_midplane": round(n / ratio, 3)}  # fmt: skip
        summary = d / "summary.json"
        if summary.exists():
            import json

            s = json.loads(summary.read_text())
            extra.update({"particles": s.get("particles"), "wall_s": round(run_wall_s(s), 1),
                          "device": s.get("device"), "status": s.get("status")})  # fmt: skip
        if "neck_radius_stretch_m" in h:  # the section on the mid-plane from the axial stretch
            rs = h["neck_radius_stretch_m"] / necking_bar.R0
            for U in (6.0, 7.0):
                if u[-1] >= U - 1e-9:
                    extra[f"r_over_r0_stretch_at_{U:g}mm"] = float(np.interp(U, u, rs))
        if "numerical_dissipation_J" in h:  # the upwind terms' share of the plastic work put in over each millimetre
            for a, b in ((4.0, 5.0), (5.0, 6.0), (6.0, 7.0)):
                if u[-1] >= b - 5e-3:  # a history thinned to every n-th row may stop a few um short of 7 mm
                    dn, dw = (np.interp([a, b], u, h[k]) for k in ("numerical_dissipation_J", "plastic_work_J"))
                    extra[f"upwind_over_plastic_work_{a:g}_{b:g}mm"] = float((dn[1] - dn[0]) / (dw[1] - dw[0]))
        for U in (6.0, 6.5, 7.0):  # the force against FE's as the neck thins (a thinned history may stop um short)
            if u[-1] >= U - 5e-3:
                fe_f = np.interp(U, ref["end_displacement_mm"], ref["force_kN"])
                extra[f"force_error_at_{U:g}mm"] = float(np.interp(U, u, f) / fe_f - 1.0)
        ref_r = np.interp(u, ref["end_displacement_mm"], ref["r_over_r0"])
        extra["max_curve_error"] = float(np.max(np.abs(r - ref_r) / ref_r))
        label = f"r0/{n}" + (f", time scale {ts:g}" if ts is not None else "")
        if ratio != 1.0:
            label += f", layers r0/{n / ratio:g} at the mid-plane"
        if tag:
            label += f", {tag.replace('_', ', ')}"
            extra["tag"] = tag
        rows.append(row_of(label, u, r, f, extra))
        curves.append((label, u, r, f))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with (args.out / "necking_study.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    checks = family_checks(rows)
    if checks:
        with (args.out / "necking_acceptance.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(checks[0]))
            w.writeheader()
            w.writerows(checks)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    a1.plot(ref["end_displacement_mm"], ref["r_over_r0"], "k--", label="FE reference")
    a2.plot(ref["end_displacement_mm"], ref["force_kN"], "k--", label="FE reference")
    for label, u, r, f in curves:
        a1.plot(u, r, label=f"warp-sph, {label}")
        a2.plot(u, f, label=f"warp-sph, {label}")
    a1.set_xlabel("end displacement u [mm]")
    a1.set_ylabel("r / r0 at the neck")
    a2.set_xlabel("end displacement u [mm]")
    a2.set_ylabel("force of the whole bar [kN]")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out / "necking_study.png", dpi=120)
    for r in rows:
        print(r)
    for c in checks:
        print(c)


COMPARED = ("time_s", "end_displacement_m", "neck_radius_m", "force_N", "plastic_work_J", "kinetic_energy_J")


def compare(args: argparse.Namespace) -> None:
    """Histories ``args.pairs`` (A B [C D ...]) of one run from two devices or code versions, pair by pair, at the
    steps both hold: per column of :data:`COMPARED` the largest difference relative to the column's largest
    magnitude in A (dimensionless), written to ``args.out/necking_devices.csv``; bad input refused before any work."""
    if not args.pairs or len(args.pairs) % 2:
        raise SystemExit(f"compare: --pairs takes histories two by two (A B [C D ...]); got {len(args.pairs or [])}")
    missing = [str(p) for p in args.pairs if not p.is_file()]
    if missing:
        raise SystemExit("compare: no such history file: " + ", ".join(missing))
    rows = []
    for a, b in zip(args.pairs[::2], args.pairs[1::2], strict=True):
        ha, hb = with_units(read_history(a)), with_units(read_history(b))
        common, ia, ib = np.intersect1d(ha["step"], hb["step"], return_indices=True)
        if common.size == 0:
            raise SystemExit(f"compare: {a} and {b} have no step in common")
        row = {"a": Path(a).name, "b": Path(b).name, "rows_compared": int(common.size), "last_step": int(common[-1]),
               "end_displacement_mm_at_last": 1e3 * float(ha["end_displacement_m"][ia[-1]])}  # fmt: skip
        for c in COMPARED:
            scale = float(np.max(np.abs(ha[c][ia]))) or 1.0
            row[f"max_rel_diff_{c}"] = float(np.max(np.abs(ha[c][ia] - hb[c][ib]))) / scale
        rows.append(row)
        print(row)
    with (args.out / "necking_devices.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=["run", "table", "compare"])
    ap.add_argument("--pairs", nargs="+", type=Path, help="compare: history CSVs, two by two")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--radius-counts", type=int, nargs="+", default=[8, 12, 16], help="particles across r0")
    ap.add_argument("--time-scale", type=float, default=10.0, help="pulling speed = 1 m/s x this")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--out", type=Path, default=Path("results/necking"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    {"run": run, "table": table, "compare": compare}[args.action](args)


if __name__ == "__main__":
    main()
