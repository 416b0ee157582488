"""What a run reports (on the current device): deterministic reductions, the energy ledger, momenta, the support
monitor, the health check, the output fields and the dies' surfaces."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import warp as wp

from warp_sph.errors import SimulationError
from warp_sph.kernels import diagnostics, reduce

if TYPE_CHECKING:
    from warp_sph.solver.simulation import Simulation
    from warp_sph.state import ParticleState


class Reductions:
    """Deterministic sums over the particles: fixed chunks on the device (no float atomics), then the partials on
    the host."""

    def __init__(self, n: int) -> None:
        self.n = n
        n_chunks = min(1024, n)
        self.chunk = -(-n // n_chunks)
        self.n_chunks = -(-n // self.chunk)
        self._partial_vec = wp.zeros(self.n_chunks, dtype=wp.vec3d)
        self._partial_sca = wp.zeros(self.n_chunks, dtype=wp.float64)
        self.first_bad = wp.zeros(1, dtype=wp.int32)  # the health check's flag

    def sum(self, arr: wp.array) -> float | np.ndarray:
        """Sum of a float64 or vec3d per-particle array (a float, or 3 numbers for a vec3d array)."""
        partial = self._partial_vec if arr.dtype == wp.vec3d else self._partial_sca
        reduce.eval_chunk_sum(arr, self.chunk, partial)
        total = np.sum(partial.numpy(), axis=0)
        return total if arr.dtype == wp.vec3d else float(total)


def energies(sim: Simulation) -> dict[str, float]:
    """The energy ledger of the modelled part at t_n [J] (see :meth:`Simulation.energies`)."""
    s, total = sim.state, sim.reductions.sum
    ke = wp.zeros(sim.n, dtype=wp.float64)
    se = wp.zeros(sim.n, dtype=wp.float64)
    diagnostics.eval_particle_energies(sim.params, sim.particles, ke, se)
    e = {
        "kinetic": total(ke),
        "elastic": total(se),
        "plastic": total(s.plastic_work),
        "external": total(s.die_work) + total(s.boundary_work),
        "contact_dissipation": total(s.contact_dissipation),
        "numerical_dissipation": total(s.numerical_dissipation),
    }
    accounted = e["kinetic"] + e["elastic"] + e["plastic"] + e["contact_dissipation"] + e["numerical_dissipation"]
    e["balance_error"] = sim.kinetic0 + e["external"] - accounted
    if sim.heat is not None:  # METHOD.md §11: the plastic and contact heat, and the heat from dies and air
        h = sim.heat.summary(total)
        e.update({k: h[k] for k in ("heat_content_change", "heat_from_dies", "heat_from_air", "plastic_heat",
                                    "friction_heat", "thermal_work")})  # fmt: skip
        e["balance_error"] += h["thermal_work"]  # the thermal strain's work is put in as well
        supplied = sim.kinetic0 + e["external"] + h["thermal_work"] + h["heat_from_dies"] + h["heat_from_air"]
        kept = e["kinetic"] + e["elastic"] + (e["plastic"] - h["plastic_heat"]) + e["numerical_dissipation"]
        lost = e["contact_dissipation"] - h["friction_heat"]  # the dies' share of the friction heat
        e["heat_balance_error"] = supplied - (kept + lost + h["heat_content_change"])
    return e


def external_work(sim: Simulation) -> float:
    """Work done on the modelled part by the dies, prescribed velocities and symmetry planes [J]."""
    return sim.reductions.sum(sim.state.die_work) + sim.reductions.sum(sim.state.boundary_work)


def linear_momentum(state: ParticleState) -> np.ndarray:
    """Total linear momentum [kg m/s]."""
    return np.sum(state.mass.numpy()[:, None] * state.v_n.numpy(), axis=0)


def angular_momentum(state: ParticleState, origin: np.ndarray | None = None) -> np.ndarray:
    """Total angular momentum about ``origin`` (default the centroid) [kg m^2/s]."""
    m, x, v = state.mass.numpy(), state.x_n.numpy(), state.v_n.numpy()
    o = np.sum(m[:, None] * x, axis=0) / m.sum() if origin is None else np.asarray(origin)
    return np.sum(m[:, None] * np.cross(x - o, v), axis=0)


def support_monitor(count: np.ndarray, cond: np.ndarray, regularised: int) -> dict[str, float]:
    """Particle disorder at the last neighbour build from the neighbour counts and cond(L) (see
    :meth:`Simulation.support_monitor`)."""
    supported = count >= 4
    return {
        "min_neighbours": int(count[supported].min()) if supported.any() else 0,
        "unsupported_particles": int((~supported).sum()),
        "max_cond_L": float(cond[supported].max()) if supported.any() else float("inf"),
        "regularised_L": int(regularised),
    }


def check_health(sim: Simulation) -> None:
    """Stop with a SimulationError naming step, time, particle and position on NaN, J <= 0 or det F <= 0."""
    s, flag = sim.state, sim.reductions.first_bad
    flag.fill_(sim.n)
    diagnostics.eval_check_health(sim.particles, flag)
    bad = int(flag.numpy()[0])
    if bad < sim.n:
        pos = s.x_n.numpy()[bad]
        J = float(s.J.numpy()[bad] * s.j_n.numpy()[bad])
        pid = int(sim.particle_ids[bad])
        raise SimulationError(
            f"unstable at step {sim.step_count}, t = {sim.t:.6e} s: particle {pid} at "
            f"({pos[0]:.4e}, {pos[1]:.4e}, {pos[2]:.4e}) m has J = {J:.4e} or a non-finite state. "
            f"Likely causes: time step too large (cfl = {sim.settings.cfl}), too few neighbours "
            f"(max {sim.info.max_neighbours}), or a boundary moving too fast for dt = {sim.info.dt:.3e} s."
        )


def fields(sim: Simulation, original_order: bool = True) -> dict[str, np.ndarray]:
    """Host copies of the output fields at t_n (see :meth:`Simulation.fields`)."""
    s = sim.state
    pr = wp.zeros(sim.n, dtype=wp.float64)
    vm = wp.zeros(sim.n, dtype=wp.float64)
    diagnostics.eval_output_fields(sim.params, sim.particles, pr, vm)
    x = s.x_n.numpy().copy()
    out = {
        "position": x,
        "displacement": x - sim.scene.body.made_positions[sim.particle_ids],  # from the workpiece as made
        "velocity": s.v_n.numpy().copy(),
        "pressure": pr.numpy().copy(),
        "von_mises": vm.numpy().copy(),
        "peeq": s.e_p.numpy().copy(),
        "J": s.J.numpy() * s.j_n.numpy(),
        "neighbours": sim.count.numpy().copy(),
    }
    if sim.heat is not None:
        out["temperature"] = sim.heat.fields.T_n.numpy() - 273.15  # [C]
    return {k: sim.row_order.original(v) for k, v in out.items()} if original_order else out


def die_surfaces(sim: Simulation) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, points [m], triangles) of each die where it is now (see :meth:`Simulation.die_surfaces`)."""
    x = sim.state.x_n.numpy()
    centre = x.mean(axis=0)
    extent = 1.5 * (float(np.max(np.linalg.norm(x - centre, axis=1))) + 2 * sim.dx)  # covers mirrored parts
    return [
        (die.name, *die.surface(point, centre, extent))
        for die, point in zip(sim.dies.dies, sim.dies.points, strict=True)
    ]
