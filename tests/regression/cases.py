"""Short coarse CPU histories of every scene, stored to the bit: a refactor must reproduce them exactly.

Each case builds a job of scenes/*.toml with command-line overrides (as ``warp-sph run JOB.toml ...`` takes them;
the histories were first stored from the scene scripts that the jobs replace, and the jobs reproduce them to the
bit) at a coarse spacing, steps it a few dozen times on the CPU and records, after every
step, the time, the time step, each die's force, each prescribed set's reaction, the energy ledger and sums of
the particle state, all as exact hexadecimal floats; the last row adds a SHA-256 of the committed state.
``python tests/regression/cases.py`` rewrites the stored files (only when a change is meant to alter results;
say why in its commit); ``tests/test_regression.py`` compares against them.
"""

from __future__ import annotations

import csv
import hashlib
import io
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "scenes"))
sys.path.insert(0, str(ROOT))


def _job(name: str, argv: list[str]) -> Callable[[Path], object]:
    """A builder of the job scenes/NAME.toml with command-line options ``argv`` (as ``warp-sph run`` takes them)."""

    def build(out: Path):
        from warp_sph.job.commands import job_from_args, parser

        args = parser("run").parse_args([str(ROOT / "scenes" / f"{name}.toml"), *argv, "--out", str(out), "--quiet"])
        return job_from_args(args).build().sim

    return build


NECK = ["--dx", "2.1e-3", "--time-scale", "20"]
PLATE = ["--dx", "8e-3", "--time-scale", "100"]
# the impact face held (u_z = 0 on the particle layer of the face) instead of a wall
FIXED_FACE = 'prescribed=[{name = "face", region_max = [inf, inf, 0.0], components = ["z"]}]'
TRESCA = ["--set", "dies.*.friction=tresca", "--set", "dies.*.m=0.5"]
GHOST = ["--set", "dies.*.contact=ghost"]
# kinematic contact with lift-off: a particle layer on the impact face, the wall dx/2 below it
RIGID_WALL = ["--set", "dies.wall.contact=kinematic", "--set", "billet.face_layers=bottom"]
HUB = ["--dx", "2e-3", "--time-scale", "1000"]

# name -> (builder, steps)
CASES: dict[str, tuple[Callable[[Path], object], int]] = {
    "necking_total_lagrangian": (_job("necking_bar", NECK), 30),
    "necking_updated_lagrangian": (_job("necking_bar", [*NECK, "--reference-interval", "1"]), 30),
    "necking_skin_reorder_lanes": (
        _job(
            "necking_bar",
            [
                *NECK,
                "--reference-interval",
                "1",
                "--reorder-every",
                "7",
                "--neighbour-lanes",
                "3",
                "--set",
                "solver.verlet_skin=0.3",
            ],
        ),
        30,
    ),  # fmt: skip
    "necking_graded": (
        _job(
            "necking_bar",
            [
                *NECK,
                "--set",
                "billet.grading_ratio=0.5",
                "--set",
                "billet.grading_length=4e-3",
                "--set",
                "billet.grading_ramp=4e-3",
            ],
        ),
        20,
    ),  # fmt: skip
    "plate_ghost_dies": (_job("plate_forging", PLATE), 30),
    "plate_ghost_tresca": (_job("plate_forging", [*PLATE, *TRESCA]), 20),
    "plate_kinematic_contact": (_job("plate_forging", [*PLATE, "--set", "dies.*.contact=kinematic"]), 30),
    "hub_kinematic_contact": (
        _job("complex_die_forging", [*HUB, "--set", "billet.height=18.6e-3"]),
        30,
    ),
    "hub_ghost_mesh_dies": (_job("complex_die_forging", [*HUB, "--set", "billet.height=20.5e-3", *GHOST]), 30),
    "taylor_ghost_wall": (_job("taylor_bar", ["--dx", "8e-4"]), 30),
    "taylor_rigid_wall": (
        _job("taylor_bar", ["--dx", "8e-4", *RIGID_WALL]),
        30,
    ),
    "taylor_fixed_face_updated": (
        _job(
            "taylor_bar",
            [
                "--dx",
                "8e-4",
                "--reference-interval",
                "1",
                "--set",
                "dies=[]",
                "--set",
                "billet.face_layers=bottom",
                "--set",
                FIXED_FACE,
            ],
        ),
        30,
    ),  # fmt: skip
}


def _hex(v: float) -> str:
    return float(v).hex()


def row(sim) -> dict[str, str]:
    """One history row: exact values of what a step decides."""
    out = {"step": str(sim.step_count), "t": _hex(sim.t), "dt": _hex(sim.info.dt)}
    for die in sim.scene.dies:
        f = sim.die_reaction(die.name)
        for i, c in enumerate("xyz"):
            out[f"die_{die.name}_{c}"] = _hex(f[i])
    for pv in sim.scene.prescribed:
        f = sim.reaction(pv.name)
        for i, c in enumerate("xyz"):
            out[f"reaction_{pv.name}_{c}"] = _hex(f[i])
    for k, v in sim.energies().items():
        out[f"energy_{k}"] = _hex(v)
    x, v = sim.positions(), sim.fields()["velocity"]
    for i, c in enumerate("xyz"):
        out[f"sum_x_{c}"] = _hex(np.sum(x[:, i]))
        out[f"sum_v_{c}"] = _hex(np.sum(v[:, i]))
    out["sum_peeq"] = _hex(np.sum(sim.fields()["peeq"]))
    return out


def state_digest(sim) -> str:
    """SHA-256 of the committed state in the body's particle order."""
    snap = sim.snapshot()["arrays"]
    h = hashlib.sha256()
    for k in sorted(snap):
        if k.startswith("state_"):
            h.update(k.encode())
            h.update(np.ascontiguousarray(snap[k]).tobytes())
    return h.hexdigest()


def history(name: str, out: Path) -> str:
    """The CSV text of case ``name`` run now (``out``: a scratch folder the scene may write into)."""
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
    build, steps = CASES[name]
    sim = build(out)
    rows = []
    for _ in range(steps):
        sim.step()
        rows.append(row(sim))
    rows[-1]["state_sha256"] = state_digest(sim)
    buf = io.StringIO()
    cols = list(rows[-1])
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n", restval="")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def stored(name: str) -> Path:
    return HERE / f"{name}.csv"


def main(argv: list[str]) -> int:
    import tempfile

    names = argv or list(CASES)
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            stored(name).write_text(history(name, Path(tmp)))
        print(f"wrote {stored(name).relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
