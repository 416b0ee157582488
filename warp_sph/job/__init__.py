"""Forging jobs: ``warp-sph run JOB.toml`` / ``warp-sph check JOB.toml`` and the equal Python API (docs/JOBS.md).

import warp_sph as ws

job = ws.Job.from_toml("scenes/plate_forging.toml")
job.solver.dx = 8e-3
history = job.run(out="results/plate")
"""

from warp_sph.job.commands import check, check_main, load, run, run_main
from warp_sph.job.schema import Billet, Cavity, Die, Job, MaterialSpec, Monitor, Motion, Output, Prescribed, Solver

__all__ = [
    "Billet",
    "Cavity",
    "Die",
    "Job",
    "MaterialSpec",
    "Monitor",
    "Motion",
    "Output",
    "Prescribed",
    "Solver",
    "check",
    "check_main",
    "load",
    "run",
    "run_main",
]
