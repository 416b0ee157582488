"""Benchmark a scene script's step: ms per step, the per-phase breakdown and where the host spends its time.

Usage:
    python bench/bench_scene.py complex_die_forging --device cuda:0 --dx 5e-4 --time-scale 100 --ghost-dies
    python bench/bench_scene.py plate_forging --device cpu --dx 4e-3 --steps 20 --json OUT/bench_plate.json

The first argument names a script in scenes/ (over its job file scenes/NAME.toml); every other argument goes to
that script's parser (its defaults otherwise). The scene is built, ``--warmup`` steps run untimed (kernel
compilation, first neighbour build), then ``--steps`` timed steps, then as many steps again with each phase
synchronised and timed (``Simulation.profile``, not part of the ms/step figure), and, with ``--cprofile``, as
many again under Python's profiler (host time per function: launches, host-device copies, synchronisations).
It also times what a run does besides stepping (`warp_sph.runner.run_scene`): the scene's history row with the
support monitor (every ``--history-every`` steps in a run) and the state snapshot (every 200 steps), each the mean
of five synchronised calls [ms].
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import io
import json
import pstats
import sys
import time
from pathlib import Path

import numpy as np
import warp as wp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenes"))


def kernel_times(sim, steps: int) -> dict[str, float]:
    """GPU time of each kernel and copy over ``steps`` plain steps (launched one by one, so every launch is timed
    by CUDA events), in ms a step, largest first, with their total."""
    graph = sim.settings.graph
    sim.settings.graph = False
    wp.timing_begin(cuda_filter=wp.TIMING_KERNEL | wp.TIMING_MEMCPY | wp.TIMING_MEMSET)
    sim.run(steps=steps)
    results = wp.timing_end()
    sim.settings.graph = graph
    per: dict[str, float] = {}
    for r in results:
        per[r.name] = per.get(r.name, 0.0) + r.elapsed / steps
    out = {k: round(v, 4) for k, v in sorted(per.items(), key=lambda kv: -kv[1])}
    return {"total": round(sum(per.values()), 4), **out}


def graph_replay_ms(sim, steps: int) -> float | None:
    """Wall time of replaying the captured stages and commit ``steps`` times back to back [ms a replay]: the GPU
    time of a step's stages without the host's part of the step (None: the step is not captured)."""
    graph = sim.integrator.graph
    if graph is None:
        return None
    wp.synchronize_device(sim.device)
    t0 = time.perf_counter()
    for _ in range(steps):
        wp.capture_launch(graph)
    wp.synchronize_device(sim.device)
    return round(1e3 * (time.perf_counter() - t0) / steps, 4)


def bench_scene(
    module: str, scene_args: list[str], warmup: int, steps: int, host_profile: bool, kernels: bool = False
) -> dict:
    """Build ``scenes/<module>.py`` with ``scene_args`` and time its steps; returns the measurements."""
    scene = importlib.import_module(module)
    args = scene.parser().parse_args(scene_args)
    if hasattr(scene, "build"):  # the built job, the job and the script's extra measures
        built, _, measures = scene.build(args)
    else:  # a script that adds no measures to its job's history
        from warp_sph.job.commands import job_from_args

        built, measures = job_from_args(args, scene.settings(args)).build(args.end_time), None
    sim = built.sim

    def row(s):
        return built.row(s) if measures is None else {**built.row(s), **measures(s)}

    dev = sim.device
    sim.run(steps=warmup)
    wp.synchronize_device(dev)
    t0 = time.perf_counter()
    sim.run(steps=steps)
    wp.synchronize_device(dev)
    wall = (time.perf_counter() - t0) / steps
    sim.profile = {}
    sim.run(steps=steps)
    phases = {k: round(1e3 * v / steps, 4) for k, v in sorted(sim.profile.items(), key=lambda kv: -kv[1])}
    sim.profile = None
    extra = {}
    for name, call in (("history_row_ms", lambda: (row(sim), sim.support_monitor())), ("snapshot_ms", sim.snapshot)):
        call()  # first use: any kernels compile
        wp.synchronize_device(dev)
        t1 = time.perf_counter()
        for _ in range(5):
            call()
        wp.synchronize_device(dev)
        extra[name] = round(1e3 * (time.perf_counter() - t1) / 5, 4)
    out = {
        "scene": module,
        "args": " ".join(scene_args),
        "device": wp.get_device(dev).name,
        "particles": sim.n,
        "ms_per_step": 1e3 * wall,
        "particle_steps_per_s": sim.n / wall,
        "mean_neighbours": float(np.mean(sim.count.numpy())),
        "dt_s": sim.info.dt,
        "phases_ms_per_step": phases,
        **extra,
    }
    if kernels and wp.get_device(dev).is_cuda:
        out["kernel_ms_per_step"] = kernel_times(sim, steps)
    if host_profile:
        prof = cProfile.Profile()
        prof.enable()
        sim.run(steps=steps)
        wp.synchronize_device(dev)
        prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(25)
        out["host_profile_top25"] = buf.getvalue()
    if kernels:  # last: replaying one step's stages again and again moves the state on without its time
        out["graph_replay_ms"] = graph_replay_ms(sim, steps)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", help="a script in scenes/ (without .py), e.g. complex_die_forging")
    ap.add_argument("--warmup", type=int, default=10, help="untimed steps first (compilation, caches)")
    ap.add_argument("--steps", type=int, default=40, help="timed steps (and as many for each profile)")
    ap.add_argument("--cprofile", action="store_true", help="also profile the host side of the steps")
    ap.add_argument(
        "--kernel-times",
        action="store_true",
        help="also the GPU time of each kernel (CUDA events) and of the captured stages replayed",
    )
    ap.add_argument("--json", type=Path, default=None, help="write the measurements to this JSON file")
    args, scene_args = ap.parse_known_args(argv)
    if args.warmup < 1 or args.steps < 1:
        ap.error("--warmup and --steps must be >= 1")
    if not (ROOT / "scenes" / f"{args.scene}.py").is_file():
        ap.error(f"no scene script scenes/{args.scene}.py")
    wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
    if "--out" not in scene_args:
        scene_args += ["--out", "/tmp/bench_scene_out"]
    r = bench_scene(args.scene, scene_args, args.warmup, args.steps, args.cprofile, args.kernel_times)
    text = json.dumps(r, indent=1)
    print(text.replace("\\n", "\n"))
    if args.json:
        args.json.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
