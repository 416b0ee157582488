"""Running a scene with outputs: common command-line options, progress, history, frames, summary."""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import platform
import signal
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from warp_sph.errors import InputError, SimulationError
from warp_sph.io import (
    FrameWriter,
    HistoryWriter,
    describe_earlier_run,
    earlier_run,
    prepare_output_dir,
    remove_earlier_run,
    write_json,
)
from warp_sph.solver import Simulation

# options that change how a run is done or written, not its solution: a resumed run may differ in them
NOT_PHYSICS = frozenset(
    {"device", "out", "resume", "quiet", "frames", "frame_every", "checkpoint_minutes", "checkpoint_steps",
     "history_every", "neighbour_lanes", "reorder_every", "end_time", "no_snapshots", "post", "parting_radius",
     "overwrite", "verbose"}
)  # fmt: skip


def physics_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scene options that decide the solution (all but :data:`NOT_PHYSICS`), as JSON values; a file (a die's
    STL) by its name and the SHA-256 of its contents, so that the same dies match in another checkout."""
    out: dict[str, Any] = {}
    for k, v in sorted(vars(args).items()):
        if k in NOT_PHYSICS:
            continue
        if isinstance(v, Path):
            v = f"{v.name} (sha256 {hashlib.sha256(v.read_bytes()).hexdigest()[:16]})" if v.is_file() else str(v)
        out[k] = list(v) if isinstance(v, tuple) else v
    return out


def check_resume_options(args: argparse.Namespace, checkpoint: Path, defaults: dict[str, Any] | None = None) -> None:
    """InputError if the checkpoint was written by a run started with other solution-deciding options than
    ``args`` (checkpoints written before the options were kept are not checked; an option the checkpoint lacks,
    one added to warp-sph after it was written, counts as its value in ``defaults``, the behaviour before it)."""
    try:
        with np.load(checkpoint) as data:
            saved = json.loads(str(data["meta"])).get("run_options")
    except Exception as exc:  # not an npz, or not one of ours
        raise InputError(f"--resume: '{checkpoint}' is not a readable checkpoint ({exc}); start a new run.") from exc
    if saved is None:
        return
    now = physics_options(args)
    saved = {k: v for k, v in saved.items() if k not in NOT_PHYSICS}  # as ``now``: e.g. a job's own end_time
    saved = {**{k: v for k, v in (defaults or {}).items() if k in now}, **saved}
    diff = sorted(k for k in set(saved) | set(now) if saved.get(k) != now.get(k))
    if diff:
        was = ", ".join(f"--{k.replace('_', '-')} {saved.get(k)}" for k in diff)
        given = ", ".join(f"--{k.replace('_', '-')} {now.get(k)}" for k in diff)
        raise InputError(
            f"--resume: the run in '{checkpoint.parent}' was started with {was}, this command has {given}: resume "
            "with the options it was started with, or start a new run in another --out folder."
        )


def check_fresh_output(out: Path, overwrite: bool = False) -> None:
    """InputError if ``out`` holds an earlier run (:func:`warp_sph.io.earlier_run`) and ``overwrite`` is off."""
    if not overwrite and earlier_run(out):
        raise InputError(
            f"'{out}' holds an earlier run ({describe_earlier_run(out)}): give another --out, --resume to continue "
            "that run, or --overwrite to replace it."
        )


class Progress:
    """A one-line progress report on stderr: step, time, particle-steps/s, ETA.

    Args:
        n: Particle count.
        end_time: Process time the run ends at [s].
        quiet: Print nothing.
        start_step: The step this leg of the run starts at (a resumed run: its checkpoint's).
        start_time: The process time this leg starts at [s].
    """

    def __init__(
        self, n: int, end_time: float, quiet: bool = False, start_step: int = 0, start_time: float = 0.0
    ) -> None:
        self.n, self.end_time, self.quiet = n, end_time, quiet
        self.start_step, self.start_time = start_step, start_time
        self.t0 = time.perf_counter()
        self.last = 0.0

    def rate_and_eta(self, step: int, t: float, wall: float) -> tuple[float, float]:
        """Particle-steps per second of wall time and the wall time left [s], at ``step`` and process time ``t``
        [s] after ``wall`` seconds of this leg: both from the steps and process time of this leg only (a resumed
        run's earlier steps took none of its wall time). The ETA is NaN before this leg has advanced."""
        rate = self.n * (step - self.start_step) / max(wall, 1e-9)
        span = self.end_time - self.start_time
        done = min(1.0, (t - self.start_time) / span) if span > 0 else 1.0
        eta = wall * (1 - done) / done if done > 0 else float("nan")
        return rate, eta

    def update(self, sim: Simulation, force: bool = False) -> None:
        """Rewrite the line (at most every 2 s unless ``force``)."""
        now = time.perf_counter()
        if self.quiet or (now - self.last < 2.0 and not force):
            return
        self.last = now
        rate, eta = self.rate_and_eta(sim.step_count, sim.t, now - self.t0)
        frac = min(1.0, sim.t / self.end_time)
        sys.stderr.write(
            f"\rstep {sim.step_count:8d}  t = {sim.t:.4e} s ({100 * frac:5.1f}%)  "
            f"{rate:.3g} particle-steps/s  ETA {eta:7.0f} s "
        )
        sys.stderr.flush()


def run_scene(
    sim: Simulation,
    out: Path,
    end_time: float,
    history_row: Callable[[Simulation], dict[str, float]],
    columns: list[str],
    frames: int = 20,
    history_every: int = 10,
    quiet: bool = False,
    summary: dict[str, Any] | None = None,
    on_record: Callable[[Simulation, dict[str, float]], None] | None = None,
    on_step: Callable[[Simulation], None] | None = None,
    resume: bool = False,
    checkpoint_minutes: float = 10.0,
    checkpoint_every: int | None = None,
    good_state_every: int = 200,
    frame_every: float | None = None,
    options: dict[str, Any] | None = None,
    overwrite: bool = False,
) -> dict[str, np.ndarray]:
    """Run to ``end_time`` [s] writing ``history.csv`` (every ``history_every`` steps), frames
    (particles.pvd, and die_NAME.pvd with each die's surface),
    ``checkpoint.npz`` (every ``checkpoint_minutes`` of wall time or ``checkpoint_every`` steps,
    and at the end) and ``summary.json`` into ``out``. With ``resume`` the run continues from the
    checkpoint in ``out`` and gives the same history as an uninterrupted run. An instability stops
    the run with the outputs so far intact, a last frame (of the failed state, to see what went
    wrong) and ``checkpoint.npz`` of the last state that passed a health check (kept in host
    memory every ``good_state_every`` steps), so ``--resume`` restarts from before the fault
    (e.g. with a smaller CFL number). ``summary.json`` gives the wall time [s] of this leg (``wall_s``) and of
    all legs (``wall_total_s``: each resumed leg counted from the checkpoint it started at, so the time an
    uninterrupted run would have taken, plus the restarts). ``options`` (the scene's solution-deciding options,
    :func:`physics_options`) go into the checkpoints, for ``--resume`` to check.

    A folder that holds an earlier run (:func:`warp_sph.io.earlier_run`) is refused with an InputError, nothing
    touched, unless ``resume`` (continue it) or ``overwrite`` (its outputs are deleted first); the folder is
    created here, when the run starts. Ctrl-C (SIGINT) and SIGTERM in the step loop end the run after the step
    in progress, as a time limit does: a checkpoint of that whole step, the history, a last frame and
    summary.json (status "interrupted"), then :class:`Terminated`; a second Ctrl-C stops at once (the last
    periodic checkpoint is kept). The handlers are installed for the step loop when this runs in the main
    thread, and the previous ones restored after it. Returns the history columns (from the start of the run)."""
    if frame_every is not None and not frame_every > 0:  # (before anything is written)
        raise InputError(f"--frame-every {frame_every} s must be positive.")
    if checkpoint_every is not None and checkpoint_every < 1:
        raise InputError(f"--checkpoint-steps {checkpoint_every} must be >= 1 step.")
    # a run decomposed over several ranks (warp_sph.parallel.run.ParallelRun): every rank steps and gathers alike,
    # rank 0 alone writes; one rank: the same calls, no messages
    root = getattr(sim, "is_root", True)
    agree = getattr(sim, "any", lambda flag: flag)  # the ranks' flags combined, so that each takes the same branch
    quiet = quiet or not root
    if not resume:
        if root:
            check_fresh_output(out, overwrite)
            if overwrite:
                remove_earlier_run(out)
    elif not (Path(out) / "checkpoint.npz").is_file():
        raise InputError(f"resume: no checkpoint.npz in '{out}': give the output folder of an earlier run.")
    out = prepare_output_dir(out) if root else Path(out)
    sim.run_options = options
    ckpt = out / "checkpoint.npz"
    if resume:
        sim.restore(ckpt)
    hist = (HistoryWriter(out / "history.csv", columns, sim.step_count if resume else None, history_every) if root
            else _NoOutput())  # fmt: skip
    if frame_every is not None:
        frames = max(1, int(math.ceil(end_time / frame_every - 1e-9)))
    frame_writer = FrameWriter if root else _NoFrames
    fw = frame_writer(out, resume_time=sim.t if resume else None) if frames > 0 else None
    die_writers = (
        {d.name: frame_writer(out, f"die_{d.name}", resume_time=sim.t if resume else None) for d in sim.scene.dies}
        if frames > 0
        else {}
    )

    def write_frame(s: Simulation) -> None:
        fields = s.fields()
        for more in s.particle_fields.values():  # e.g. the laps' marks (body order)
            fields.update(more())
        fw.write(s.t, fields)
        for name, pts, tri in s.die_surfaces():
            fields = s.die_fields[name]() if name in s.die_fields else None  # die loads per vertex
            die_writers[name].write_surface(s.t, pts, tri, fields)

    if frame_every is not None:  # frames at a fixed interval of process time, and the last one
        frames = max(1, int(math.ceil(end_time / frame_every - 1e-9)))
        frame_times = [min(k * frame_every, end_time) for k in range(frames + 1)]
    else:
        frame_times = [end_time * k / frames for k in range(frames + 1)] if frames > 0 else []
    next_frame = len(fw.entries) if fw is not None else 0
    if hasattr(sim, "bcast"):
        next_frame = sim.bcast(next_frame)  # the frames rank 0 has written (a resumed run)
    last_ckpt = time.perf_counter()
    progress = Progress(sim.n, end_time, quiet, sim.step_count, sim.t)
    rows: list[dict[str, float]] = []
    if resume and (hist.kept if root else True):
        from warp_sph.io import read_history

        old = read_history(out / "history.csv")
        rows = [{c: float(old[c][i]) for c in columns} for i in range(len(old[columns[0]]))]
    wall0 = time.perf_counter()
    wall_before = sim.wall_s  # the legs before this one (from the checkpoint resumed from; 0 for a fresh run)

    def stamp() -> None:  # the wall time of all legs up to the current state, kept in snapshots and checkpoints
        sim.wall_s = wall_before + time.perf_counter() - wall0

    monitor = {"min_neighbours": 10**9, "max_unsupported_particles": 0, "max_cond_L": 0.0, "max_regularised_L": 0}

    def track(m: dict[str, float], step: int) -> None:
        if m["unsupported_particles"] > monitor["max_unsupported_particles"] and not quiet:
            sys.stderr.write(
                f"\nwarning: {m['unsupported_particles']} particles have lost their support (fewer than 4 "
                f"neighbours) at step {step}: torn off or flying free; they carry no stress.\n"
            )
        monitor["min_neighbours"] = min(monitor["min_neighbours"], m["min_neighbours"])
        monitor["max_unsupported_particles"] = max(monitor["max_unsupported_particles"], m["unsupported_particles"])
        monitor["max_cond_L"] = max(monitor["max_cond_L"], m["max_cond_L"])
        monitor["max_regularised_L"] = max(monitor["max_regularised_L"], m["regularised_L"])

    def record(s: Simulation) -> None:
        if s.step_count > 0:  # particle disorder, tracked into summary.json (lists exist from step 1)
            track(s.support_monitor(), s.step_count)
        row = history_row(s)
        hist.write(row)
        rows.append(row)
        if on_record is not None:
            on_record(s, row)

    if not rows:
        record(sim)
    good = sim.snapshot()  # the last state known to be healthy
    status = "completed"
    message = ""
    whole_step = True  # False while an exception may have left a step half done
    _STOP.armed, _STOP.signum = True, None  # SIGINT, SIGTERM from now on end the run after the current step
    handlers = _catch_stop_signals()
    try:
        while sim.t < end_time * (1 - 1e-12):
            if agree(_STOP.signum is not None):  # asked to stop (Ctrl-C, SIGTERM): a checkpoint of this whole step
                sim.check_health()
                stamp()
                sim.checkpoint(ckpt)
                status = "interrupted"
                message = (
                    f"stopped by {_signal_name(_STOP.signum or signal.SIGTERM)} at step {sim.step_count} "
                    f"(t = {sim.t:.6e} s); "
                    f"checkpoint written, continue with --resume"
                )
                break
            if fw is not None and next_frame < len(frame_times) and sim.t >= frame_times[next_frame] * (1 - 1e-9):
                write_frame(sim)
                next_frame += 1
            if sim.finished:  # a press ended the run before its end time: a whole run, said why
                message = sim.finished
                break
            sim.step()
            if on_step is not None:
                on_step(sim)
            if sim.step_count % history_every == 0:
                record(sim)
            if good_state_every and sim.step_count % good_state_every == 0:
                sim.check_health()
                stamp()
                good = sim.snapshot()
            due = checkpoint_every is not None and sim.step_count % checkpoint_every == 0
            if due or agree(time.perf_counter() - last_ckpt > 60.0 * checkpoint_minutes):
                sim.check_health()  # never checkpoint a bad state
                stamp()
                sim.checkpoint(ckpt)
                last_ckpt = time.perf_counter()
            progress.update(sim)
    except SimulationError as exc:
        status, message = "unstable", str(exc)
        sim.checkpoint(ckpt, good)
        message += f" The last good state (step {good['meta']['step_count']}) is in {ckpt}."
    except BaseException as exc:  # a second Ctrl-C, or an error: keep the last periodic checkpoint, write no new one
        status, message, whole_step = "interrupted", repr(exc), False
        raise
    finally:
        _STOP.armed = False
        _restore_signals(handlers)
        # an exception may land inside a step (stage arrays half updated): record only whole steps
        if whole_step and (not rows or rows[-1].get("step") != sim.step_count):
            record(sim)
        if fw is not None:
            write_frame(sim)
        stamp()
        if status == "completed":
            sim.checkpoint(ckpt)
        hist.close()
        progress.update(sim, force=True)
        if not quiet:
            sys.stderr.write("\n")
        info = {
            "status": status,
            "message": message,
            "scene": sim.scene.name,
            "device": sim.device,
            "particles": sim.n,
            "dx_m": sim.dx,
            "steps": sim.step_count,
            "time_s": sim.t,
            "wall_s": time.perf_counter() - wall0,  # this leg
            "wall_total_s": sim.wall_s,  # every leg, each resumed one counted from its checkpoint
            "python": platform.python_version(),
            "settings": vars(sim.settings),
            "material": vars(sim.material),
            "final": rows[-1] if rows else {},
            "support_monitor": monitor,
        }
        for name, monitor in sim.host_state.items():  # what the monitors found (e.g. the laps)
            if hasattr(monitor, "summary"):
                info[name] = monitor.summary(sim)
        if sim.presses:
            info["presses"] = {name: {"kind": p.kind, **p.state()} for name, p in sim.presses.items()}
        try:
            import warp

            info["warp"] = warp.__version__
        except ImportError:  # pragma: no cover
            pass
        info.update(summary or {})
        if root:
            write_json(out / "summary.json", info)
    result = {c: np.array([r[c] for r in rows]) for c in columns}
    x = next((c for c in ("stroke", "end_displacement") if c in result), "time")
    if root:
        plot_energies(result, out / "energies.png", x)
    if status == "interrupted":
        raise Terminated(message)
    if status != "completed":
        raise SimulationError(message)
    return result


class _NoOutput:
    """What a rank other than rank 0 of a decomposed run writes: nothing (rank 0 writes the run's files)."""

    kept = 0

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.entries: list = []

    def write(self, *args: Any, **kwargs: Any) -> None:
        pass

    def write_surface(self, *args: Any, **kwargs: Any) -> None:
        pass

    def close(self) -> None:
        pass


_NoFrames = _NoOutput


ENERGY_COLUMNS = [
    "kinetic_energy_J",
    "internal_energy_J",
    "plastic_work_J",
    "external_work_J",
    "contact_dissipation_J",
    "numerical_dissipation_J",
    "energy_balance_error",
    "ke_over_ie",
]


def energy_row(sim: Simulation, factor: float = 1.0) -> dict[str, float]:
    """The energy ledger for a history row [J], times ``factor`` (the symmetry multiple: 4 for a quarter model).

    The keys are the history columns (:data:`ENERGY_COLUMNS`, SI units in their names): internal_energy_J is the
    stored elastic energy; energy_balance_error is the ledger's residual over the energy put in (external work +
    initial kinetic energy), a fraction; ke_over_ie is kinetic over internal (elastic + plastic) energy.
    """
    e = sim.energies()
    supplied = e["external"] + sim.kinetic0
    ie = e["elastic"] + e["plastic"]
    return {
        "kinetic_energy_J": factor * e["kinetic"],
        "internal_energy_J": factor * e["elastic"],
        "plastic_work_J": factor * e["plastic"],
        "external_work_J": factor * e["external"],
        "contact_dissipation_J": factor * e["contact_dissipation"],
        "numerical_dissipation_J": factor * e["numerical_dissipation"],
        "energy_balance_error": e["balance_error"] / supplied if abs(supplied) > 0 else 0.0,
        "ke_over_ie": e["kinetic"] / ie if ie > 0 else 0.0,
    }


HEAT_COLUMNS = [
    "mean_temperature_C",
    "min_temperature_C",
    "max_temperature_C",
    "heat_content_change_J",
    "heat_from_dies_J",
    "heat_from_air_J",
    "plastic_heat_J",
    "friction_heat_J",
    "heat_balance_error",
    "dt_mechanical_s",
    "dt_thermal_s",
]


def heat_row(sim: Simulation, factor: float = 1.0) -> dict[str, float]:
    """The temperatures [C] and heats [J] of a hot run's history row (:data:`HEAT_COLUMNS`), heats times ``factor``
    (the symmetry multiple). heat_balance_error is the ledger with heat over the energy put in: work of the dies
    and constraints + initial kinetic energy + heat from dies and air, against kinetic + stored elastic + the
    plastic work not turned into heat + upwind dissipation + the dies' share of the friction heat + the change
    of the heat content; dt_mechanical_s and dt_thermal_s are the limits of the last step (the smaller one ran)."""
    e, h = sim.energies(), sim.heat.summary(sim.reductions.sum)
    supplied = e["external"] + sim.kinetic0 + max(e["heat_from_dies"] + e["heat_from_air"], 0.0)
    return {
        "mean_temperature_C": h["mean_temperature"] - 273.15,
        "min_temperature_C": h["min_temperature"] - 273.15,
        "max_temperature_C": h["max_temperature"] - 273.15,
        "heat_content_change_J": factor * h["heat_content_change"],
        "heat_from_dies_J": factor * h["heat_from_dies"],
        "heat_from_air_J": factor * h["heat_from_air"],
        "plastic_heat_J": factor * h["plastic_heat"],
        "friction_heat_J": factor * h["friction_heat"],
        "heat_balance_error": e["heat_balance_error"] / supplied if abs(supplied) > 0 else 0.0,
        "dt_mechanical_s": sim.time_step.mechanical,
        "dt_thermal_s": sim.time_step.thermal,
    }


def plot_energies(hist: dict[str, np.ndarray], path: Path, x: str = "time") -> Path | None:
    """PNG of the energy ledger over ``x`` (a history column; ``"time"``, ``"stroke"`` or ``"end_displacement"`` name
    the columns with units, and for ``"time"`` a stroke or end displacement column is preferred where there is one):
    the work put in against where it went."""
    if not all(c in hist for c in ENERGY_COLUMNS[:6]):
        return None
    names = {"time": ["stroke_m", "end_displacement_m", "time_s", "time"], "stroke": ["stroke_m", "stroke"],
             "end_displacement": ["end_displacement_m", "end_displacement"]}.get(x, [x])  # fmt: skip
    x = next((c for c in names if c in hist), None)
    if x is None or len(hist[x]) < 2:
        return None
    try:
        import matplotlib
    except ImportError:  # pragma: no cover (pyvista brings matplotlib)
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    length = x.startswith(("stroke", "end_displacement"))
    scale, label = (1e3, f"{x.removesuffix('_m')} [mm]") if length else (1e6, "time [us]")
    u = scale * hist[x]
    parts = [
        ("kinetic_energy_J", "kinetic"),
        ("internal_energy_J", "stored elastic"),
        ("plastic_work_J", "plastic work"),
        ("contact_dissipation_J", "contact (friction, impact)"),
        ("numerical_dissipation_J", "upwind dissipation"),
    ]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.stackplot(u, *[hist[c] for c, _ in parts], labels=[lab for _, lab in parts], alpha=0.8)
    supplied = hist["external_work_J"] + hist["kinetic_energy_J"][0]  # (the first row is t = 0)
    ax.plot(u, supplied, "k--", lw=1.5, label="work put in (external + initial kinetic)")
    ax.set_xlabel(label)
    ax.set_ylabel("energy, whole part [J]")
    err = hist["energy_balance_error"][-1]
    ax.set_title(f"energy ledger: balance error {err:.2%} of the work put in", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def smoothstep_ramp(v_max: float, ramp_time: float) -> tuple[Callable[[float], float], Callable[[float], float]]:
    """Velocity v(t) rising smoothly (C1) from 0 to v_max over ramp_time [s], and its integral u(t) [m]."""

    def v(t: float) -> float:
        s = min(max(t / ramp_time, 0.0), 1.0)
        return v_max * s * s * (3 - 2 * s)

    def u(t: float) -> float:
        if t < ramp_time:
            s = max(t, 0.0) / ramp_time
            return v_max * ramp_time * (s**3 - 0.5 * s**4)
        return v_max * (0.5 * ramp_time + t - ramp_time)

    return v, u


class Terminated(Exception):
    """The run was asked to stop (Ctrl-C, or SIGTERM from e.g. a batch system's time limit)."""


class _StopRequest:
    """The stop signals' flag: inside :func:`run_scene`'s step loop (``armed``) SIGINT or SIGTERM only sets
    ``signum`` and the loop stops after the step it is in, with a checkpoint of that step; outside it SIGTERM
    raises :class:`Terminated` and SIGINT ``KeyboardInterrupt``; a second SIGINT in the loop raises
    ``KeyboardInterrupt`` at once."""

    armed = False
    signum: int | None = None


_STOP = _StopRequest()


def _signal_name(signum: int) -> str:
    if signum == signal.SIGINT:
        return "Ctrl-C (SIGINT)"
    try:
        return signal.Signals(signum).name
    except ValueError:  # pragma: no cover
        return f"signal {signum}"


def _terminate(signum: int, frame: object) -> None:
    if _STOP.armed:
        if _STOP.signum is not None and signum == signal.SIGINT:  # Ctrl-C twice: stop now
            raise KeyboardInterrupt
        if _STOP.signum is None and signum == signal.SIGINT:
            sys.stderr.write("\nCtrl-C: stopping after this step with a checkpoint (Ctrl-C again: stop at once)\n")
            sys.stderr.flush()
        _STOP.signum = signum
        return
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(f"stopped by {_signal_name(signum)} outside the step loop (in the set-up or the final outputs)")


def _catch_stop_signals() -> dict[int, Any]:
    """Route SIGINT and SIGTERM to :func:`_terminate` (main thread only: elsewhere signals cannot be caught);
    returns the previous handlers."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, _terminate)
    return previous


def _restore_signals(previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def scene_main(main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """Run a scene's main, turning input errors into a message and exit code 2 (no traceback).

    Ctrl-C (SIGINT) and SIGTERM (a time limit, ``timeout``, a batch scheduler) end a running simulation after
    the step it is in: a checkpoint of that step, the history, a last frame and summary.json (status
    "interrupted") are written, so ``--resume`` loses nothing; before the step loop (setup, kernel
    compilation) they stop at once, and so does a second Ctrl-C. Exit code 130.
    """
    code = 1
    try:
        code = _scene_main(main, argv)
        return code
    except BaseException:  # an error: its traceback before a decomposed run's ranks are stopped
        from warp_sph.parallel.run import launched_ranks

        if launched_ranks() > 1:
            traceback.print_exc()
        raise
    finally:
        if code:
            _stop_other_ranks(code)


def _stop_other_ranks(code: int) -> None:
    """Under mpiexec, a rank that stops (refused input, an instability, an error) stops the others with its exit
    code, rather than leave them waiting for it in the next exchange."""
    from warp_sph.parallel.run import launched_ranks

    if launched_ranks() > 1:  # (importing mpi4py joins the ranks' MPI world, if this rank had not yet)
        from mpi4py import MPI

        sys.stderr.flush()
        MPI.COMM_WORLD.Abort(code)


def _scene_main(main: Callable[[list[str] | None], int], argv: list[str] | None) -> int:
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return main(argv)
    except InputError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2
    except SimulationError as exc:
        sys.stderr.write(f"\nstopped: {exc}\n")
        return 3
    except Terminated as exc:
        sys.stderr.write(f"\ninterrupted: {exc}\n")
        return 130
    except KeyboardInterrupt:
        sys.stderr.write(
            "\ninterrupted at once (Ctrl-C outside a step or twice): the outputs so far are kept; --resume "
            "continues from the last periodic checkpoint if one was written\n"
        )
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
