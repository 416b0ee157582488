"""Decomposed runs against the single-rank run, under MPI (tests/test_parallel.py starts them):

    mpiexec -n 2 python tests/parallel_cases.py CASE OUT.json

Each rank steps its part of CASE; rank 0 then runs the same scene on one rank (a plain Simulation) and writes what
the two give to OUT.json: for each state field whether it is bitwise equal and its largest difference relative to
the field's largest magnitude, and the same for the die force (or the prescribed set's reaction; every step) and the
energies.

Cases (:data:`SCENES`): ``block`` (a plastic copper block flying along its long axis through the cut between the
ranks, so its particles move to the other rank with their state), ``block_windows`` (the same with the reference
kept over 5 steps), ``hot_block`` (the same hot, cooling in air), ``plate`` (the plate forging at a coarse spacing:
ghost dies, symmetry planes), ``necking`` (the necking bar: a prescribed velocity, its reaction compared as the die
force), ``checkpoint`` (the hot block written to a checkpoint by the ranks half way, which one rank resumes from),
``press`` (a cube on a hydraulic press that stalls), ``block_skin`` (the block
with a Verlet skin), ``refused`` (re-sorted rows: refused on every rank before any work).
"""

from __future__ import annotations

import dataclasses
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.parallel import Comm, DecomposedSimulation  # noqa: E402

STEPS = 200  # the issue's test 1 (block, plate) and the migration; the other cases run SHORT
SHORT = 100
ENERGIES = ("kinetic", "elastic", "plastic", "external", "heat_content_change", "heat_from_air", "plastic_heat")
FIELDS = ("x_n", "v_n", "F", "H", "J", "V", "bbar_e", "e_p", "plastic_work", "die_work", "numerical_dissipation")


def block_scene() -> tuple[ws.Scene, ws.SolverSettings]:
    """432 copper particles, 6 x 6 x 12 mm, random velocities of 20 m/s about a drift of 300 m/s along z (the slab
    axis): over 200 steps the block moves about four spacings through the cut."""
    dx = 1e-3
    body = ws.box((0, 0, 0), (6 * dx, 6 * dx, 12 * dx), dx)
    v0 = np.random.default_rng(0).normal(scale=20.0, size=(body.count, 3)) + np.array([0.0, 0.0, 300.0])
    return ws.Scene(body, ws.Material.copper(), initial_velocity=v0, name="flying-block"), ws.SolverSettings()


def hot_block_scene() -> tuple[ws.Scene, ws.SolverSettings]:
    """The flying block at 900 K in air at 293 K (copper's k and c, expansion 1.7e-5 1/K)."""
    scene, settings = block_scene()
    hot = dataclasses.replace(scene.material, thermal=ws.ThermalProperties(390.0, 385.0, expansion=1.7e-5))
    heat = ws.HeatConditions(900.0, air_film=20.0, emissivity=0.5)
    return dataclasses.replace(scene, material=hot, heat=heat, name="hot-flying-block"), settings


def press_scene() -> tuple[ws.Scene, ws.SolverSettings]:
    """One eighth of a 10 mm copper cube (symmetry planes x, y, z = 0) under a flat top die on a hydraulic press of
    20 m/s and 25 kN (the whole cube's load: four times the model's), which the cube's resistance stalls."""
    from warp_sph.dies import FlatDie
    from warp_sph.presses import HydraulicPress

    dx, half = 1e-3, 5e-3
    body = ws.box((0, 0, 0), (half, half, half), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)],
                  node_faces=[("z", half)])  # fmt: skip
    press = HydraulicPress(20.0, 25e3, ramp_time=5e-6)
    press.load_factor = 4.0
    top = FlatDie("top", point=(0, 0, half + 0.5 * dx), normal=(0, 0, -1), velocity=press, mu=0.0)
    scene = ws.Scene(body, ws.Material.copper(), dies=[top], name="cube-on-a-press")
    return scene, ws.SolverSettings(volume_dissipation=False)


def job_scene(name: str, argv: list[str]) -> tuple[ws.Scene, ws.SolverSettings]:
    """The scene and settings of scenes/NAME.toml with the command-line options ``argv``."""
    from warp_sph.job.commands import job_from_args, parser

    job = str(Path(__file__).resolve().parents[1] / "scenes" / f"{name}.toml")
    args = parser("run").parse_args([job, *argv, "--out", tempfile.mkdtemp()])
    sim = job_from_args(args).build().sim
    return sim.scene, sim.settings


SCENES = {
    # a plastic block flying through the cut (particles change rank)
    "block": block_scene,
    # the same with the reference kept over windows of 5 steps (particles change rank inside a window)
    "block_windows": lambda: (block_scene()[0], ws.SolverSettings(reference_interval=5)),
    # the flying block hot (900 K in air at 293 K: conduction, convection and radiation, plastic heat)
    "hot_block": lambda: hot_block_scene(),
    # the flying block with a Verlet skin of 0.3 dx (the ranks' particles change where the candidates are rebuilt)
    "block_skin": lambda: (block_scene()[0], ws.SolverSettings(verlet_skin=0.3)),
    # the plate forging at dx = 6.4 mm (605 particles): ghost dies, two symmetry planes
    "plate": lambda: job_scene("plate_forging", ["--dx", "6.4e-3", "--time-scale", "100"]),
    # the necking bar at dx = 2.1 mm, updated reference: a prescribed velocity on the end (its reaction compared)
    "necking": lambda: job_scene("necking_bar", ["--dx", "2.1e-3", "--time-scale", "20", "--reference-interval", "1"]),
    # the cube on a hydraulic press that stalls (the die's motion from the load summed over the ranks)
    "press": press_scene,
    "checkpoint": hot_block_scene,
}


def compare(a: dict[str, np.ndarray], b: dict[str, np.ndarray], names) -> dict[str, list]:
    """For each name: [bitwise equal, largest difference relative to the largest magnitude of b]."""
    out = {}
    for k in names:
        scale = max(float(np.abs(b[k]).max()), 1e-300)
        out[k] = [bool(np.array_equal(a[k], b[k])), float(np.abs(a[k] - b[k]).max() / scale)]
    return out


def run(case: str, comm: Comm) -> dict | None:
    if case == "refused":
        scene = ws.Scene(ws.box((0, 0, 0), (8e-3,) * 3, 1e-3), ws.Material.copper(), name="block")
        try:
            DecomposedSimulation(scene, ws.SolverSettings(reorder_interval=10), comm)
        except ws.InputError as err:
            return {"refused": str(err)}
        return {"refused": None}
    scene, settings = SCENES[case]()
    die = scene.dies[0].name if scene.dies else None
    end = scene.prescribed[0].name if scene.prescribed else None
    parted = DecomposedSimulation(scene, settings, comm)
    steps = STEPS if case in ("block", "plate", "checkpoint") else SHORT
    forces, half = [], steps // 2
    ckpt = Path(tempfile.gettempdir()) / f"parallel_case_{case}.npz"
    for k in range(steps):
        if case == "checkpoint" and k == half:
            parted.checkpoint(ckpt)
        if parted.sim.finished:  # a press ended the run
            break
        parted.step()
        forces.append(parted.die_reaction(die) if die else parted.reaction(end) if end else np.zeros(3))
    state, energies = parted.state(), parted.energies()
    if comm.rank != 0:
        return None
    scene, settings = SCENES[case]()  # built again: a press is the state of its die's motion
    single = ws.Simulation(scene, settings)
    single_forces = []
    for _ in range(len(forces)):
        single.step()
        single_forces.append(single.die_reaction(die) if die else single.reaction(end) if end else np.zeros(3))
    if scene.heat is not None:
        single_state = {f"heat_{k}": v for k, v in single.heat.committed().items()}
        heat = compare(state, single_state, ("heat_T_n", "heat_heat_from_air", "heat_plastic_heat"))
    result = {
        "heat": heat if scene.heat is not None else {},
        "particles": scene.body.count,
        "ranks": comm.size,
        "decompositions": parted.decompositions,
        "state": compare(state, single.state.numpy(), FIELDS),
        "energies": compare(energies, single.energies(), ENERGIES[: 4 if scene.heat is None else None]),
        "die_force": compare({"f": np.array(forces)}, {"f": np.array(single_forces)}, ("f",))["f"],
        "halo_bytes_rank0": parted.halo_bytes(),
        "steps": len(forces),
        "finished": [parted.sim.finished, single.finished],
    }
    if case == "checkpoint":  # one rank resumes the ranks' checkpoint: the uninterrupted run's state
        resumed = ws.Simulation(scene, settings)
        resumed.restore(ckpt)
        resumed.run(steps=steps - half)
        result["resumed"] = compare(resumed.state.numpy(), single.state.numpy(), FIELDS)
        result["resumed"].update(compare(resumed.heat.committed(), single.heat.committed(), ("T_n", "heat_from_air")))
        ckpt.unlink()
    return result


def main() -> int:
    wp.config.log_level = wp.LOG_WARNING
    case, out = sys.argv[1], Path(sys.argv[2])
    result = run(case, Comm())
    if result is not None:
        out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
