"""The same problem twice on the CPU gives bitwise-identical results (no float atomics)."""

import numpy as np

import warp_sph as ws


def run_once(copper):
    body = ws.cylinder(3e-3, (0.0, 6e-3), 1e-3, sector="quarter", symmetry_z=[0.0])
    rng = np.random.default_rng(3)
    v0 = rng.normal(scale=1.0, size=(body.count, 3))
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0))
    sim.run(steps=25)
    return sim.state.numpy()


def test_two_runs_are_bitwise_identical(copper):
    a, b = run_once(copper), run_once(copper)
    for name in ("x", "v", "F", "H", "J", "bbar_e"):
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
