"""Outputs a user opens next to ParaView, meshio and numpy: history, VTU/PVD frames, summary, PNG."""

import json

import meshio
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import cli
from warp_sph.errors import InputError
from warp_sph.io import read_history
from warp_sph.render import frame_list, render
from warp_sph.runner import run_scene


def tiny_run(tmp_path, copper):
    body = ws.box((0, 0, 0), (6e-3, 4e-3, 4e-3), 1e-3)
    v0 = lambda x: np.c_[np.cos(np.pi * x[:, 0] / 6e-3), 0 * x[:, :2]]  # noqa: E731
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0, name="tiny"))

    def row(s):
        e = s.energies()
        return {"step": s.step_count, "time": s.t, "kinetic_energy": e["kinetic"], "internal_energy": e["elastic"]}

    cols = ["step", "time", "kinetic_energy", "internal_energy"]
    return sim, run_scene(sim, tmp_path, 2e-6, row, cols, frames=3, history_every=5, quiet=True)


def test_history_frames_summary_open_with_numpy_and_meshio(tmp_path, copper):
    sim, hist = tiny_run(tmp_path, copper)
    h = read_history(tmp_path / "history.csv")
    np.testing.assert_array_equal(h["step"], hist["step"])
    assert h["time"][-1] >= 2e-6 * (1 - 1e-12)
    total = h["kinetic_energy"] + h["internal_energy"]
    assert np.all(np.diff(total) <= 1e-12 * total[0]), "energy of a free elastic body never rises"
    frames = frame_list(tmp_path)
    assert len(frames) >= 4 and frames[0][0] == 0.0
    mesh = meshio.read(frames[-1][1])
    assert mesh.points.shape == (sim.n, 3)
    for name in ("displacement_m", "velocity_m_per_s", "pressure_Pa", "von_mises_Pa", "peeq", "J", "neighbours"):
        assert name in mesh.point_data, name
    np.testing.assert_allclose(mesh.points, sim.state.X.numpy())
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["particles"] == sim.n and summary["device"] == "cpu"


def test_snapshot_png_is_not_blank(tmp_path, copper):
    tiny_run(tmp_path, copper)
    png = render(tmp_path, "von_mises", time=1e-6, out=tmp_path / "vm.png", mirror="y")
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[0] > 100 and img.shape[1] > 100
    assert img[..., :3].std() > 0.05, "the snapshot is blank"
    # a section: only the layer next to y = 0 (chosen in the reference configuration), not mirrored in y
    sec = matplotlib.image.imread(render(tmp_path, "peeq", out=tmp_path / "s.png", mirror="y", section="y"))
    assert sec[..., :3].std() > 0.05, "the section is blank"
    with pytest.raises(InputError, match="one axis letter"):
        render(tmp_path, "peeq", section="xy")


def test_cli_errors_exit_2_with_a_message(tmp_path, copper, capsys):
    tiny_run(tmp_path, copper)
    assert cli.main(["render", str(tmp_path), "--field", "temperature"]) == 2
    assert "unknown field 'temperature'" in capsys.readouterr().err
    assert cli.main(["render", str(tmp_path / "nowhere")]) == 2
    assert cli.main(["run", str(tmp_path / "missing_scene.py")]) == 2


def test_cli_runs_a_scene_end_to_end_and_resumes_it(tmp_path):
    """warp-sph run SCENE ... then warp-sph run SCENE ... --resume DIR gives the uninterrupted history."""
    import subprocess
    import sys
    from pathlib import Path

    scene = str(Path(__file__).resolve().parents[1] / "scenes" / "necking_bar.py")
    common = ["--dx", "1.6e-3", "--time-scale", "10", "--frames", "2", "--quiet"]

    def warp_sph(*args):
        cmd = [sys.executable, "-c", "import sys; from warp_sph.cli import main; sys.exit(main())", *args]
        return subprocess.run(cmd, capture_output=True, text=True)

    full, part = tmp_path / "full", tmp_path / "part"
    assert warp_sph("run", scene, *common, "--end-time", "4e-5", "--out", str(full)).returncode == 0
    assert warp_sph("run", scene, *common, "--end-time", "2e-5", "--out", str(part)).returncode == 0
    r = warp_sph("run", scene, *common, "--end-time", "4e-5", "--resume", str(part))
    assert r.returncode == 0, r.stderr
    a, b = read_history(full / "history.csv"), read_history(part / "history.csv")
    for col in ("step", "time_s", "force_N", "neck_radius_m", "plastic_work_J", "external_work_J"):
        np.testing.assert_array_equal(a[col], b[col], err_msg=col)
    mesh = meshio.read(sorted((full / "frames").glob("particles_*.vtu"))[-1])
    assert {"displacement_m", "velocity_m_per_s", "pressure_Pa", "von_mises_Pa", "peeq", "J"} <= set(mesh.point_data)
    assert json.loads((full / "summary.json").read_text())["status"] == "completed"
