"""Bad input: a message that names the problem and the fix, exit code 2, no traceback."""

import re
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
        (["--device", "gpu"], "device 'gpu' is not available here: use one of cpu"),
        (["--dx=-1e-3"], "must be a positive length"),
        (["--dx", "5e-3"], "too coarse"),
        (["--time-scale", "0"], "positive factor"),
        (["--out", "/proc/forbidden"], "not writable"),
        (["--resume"], "no checkpoint.npz"),
        (["--neighbour-lanes", "0"], "threads per particle"),
        (["--history-every", "0"], "must be >= 1 step"),
        (
            ["--checkpoint-steps", "0"],
            "--checkpoint-steps: output.checkpoint_steps = 0 steps is out of range",
        ),
        (["--frame-every", "-1e-6"], "--frame-every: output.frame_every = -1e-06 must be a positive time in s"),
        (["--end-time", "-1e-6"], "--end-time -1e-06 must be a positive time in seconds."),
        (["--time-scale", "-inf"], "--time-scale: solver.time_scale = -inf must be a positive factor"),
    ],
)
def test_scene_refuses_bad_options(tmp_path, args, message):
    argv = [sys.executable, SCENE, "--out", str(tmp_path / "run"), *args]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "run").exists(), "a refused run leaves no output folder behind"


def test_a_negative_number_reaches_the_options_own_message(tmp_path):
    """--dx -1e-3 (argparse took "-1e-3" for an option: "expected one argument") is read as the value and refused
    by the scene's check, through warp-sph run as through the script."""
    for argv in ([sys.executable, SCENE], [sys.executable, "-m", "warp_sph.cli", "run", SCENE]):
        r = subprocess.run([*argv, "--out", str(tmp_path / "run"), "--dx", "-1e-3"], capture_output=True, text=True,
                           timeout=120)  # fmt: skip
        assert r.returncode == 2 and "error: --dx: solver.dx = -0.001 must be a positive length in m" in r.stderr, (
            r.stderr
        )
        assert not (tmp_path / "run").exists()


def _numeric_options(parser):
    """(option, type, nargs) of every option of an argparse parser that takes numbers."""
    for action in parser._actions:
        if action.option_strings and action.type in (int, float):
            yield action.option_strings[-1], action.type, action.nargs


def _scene_parsers():
    """(name, parser) of every scene script with a parser of the common options."""
    import importlib

    scenes = Path(SCENE).parent
    sys.path.insert(0, str(scenes))
    try:
        for path in sorted(scenes.glob("*.py")):
            mod = importlib.import_module(path.stem)
            if hasattr(mod, "parser") and hasattr(mod, "scene_main"):
                yield path.stem, mod.parser()
    finally:
        sys.path.remove(str(scenes))


def test_every_numeric_option_takes_a_negative_number():
    """Each number option of the common options, of every scene and of the warp-sph command reads -1e-3 (or -3
    for a count) as its value, so that the option's own check answers."""
    import argparse

    from warp_sph.cli import build_parser
    from warp_sph.job.commands import parser as job_parser

    cli = build_parser()
    sub = next(a for a in cli._actions if isinstance(a, argparse._SubParsersAction))
    parsers = [("run", job_parser("run"), ["job.toml"]), ("check", job_parser("check"), ["job.toml"])]
    parsers += [("render", sub.choices["render"], ["run_dir"])]
    parsers += [(name, p, []) for name, p in _scene_parsers()]
    assert len(parsers) >= 4
    seen = 0
    for name, parser, head in parsers:
        for option, kind, nargs in _numeric_options(parser):
            text = "-1e-3" if kind is float else "-3"
            values = [text] * (nargs if isinstance(nargs, int) else 1)
            got = vars(parser.parse_args([*head, option, *values]))[option.lstrip("-").replace("-", "_")]
            got = list(got) if isinstance(got, (list, tuple)) else [got]
            assert got == [kind(text)] * len(values), (name, option)
            seen += 1
    assert seen >= 20
    assert cli.parse_args(["render", "run_dir", "--clim", "-5e6", "-1e-3"]).clim == [-5e6, -1e-3]
    for spelling in ("-1", "-.5", "-2.5E+06", "-inf"):
        assert job_parser("run").parse_args(["job.toml", "--dx", spelling]).dx == float(spelling)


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


def test_a_damaged_stl_die_is_refused_with_its_name_and_no_output_folder(tmp_path):
    """Random bytes as the top die: not a meshio traceback (exit 1) but a message naming the file, exit 2, and no
    output folder made."""
    bad = tmp_path / "top.stl"
    bad.write_bytes(np.random.default_rng(0).bytes(4096))
    scene = str(Path(SCENE).parent / "complex_die_forging.py")
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, scene, "--top-die", str(bad), "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert f"error: surface mesh '{bad}' cannot be read as STL: it is neither an ASCII STL nor a binary STL" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists(), r.stderr


MESH_DIE_JOB = """
name = "damaged_die"
[billet]
shape = "box"
lo = [0.0, 0.0, 0.0]
hi = [4e-3, 4e-3, 4e-3]
[[dies]]
name = "top"
kind = "stl"
file = "die.stl"
[solver]
dx = 1e-3
"""


def test_a_damaged_stl_die_of_a_job_is_refused_before_the_output_folder_is_made(tmp_path):
    bad = tmp_path / "die.stl"
    bad.write_bytes(np.random.default_rng(1).bytes(1000))
    out = tmp_path / "deeper" / "run"
    job = tmp_path / "job.toml"
    job.write_text(MESH_DIE_JOB)
    r = subprocess.run([sys.executable, "-m", "warp_sph.cli", "run", str(job), "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 2 and r.stderr.startswith(f"error: surface mesh '{bad}' cannot be read as STL"), r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "deeper").exists(), "no folder made, not even a parent"


@pytest.mark.parametrize(
    "content,message",
    [
        (b"solid die\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 zero\n", "cannot be read as STL"),
        (b"", "has no triangles (no cells at all, 0 points)"),
    ],
)
def test_read_surface_names_the_file_and_the_fault(tmp_path, content, message):
    from warp_sph.particles import read_surface

    path = tmp_path / "die.stl"
    path.write_bytes(content)
    with pytest.raises(ws.InputError, match=rf"surface mesh '{path}' {re.escape(message)}"):
        read_surface(path)


def test_read_surface_refuses_coordinates_that_are_not_numbers(tmp_path):
    from warp_sph.particles import read_surface

    binary = tmp_path / "nan.stl"  # a binary STL of one triangle with a NaN corner
    tri = np.array([[0, 0, 1], [np.nan, 0, 0], [1, 0, 0], [0, 1, 0]], dtype="<f4")
    binary.write_bytes(b"\0" * 80 + (1).to_bytes(4, "little") + tri.tobytes() + b"\0\0")
    with pytest.raises(ws.InputError, match="1 points with coordinates that are not finite"):
        read_surface(binary)


def _fake_run(out, rows=519):
    out.mkdir(parents=True)
    (out / "history.csv").write_text("step,time\n" + "".join(f"{10 * k},{1e-7 * k}\n" for k in range(rows)))
    (out / "summary.json").write_text('{"status": "completed", "time_s": 7e-3}')
    return {p.name: p.read_bytes() for p in out.iterdir()}


def test_a_run_into_a_folder_holding_a_run_is_refused_unless_overwrite(tmp_path):
    """The earlier run (519 history rows) is neither overwritten nor touched: exit 2 with what it holds and the
    three ways on; --overwrite replaces it."""
    out = tmp_path / "run"
    before = _fake_run(out)
    base = [sys.executable, SCENE, "--out", str(out), "--dx", "1.6e-3", "--time-scale", "10", "--end-time", "1e-6",
            "--frames", "1", "--quiet"]  # fmt: skip
    r = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    assert (
        f"error: '{out}' holds an earlier run (history.csv (519 rows), summary.json (status completed, t = 0.007 s)): "
        "give another --out, --resume to continue that run, or --overwrite to replace it." in r.stderr
    ), r.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before, "nothing touched"
    r = subprocess.run([*base, "--overwrite"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    from warp_sph.io import read_history

    steps = read_history(out / "history.csv")["step"]
    assert steps[0] == 0 and len(steps) < 519


def test_run_scene_refuses_a_folder_holding_a_run_and_overwrite_clears_it(tmp_path, copper):
    """The same in Python (run_scene, what job files run through): InputError before any work, nothing touched;
    overwrite=True deletes the earlier outputs first (no stale frames of the earlier run stay beside the new)."""
    from warp_sph.runner import run_scene

    def sim():
        return ws.Simulation(ws.Scene(ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3), copper, name="refuse"))

    def row(s):
        return {"step": s.step_count, "time": s.t}

    run_scene(sim(), tmp_path, 2e-6, row, ["step", "time"], frames=4, quiet=True)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert len(list((tmp_path / "frames").glob("particles_*.vtu"))) == 5
    with pytest.raises(ws.InputError, match="holds an earlier run"):
        run_scene(sim(), tmp_path, 1e-6, row, ["step", "time"], frames=1, quiet=True)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before
    (tmp_path / "notes.txt").write_text("mine")
    run_scene(sim(), tmp_path, 1e-6, row, ["step", "time"], frames=1, quiet=True, overwrite=True)
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == ["particles_00000.vtu", "particles_00001.vtu"]
    assert (tmp_path / "notes.txt").read_text() == "mine", "files that are not a run's outputs are kept"
    run_scene(sim(), tmp_path, 2e-6, row, ["step", "time"], frames=1, quiet=True, resume=True)  # resume: allowed


def test_device_cuda_names_the_first_gpu_or_is_refused_without_one():
    """'cuda' (what each MPI rank maps to its own GPU) is the first GPU where there is one, else a clear refusal."""
    import warp as wp

    from warp_sph.errors import InputError
    from warp_sph.solver import resolve_device

    if wp.get_cuda_device_count() > 0:
        assert resolve_device("cuda") == "cuda:0"
    else:
        with pytest.raises(InputError, match="device 'cuda' is not available here: use one of cpu"):
            resolve_device("cuda")
