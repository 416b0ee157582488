"""Every fault is provoked and answered (message, last good state, outputs kept)."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import warp_sph as ws
from warp_sph.runner import run_scene

COLS = ["step", "time", "kinetic_energy"]


def row(s):
    return {"step": s.step_count, "time": s.t, "kinetic_energy": s.energies()["kinetic"]}


def poison(field, a, value):
    """A callback that corrupts one particle's state once, at step 30 (a forced fault)."""

    def on_step(s):
        if s.step_count == 30:
            arr = getattr(s.state, field).numpy().copy()
            arr[a] = value
            getattr(s.state, field).assign(arr)

    return on_step


@pytest.mark.parametrize(
    "field, value, what",
    [
        ("v_n", np.array([np.inf, 0.0, 0.0]), "non-finite velocity"),
        ("j_n", -0.5, "j <= 0"),
        ("f_n", np.diag([1.0, 1.0, -1.0]), "det F <= 0"),
    ],
)
def test_fault_stops_the_run_with_a_message_a_frame_and_the_last_good_state(tmp_path, copper, field, value, what):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    v0 = np.random.default_rng(2).normal(scale=0.5, size=(body.count, 3))
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0, name="fault"), ws.SolverSettings())
    out = tmp_path / "run"
    with pytest.raises(ws.SimulationError) as err:
        run_scene(sim, out, 1.0, row, COLS, frames=2, history_every=5, quiet=True, on_step=poison(field, 17, value),
                  good_state_every=20)  # fmt: skip
    msg = str(err.value)
    # stopped at the first check after the fault (the check runs every step by default)
    assert "step 31," in msg and "particle " in msg and "t = " in msg and ") m has" in msg, msg
    assert "Likely causes" in msg and "last good state (step 20)" in msg, msg
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "unstable"
    assert (out / "frames").is_dir() and len(list((out / "frames").glob("*.vtu"))) >= 2  # first and the final frame
    # the checkpoint holds the good state of step 20: a run resumed from it is healthy again
    again = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0, name="fault"))
    again.restore(out / "checkpoint.npz")
    assert again.step_count == 20
    again.run(steps=15)
    again.check_health()


def test_a_particle_launched_away_is_flagged_and_stays_finite(copper):
    box = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    corner = box.positions.max(axis=0)
    h = 1.3e-3  # the default smoothing length for dx = 1 mm; support 2h
    stray = corner + 0.9 * 2 * h / np.sqrt(3)  # inside the corner particle's support, moving away
    body = ws.Body(np.vstack([box.positions, stray]), np.append(box.volumes, 1e-9), 1e-3)
    a = body.count - 1
    v0 = np.zeros((body.count, 3))
    v0[a] = (60.0, 60.0, 60.0)
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0))
    sim.step()
    assert sim.count.numpy()[a] >= 1, "it starts with a neighbour (the list does not hold the particle itself)"
    sim.run(steps=300)
    sim.check_health()
    assert sim.count.numpy()[a] == 0, "it has lost its support"
    assert sim.info.regularised >= 1, "its correction matrix is flagged as regularised"
    monitor = sim.support_monitor()  # what run_scene tracks into summary.json
    assert monitor["unsupported_particles"] == 1 and monitor["min_neighbours"] >= 4
    assert 1 <= monitor["max_cond_L"] < 1e3, "the body's own particles stay well conditioned"
    x, v = sim.positions(), sim.state.v_n.numpy()
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(v)) and np.all(np.isfinite(sim.state.P.numpy()))
    assert np.linalg.norm(x[a] - corner) > 2 * h, "it flew on, free"
    assert np.linalg.norm(v[a]) > 0.5 * np.linalg.norm(v0[a])


WRITER = """
import sys, numpy as np, warp as wp
wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
import warp_sph as ws
body = ws.box((0, 0, 0), (8e-3, 8e-3, 8e-3), 1e-3)
sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), name="writer"))
sim.checkpoint(sys.argv[1])
print("ready", flush=True)
while True:  # nothing but checkpoint writes: a kill lands in the middle of one
    sim.step()
    sim.checkpoint(sys.argv[1])
"""


def test_killing_the_process_during_checkpoint_writes_leaves_a_readable_checkpoint(tmp_path):
    path = tmp_path / "checkpoint.npz"
    for delay in (0.3, 0.75, 1.2):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True)
        while proc.stdout.readline().strip() != "ready":  # (Warp may print its banner first)
            pass
        time.sleep(delay)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        body = ws.box((0, 0, 0), (8e-3, 8e-3, 8e-3), 1e-3)
        sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), name="writer"))
        sim.restore(path)  # complete: the previous or the new checkpoint, never a torn one
        sim.run(steps=2)
        sim.check_health()
        leftovers = [p for p in tmp_path.iterdir() if p.name != "checkpoint.npz"]
        assert all(p.name.endswith(".tmp") for p in leftovers)  # at most an orphaned temporary file
