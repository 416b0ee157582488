"""The hot upsetting against its CalculiX reference (docs/VALIDATION.md §8): force against reduction, temperatures
on the axis and the mid-plane, and the barrel radius at the end, for SPH runs at several spacings.

    warp-sph run scenes/hot_upsetting.toml --dx DX --time-scale 40 --mass-scaling 100 \\
        --set material.flow_stress=table --set material.flow_table=materials/c45_hot_flow_stress_1_per_s.csv \\
        --out results/hot_DX          (for each DX: 3e-3, 2e-3, 1.5e-3; 1.25e-3, 1e-3; 22.5e-3/23, 7.5e-4)
    python validation/hot_upsetting_study.py results/hot_3e-3 results/hot_2e-3 results/hot_1.5e-3 \
        --out docs/hot_upsetting

The FE model (python -m warp_sph.tools.hot_upsetting_fe) uses the table's column at 1/s as a rate-independent flow
stress, hence the runs' table; it has no friction heat, which the SPH runs keep (half of it, the case's share:
the top face sticks, so it is small). Writes hot_upsetting.csv (one row per run: final force, centre, skin and side
temperatures against FE at the same points, the force's deviation over the stroke, the barrel radius against
FE's by the same material point and by the surface) and hot_upsetting_force.png,
hot_upsetting_temperatures.png.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from warp_sph.io import read_history  # noqa: E402

REFERENCE = Path(__file__).resolve().parents[1] / "scenes" / "reference"
HALF_HEIGHT = 0.0225  # [m] the model's height above the mid-plane at the start
RADIUS = 0.015  # [m] of the billet at the start
STROKE = 0.01125  # [m] of the top die (half the total reduction)


def read_fe() -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The FE force history and its final profiles (axis, mid-plane, top face)."""
    text = [ln for ln in (REFERENCE / "hot_upsetting_fe.csv").read_text().splitlines() if not ln.startswith("#")]
    hist = np.genfromtxt(text, delimiter=",", names=True)
    rows = list(csv.DictReader(ln for ln in (REFERENCE / "hot_upsetting_fe_profiles.csv").open() if ln[0] != "#"))
    lines: dict[str, list] = {}
    for r in rows:
        lines.setdefault(r["line"], []).append((float(r["r_m"]), float(r["z_m"]), float(r["T_C"])))
    return {k: hist[k] for k in hist.dtype.names}, {k: np.array(v) for k, v in lines.items()}


def last_frame(run: Path) -> dict[str, np.ndarray]:
    """Positions [m], where the particles were made [m] and temperatures [C] of the run's last frame."""
    import meshio

    pvd = (run / "particles.pvd").read_text()
    name = pvd.strip().split('file="')[-1].split('"')[0]
    mesh = meshio.read(run / name)
    x = np.asarray(mesh.points, dtype=float)
    made = x - np.asarray(mesh.point_data["displacement_m"], dtype=float)
    return {"x": x, "X0": made, "T": np.asarray(mesh.point_data["temperature_C"], float)}


def fe_radius_of_material_point(r0: float, fe_mid: np.ndarray) -> float:
    """Final radius [m] of the FE's mid-plane material point that started at radius r0 [m]: the mid-plane nodes,
    in their mesh order, start evenly spaced on [0, R] (the mesh is uniform), so their final radii interpolated at
    r0 give it."""
    start = np.linspace(0.0, RADIUS, len(fe_mid))
    return float(np.interp(r0, start, fe_mid[:, 0]))


def force_deviation(hist: dict[str, np.ndarray], fe: dict[str, np.ndarray]) -> np.ndarray:
    """Relative deviation of the SPH force from FE's at the same reduction, over 5-50% reduction [-]."""
    red = hist["stroke_m"] / HALF_HEIGHT
    band = (red >= 0.05) & (red <= 0.5)
    fe_force = np.interp(red[band], fe["stroke_m"] / (2 * HALF_HEIGHT), fe["force_N"])
    return hist["force_top_N"][band] / fe_force - 1.0


def measure(run: Path, fe: dict[str, np.ndarray], fe_lines: dict[str, np.ndarray]) -> dict[str, float]:
    """The run's final values, the FE temperatures at its particles' positions, the force's deviation from FE over
    the stroke, and the barrel two ways: the outermost mid-plane particle's radius against the FE radius of the
    material point that started where that particle did (like for like), and that radius plus half a spacing
    against the FE surface (an upper estimate of the SPH surface)."""
    hist = read_history(run / "history.csv")
    summary = json.loads((run / "summary.json").read_text())
    frame = last_frame(run)
    x, T, X0 = frame["x"], frame["T"], frame["X0"]
    dx = float(summary["dx_m"])
    r = np.hypot(x[:, 0], x[:, 1])
    axis = r < 0.75 * dx * np.sqrt(2.0)
    centre = np.argmin(np.linalg.norm(x, axis=1))  # nearest the centre of the billet (on the mid-plane layer)
    skin = np.argmax(np.where(axis, x[:, 2], -np.inf))
    mid = x[:, 2] < dx
    side = np.argmax(np.where(mid, r, -np.inf))
    fe_axis = fe_lines["axis"][np.argsort(fe_lines["axis"][:, 1])]
    fe_mid = fe_lines["mid_plane"][np.argsort(fe_lines["mid_plane"][:, 0])]
    dev = force_deviation(hist, fe)
    side_r0 = float(np.hypot(X0[side, 0], X0[side, 1]))
    return {
        "dx_m": dx,
        "particles": summary["particles"],
        "force_N": float(hist["force_top_N"][-1]),
        "reduction": 2 * float(hist["stroke_m"][-1]) / (2 * HALF_HEIGHT),
        "centre_r_m": float(r[centre]),
        "centre_C": float(T[centre]),
        "centre_fe_C": float(np.interp(r[centre], fe_mid[:, 0], fe_mid[:, 2])),
        "skin_z_m": float(x[skin, 2]),
        "skin_C": float(T[skin]),
        "skin_fe_C": float(np.interp(x[skin, 2], fe_axis[:, 1], fe_axis[:, 2])),
        "side_r_m": float(r[side]),
        "side_C": float(T[side]),
        "side_fe_C": float(np.interp(r[side], fe_mid[:, 0], fe_mid[:, 2])),
        "force_deviation_max": float(dev.max()),
        "force_deviation_min": float(dev.min()),
        "force_deviation_mean": float(dev.mean()),
        "side_r0_m": side_r0,
        "side_fe_r_m": fe_radius_of_material_point(side_r0, fe_mid),
        "barrel_radius_m": float(r[mid].max() + 0.5 * dx),
        "heat_balance_error": float(hist["heat_balance_error"][-1]),
        "ke_over_ie_max": float(np.max(hist["ke_over_ie"][len(hist["ke_over_ie"]) // 10 :])),
        "wall_s": float(summary["wall_s"]),
        "device": summary["device"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", type=Path, nargs="+", help="output folders of hot_upsetting runs")
    ap.add_argument("--out", type=Path, default=Path("results/hot_upsetting_study"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    fe, lines = read_fe()
    fe_final = {k: float(v[-1]) for k, v in fe.items()}
    rows = [measure(run, fe, lines) for run in args.runs]
    with (args.out / "hot_upsetting.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[*rows[0], "force_fe_N", "barrel_radius_fe_m"])
        w.writeheader()
        for row in rows:
            w.writerow({**row, "force_fe_N": fe_final["force_N"], "barrel_radius_fe_m": fe_final["barrel_radius_m"]})
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(100 * fe["stroke_m"] / (2 * HALF_HEIGHT), 1e-3 * fe["force_N"], "k-", lw=2, label="CalculiX (axisymmetric)")
    for run, row in zip(args.runs, rows, strict=True):
        h = read_history(run / "history.csv")
        ax.plot(100 * h["stroke_m"] / HALF_HEIGHT, 1e-3 * h["force_top_N"], label=f"SPH dx = {1e3 * row['dx_m']:g} mm")
    ax.set_xlabel("height reduction [%]")
    ax.set_ylabel("die force [kN]")
    ax.set_ylim(0, None)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("hot upsetting of C45, 1100 C billet, 250 C dies", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out / "hot_upsetting_force.png", dpi=110)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.6, 4.0))
    fe_axis = lines["axis"][np.argsort(lines["axis"][:, 1])]
    fe_mid = lines["mid_plane"][np.argsort(lines["mid_plane"][:, 0])]
    a1.plot(1e3 * fe_axis[:, 1], fe_axis[:, 2], "k-", lw=2, label="CalculiX")
    a2.plot(1e3 * fe_mid[:, 0], fe_mid[:, 2], "k-", lw=2, label="CalculiX")
    for run, row in zip(args.runs, rows, strict=True):
        f = last_frame(run)
        x, T, dx = f["x"], f["T"], row["dx_m"]
        r = np.hypot(x[:, 0], x[:, 1])
        on_axis = r < 0.75 * dx * np.sqrt(2.0)
        order = np.argsort(x[on_axis, 2])
        a1.plot(1e3 * x[on_axis, 2][order], T[on_axis][order], "o-", ms=3, label=f"SPH dx = {1e3 * dx:g} mm")
        mid = x[:, 2] < dx
        order = np.argsort(r[mid])
        a2.plot(1e3 * r[mid][order], T[mid][order], "o", ms=3, label=f"SPH dx = {1e3 * dx:g} mm")
    a1.set_xlabel("height above the mid-plane on the axis [mm]")
    a2.set_xlabel("radius on the mid-plane [mm]")
    for a in (a1, a2):
        a.set_ylabel("temperature [C]")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("temperatures at 50% reduction", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out / "hot_upsetting_temperatures.png", dpi=110)
    plt.close(fig)
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
