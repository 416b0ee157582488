"""A resumed run gives the same history as an uninterrupted one (bitwise, same device)."""

import json

import numpy as np
import pytest

import warp_sph as ws
from warp_sph.dies import FlatDie
from warp_sph.errors import InputError
from warp_sph.io import read_history
from warp_sph.runner import run_scene
from warp_sph.state import ParticleState

COLS = ["step", "time", "die_force", "external_work", "kinetic_energy", "plastic_work"]


def make_sim(name="press"):
    mat = ws.Material.copper()
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3, symmetry=[("x", 0.0), ("y", 0.0)], node_faces=[("z", 4e-3)])
    top = FlatDie("top", point=(0, 0, 4.5e-3), normal=(0, 0, -1), velocity=(0, 0, -50.0), mu=0.1)
    floor = FlatDie("floor", point=(0, 0, -1e-9), normal=(0, 0, 1), mu=0.1)
    return ws.Simulation(ws.Scene(body, mat, dies=[top, floor], name=name))


def row(s):
    e = s.energies()
    return {"step": s.step_count, "time": s.t, "die_force": s.die_reaction("top")[2], "external_work": s.external_work,
            "kinetic_energy": e["kinetic"], "plastic_work": e["plastic"]}  # fmt: skip


class Crash(Exception):
    pass


def test_resume_equals_uninterrupted(tmp_path):
    end = 6e-6
    full = tmp_path / "full"
    run_scene(make_sim(), full, end, row, COLS, frames=3, history_every=5, quiet=True)
    part = tmp_path / "part"

    def crash(s, r):
        if s.step_count >= 47:
            raise Crash()

    with pytest.raises(Crash):
        run_scene(make_sim(), part, end, row, COLS, frames=3, history_every=5, quiet=True, on_record=crash,
                  checkpoint_every=20)  # fmt: skip
    run_scene(make_sim(), part, end, row, COLS, frames=3, history_every=5, quiet=True, resume=True)
    a, b = read_history(full / "history.csv"), read_history(part / "history.csv")
    for c in COLS:
        np.testing.assert_array_equal(a[c], b[c], err_msg=c)
    assert a["plastic_work"][-1] > 0 and a["external_work"][-1] > 0
    # wall time: the resumed leg alone, and every leg (the first counted up to the checkpoint at step 40)
    sf, sp = (json.loads((d / "summary.json").read_text()) for d in (full, part))
    assert abs(sf["wall_total_s"] - sf["wall_s"]) < 0.05 * sf["wall_s"] + 0.01, "a fresh run has one leg"
    assert sp["wall_total_s"] > sp["wall_s"] > 0
    with np.load(part / "checkpoint.npz") as d:
        assert json.loads(str(d["meta"]))["wall_s"] == sp["wall_total_s"], "the final checkpoint keeps the total"
    with np.load(full / "checkpoint.npz") as c, np.load(part / "checkpoint.npz") as d:
        assert sorted(c.files) == sorted(d.files)
        assert "state_F" in c.files and "state_PL" not in c.files and "state_x" not in c.files, "no scratch, no stages"
        for k in c.files:
            if k != "meta":
                np.testing.assert_array_equal(c[k], d[k], err_msg=f"final {k} differs after the resume")


def test_sigterm_stops_after_the_step_with_a_checkpoint_of_it(tmp_path):
    """SIGTERM (a time limit) inside the step loop: the run ends after the current step, its checkpoint is that
    step's (nothing since the last periodic checkpoint is lost) and the resumed run is the uninterrupted one."""
    import os
    import signal

    from warp_sph import runner

    end = 6e-6
    full = tmp_path / "full"
    run_scene(make_sim(), full, end, row, COLS, frames=2, history_every=5, quiet=True)
    part = tmp_path / "part"

    def term(s):
        if s.step_count == 47:
            os.kill(os.getpid(), signal.SIGTERM)

    previous = signal.signal(signal.SIGTERM, runner._terminate)
    try:
        with pytest.raises(runner.Terminated, match="at step 47"):
            run_scene(make_sim(), part, end, row, COLS, frames=2, history_every=5, quiet=True, on_step=term,
                      checkpoint_minutes=60.0)  # fmt: skip
        assert not runner._STOP.armed, "outside the loop SIGTERM raises again"
    finally:
        signal.signal(signal.SIGTERM, previous)
    summary = json.loads((part / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == 47
    with np.load(part / "checkpoint.npz") as d:
        assert json.loads(str(d["meta"]))["step_count"] == 47, "the checkpoint is of the step the signal came in"
    assert read_history(part / "history.csv")["step"][-1] == 47
    run_scene(make_sim(), part, end, row, COLS, frames=2, history_every=5, quiet=True, resume=True)
    a, b = read_history(full / "history.csv"), read_history(part / "history.csv")
    for c in COLS:
        np.testing.assert_array_equal(a[c], b[c], err_msg=c)


def test_resume_from_another_scene_is_refused(tmp_path):
    run_scene(make_sim(), tmp_path, 1e-6, row, COLS, frames=0, quiet=True)
    with pytest.raises(InputError, match="not 'other'"):
        make_sim("other").restore(tmp_path / "checkpoint.npz")


def test_stage_values_equal_their_values_at_t_n_between_steps():
    """What lets a checkpoint leave the stage values out (ParticleState.STAGE_AT_STEP): after every step, with dies,
    friction, symmetry planes and plastic flow, x, v, f, h, j are bitwise their values at t_n."""
    sim = make_sim()
    for _ in range(30):
        sim.step()
        a = sim.state.numpy()
        for stage, at_step in ParticleState.STAGE_AT_STEP.items():
            np.testing.assert_array_equal(a[stage], a[at_step], err_msg=f"step {sim.step_count}: {stage}")
    assert a["e_p"].max() > 0, "the press must have yielded"
