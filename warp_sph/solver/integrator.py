"""Time integration (METHOD.md §4): the CFL time step (P-30) and the three SSP-RK3 stages of a step with the commit,
launched one by one or replayed from a captured graph."""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import warp as wp

from warp_sph.kernels import angular, artificial_stress, constitutive, correction, fluxes, gradients, integrate, reduce
from warp_sph.settings import SolverSettings
from warp_sph.solver.device import on_device

if TYPE_CHECKING:
    from warp_sph.kernels.constitutive import MaterialParams
    from warp_sph.kernels.particles import Particles
    from warp_sph.parallel.halo import HaloExchange
    from warp_sph.solver.boundaries import Boundaries
    from warp_sph.solver.device import PhaseTimer
    from warp_sph.solver.dies import DieSet
    from warp_sph.solver.heat import HeatTransfer
    from warp_sph.solver.neighbours import NeighbourSearch
    from warp_sph.state import ParticleState

# Shu--Osher SSP-RK3: (A, B, weight in the full step, stage evaluation time / dt, stage output time / dt)
SSP_RK3 = (
    (0.0, 1.0, 1.0 / 6.0, 0.0, 1.0),
    (0.75, 0.25, 1.0 / 6.0, 1.0, 0.5),
    (1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 0.5, 1.0),
)


def wendland_c2(q: float, h: float) -> float:
    """Wendland C2 kernel W [1/m^3] at r = q h (kernels/sph.py) on the host."""
    t = 1.0 - 0.5 * q
    return 21.0 / (16.0 * math.pi * h**3) * t**4 * (2.0 * q + 1.0) if q < 2.0 else 0.0


@dataclass
class StepInfo:
    """What the last step did: time step [s], neighbour counts, and (read from the device only when asked)
    how many correction matrices L_a of the last neighbour build were regularised."""

    dt: float = 0.0
    max_neighbours: int = 0
    capacity: int = 0
    regrowths: int = 0
    regularised_counter: wp.array | None = dataclasses.field(default=None, repr=False)

    @property
    def regularised(self) -> int:
        """Regularised (or unsupported) L_a of the last neighbour build."""
        return 0 if self.regularised_counter is None else int(self.regularised_counter.numpy()[0])


class TimeStep:
    """dt = alpha min |x_a - x_b| / c_p (P-30) on the device, then on the host with its fallback and caps.

    Args:
        settings: cfl, dt_max and the CFL length floor.
        cp: P-wave speed [m/s].
        dx: Lattice spacing [m] (the fallback and the die-speed cap).
        min_spacing: The finest lattice spacing [m] (the length floor's unit).
        chunk: Rows of a chunk of the deterministic minimum.
        n_chunks: Number of chunks.
    """

    def __init__(
        self, settings: SolverSettings, cp: float, dx: float, min_spacing: float, chunk: int, n_chunks: int
    ) -> None:
        self.settings, self.cp, self.dx, self.min_spacing, self.chunk = settings, cp, dx, min_spacing, chunk
        self.partial_min = wp.zeros(n_chunks, dtype=wp.float64)
        self.dt = wp.zeros(1, dtype=wp.float64)  # [s], read by the stages on the device
        self.thermal = math.inf  # the stable step of heat conduction [s] (a hot run), inf: none
        self.mechanical = 0.0  # the last step's mechanical limit (P-30 with its caps) [s]
        self.global_min: Callable[[float], float] | None = None  # a decomposed run: the smallest over the ranks

    def queue(self, min_distance: wp.array) -> None:
        """dt of P-30 from the nearest-neighbour distances [m] into :attr:`dt`, on the device."""
        s = self.settings
        reduce.eval_chunk_min(min_distance, self.chunk, self.partial_min)
        reduce.eval_cfl_time_step(self.partial_min, s.cfl, self.cp, s.dt_max, s.cfl_length_floor * self.min_spacing,
                                  self.dt)  # fmt: skip

    def finish(self, die_speed: float) -> float:
        """dt [s] on the host, a fallback where P-30 gives none, capped by dt_max and the largest die speed [m/s]."""
        dt = float(self.dt.numpy()[0])
        if self.global_min is not None:  # a decomposed run: every rank takes the smallest step of all
            smallest = self.global_min(dt if dt > 0 and math.isfinite(dt) else math.inf)
            if smallest != dt:
                dt = smallest
                self.dt.fill_(dt)
        if not (dt > 0 and math.isfinite(dt)):
            dt = self.settings.dt_max if math.isfinite(self.settings.dt_max) else self.settings.cfl * self.dx / self.cp
            self.dt.fill_(dt)
        # no die may move more than dx/4 in a step (it would tunnel through the contact gap of dx/2)
        if die_speed > 0 and dt * die_speed > 0.25 * self.dx:
            dt = 0.25 * self.dx / die_speed
            self.dt.fill_(dt)
        self.mechanical = dt
        if dt > self.thermal:  # heat conduction needs the smaller step
            dt = self.thermal
            self.dt.fill_(dt)
        return dt


# what a decomposed run copies from the owners into the halo rows (warp_sph/parallel): the gradients, which the flux
# pass reads of its neighbours, and a stage's state (positions, velocity, incremental maps)
GRADIENT_FIELDS = ("grad_v", "grad_p")
STAGE_FIELDS = ("x", "v", "f", "h", "j")


class Integrator:
    """The stages of a step: per stage (1) stress from the frozen history, (2) the gradient pass, (3) the flux pass
    with the ghost dies' forces, (4) the angular-momentum projection, (5) the RK update with the constraints and
    the die contact; then the commit (on the current device).

    Args:
        ps: The particle arrays.
        state: The particle state (its arrays are those of ``ps``).
        params: The material.
        settings: The solver settings (stabilisation, lanes, projection, graph capture).
        h: Smoothing length [m].
        graded: 1 on a graded lattice (kernel coordinates apart from X), else 0.
        search: The neighbour lists.
        boundaries: Mirror planes and the stages' constraints.
        dies: The die set.
        time_step: The device time step.
        chunk: Rows of a chunk of the angular projection's moments.
        n_chunks: Number of chunks.
        timer: Phase timing.
        device: The Warp device (graph capture).
        heat: The temperature field of a hot run (None: isothermal).
    """

    def __init__(
        self,
        ps: Particles,
        state: ParticleState,
        params: MaterialParams,
        settings: SolverSettings,
        h: float,
        graded: int,
        search: NeighbourSearch,
        boundaries: Boundaries,
        dies: DieSet,
        time_step: TimeStep,
        chunk: int,
        n_chunks: int,
        timer: PhaseTimer,
        device: str,
        heat: HeatTransfer | None = None,
    ) -> None:
        self.heat = heat
        self.ps, self.state, self.params, self.settings, self.h, self.graded = ps, state, params, settings, h, graded
        self.search, self.boundaries, self.dies, self.time_step = search, boundaries, dies, time_step
        self.chunk, self.n_chunks, self.timer, self.device = chunk, n_chunks, timer, device
        n = state.mass.shape[0]
        self.waves = fluxes.WaveSpeeds()
        self.stab = fluxes.Stabilisation()
        self.stab.momentum = int(settings.momentum_dissipation)
        self.stab.volume = int(settings.volume_dissipation)
        self.stab.linear = 1.0 if settings.reconstruction == "linear" else 0.0
        # §3 artificial stress: R L per particle (a stage scratch), the kernel at the lattice spacing dx = h / (h/dx)
        self.stab.artificial = int(settings.artificial_stress > 0)
        self.stab.exponent = settings.artificial_stress_exponent
        self.stab.inv_w_dx = 1.0 / wendland_c2(1.0 / settings.h_over_dx, h)
        ps.RL = wp.zeros(n if self.stab.artificial else 1, dtype=wp.mat33d)
        self.lanes = settings.neighbour_lanes  # threads per particle in the two neighbour passes
        # the lanes' partial sums (scratch; added in lane order by the kernels that write the gradients and rates)
        self.gradient_lanes = wp.zeros((n, self.lanes), dtype=gradients.GradientSums)
        self.flux_lanes = wp.zeros((n, self.lanes), dtype=fluxes.FluxSums)
        # what the flux pass reads of each neighbour, packed once a stage (float32 fields where compact_records)
        record = fluxes.CompactNeighbourRecord if settings.compact_records else fluxes.NeighbourRecord
        self.records = wp.zeros(n, dtype=record)
        self.angular_sums = angular.AngularSums.zeros(n_chunks)
        self.graph = None  # the captured stages and commit
        self._graph_generation = -1  # of the neighbour lists it was captured on
        self.graph_unavailable = False  # set when this device cannot capture the step (then: plain launches)
        # a decomposed run (warp_sph/parallel): copies the owners' values into the halo rows where a pass reads a
        # neighbour's value that this rank cannot compute for a halo row; None: one rank
        self.halo: HaloExchange | None = None

    def set_waves(self, rho0: float, cp: float, cs: float) -> None:
        """Wave speeds of the upwind terms: density [kg/m^3], P- and S-wave speeds [m/s]."""
        self.waves.rho0, self.waves.cp, self.waves.cs = rho0, cp, cs

    # -- the passes of a stage
    @on_device
    def stress(self, stage_time: float = 1.0) -> None:
        """§5: first Piola stress from the history frozen at t_n; the stage's increment spans ``stage_time`` of the
        step (the rate of a flow stress law); §3: the artificial stress from it where that is on."""
        constitutive.eval_piola_stress(self.ps, self.params, self.time_step.dt, stage_time)
        if self.stab.artificial:  # §3: the repulsion of its tensile principal stresses
            artificial_stress.eval_artificial_stress(self.ps, self.settings.artificial_stress, self.ps.RL)

    @on_device
    def gradients(self) -> None:
        """P-17 / P-19: grad v and grad p."""
        gradients.eval_gradients(self.ps, self.search.lists, self.boundaries.mirror_planes, self.h, self.lanes,
                                 self.gradient_lanes, int(self.settings.kernel_stretch > 1.0))  # fmt: skip
        if self.halo is not None:  # the flux pass reads the neighbours' gradients
            self.halo.exchange(GRADIENT_FIELDS)

    @on_device
    def rates(self) -> None:
        """P-18, P-20, P-21 with D^p and D^j, and the ghost dies' pair forces."""
        fluxes.eval_conservation_rates(self.ps, self.records, self.graded, self.search.lists,
                                       self.boundaries.mirror_planes, self.h, self.waves, self.stab, self.lanes,
                                       self.flux_lanes, self.dies.ghost_force["lo"], self.dies.ghost_force["hi"],
                                       self.dies.ghost_power, self.settings.kernel_stretch > 1.0)  # fmt: skip

    @on_device
    def project_angular_momentum(self) -> None:
        """§3: the net torque of the upwind force removed."""
        angular.eval_angular_projection(self.ps, self.chunk, self.n_chunks, self.angular_sums)

    @on_device
    def stage_update(self, stage: int, A: float, B: float, W: float) -> None:
        """P-27..29 with the constraints (§6) of stage ``stage``: u = A u_n + B (u + dt R(u)), weight W."""
        coef = integrate.StageCoefficients()
        coef.A, coef.B, coef.W = A, B, W
        integrate.eval_stage_update(coef, self.time_step.dt, self.ps, self.boundaries.stage_constraints[stage])

    @on_device
    def commit(self) -> None:
        """History from u^{n+1}; u^{n+1} becomes u^n."""
        integrate.eval_commit(self.params, self.time_step.dt, self.ps)

    @on_device
    def update_reference(self) -> None:
        """F, H, J, V, X of the new reference; f = h = I, j = 1."""
        integrate.eval_update_reference(self.ps)

    @on_device
    def current_time_step(self) -> None:
        """dt of P-30 from the current positions over the fixed neighbour lists (between reference updates)."""
        correction.eval_pair_min_distance(self.ps, self.search.lists, self.boundaries.mirror_planes)
        self.time_step.queue(self.ps.min_distance)

    # -- a step
    def stages_and_commit(self, t: float, dt: float) -> None:
        """The three SSP-RK3 stages and the commit (§4 steps 2-3) of the step from t [s] of length dt [s]."""
        phase, dies, heat = self.timer, self.dies, self.heat
        self.state.reaction.zero_()
        dies.begin_step()
        if heat is not None:
            heat.properties()  # §11: k(T_n), c(T_n)
        for stage, (A, B, W, t_eval, t_out) in enumerate(SSP_RK3):
            # the stage's state lies t_eval dt after t_n: its increment from the history of t_n spans that much
            dies.begin_stage(t + t_eval * dt)  # ghost planes of t_n (the reference), the stage's velocities
            with phase("stress"):
                self.stress(t_eval)  # §5: constitutive update from the history frozen at t_n
            with phase("gradients"):
                self.gradients()  # P-17/P-19: grad v, grad p
            with phase("rates"):
                self.rates()  # P-18, P-20, P-21 with D^p, D^j
                dies.book_ghost_forces(W)  # dies by mirror ghosts (§6, the ghost alternative)
            if heat is not None:
                with phase("heat"):
                    heat.rates(self.search.lists, self.boundaries.mirror_planes, dies)  # §11: conduction, exchange
            if self.settings.angular_momentum_projection:
                with phase("angular"):
                    self.project_angular_momentum()  # §3
            with phase("update"):
                self.stage_update(stage, A, B, W)  # P-27..29 and constraints (§6)
                if heat is not None:
                    heat.stage_update(A, B, W, self.time_step.dt)  # §11: the temperature's stage
            if len(dies):
                with phase("contact"):
                    dies.advance(A, B, dt, t + t_eval * dt)  # die positions by the same RK stage
                    dies.contact(t + t_out * dt, W / (B * dt), B * dt, dt)  # §6 rigid dies
            if self.halo is not None:  # a decomposed run: the stage's state of the halo rows from their owners
                self.halo.exchange(STAGE_FIELDS)
                if heat is not None:
                    self.halo.exchange(("T",), heat.fields)
        with phase("commit"):
            self.commit()  # history from u^{n+1}; u^{n+1} becomes u^n
            if heat is not None:
                heat.commit(self.params)  # §11: the step's plastic and contact heat
        dies.end_step()

    def step(self, t: float, dt: float) -> None:
        """The stages and the commit of the step from t [s] of length dt [s], from a captured graph where allowed."""
        if self._graph_eligible():
            self._launch_graph(t, dt)
        else:
            self.stages_and_commit(t, dt)

    def _graph_eligible(self) -> bool:
        """Whether this step's stages can be replayed from a captured graph: every launch of
        :meth:`stages_and_commit` then reads only device arrays and values fixed at capture. Moving dies and
        friction take positions and weights integrated on the host at each stage, so only dies at rest that
        act through frictionless ghost planes (a rigid wall) allow it; phase profiling times each launch."""
        if not self.settings.graph or self.timer.profile is not None or self.graph_unavailable or self.halo is not None:
            return False
        return self.dies.graph_safe()

    def _launch_graph(self, t: float, dt: float) -> None:
        """Replay the stages and the commit from a graph, captured on first use (and after the neighbour
        lists were reallocated): the same launches in the same order, so the same result to the bit."""
        if self._graph_generation != self.search.generation:
            self.graph = None  # a captured step refers to the old lists
        if self.graph is None:
            try:
                with wp.ScopedCapture(device=self.device) as capture:
                    self.stages_and_commit(t, dt)  # recorded, not run
            except Exception as err:  # a device or driver that cannot capture: launch one by one from now on
                self.graph_unavailable = True
                warnings.warn(
                    f"graph capture failed on {self.device} ({err}); the step launches its kernels one by one "
                    "(the same result, more launch overhead). SolverSettings(graph=False) silences this.",
                    RuntimeWarning,
                    stacklevel=5,
                )
                self.stages_and_commit(t, dt)
                return
            self.graph = capture.graph
            self._graph_generation = self.search.generation
        wp.capture_launch(self.graph)
