"""warp_sph.metrics: the pressure checkerboard index sees checkerboards and not smooth fields."""

import numpy as np
import pytest

import warp_sph as ws
from tests.conftest import COPPER_ELASTIC, lattice_index
from warp_sph.metrics import checkerboard_index, linear_fit_residual


@pytest.fixture(scope="module")
def quarter_disc():
    body = ws.cylinder(10e-3, (0.0, 5e-3), 1e-3, sector="quarter")  # mirror planes x = 0 and y = 0
    return ws.Simulation(ws.Scene(body, COPPER_ELASTIC))


def test_linear_field_has_no_residual(quarter_disc):
    """Linear fields: no residual at free surfaces and corners; at the mirror planes x = 0, y = 0 the images
    carry their particle's value, so there only fields even across the plane (here linear in z) are exact."""
    x = quarter_disc.positions()
    q = 3.0 + 2e3 * x[:, 0] - 1e3 * x[:, 1] + 5e2 * x[:, 2]
    res = linear_fit_residual(quarter_disc, q)
    away = (x[:, 0] > quarter_disc.support) & (x[:, 1] > quarter_disc.support)
    assert away.sum() > 50
    assert np.max(res[away]) < 1e-9 * np.ptp(q)
    qz = 3.0 + 5e2 * x[:, 2]  # even across both mirror planes
    res_z = linear_fit_residual(quarter_disc, qz)
    assert np.isnan(res_z).sum() == 0
    assert np.max(res_z) < 1e-9 * np.ptp(qz)


def test_checkerboard_is_order_one_smooth_field_small(quarter_disc):
    x = quarter_disc.positions()
    sign = (-1.0) ** lattice_index(x, quarter_disc.dx).sum(axis=1)
    res_cb = linear_fit_residual(quarter_disc, sign)
    smooth = np.cos(np.pi * np.hypot(x[:, 0], x[:, 1]) / 10e-3)  # half a wave over the radius
    res_smooth = linear_fit_residual(quarter_disc, smooth)
    index_cb = np.mean(res_cb) / 2.0
    index_smooth = np.mean(res_smooth) / np.ptp(smooth)
    assert index_cb > 0.5, index_cb
    assert index_smooth < 0.03, index_smooth  # curvature over a kernel radius: (pi h / R)^2 / 8 ~ 0.02
    # the scene-level call: an undeformed body at rest has no pressure spread
    assert checkerboard_index(quarter_disc) == 0.0
