"""The Taylor bar impact scene at a coarse resolution (3 particles across r0 = 3.2 mm, 240
particles in the quarter, about 5300 steps, 25-30 s on one CPU core), with the scene's defaults (ghost wall,
total-Lagrangian kernel): the bar shortens and mushrooms towards the published final shape, the rear end stays
elastic, and the energy balance holds.

Measured at this resolution: length 22.04 mm, foot radius 6.52 mm, (KE + IE + W_p)/KE0 = 0.898 at 80 us
(upwind terms 9.9% of KE0; the ghost wall dissipates nothing). With the updated-Lagrangian scheme and the
kinematic wall (``--reference-interval 1 --face wall``): 22.28 mm, 6.73 mm, 0.838 (contact 2.0%, upwind 14.2%).
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))

import taylor_bar  # noqa: E402

from warp_sph.errors import InputError  # noqa: E402
from warp_sph.job import run  # noqa: E402


@pytest.fixture(scope="module")
def coarse_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("taylor")
    dx = taylor_bar.R0 / 3
    args = taylor_bar.parser().parse_args(["--dx", repr(dx), "--out", str(out), "--frames", "1", "--quiet"])
    b, job, extra = taylor_bar.build(args)
    _, hist = run(job, out, built=b, extra=extra, extra_columns=taylor_bar.EXTRA, quiet=True)
    return b.sim, hist


def test_bar_shortens_and_mushrooms_towards_the_published_shape(coarse_run):
    sim, hist = coarse_run
    assert hist["time_s"][-1] >= 80e-6 * (1 - 1e-9), "the run reaches 80 us"
    assert abs(hist["length_m"][0] - taylor_bar.L0) < 1e-12 and abs(hist["foot_radius_r0_m"][0] - taylor_bar.R0) < 1e-12
    # published final values (scenes/reference/taylor_published.csv), the least deformed of each
    length_pub = 1e-3 * taylor_bar.published_range("final_length_mm")[1]  # 21.43 mm
    radius_pub = 1e-3 * taylor_bar.published_range("final_foot_radius_mm")[0]  # 7.11 mm
    length, radius = hist["length_m"][-1], hist["foot_radius_m"][-1]
    # the right way by at least half the published change
    assert length < taylor_bar.L0 - 0.5 * (taylor_bar.L0 - length_pub), f"length {1e3 * length:.2f} mm"
    assert radius > taylor_bar.R0 + 0.5 * (radius_pub - taylor_bar.R0), f"foot radius {1e3 * radius:.2f} mm"
    # and not beyond the published shape by more than the coarse-resolution error (measured: length 2.9% long,
    # foot radius 9.8% short)
    length_lo = 1e-3 * taylor_bar.published_range("final_length_mm")[0]
    radius_hi = 1e-3 * taylor_bar.published_range("final_foot_radius_mm")[1]
    assert abs(length - length_lo) < 0.15 * length_lo, f"length {1e3 * length:.2f} mm vs {1e3 * length_lo:.2f} mm"
    assert abs(radius - radius_hi) < 0.15 * radius_hi, f"radius {1e3 * radius:.2f} mm vs {1e3 * radius_hi:.2f} mm"
    # the bar has stopped: at 80 us (published: at rest by about 75 us) little kinetic energy is left
    assert hist["kinetic_energy_J"][-1] < 0.02 * hist["kinetic_energy_J"][0]


def test_plastic_flow_stays_at_the_impact_end(coarse_run):
    sim, _ = coarse_run
    z0 = sim.scene.body.positions[:, 2]
    peeq = sim.fields()["peeq"]
    rear = z0 > 0.8 * taylor_bar.L0
    assert peeq[rear].max() < 0.01, f"PEEQ {peeq[rear].max():.3f} in the rear fifth: it should stay elastic"
    foot = sim.taylor["foot"]
    assert peeq[foot].max() > 1.0, "large plastic strain at the impact face"
    x = sim.positions()
    r_rear = np.hypot(x[rear, 0], x[rear, 1]).max()
    r_rear0 = np.hypot(*sim.scene.body.positions[rear, :2].T).max()
    assert abs(r_rear - r_rear0) < 0.02 * r_rear0, "the rear keeps its radius"


def test_energy_within_the_dissipation_bound(coarse_run):
    """KE + IE + W_p may only fall (the upwind terms and the kinematic contact dissipate, nothing does work
    on the bar: the wall is fixed and the mirror planes do no work). Tolerances: 1e-9 KE0 above KE0 (float64
    round-off of sums over 240 particles and 7400 increments of plastic work is about 1e-12 KE0), 1e-6 KE0
    rise between two records (measured: it never rises); at most 25% lost (measured 10.2% at r0/3, 9.3%
    at r0/4: first-order upwind dissipation, which falls with dx; more would mean the scheme, not
    plasticity, took the impact energy)."""
    _, hist = coarse_run
    ke0 = taylor_bar.initial_kinetic_energy()
    assert math.isclose(hist["kinetic_energy_J"][0], ke0, rel_tol=1e-9), "the exact volume is filled"
    total = hist["total_energy_J"]
    assert total.max() <= ke0 * (1 + 1e-9), f"energy created: max {total.max() / ke0:.12f} KE0"
    assert np.diff(total).max() <= 1e-6 * ke0, f"total energy rose by {np.diff(total).max():.3e} J"
    assert total[-1] >= 0.75 * ke0, f"lost {1 - total[-1] / ke0:.1%} of the impact energy"
    assert hist["plastic_work_J"][-1] > 0.7 * ke0, "the impact energy ends as plastic work"
    # where the stepper keeps an energy ledger, the dissipation accounts for the loss within 2% of KE0
    diss = hist["contact_dissipation_J"] + hist["numerical_dissipation_J"]
    if np.all(np.isfinite(diss)):
        assert np.abs(ke0 - total - diss).max() < 0.02 * ke0, "energy ledger does not close"


def test_time_scale_is_refused(tmp_path):
    args = taylor_bar.parser().parse_args(["--time-scale", "10", "--out", str(tmp_path)])
    with pytest.raises(InputError, match="impact"):
        taylor_bar.build(args)
    assert taylor_bar.scene_main(taylor_bar.main, ["--time-scale", "2", "--out", str(tmp_path)]) == 2
