"""Benchmark: particle-steps per second of the elastic core on an elastic block.

Usage:
    python bench/bench_elastic.py --device cpu --sizes 1000 8000 27000
    python bench/bench_elastic.py --device cuda:0 --sizes 100000 1000000 4000000

A particle-step is one particle advanced one full SSP-RK3 step (neighbour rebuild included).
Kernels are compiled and the first steps run before timing. Writes one CSV row per size.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402


def block_scene(
    n_target: int, plastic: bool = False, shuffle: bool = False, morton: bool = False, hot: bool = False
) -> ws.Scene:
    """A cube of about n_target particles, dx = 1 mm, copper (elastic, or Table 2 J2 plasticity), random velocity;
    ``shuffle``: the particles in random order instead of the lattice's (neighbours far apart in memory, as after
    large flow: the gain a reordering by grid cell could give); ``morton``: then sorted along a Z-order curve
    (``Body.in_spatial_order``); ``hot``: with heat transfer (copper's k 390 W/(m K), c 385 J/(kg K), at 900 K
    in air at 293 K: conduction, free-surface exchange, plastic heat every step)."""
    side = round(n_target ** (1 / 3))
    dx = 1e-3
    body = ws.box((0, 0, 0), (side * dx,) * 3, dx)
    if shuffle:
        body = body.reordered(np.random.default_rng(1).permutation(body.count))
    if morton:
        body = body.in_spatial_order()
    rng = np.random.default_rng(0)
    v0 = rng.normal(scale=0.1, size=(body.count, 3))
    mat = ws.Material.copper() if plastic else ws.Material(E=117e9, nu=0.35, rho0=8930.0, name="copper-elastic")
    heat = None
    if hot:
        mat = dataclasses.replace(mat, thermal=ws.ThermalProperties(390.0, 385.0, expansion=1.7e-5))
        heat = ws.HeatConditions(900.0, air_film=20.0, emissivity=0.5)
    return ws.Scene(body, mat, initial_velocity=v0, name="elastic-block", heat=heat)


def bench(
    device: str,
    n_target: int,
    warmup: int,
    steps: int,
    plastic: bool = False,
    graph: bool = True,
    shuffle: bool = False,
    skin: float = 0.0,
    morton: bool = False,
    reorder: int = 0,
    hot: bool = False,
    compact: bool = False,
) -> dict:
    scene = block_scene(n_target, plastic, shuffle, morton, hot)
    settings = ws.SolverSettings(
        device=device, graph=graph, verlet_skin=skin, reorder_interval=reorder, compact_records=compact
    )
    sim = ws.Simulation(scene, settings)
    sim.run(steps=warmup)
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    sim.run(steps=steps)
    wp.synchronize_device(device)
    wall = time.perf_counter() - t0
    mean_nbr = float(np.mean(sim.count.numpy()))
    # per-phase breakdown in separate, synchronised steps (not part of the throughput figure)
    sim.profile = {}
    prof_steps = max(3, steps // 4)
    sim.run(steps=prof_steps)
    breakdown = {k: 1e3 * v / prof_steps for k, v in sorted(sim.profile.items(), key=lambda kv: -kv[1])}
    mem = None
    if device.startswith("cuda"):
        mem = wp.get_device(device).total_memory - wp.get_device(device).free_memory
    return {
        "device": wp.get_device(device).name,
        "material": scene.material.name + (" hot" if hot else ""),
        "graph": graph,
        "order": ("shuffled" if shuffle else "lattice")
        + ("+morton" if morton else "")
        + (f"+reorder{reorder}" if reorder else ""),
        "verlet_skin": skin,
        "compact_records": compact,
        "candidate_builds": sim.neighbour_search.candidate_builds,
        "particles": sim.n,
        "steps": steps,
        "seconds": wall,
        "particle_steps_per_s": sim.n * steps / wall,
        "mean_neighbours": mean_nbr,
        "pair_interactions_per_s": sim.n * steps * mean_nbr / wall,
        "ms_per_step": 1e3 * wall / steps,
        "bytes_per_particle_device": (mem / sim.n) if mem else math.nan,
        "breakdown_ms_per_step": breakdown,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu", help="Warp device (cpu, cuda:0)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 8000], help="particle counts (cubes)")
    ap.add_argument("--warmup", type=int, default=3, help="untimed steps first (compilation, caches)")
    ap.add_argument("--steps", type=int, default=20, help="timed steps")
    ap.add_argument("--plastic", action="store_true", help="J2-plastic copper (return map every stage)")
    ap.add_argument("--hot", action="store_true", help="with heat transfer (conduction, air, plastic heat)")
    ap.add_argument("--no-graph", action="store_true", help="launch every kernel from Python (SolverSettings.graph)")
    ap.add_argument("--shuffle", action="store_true", help="particles in random order (no memory locality)")
    ap.add_argument("--morton", action="store_true", help="then sort the particles along a Z-order curve")
    ap.add_argument("--compact-records", action="store_true", help="float32 neighbour records (compact_records)")
    ap.add_argument("--skin", type=float, default=0.0, help="Verlet skin [dx] (SolverSettings.verlet_skin)")
    ap.add_argument(
        "--reorder-every",
        type=int,
        default=0,
        help="re-sort the rows every this many steps (SolverSettings.reorder_interval); with --warmup N+1 and "
        "--steps < N the timed steps follow one re-sort and include none",
    )
    ap.add_argument("--csv", type=Path, default=None, help="append the rows to this CSV file")
    args = ap.parse_args()
    wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
    rows = []
    for n in args.sizes:
        r = bench(
            args.device,
            n,
            args.warmup,
            args.steps,
            args.plastic,
            graph=not args.no_graph,
            shuffle=args.shuffle,
            skin=args.skin,
            morton=args.morton,
            reorder=args.reorder_every,
            hot=args.hot,
            compact=args.compact_records,
        )
        print(json.dumps(r), flush=True)
        rows.append(r)
    if args.csv:
        new = not args.csv.exists()
        with args.csv.open("a", newline="") as fh:
            w = csv.writer(fh)
            if new:
                w.writerow(
                    [
                        "device",
                        "material",
                        "graph",
                        "order",
                        "verlet_skin",
                        "particles",
                        "particle_steps_per_s",
                        "pair_interactions_per_s",
                        "mean_neighbours",
                        "ms_per_step",
                        "bytes_per_particle_device",
                        "breakdown_ms_per_step",
                    ]
                )
            for r in rows:
                w.writerow([r["device"], r["material"], r["graph"], r["order"], r["verlet_skin"], r["particles"],
                            f"{r['particle_steps_per_s']:.4g}",
                            f"{r['pair_interactions_per_s']:.4g}", f"{r['mean_neighbours']:.1f}",
                            f"{r['ms_per_step']:.4g}", f"{r['bytes_per_particle_device']:.0f}",
                            json.dumps(r["breakdown_ms_per_step"])])  # fmt: skip


if __name__ == "__main__":
    main()
