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


SCRIPT = """
import sys, numpy as np, warp as wp
wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
import warp_sph as ws
body = ws.cylinder(3e-3, (0.0, 6e-3), 1e-3, sector="quarter", symmetry_z=[0.0])
v0 = np.random.default_rng(3).normal(scale=1.0, size=(body.count, 3))
sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), initial_velocity=v0))
sim.run(steps=20)
np.save(sys.argv[1], np.concatenate([sim.state.X.numpy().ravel(), sim.state.e_p.numpy(), [sim.t]]))
"""


def test_fresh_processes_give_bitwise_identical_results(tmp_path):
    import subprocess
    import sys

    out = []
    for k in range(2):
        path = tmp_path / f"run{k}.npy"
        subprocess.run([sys.executable, "-c", SCRIPT, str(path)], check=True, capture_output=True)
        out.append(np.load(path))
    np.testing.assert_array_equal(out[0], out[1])
