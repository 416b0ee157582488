"""How well can particle layers measure a neck? (docs/VALIDATION.md §3.5)

The FE reference reports the radius of the section *on* the mid-plane. A particle model knows the
volume of each particle layer, and a layer of reference thickness dZ covers, once the bar has
necked, a stretch of the current axis over which the section varies. This script takes exact,
smooth necks (no simulation), lays particle layers of reference thickness dZ = r0 / N on them and
applies the two estimators of ``scenes/necking_bar.py``:

- ``layer``: the first layer's mean section, its volume over its current thickness (``neck_radius``);
- ``stretch``: the section from the axial stretch on the mid-plane (``neck_radius_stretch``).

The necks: section A(z) = A_min + (A_0 - A_min) (1 - exp(-(z / l)^2)) in the current configuration
(r0 = 1, A_0 = pi), the material mapped to it by volume (A_0 dZ = A dz, isochoric), for the neck
radii of the FE reference at 5, 6 and 7 mm (0.670, 0.507, 0.303 r0) and half-widths l = 0.6, 1.0,
1.5 r0. ``core_dZ_over_r0`` is the reference thickness of the material whose section is within 10%
of the minimum: what a layer must be thinner than to see the minimum.

    python validation/neck_sampling.py --out docs/necking/neck_sampling
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))

from necking_bar import midplane_radius  # noqa: E402

NECK_RADII = (0.670, 0.507, 0.303)  # r/r0 of the FE reference at u = 5, 6, 7 mm
HALF_WIDTHS = (0.6, 1.0, 1.5)  # l / r0
RESOLUTIONS = (8, 12, 16, 24, 32, 48, 64)  # particles across the radius (dZ = r0 / N)


def reference_map(r_min: float, half_width: float) -> tuple[np.ndarray, np.ndarray, callable]:
    """Current heights z, their reference heights Z(z) (r0 = 1) and the section A(z) of one neck."""
    a0, a_min = math.pi, math.pi * r_min**2

    def area(z: np.ndarray) -> np.ndarray:
        return a_min + (a0 - a_min) * (1.0 - np.exp(-((z / half_width) ** 2)))

    z = np.linspace(0.0, 12.0 * half_width, 400_001)
    seg = 0.5 * (area(z[1:]) + area(z[:-1])) * np.diff(z)
    return z, np.concatenate([[0.0], np.cumsum(seg)]) / a0, area


def sample(r_min: float, half_width: float, n: int) -> dict[str, float]:
    """The two estimates for one neck sampled by layers of reference thickness r0 / n."""
    z, Z, area = reference_map(r_min, half_width)
    dZ = 1.0 / n
    z_ref = dZ * np.array([0.5, 1.5])
    z_now = np.interp(z_ref, Z, z)
    vol = np.full(2, math.pi * dZ)  # isochoric: every layer keeps the volume A_0 dZ of the full section
    quarter = vol / 4.0
    layer = math.sqrt(4.0 * quarter[0] / (2.0 * z_now[0]) / math.pi)
    core = np.interp(np.interp(1.1 * math.pi * r_min**2, area(z), z), z, Z)  # area(z) increases with z
    return {
        "r_min": r_min,
        "half_width_over_r0": half_width,
        "particles_across_radius": n,
        "layer": layer,
        "stretch": midplane_radius(z_ref, z_now, quarter),
        "layer_error": layer / r_min - 1.0,
        "stretch_error": midplane_radius(z_ref, z_now, quarter) / r_min - 1.0,
        "core_dZ_over_r0": float(core),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("docs/necking/neck_sampling"), help="CSV and PNG path stem")
    args = p.parse_args(argv)
    rows = [sample(r, w, n) for r in NECK_RADII for w in HALF_WIDTHS for n in RESOLUTIONS]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(NECK_RADII), figsize=(13, 4), sharey=True)
    for ax, r in zip(axes, NECK_RADII, strict=True):
        for k, hw in enumerate(HALF_WIDTHS):
            sel = [q for q in rows if q["r_min"] == r and q["half_width_over_r0"] == hw]
            n = [q["particles_across_radius"] for q in sel]
            ax.plot(n, [100 * q["layer_error"] for q in sel], f"C{k}-o", ms=3, label=f"layer mean, l = {hw} r0")
            ax.plot(n, [100 * q["stretch_error"] for q in sel], f"C{k}--s", ms=3, label=f"stretch, l = {hw} r0")
        ax.axhline(3.0, color="k", lw=0.8, ls=":")
        ax.set_xscale("log", base=2)
        ax.set_xticks(RESOLUTIONS, [str(n) for n in RESOLUTIONS])
        ax.set_title(f"exact neck r_min = {r} r0")
        ax.set_xlabel("particles across the radius N (dZ = r0 / N)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("measured / true neck radius - 1 [%]")
    axes[-1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out.with_suffix(".png"), dpi=110)
    for q in rows:
        if q["half_width_over_r0"] == 1.0:
            print(
                f"r_min {q['r_min']:.3f} N {q['particles_across_radius']:3d}: layer {100 * q['layer_error']:+6.2f}% "
                f"stretch {100 * q['stretch_error']:+6.2f}%  core dZ {q['core_dZ_over_r0']:.3f} r0"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
