"""Issue 3, test 3: the necking scene at a coarse resolution on the CPU forms its neck at the mid-plane."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))

import necking_bar  # noqa: E402


def test_coarse_necking_bar_necks_at_the_mid_plane(tmp_path):
    dx = 1.6e-3  # 4 particles across the radius
    args = necking_bar.parser().parse_args(
        [
            "--dx",
            str(dx),
            "--time-scale",
            "10",
            "--stroke",
            "4.5e-3",
            "--out",
            str(tmp_path),
            "--frames",
            "2",
            "--quiet",
        ]
    )
    sim, end_time, row = necking_bar.build(args)
    hist = necking_bar.run_scene(sim, tmp_path, end_time, row, necking_bar.COLUMNS, frames=2, quiet=True)
    z, r = necking_bar.radius_profile(sim)
    z_ref = np.unique(sim.scene.body.positions[:, 2])[: len(z)]  # layer heights before deformation
    k = int(np.argmin(r))
    assert z_ref[k] < dx, f"minimum radius in the layer at z0 = {z_ref[k] * 1e3:.2f} mm, not at the mid-plane"
    r_mid, r_end = r[0] / necking_bar.R0, r[-1] / necking_bar.R0
    assert r_mid < 0.85 and r_end > 0.9, f"no neck: r/r0 = {r_mid:.3f} at the middle, {r_end:.3f} near the end"
    # the force passed its maximum (about 77 kN, VALIDATION.md §A) and is falling as the neck grows
    peak = hist["force"].max()
    assert 70e3 < peak < 85e3, f"peak force {peak / 1e3:.1f} kN"
    assert hist["force"][-1] < 0.95 * peak
    assert (tmp_path / "history.csv").exists() and (tmp_path / "particles.pvd").exists()
