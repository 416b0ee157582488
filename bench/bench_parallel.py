"""Benchmark: a decomposed run's step, its halo exchanges and the bytes they move (docs/PERFORMANCE.md §9).

Usage (each rank on its own device; ``--device cuda`` gives each rank a GPU of its host):
    mpiexec -n 2 python bench/bench_parallel.py --device cpu --dx 4e-3 --warmup 5 --steps 20
    mpiexec -n 4 python bench/bench_parallel.py --device cuda --dx 5e-4 --warmup 10 --steps 100

Times the plate of scenes/plate_forging.toml (ghost dies, symmetry planes; --dx its spacing): the step of the
whole decomposed run, the part of it each rank spends in halo exchanges (packing, the messages, unpacking), and the
halo bytes a rank sends per step. Rank 0 prints one JSON line: the per-rank values as lists, and their maxima.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from warp_sph.parallel import Comm, DecomposedSimulation  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu", help="cpu, or cuda (a GPU a rank)")
    ap.add_argument("--dx", type=float, default=4e-3, help="particle spacing of the plate [m]")
    ap.add_argument("--time-scale", type=float, default=100.0)
    ap.add_argument("--warmup", type=int, default=5, help="untimed steps first (compilation, caches)")
    ap.add_argument("--steps", type=int, default=20, help="timed steps")
    args = ap.parse_args()
    wp.config.log_level = wp.LOG_WARNING
    from warp_sph.job.commands import job_from_args, parser

    job = str(Path(__file__).resolve().parents[1] / "scenes" / "plate_forging.toml")
    argv = [job, "--dx", str(args.dx), "--time-scale", str(args.time_scale), "--device", "cpu",
            "--out", tempfile.mkdtemp()]  # fmt: skip
    built = job_from_args(parser("run").parse_args(argv)).build().sim  # the scene (built on the CPU)
    settings = built.settings.__class__(**{**vars(built.settings), "device": args.device})
    comm = Comm()
    run = DecomposedSimulation(built.scene, settings, comm)
    run.run(args.warmup)
    decompositions = run.decompositions
    wp.synchronize()
    halo = run.sim.integrator.halo
    halo.seconds, bytes0 = 0.0, halo.bytes_sent
    comm.allgather(None)
    t0 = time.perf_counter()
    run.run(args.steps)
    wp.synchronize()
    wall = time.perf_counter() - t0
    halo = run.sim.integrator.halo
    if run.decompositions != decompositions:  # a decomposition during the timed steps: its own counters
        bytes0 = 0
    rows = comm.allgather(
        {
            "particles_owned": int(len(run.owned_rows)),
            "halo_rows": int(run.sim.n - len(run.owned_rows)),
            "ms_per_step": 1e3 * wall / args.steps,
            "exchange_ms_per_step": 1e3 * halo.seconds / args.steps,
            "halo_bytes_sent_per_step": (halo.bytes_sent - bytes0) / args.steps,
        }
    )
    if comm.rank == 0:
        out = {
            "device": args.device,
            "ranks": comm.size,
            "particles": run.body.count,
            "dx_m": args.dx,
            "steps": args.steps,
            "decompositions_in_timed_steps": run.decompositions - decompositions,
            **{k: [r[k] for r in rows] for k in rows[0]},
        }
        out["ms_per_step_max"] = float(np.max(out["ms_per_step"]))
        out["exchange_fraction_max"] = float(np.max(np.array(out["exchange_ms_per_step"]) / out["ms_per_step_max"]))
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
