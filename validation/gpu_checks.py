"""Long-run checks that need a GPU: soak, determinism across fresh processes, memory limit.

    python validation/gpu_checks.py soak --device cuda:0 --steps 100000 --out results/soak
    python validation/gpu_checks.py determinism --device cuda:0
    python validation/gpu_checks.py memory --device cuda:0

soak: a free elastic copper bar (48 x 8 x 8 particles, dx = 1 mm, first longitudinal mode, 1 m/s)
stepped ``--steps`` times; every 1000 steps it writes t, kinetic + elastic energy and the linear
momentum to OUT/soak.csv, and at the end the figures (largest one-step energy rise relative to E0,
total energy loss, momentum drift relative to sum m|v|) to OUT/soak.json. The upwind terms only
dissipate, so the energy must never rise; linear momentum is conserved to round-off.

determinism: the same elasto-plastic run in two fresh processes; prints whether the final state
is bitwise identical.

graph: the elasto-plastic block of the benchmark (--particles, default 32 768, random velocity) stepped 50 times
with the step replayed from a captured graph and with every kernel launched from Python; prints the largest relative
difference of each state array and whether the two are bitwise identical (expected: within 1e-12 relative).

optimised: the identity check with every performance option on. A shuffled elasto-plastic block (--particles, default
32 768, random velocity of 20 m/s so that it yields) stepped 60 times plainly (no graph, no skin, the particles kept
in their order) and optimised (graph replay, Verlet skin 0.3 dx, Z-order re-sort every 20 steps, --lanes threads
per particle in the neighbour passes); prints the largest
difference of each output field (body order) relative to the field's largest magnitude (expected: within 1e-12 on the
state's fields; the displacement is printed beside them).

memory: asks for a block larger than the free device memory and prints the refusal (which must
name how many particles fit), then allocates a block of 80% of that figure to show it does fit.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warp_sph as ws  # noqa: E402
from warp_sph.errors import InputError  # noqa: E402


def soak(args: argparse.Namespace) -> None:
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
    args.out.mkdir(parents=True, exist_ok=True)
    L, dx = 48e-3, 1e-3
    body = ws.box((0, 0, 0), (L, 8e-3, 8e-3), dx)
    mat = ws.Material(E=117e9, nu=0.35, rho0=8930.0, name="copper-elastic")

    def vel(x: np.ndarray) -> np.ndarray:
        return np.stack([np.cos(np.pi * x[:, 0] / L), 0 * x[:, 0], 0 * x[:, 0]], axis=1)

    sim = ws.Simulation(ws.Scene(body, mat, initial_velocity=vel), ws.SolverSettings(device=args.device))
    scale = float(np.sum(sim.state.mass.numpy() * np.linalg.norm(vel(body.positions), axis=1)))
    p0 = sim.linear_momentum()
    e = sim.energies()
    E0 = e["kinetic"] + e["elastic"]
    rows, prev, max_rise = [], E0, 0.0
    t0 = time.perf_counter()
    with (args.out / "soak.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["step", "time", "total_energy", "energy_over_E0", "momentum_drift"])
        while sim.step_count < args.steps:
            sim.run(steps=min(args.every, args.steps - sim.step_count))
            e = sim.energies()
            E = e["kinetic"] + e["elastic"]
            max_rise = max(max_rise, (E - prev) / E0)
            prev = E
            drift = float(np.abs(sim.linear_momentum() - p0).max() / scale)
            rows.append((sim.step_count, sim.t, E, E / E0, drift))
            w.writerow([sim.step_count, f"{sim.t:.9e}", f"{E:.12e}", f"{E / E0:.12f}", f"{drift:.3e}"])
            fh.flush()
    out = {
        "device": sim.device,
        "particles": sim.n,
        "steps": sim.step_count,
        "simulated_time_s": sim.t,
        "wall_s": time.perf_counter() - t0,
        "max_energy_rise_per_interval_over_E0": max_rise,
        "energy_loss_over_E0": 1 - rows[-1][3],
        "max_momentum_drift": max(r[4] for r in rows),
    }
    (args.out / "soak.json").write_text(json.dumps(out, indent=2))
    print(json.dumps(out), flush=True)


DET = """
import sys, hashlib, numpy as np, warp as wp
wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
import warp_sph as ws
body = ws.cylinder(6e-3, (0.0, 12e-3), 1e-3, sector="quarter", symmetry_z=[0.0])
v0 = np.random.default_rng(3).normal(scale=5.0, size=(body.count, 3))
sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), initial_velocity=v0), ws.SolverSettings(device=sys.argv[1]))
sim.run(steps=200)
s = sim.state.numpy()
print(hashlib.sha256(b"".join(np.ascontiguousarray(s[k]).tobytes() for k in ("x", "v", "F", "J", "e_p"))).hexdigest())
"""


def determinism(args: argparse.Namespace) -> None:
    digests = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", DET, args.device], capture_output=True, text=True, check=True)
        digests.append(r.stdout.strip().splitlines()[-1])
    print(json.dumps({"device": args.device, "digests": digests, "bitwise_identical": digests[0] == digests[1]}))


def relative_differences(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, float]:
    """Per array: the largest |a - b| over the largest |a| (0 where a is all zero and b equals it)."""
    return {k: float(np.max(np.abs(a[k] - b[k]))) / max(float(np.max(np.abs(a[k]))), 1e-300) for k in a}


def graph(args: argparse.Namespace) -> None:
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_elastic import block_scene

    states = {}
    for g in (False, True):
        sim = ws.Simulation(block_scene(args.particles, plastic=True), ws.SolverSettings(device=args.device, graph=g))
        sim.run(steps=50)
        states[g] = sim.state.numpy()
    worst = relative_differences(states[False], states[True])
    identical = all(np.array_equal(states[False][k], states[True][k]) for k in states[False])
    print(json.dumps({"device": args.device, "bitwise_identical": identical, "max_rel_difference": max(worst.values()),
                      "per_array": worst}))  # fmt: skip


def optimised(args: argparse.Namespace) -> None:
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_elastic import block_scene

    scene = block_scene(args.particles, plastic=True, shuffle=True)
    scene.initial_velocity = 200.0 * scene.initial_velocity  # 0.1 -> 20 m/s: plastic flow within the 60 steps
    plain = ws.SolverSettings(device=args.device, graph=False)
    fast = ws.SolverSettings(device=args.device, graph=True, verlet_skin=0.3, reorder_interval=20,
                             neighbour_lanes=args.lanes)  # fmt: skip
    out = {}
    for tag, settings in (("plain", plain), ("optimised", fast)):
        sim = ws.Simulation(scene, settings)
        sim.run(steps=60)
        out[tag] = sim.fields()
    worst = relative_differences(out["plain"], out["optimised"])
    # the criterion on the state's fields, as in the CPU test; the displacement x - X0, a difference of two positions
    # far larger than it, is reported beside them (its round-off is the positions', not its own size's)
    state = ("position", "velocity", "pressure", "von_mises", "peeq", "J")
    u = out["plain"]["displacement"]
    print(json.dumps({"device": args.device, "particles": int(u.shape[0]), "steps": 60, "lanes": args.lanes,
                      "max_peeq": float(out["plain"]["peeq"].max()), "max_displacement_m": float(np.abs(u).max()),
                      "max_position_m": float(np.abs(out["plain"]["position"]).max()),
                      "max_rel_difference": max(worst[k] for k in state),
                      "within_1e-12": max(worst[k] for k in state) <= 1e-12, "per_field": worst}))  # fmt: skip


def memory(args: argparse.Namespace) -> None:
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING  # no banner, no module-load lines
    if not wp.get_device(args.device).is_cuda:
        sys.exit("memory: the free-memory check applies to CUDA devices only")
    free = wp.get_device(args.device).free_memory
    per = ws.solver.estimate_device_bytes(1_000_000, 96) / 1e6
    side = int(round((2.0 * free / per) ** (1 / 3)))
    mat = ws.Material.copper()
    try:
        ws.Simulation(ws.Scene(ws.box((0, 0, 0), (side * 1e-3,) * 3, 1e-3), mat), ws.SolverSettings(device=args.device))
        print(json.dumps({"refused": False, "particles": side**3}))
        return
    except InputError as err:
        msg = str(err)
    print(json.dumps({"free_GiB": free / 2**30, "asked_particles": side**3, "refusal": msg}), flush=True)
    fit = int(msg.split("about ")[2].split(" particles fit")[0])
    side = int((0.8 * fit) ** (1 / 3))
    t0 = time.perf_counter()
    block = ws.box((0, 0, 0), (side * 1e-3,) * 3, 1e-3)
    sim = ws.Simulation(ws.Scene(block, mat), ws.SolverSettings(device=args.device))
    sim.run(steps=2)
    wp.synchronize_device(args.device)
    used = wp.get_device(args.device).total_memory - wp.get_device(args.device).free_memory
    estimate = ws.solver.estimate_device_bytes(sim.n, sim.capacity) / sim.n
    report = {"ran_particles": sim.n, "steps": 2, "wall_s": time.perf_counter() - t0}
    report.update({"device_bytes_used_per_particle": used / sim.n, "estimate_bytes_per_particle": estimate})
    print(json.dumps(report))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["soak", "determinism", "memory", "graph", "optimised"])
    ap.add_argument("--device", default="cuda:0", help="Warp device")
    ap.add_argument("--steps", type=int, default=100_000, help="soak: time steps")
    ap.add_argument("--particles", type=int, default=32_768, help="graph, optimised: particles of the block")
    ap.add_argument("--every", type=int, default=1000, help="soak: steps between records")
    ap.add_argument("--lanes", type=int, default=1, help="optimised: SolverSettings.neighbour_lanes of the fast run")
    ap.add_argument("--out", type=Path, default=Path("results/soak"), help="soak: output folder")
    args = ap.parse_args()
    checks = {"soak": soak, "determinism": determinism, "memory": memory, "graph": graph, "optimised": optimised}
    checks[args.what](args)


if __name__ == "__main__":
    main()
