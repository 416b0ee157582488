"""What a run and a render print: nothing from Warp or VTK by default, their lines with --verbose."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

import warp_sph as ws

SCENE = str(Path(__file__).resolve().parents[1] / "scenes" / "necking_bar.py")
NOISE = ("Warp 1.", "initialized", "Module ", "CUDA", "Kernel cache", "took", "vtk", "X server", "WARN")


def test_a_cpu_run_prints_no_warp_lines_unless_verbose(tmp_path):
    """By default neither stream holds Warp's banner, its "Module ... load" lines or the CUDA driver warning of a
    CPU-only machine: stdout is the scene's result line, stderr empty (--quiet: no progress line)."""
    base = [sys.executable, SCENE, "--dx", "1.6e-3", "--time-scale", "10", "--end-time", "2e-7", "--frames", "1",
            "--quiet", "--device", "cpu"]  # fmt: skip
    r = subprocess.run([*base, "--out", str(tmp_path / "a")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", r.stderr
    assert not any(n in line for line in r.stdout.splitlines() for n in NOISE), r.stdout
    v = subprocess.run([*base, "--out", str(tmp_path / "b"), "--verbose"], capture_output=True, text=True, timeout=300)
    assert v.returncode == 0, v.stderr
    assert "Warp " in v.stdout and "initialized" in v.stdout and "Module " in v.stdout, v.stdout
    if "CUDA driver not available" in v.stdout:  # a machine without the NVIDIA driver: its warning is back too
        assert "Warp CUDA warning: Could not find or load the NVIDIA CUDA driver" in v.stderr, v.stderr


def test_a_render_prints_only_the_png_path_unless_verbose(tmp_path):
    from warp_sph.io import FrameWriter

    pts = ws.box((0, 0, 0), (3e-3, 3e-3, 3e-3), 1e-3).positions
    zero = np.zeros(len(pts))
    FrameWriter(tmp_path).write(0.0, {"position": pts, "peeq": zero, "pressure": zero})
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}  # (no display: VTK would warn of it)
    cmd = [sys.executable, "-m", "warp_sph.cli", "render", str(tmp_path), "--png", str(tmp_path / "a.png")]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"{tmp_path / 'a.png'}\n" and r.stderr == "", r.stderr
    assert not any(n in r.stdout + r.stderr for n in NOISE)
    v = subprocess.run([*cmd, "--verbose"], capture_output=True, text=True, timeout=300, env=env)
    assert v.returncode == 0 and v.stdout == r.stdout, v.stderr
    if _vtk_warns_without_display():  # this VTK warns of the missing display: the warning is back with --verbose
        assert "bad X server connection" in v.stderr, v.stderr


def _vtk_warns_without_display() -> bool:
    """Whether a plain pyvista screenshot, without a display, prints VTK's "bad X server connection"."""
    probe = "import pyvista as pv; p = pv.Plotter(off_screen=True); p.add_mesh(pv.Sphere()); p.screenshot(None)"
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, env=env)
    return "bad X server connection" in r.stderr
