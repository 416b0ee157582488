"""``warp-sph run JOB.toml`` and ``warp-sph check JOB.toml``: the command line over a job, and the Python API's
:func:`load`, :func:`run` and :func:`check` behind it."""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from warp_sph.errors import InputError
from warp_sph.job.build import Built, build
from warp_sph.job.parse import apply_setting, from_dict, read_toml
from warp_sph.job.schema import Job, Solver
from warp_sph.solver import estimate_device_bytes


def _resolve_files(job: Job, base: Path) -> Job:
    """The job with its STL and table paths made relative to the job file's folder (absolute paths kept)."""
    for d in [*job.dies, *(d for op in job.operations for d in op.dies)]:
        if d.file and not Path(d.file).is_absolute():
            d.file = str((base / d.file).resolve())
        if d.file and not Path(d.file).is_file():
            raise InputError(f"die '{d.name}': file '{d.file}' not found.")
    b = job.billet
    if b.file and not Path(b.file).is_absolute():
        b.file = str((base / b.file).resolve())
    if b.file and not Path(b.file).is_file():
        raise InputError(f"billet.file '{b.file}' not found.")
    m = job.material
    if m.flow_table and not Path(m.flow_table).is_absolute():
        m.flow_table = str((base / m.flow_table).resolve())
    if m.flow_table and not Path(m.flow_table).is_file():
        raise InputError(f"material.flow_table '{m.flow_table}' not found.")
    return job


def load(path: str | Path, settings: list[str] | None = None) -> Job:
    """The job of a TOML file, with ``settings`` (``KEY=VALUE`` strings, as ``--set``) applied first; every key
    checked."""
    data = read_toml(path)
    for s in settings or []:
        apply_setting(data, s)
    return _resolve_files(from_dict(Job, data), Path(path).resolve().parent)


def physics(job: Job) -> dict[str, Any]:
    """The job's solution-deciding keys as flat JSON values (``solver.dx`` ...), kept in checkpoints so that a
    resumed run is checked against them (the device, outputs, and lanes and reordering that change round-off only,
    are left out)."""
    d = dataclasses.asdict(job)
    d.pop("output")
    for k in ("device", "neighbour_lanes", "reorder_interval", "graph"):
        d["solver"].pop(k)
    flat: dict[str, Any] = {}

    def walk(prefix: str, v: Any) -> None:
        if isinstance(v, dict):
            for k, x in v.items():
                walk(f"{prefix}.{k}" if prefix else k, x)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for i, x in enumerate(v):
                walk(f"{prefix}.{x.get('name', i)}", x)
        elif isinstance(v, float) and not math.isfinite(v):
            flat[prefix] = str(v)
        elif prefix.endswith(".file") and v:  # a surface by its name and contents: the same in another checkout
            digest = hashlib.sha256(Path(v).read_bytes()).hexdigest()[:16]
            flat[prefix] = f"{Path(v).name} (sha256 {digest})"
        else:
            flat[prefix] = [list(x) if isinstance(x, tuple) else x for x in v] if isinstance(v, (list, tuple)) else v

    walk("", d)
    return flat


def run(
    job: Job,
    out: str | Path,
    end_time: float | None = None,
    resume: bool = False,
    overwrite: bool = False,
    quiet: bool = False,
    extra: Callable[[Any], dict[str, float]] | None = None,
    extra_columns: list[str] | None = None,
    summary: dict[str, Any] | None = None,
    on_record: Callable[[Any, dict[str, float]], None] | None = None,
    on_step: Callable[[Any], None] | None = None,
    built: Built | None = None,
    options: dict[str, Any] | None = None,
) -> tuple[Built, dict[str, np.ndarray]]:
    """Run a job with every output of ``warp-sph run``: history.csv, frames, checkpoints, summary.json.

    Args:
        job: The job.
        out: Output folder (created when the run starts).
        end_time: Process time [s] to stop at (default: the job's end).
        resume: Continue the run in ``out`` from its checkpoint (the same history as an uninterrupted run).
        overwrite: Replace an earlier run in ``out``.
        quiet: No progress line.
        extra: Extra history values of a state (case-specific measures), columns ``extra_columns``.
        extra_columns: Their names, with units.
        summary: Entries added to summary.json.
        on_record: Called with the simulation and each history row.
        on_step: Called after every step.
        built: The job already built (:func:`warp_sph.job.build.build`), e.g. with a script's additions.
        options: The solution-deciding options kept in the checkpoints and checked on ``resume`` (default: every
            key of the job that decides the solution, :func:`physics`).

    Returns:
        The built job and the history columns.
    """
    from warp_sph import runner
    from warp_sph.io import check_output_dir

    out = Path(out)
    from warp_sph.parallel.run import launched_rank, launched_ranks

    if job.operations:  # a sequence: one run per operation, the workpiece carried (warp_sph.job.operations)
        from warp_sph.job.operations import run_operations

        if launched_ranks() > 1:
            raise InputError("a job of [[operations]] runs on one rank for now: start it without mpiexec.")
        if end_time is not None or built is not None or options is not None:
            raise InputError("a job with [[operations]] runs each to its own end: give each operation's end_time.")
        kw = {"extra": extra, "extra_columns": extra_columns, "summary": summary, "on_record": on_record,
              "on_step": on_step}  # fmt: skip
        return run_operations(job, out, resume, overwrite, quiet, **kw)
    opts = physics(job) if options is None else options
    if resume:  # the folder is checked before the job is built (a large lattice, dies on the device)
        ckpt = out / "checkpoint.npz"
        if not ckpt.is_file():
            raise InputError(f"--resume: no checkpoint.npz in '{out}': give the output folder of an earlier run.")
        added = {f"solver.{f.name}": f.default for f in dataclasses.fields(Solver)}  # keys newer than a checkpoint
        runner.check_resume_options(argparse.Namespace(**opts), ckpt, added)
    elif launched_rank() == 0:  # under mpiexec rank 0 alone looks at (and writes) the output folder
        runner.check_fresh_output(out, overwrite)
    if launched_rank() == 0:
        check_output_dir(out)
    b = built if built is not None else build(job, end_time)
    columns = b.columns + list(extra_columns or [])
    row = b.row if extra is None else (lambda s: {**b.row(s), **extra(s)})
    o = job.output
    info = {"job": job.name, "time_scale": job.solver.time_scale, **(summary or {})}
    sim = b.sim
    if launched_ranks() > 1:  # under mpiexec: the run split over the ranks (docs/METHOD.md §13)
        from warp_sph.parallel.run import decomposed_run

        sim = decomposed_run(b.sim)
        info["ranks"] = launched_ranks()
    hist = runner.run_scene(
        sim,
        out,
        b.end_time,
        row,
        columns,
        frames=o.frames,
        history_every=o.history_every,
        quiet=quiet,
        summary=info,
        on_record=on_record,
        on_step=on_step,
        resume=resume,
        checkpoint_minutes=o.checkpoint_minutes,
        checkpoint_every=o.checkpoint_steps,
        frame_every=o.frame_every,
        options=opts,
        overwrite=overwrite,
    )
    return b, hist


def check(job: Job, probe_steps: int = 5) -> dict[str, Any]:
    """Validate a job without running it: particle count, device memory [bytes], first time step [s], estimated
    steps and run time [s] on the job's device from a short timed probe of ``probe_steps`` steps (after one step
    that compiles the kernels). Nothing is written."""
    t0 = time.perf_counter()
    if job.operations:  # a sequence: the first operation's estimate, every operation checked
        from warp_sph.job import operations

        operations.check(job)
        return check(operations.operation_job(job, job.operations[0]), probe_steps)
    b = build(job)
    sim = b.sim
    capacity = int(getattr(sim, "capacity", 0) or 0)
    sim.step()
    dt0 = float(sim.info.dt)
    capacity = int(getattr(sim.info, "capacity", capacity) or capacity)
    memory = estimate_device_bytes(sim.n, capacity, len(job.dies), lanes=job.solver.neighbour_lanes)
    t1 = time.perf_counter()
    steps0 = sim.step_count
    for _ in range(probe_steps):
        sim.step()
    wall = time.perf_counter() - t1
    per_step = wall / max(sim.step_count - steps0, 1)
    dt = sim.t / sim.step_count
    steps = int(math.ceil(b.end_time / dt))
    return {
        "job": job.name,
        "particles": sim.n,
        "dx_m": job.solver.dx,
        "device": sim.device,
        "device_memory_bytes": int(memory),
        "first_time_step_s": dt0,
        "end_time_s": b.end_time,
        "estimated_steps": steps,
        "probe_seconds_per_step": per_step,
        "estimated_run_seconds": steps * per_step,
        "setup_seconds": t1 - t0,
        "columns": b.columns,
    }


def _check_text(r: dict[str, Any]) -> str:
    mem = r["device_memory_bytes"]
    return "\n".join(
        [
            f"job '{r['job']}': valid",
            f"  particles            {r['particles']}  (dx = {r['dx_m']:g} m)",
            f"  device memory        {mem / 2**20:.1f} MiB on {r['device']} (estimate)",
            f"  first time step      {r['first_time_step_s']:.4e} s",
            f"  end time             {r['end_time_s']:.4e} s",
            f"  estimated steps      {r['estimated_steps']}",
            f"  estimated run time   {r['estimated_run_seconds']:.3g} s on {r['device']} "
            f"({1e3 * r['probe_seconds_per_step']:.3g} ms a step, measured over a few steps; the time step may fall "
            "as the part deforms)",
            f"  history columns      {', '.join(r['columns'])}",
        ]
    )


def parser(command: str = "run", job: str | Path | None = None, description: str = "") -> argparse.ArgumentParser:
    """Options of ``warp-sph run|check JOB.toml``: each replaces the file's value. With ``job`` (a scene script's
    own job file) the job file is an optional first argument defaulting to it."""
    prog = f"warp-sph {command}" if job is None else None
    from warp_sph.console import ArgumentParser

    p = ArgumentParser(prog=prog, description=description or f"{command} a forging job (docs/JOBS.md)")
    if job is None:
        p.add_argument("job", help="job file, e.g. scenes/plate_forging.toml")
    else:
        p.add_argument("--job", default=str(job), help="the job file")
    p.add_argument("--dx", type=float, help="particle spacing [m] (solver.dx)")
    p.add_argument("--device", help="Warp device: cpu or cuda:0 (solver.device)")
    p.add_argument("--time-scale", type=float, help="process speed-up factor (solver.time_scale)")
    p.add_argument("--mass-scaling", type=float, help="density factor (solver.mass_scaling)")
    p.add_argument("--cfl-floor", type=float, help="CFL length floor, fraction of dx (solver.cfl_floor)")
    p.add_argument("--reference-interval", type=int, help="steps between reference updates (solver.reference_interval)")
    p.add_argument(
        "--reorder-every", type=int, metavar="STEPS", help="Z-order re-sort interval (solver.reorder_interval)"
    )
    p.add_argument("--neighbour-lanes", type=int, metavar="LANES", help="threads per particle (solver.neighbour_lanes)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any key of the file, e.g. --set dies.top.mu=0.2 (arrays by name, index or *)",
    )
    if command == "run":
        p.add_argument("--out", type=Path, default=None, help="output folder (default: results/JOB_NAME)")
        p.add_argument("--end-time", type=float, help="stop at this process time [s]")
        p.add_argument("--frames", type=int, help="ParaView frames over the run (output.frames)")
        p.add_argument("--frame-every", type=float, help="process time between frames [s] (output.frame_every)")
        p.add_argument("--history-every", type=int, metavar="STEPS", help="steps between history rows")
        p.add_argument("--checkpoint-minutes", type=float, help="wall-clock minutes between checkpoints")
        p.add_argument("--checkpoint-steps", type=int, help="also checkpoint every this many steps")
        p.add_argument(
            "--resume",
            nargs="?",
            const=True,
            default=False,
            metavar="DIR",
            help="continue the run in DIR (default: --out) from its last checkpoint",
        )
        p.add_argument("--overwrite", action="store_true", help="replace an earlier run in the output folder")
        p.add_argument("--quiet", action="store_true", help="no progress line")
    else:
        p.add_argument("--probe-steps", type=int, default=5, help="steps of the timed probe")
        p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument("--verbose", action="store_true", help="let Warp and VTK print their start-up lines")
    return p


OVERRIDES = {
    "dx": "solver.dx",
    "device": "solver.device",
    "time_scale": "solver.time_scale",
    "mass_scaling": "solver.mass_scaling",
    "cfl_floor": "solver.cfl_floor",
    "reference_interval": "solver.reference_interval",
    "reorder_every": "solver.reorder_interval",
    "neighbour_lanes": "solver.neighbour_lanes",
    "frames": "output.frames",
    "frame_every": "output.frame_every",
    "history_every": "output.history_every",
    "checkpoint_minutes": "output.checkpoint_minutes",
    "checkpoint_steps": "output.checkpoint_steps",
}


def job_from_args(args: argparse.Namespace, settings: list[str] | None = None) -> Job:
    """The job file with the command line's values in place of its own (every one checked as a key of the file);
    ``settings`` (``KEY=VALUE``, a scene script's options) apply before ``--set``. Starts Warp (quietly unless
    ``--verbose``) before anything else touches it."""
    from warp_sph.console import init_warp, quiet_vtk

    init_warp(getattr(args, "verbose", False))
    quiet_vtk(getattr(args, "verbose", False))
    end = getattr(args, "end_time", None)
    if end is not None and not (end > 0 and math.isfinite(end)):
        raise InputError(f"--end-time {end} must be a positive time in seconds.")
    data = read_toml(args.job)
    for s in [*(settings or []), *args.set]:
        apply_setting(data, s)
    for opt, dotted in OVERRIDES.items():
        v = getattr(args, opt, None)
        if v is not None:
            table, k = dotted.split(".")
            data.setdefault(table, {})[k] = v
    try:
        job = from_dict(Job, data)
    except InputError as exc:  # name the option, not only the key
        for opt, dotted in OVERRIDES.items():
            if getattr(args, opt, None) is not None and str(exc).startswith(dotted + " "):
                raise InputError(f"--{opt.replace('_', '-')}: {exc}") from exc
        raise
    return _resolve_files(job, Path(args.job).resolve().parent)


def _guarded(f: Callable[[], int]) -> int:
    from warp_sph.runner import scene_main

    return scene_main(lambda argv: f())


def output_folder(args: argparse.Namespace, job: Job) -> tuple[Path, bool]:
    """The output folder and resume flag of the command line (``--resume DIR`` names the folder)."""
    if isinstance(args.resume, str):
        return Path(args.resume), True
    return (Path(args.out) if args.out is not None else Path("results") / job.name), bool(args.resume)


def run_main(argv: list[str] | None = None) -> int:
    """``warp-sph run JOB.toml [options]``: exit 0 done, 2 refused input, 3 unstable, 130 interrupted."""
    args = parser("run").parse_args(sys.argv[1:] if argv is None else argv)

    def go() -> int:
        job = job_from_args(args)
        out, resume = output_folder(args, job)
        b, hist = run(job, out, end_time=args.end_time, resume=resume, overwrite=args.overwrite, quiet=args.quiet)
        last = {k: float(v[-1]) for k, v in hist.items()}
        from warp_sph.parallel.run import launched_rank

        if launched_rank() != 0:  # a decomposed run: rank 0 reports it
            return 0
        print(
            f"{job.name}: t = {last['time_s']:.4e} s after {int(last['step'])} steps; "
            + ", ".join(
                f"{k} {v:.4g}"
                for k, v in last.items()
                if k.startswith(("force_", "fill_", "flash_", "reaction_", "stroke_"))
            )
            + f"; outputs in {out}"
        )
        return 0

    return _guarded(go)


def check_main(argv: list[str] | None = None) -> int:
    """``warp-sph check JOB.toml [options]``: validate a job and estimate its run; exit 0 valid, 2 refused."""
    args = parser("check").parse_args(sys.argv[1:] if argv is None else argv)

    def go() -> int:
        job = job_from_args(args)
        r = check(job, args.probe_steps)
        print(json.dumps(r, indent=2) if args.json else _check_text(r))
        return 0

    return _guarded(go)
