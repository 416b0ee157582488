"""Bad input: a message that names the problem and the fix, exit code 2, no traceback."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import warp_sph as ws

SCENE = str(Path(__file__).resolve().parents[1] / "scenes" / "necking_bar.py")


@pytest.mark.parametrize(
    "args,message",
    [
        (["--device", "cuda:7"], "device 'cuda:7' is not available"),
        (["--dx=-1e-3"], "must be a positive length"),
        (["--dx", "5e-3"], "too coarse"),
        (["--time-scale", "0"], "positive factor"),
        (["--out", "/proc/forbidden"], "not writable"),
        (["--resume"], "no checkpoint.npz"),
        (["--neighbour-lanes", "0"], "threads per particle"),
        (["--history-every", "0"], "must be >= 1 step"),
    ],
)
def test_scene_refuses_bad_options(tmp_path, args, message):
    argv = [sys.executable, SCENE, "--out", str(tmp_path / "run"), *args]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"E": -1.0}, "Young's modulus"),
        ({"nu": 0.5}, "Poisson's ratio"),
        ({"rho0": 0.0}, "density"),
        ({"tau0": 400e6, "tinf": 300e6}, "saturation stress"),
    ],
)
def test_material_constants_out_of_range(kwargs, message):
    base = {"E": 117e9, "nu": 0.35, "rho0": 8930.0}
    with pytest.raises(ws.InputError, match=message):
        ws.Material(**{**base, **kwargs})


def test_particles_inside_a_die_are_refused(copper):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    die = ws.dies.FlatDie("top", point=(0, 0, 3e-3), normal=(0, 0, -1))
    with pytest.raises(ws.InputError, match="start inside die 'top'"):
        ws.Simulation(ws.Scene(body, copper, dies=[die]))


def _box_surface():
    from warp_sph.dies import box_surface

    return box_surface((0.0, 0.0, -1e-2), (1e-2, 1e-2, 0.0))


def test_bad_die_meshes_are_refused(tmp_path, copper):
    from warp_sph.dies import MeshDie

    with pytest.raises(ws.InputError, match="not found"):
        MeshDie("top", tmp_path / "missing.stl")
    pts, tri = _box_surface()
    with pytest.raises(ws.InputError, match="watertight|edge"):
        MeshDie("top", (pts, tri[:-1]))  # one triangle missing: a hole
    with pytest.raises(ws.InputError, match="normals point into the die"):
        MeshDie("top", (pts, tri[:, ::-1]))  # inside out
    die = MeshDie("floor", (pts, tri))  # the block z in [-10, 0] mm
    body = ws.box((2e-3, 2e-3, -2e-3), (6e-3, 6e-3, 3e-3), 1e-3)  # its lower layers sink into it
    with pytest.raises(ws.InputError, match="start inside die 'floor'"):
        ws.Simulation(ws.Scene(body, copper, dies=[die]))


@pytest.mark.parametrize(
    "kwargs,message",
    [({"cfl": 1.5}, "cfl = 1.5"), ({"cfl_length_floor": 2.0}, "cfl_length_floor"), ({"mass_scaling": 0.5}, "mass")],
)
def test_solver_settings_out_of_range(kwargs, message):
    with pytest.raises(ws.InputError, match=message):
        ws.SolverSettings(**kwargs)


def test_resume_refuses_other_physics_options_and_takes_other_run_options(tmp_path):
    """--resume checks the checkpoint's solution-deciding options (time scale, material, ...) before any work;
    options that only change how the run is done or written (lanes, history rows, device, end time) may differ."""
    out = tmp_path / "run"
    base = [sys.executable, SCENE, "--out", str(out), "--dx", "1.6e-3", "--frames", "0", "--quiet"]
    first = subprocess.run([*base, "--time-scale", "10", "--end-time", "1e-6"], capture_output=True, text=True,
                           timeout=300)  # fmt: skip
    assert first.returncode == 0, first.stderr
    bad = subprocess.run([*base, "--time-scale", "3", "--material", "paper", "--end-time", "2e-6", "--resume"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert bad.returncode == 2, bad.stderr
    assert "was started with --material classic, --time-scale 10.0" in bad.stderr, bad.stderr
    assert "this command has --material paper, --time-scale 3.0" in bad.stderr and "Traceback" not in bad.stderr
    ok = subprocess.run([*base, "--time-scale", "10", "--end-time", "2e-6", "--resume", "--neighbour-lanes", "2",
                         "--history-every", "3"], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    from warp_sph.io import read_history

    t = read_history(out / "history.csv")["time_s"]  # the first leg's rows kept, then the resumed leg's to 2e-6 s
    assert t[0] == 0 and np.any(t < 1e-6) and 0 <= t[-1] - 2e-6 < 1e-7 and np.all(np.diff(t) > 0)


def test_resume_from_an_unreadable_checkpoint_is_refused(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.npz").write_text("not a checkpoint")
    r = subprocess.run([sys.executable, SCENE, "--out", str(out), "--resume"], capture_output=True, text=True,
                       timeout=120)  # fmt: skip
    assert r.returncode == 2 and "is not a readable checkpoint" in r.stderr and "Traceback" not in r.stderr, r.stderr
