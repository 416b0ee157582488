"""Issue 4, test 3: the plate-forging scene at a coarse resolution completes its full stroke."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))

import plate_forging  # noqa: E402


@pytest.mark.slow  # about 6 minutes on one CPU core; at dx = 8 mm (4 layers) the load dips at 10-13 mm
def test_coarse_plate_forging_full_stroke(tmp_path):
    dx = 5e-3
    args = plate_forging.parser().parse_args(
        ["--dx", str(dx), "--time-scale", "100", "--out", str(tmp_path), "--frames", "2", "--quiet"]
    )
    sim, end_time, row = plate_forging.build(args)
    hist = plate_forging.run_scene(sim, tmp_path, end_time, row, plate_forging.COLUMNS, frames=2, quiet=True)
    assert hist["stroke"][-1] > 0.0199, "the full 20 mm stroke"
    after_yield = hist["stroke"] > 1e-3
    # after the start-up (the die reaches its speed over the first 0.8 mm) the load rises steadily
    samples = np.interp(np.arange(2e-3, 20.01e-3, 1e-3), hist["stroke"], hist["die_force"])
    assert np.all(np.diff(samples) > 0), f"die force not monotone after yield: {np.round(samples / 1e6, 2)} MN"
    z = sim.state.X.numpy()[:, 2]
    top_face = sim.die_points[1][2]
    assert z.min() >= sim.die_points[0][2] and z.max() <= top_face, "no particle inside a die"
    assert hist["ke_over_ie"][after_yield].max() < 0.05, "quasi-static at this time scale"
    # the force lies between the frictionless solution and the sticking slab estimate (full disc)
    f20 = hist["die_force"][-1]
    assert 26.0e6 < f20 < 139e6, f"die force at 20 mm {f20 / 1e6:.1f} MN"
