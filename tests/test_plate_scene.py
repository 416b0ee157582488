"""Issue 4, test 3: the plate-forging scene at a coarse resolution completes its full stroke."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))

import plate_forging  # noqa: E402


def test_coarse_plate_forging_full_stroke(tmp_path):
    """Ghost dies (full kernel support at the faces), mu = 0.1, dx = 6.4 mm (5 layers), time scale 70: 269 s on one
    core of an AMD EPYC (session 27; time scale 50: 457 s there, beside another run). Measured there: KE/IE at most
    2.6% after 1 mm at time scale 70 (1.3% at 50, 6.4% at 100), the force at 20 mm 61.98 MN (61.87 at 50: +0.2%)."""
    dx = 6.4e-3
    args = plate_forging.parser().parse_args(
        ["--dx", str(dx), "--time-scale", "70", "--ghost-dies", "--out", str(tmp_path), "--frames", "2", "--quiet"]
    )
    sim, end_time, row = plate_forging.build(args)
    hist = plate_forging.run_scene(sim, tmp_path, end_time, row, plate_forging.COLUMNS, frames=2, quiet=True)
    assert hist["stroke"][-1] > 0.0199, "the full 20 mm stroke"
    after_yield = hist["stroke"] > 1e-3
    # after the start-up (the die reaches its speed over the first 0.8 mm) the load rises steadily
    # (means over 1 mm windows of stroke: the instantaneous load rings with the elastic wave through the height)
    centres = np.arange(2.5e-3, 19.6e-3, 1e-3)
    samples = np.array([hist["die_force"][np.abs(hist["stroke"] - c) <= 0.5e-3].mean() for c in centres])
    assert np.all(np.diff(samples) > 0), f"die force not monotone after yield: {np.round(samples / 1e6, 2)} MN"
    z = sim.state.X.numpy()[:, 2]
    top_face = sim.die_points[1][2]
    assert z.min() >= sim.die_points[0][2] and z.max() <= top_face, "no particle inside a die"
    assert hist["ke_over_ie"][after_yield].max() < 0.05, "quasi-static at this time scale"
    # the force lies between the frictionless solution and the sticking slab estimate (full disc)
    f20 = hist["die_force"][-1]
    assert 26.0e6 < f20 < 139e6, f"die force at 20 mm {f20 / 1e6:.1f} MN"
