"""METHOD.md §7: D^p damps 2dx zig-zag velocity modes, D^j damps checkerboard pressure."""

import numpy as np
import pytest

import warp_sph as ws
from tests.conftest import lattice_index


def zigzag_sim(copper, **settings):
    body = ws.box((0, 0, 0), (8e-3, 8e-3, 8e-3), 1e-3)
    sign = (-1.0) ** lattice_index(body.positions, body.dx).sum(axis=1)
    v0 = 0.1 * np.stack([sign, 0 * sign, 0 * sign], axis=1)
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0), ws.SolverSettings(**settings))
    return sim, sign


def amplitude(sign, values):
    return abs(np.dot(sign, values)) / np.dot(sign, sign)


@pytest.mark.parametrize("on", [True, False])
def test_momentum_dissipation_damps_zigzag(copper, on):
    sim, sign = zigzag_sim(copper, momentum_dissipation=on)
    a0 = amplitude(sign, sim.state.v_n.numpy()[:, 0])
    sim.run(steps=40)
    a = amplitude(sign, sim.state.v_n.numpy()[:, 0]) / a0
    if on:
        assert a < 0.05, f"zig-zag amplitude kept {a:.3f} with D^p on"
    else:
        assert a > 0.5, f"zig-zag amplitude fell to {a:.3f} with D^p off: the test would not see D^p"


@pytest.mark.parametrize("on", [True, False])
def test_volume_dissipation_damps_checkerboard_pressure(copper, on):
    body = ws.box((0, 0, 0), (8e-3, 8e-3, 8e-3), 1e-3)
    sign = (-1.0) ** lattice_index(body.positions, body.dx).sum(axis=1)
    sim = ws.Simulation(ws.Scene(body, copper), ws.SolverSettings(volume_dissipation=on))
    sim.state.J.assign(1.0 + 1e-4 * sign)  # a pressure checkerboard of +-K 1e-4
    a0 = amplitude(sign, sim.state.J.numpy() - 1.0)
    sim.run(steps=40)
    a = amplitude(sign, sim.state.J.numpy() - 1.0) / a0
    if on:
        assert a < 0.05, f"checkerboard kept {a:.3f} with D^j on"
    else:
        assert a > 0.5, f"checkerboard fell to {a:.3f} with D^j off: the test would not see D^j"
