"""The Updated Lagrangian upwind SPH simulation (METHOD.md §4), the same code on every Warp device.

A step:
  1. neighbours of the reference configuration X = x^n (hash grid), correction matrices L_a,
     the CFL time step (P-30);
  2. three SSP-RK3 stages, each: stress from the frozen history (§5), corrected gradients of v
     and p, conservation-law rates with upwind dissipation (§2-3), optional angular-momentum
     projection, stage update with constraints (§6) and rigid-die contact;
  3. commit: history from u^{n+1}; then the new reference: F, H, J, volumes, X; f = h = I, j = 1.
With ``SolverSettings.reference_interval`` N > 1 (or 0: never) steps 1 and 3's reference update
happen every N steps only, and the steps in between integrate f, h, j from the kept reference
(total-Lagrangian windows); N = 1 is the paper's scheme.

The pieces: neighbours.py (lists, Verlet skin, row order), boundaries.py (symmetry planes, prescribed
velocities), dies.py (every die type behind one interface), integrator.py (time step, stages, graph capture),
diagnostics.py (ledger, monitors, outputs), checkpoint.py (snapshot, checkpoint, restore).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import warp as wp

from warp_sph.dies import MeshDie, at_rest
from warp_sph.errors import InputError
from warp_sph.flow_stress import no_flow_stress
from warp_sph.kernels import constitutive, correction, kernel_stretch, mirror
from warp_sph.kernels.mirror import MirrorPlanes
from warp_sph.material import Material, property_table
from warp_sph.scene import Scene
from warp_sph.settings import SolverSettings
from warp_sph.solver import checkpoint, diagnostics
from warp_sph.solver.boundaries import Boundaries
from warp_sph.solver.device import PhaseTimer, check_memory, estimate_device_bytes, on_device, resolve_device
from warp_sph.solver.dies import DieSet
from warp_sph.solver.heat import HeatTransfer
from warp_sph.solver.integrator import Integrator, StepInfo, TimeStep
from warp_sph.solver.neighbours import NeighbourSearch, RowOrder, lattice_capacity
from warp_sph.state import ParticleState


def material_params(
    material: Material,
    temperature_field: bool = False,
    time_scale: float = 1.0,
    initial_temperature: float | None = None,
) -> constitutive.MaterialParams:
    """The kernel-side struct of a :class:`~warp_sph.material.Material` (its tables on the current device);
    ``temperature_field``: the particles carry temperatures (a hot run), else the material's reference temperature
    holds everywhere; ``time_scale``: real seconds per simulated second (the rate a flow stress law sees);
    ``initial_temperature`` [K]: the billet is free of thermal stress there (its given shape is its shape at that
    temperature), so the thermal stretch is taken relative to it (:func:`stretch_from`)."""
    m = constitutive.MaterialParams()
    m.K = material.K
    m.G = material.G
    saturation = math.isfinite(material.tau0)
    m.tau0 = material.tau0 if saturation else 1.0e300
    m.H = material.H
    m.tinf = material.saturation_stress if saturation else 1.0e300
    m.delta = material.delta
    m.plastic = 1 if material.plastic else 0
    th = material.thermal
    m.temperature_field = int(temperature_field)
    m.temperature = th.reference_temperature if th is not None else 293.15
    m.reference_temperature = m.temperature

    def table(values: list[float]) -> wp.array:
        return wp.array(np.asarray(values, dtype=np.float64), dtype=wp.float64)

    temps, K, G = [m.temperature], [m.K], [m.G]
    m.moduli_tables = 0
    if th is not None and (th.youngs_modulus is not None or th.poisson_ratio is not None):
        tE, E = property_table("youngs_modulus", th.youngs_modulus if th.youngs_modulus is not None else material.E)
        tn, nu = property_table("poisson_ratio", th.poisson_ratio if th.poisson_ratio is not None else material.nu)
        temps = sorted(set(tE) | set(tn)) if len(tE) > 1 or len(tn) > 1 else [m.temperature]
        E_t, nu_t = np.interp(temps, tE, E), np.interp(temps, tn, nu)
        K = list(E_t / (3.0 * (1.0 - 2.0 * nu_t)))
        G = list(E_t / (2.0 * (1.0 + nu_t)))
        m.moduli_tables = 1
    m.moduli_temperature, m.K_value, m.G_value = table(temps), table(K), table(G)
    ta, alpha = property_table("expansion", th.expansion) if th is not None else ([m.temperature], [0.0])
    m.expansion = int(any(a != 0.0 for a in alpha))
    if m.expansion and initial_temperature is not None:
        ta, alpha = stretch_from(ta, alpha, m.reference_temperature, initial_temperature)
        m.reference_temperature = initial_temperature
    m.alpha_temperature, m.alpha_value = table(ta), table(alpha)
    m.flow = material.flow_stress.kernel_params() if material.flow_stress is not None else no_flow_stress()
    m.time_scale = time_scale
    return m


def stretch_from(
    temperatures: list[float], alpha: list[float], T_ref: float, T0: float
) -> tuple[list[float], list[float]]:
    """The secant expansion table re-based from T_ref to T0 [K]: alpha'(T) with 1 + alpha'(T) (T - T0) =
    theta(T) / theta(T0), theta(T) = 1 + alpha(T) (T - T_ref), at the table's temperatures (exact there, and
    everywhere for a constant alpha)."""
    theta0 = 1.0 + float(np.interp(T0, temperatures, alpha)) * (T0 - T_ref)
    if len(temperatures) == 1:
        return [T0], [alpha[0] / theta0]
    pts = [(T, a) for T, a in zip(temperatures, alpha, strict=True) if abs(T - T0) > 1e-6 * T0]
    rebased = [((1.0 + a * (T - T_ref)) / theta0 - 1.0) / (T - T0) for T, a in pts]
    return [T for T, _ in pts], rebased


def check_kernel_stretch(scene: Scene, settings: SolverSettings, graded: bool) -> None:
    """Refuse, before any work, what the stretch-following kernel does not combine with yet."""
    what = []
    if graded:
        what.append("a graded lattice (its kernel coordinates are fixed)")
    if settings.verlet_skin > 0:
        what.append("a Verlet skin (its candidates are searched within the isotropic support)")
    if scene.heat is not None:
        what.append("heat transfer (its conduction uses the isotropic kernel)")
    if any(isinstance(d, MeshDie) and d.ghosts for d in scene.dies):
        what.append("ghost mesh dies (their images are searched within the isotropic support)")
    if what:
        raise InputError(f"kernel_stretch = {settings.kernel_stretch} does not work with {'; '.join(what)} yet: "
                         "use kernel_stretch = 1 there.")  # fmt: skip


class Simulation:
    """A run of one scene with given settings on one device.

    Attributes:
        state: The particle arrays (:class:`~warp_sph.state.ParticleState`); ``particles`` the kernels' struct of
            them with the kernel coordinates.
        neighbour_search: Hash grid, neighbour lists and Verlet skin (:mod:`~warp_sph.solver.neighbours`).
        boundaries: Mirror planes, symmetry-plane and prescribed-velocity constraints
            (:mod:`~warp_sph.solver.boundaries`).
        dies: The die set (:mod:`~warp_sph.solver.dies`).
        time_step: The CFL time step; ``integrator`` the stages and their graph (:mod:`~warp_sph.solver.integrator`).
        reductions: Deterministic sums; ``row_order`` the particle order of the rows; ``timer`` the phase timing.

    Example:
        >>> sim = Simulation(scene, SolverSettings(device="cpu"))
        >>> sim.run(end_time=1e-5)
    """

    def __init__(self, scene: Scene, settings: SolverSettings | None = None) -> None:
        self.scene = scene
        self.settings = settings or SolverSettings()
        self.device = resolve_device(self.settings.device)
        with wp.ScopedDevice(self.device):
            self._build()

    def _build(self) -> None:
        scene, settings = self.scene, self.settings
        body, mat = scene.body, scene.material
        if settings.mass_scaling != 1.0:  # quasi-static mass scaling: the density the dynamics see
            mat = dataclasses.replace(mat, rho0=mat.rho0 * settings.mass_scaling)
        self.n = body.count
        if body.kernel_positions is not None and (settings.reference_interval != 0 or scene.dies):
            raise InputError(
                "a graded lattice (Body.kernel_positions, e.g. cylinder(..., z_grading=...)) keeps its kernel on the "
                "lattice it was mapped from, so it needs the reference kept from the start and no dies: use "
                "SolverSettings(reference_interval=0) and a scene without dies, or a uniform lattice."
            )
        if self.n > mirror.MAX_PARTICLES:
            raise InputError(f"{self.n} particles: at most {mirror.MAX_PARTICLES} (the neighbour lists' index bits).")
        self.dx = body.dx
        self.h = settings.h_over_dx * body.dx
        self.support = 2.0 * self.h
        self.material = mat
        T0 = float(np.mean(scene.heat.initial(body.count))) if scene.heat is not None else None
        self.params = material_params(mat, scene.heat is not None, settings.time_scale, T0)

        self.t = 0.0
        self.step_count = 0
        self.wall_s = 0.0  # wall time [s] spent reaching this state over all legs of a resumed run (set by the runner)
        # the options a scene script was started with that decide the solution (set by the runner, kept in
        # checkpoints so that --resume can refuse other ones)
        self.run_options: dict[str, object] | None = None
        self.info = StepInfo()
        self.reductions = diagnostics.Reductions(self.n)  # deterministic reductions: fixed chunks
        chunk, n_chunks = self.reductions.chunk, self.reductions.n_chunks
        skin = settings.verlet_skin * self.dx
        need = estimate_device_bytes(
            self.n,
            settings.neighbour_capacity or lattice_capacity(self.support, self.dx),
            len(scene.dies),
            lattice_capacity(self.support + skin, self.dx) if skin > 0 else 0,
            settings.neighbour_lanes,
        )
        check_memory(self.device, self.n, need)  # before allocating anything on the device
        self.state = ParticleState.create(body.positions, body.volumes, mat.rho0, scene.velocity0(), self.device)
        # kernel coordinates: the kernel's argument (METHOD.md §1 with X); X itself on a uniform lattice, the
        # lattice a graded body was mapped from otherwise (fixed: total Lagrangian only, checked above); kernel
        # volumes: the weights of the kernel sums (V itself on a uniform lattice; a graded lattice's cells in kernel
        # coordinates, so that a constant stress stays force-free, kernels/fluxes.py); dX/dK per axis
        self._graded = body.kernel_positions is not None
        s = self.state
        K = s.X if not self._graded else wp.array(body.kernel_positions, dtype=wp.vec3d)
        W = s.V if not self._graded else wp.array(body.kernel_volumes, dtype=wp.float64)
        stretch = wp.array(body.kernel_stretch if self._graded else np.ones((1, 3)), dtype=wp.vec3d)
        self.particles = s.struct(K, W, stretch)  # the kernels' view of the particle arrays
        # hot forging (METHOD.md §11): the temperature field and its passes; isothermal: one temperature
        self.heat = HeatTransfer(scene, settings, self.particles, body.dx, self.h) if scene.heat else None
        if self.heat is None:
            self.particles.T_n = wp.array([self.params.temperature], dtype=wp.float64)
        self.min_spacing = body.min_spacing  # the finest lattice spacing [m] (dx on a uniform lattice)
        kpos = body.positions if body.kernel_positions is None else body.kernel_positions
        self.neighbour_search = NeighbourSearch(self.n, self.support, self.dx, kpos, settings, chunk)
        # the stretch-following kernel (kernels/kernel_stretch.py): each particle's metric T, renewed with the reference
        self.stretched = settings.kernel_stretch > 1.0
        if self.stretched:
            check_kernel_stretch(scene, settings, self._graded)
        eye = np.tile(np.eye(3), (self.n if self.stretched else 1, 1, 1))
        self.particles.T = wp.array(eye, dtype=wp.mat33d)
        self._minus_stretch = wp.zeros(self.n if self.stretched else 1, dtype=wp.float64)  # per particle, then chunk
        self._stretch_chunks = wp.zeros(n_chunks if self.stretched else 1, dtype=wp.float64)
        self._minus_reach = wp.zeros(1, dtype=wp.float64)  # minus the largest stretch of all (on the device)
        self.n_regularised = wp.zeros(1, dtype=wp.int32)
        self.time_step = TimeStep(settings, mat.cp, self.dx, self.min_spacing, chunk, n_chunks)
        if self.heat is not None:
            self.time_step.thermal = self.heat.time_step  # the conduction's stable step [s of simulated time]
        self.boundaries = Boundaries(scene, self.dx)  # symmetry planes as mirror planes
        self.dies = DieSet(scene, settings, self.dx, self.support, self.boundaries.mirror_planes, self.particles,
                           self.params, self.time_step.dt)  # fmt: skip
        self.boundaries.build_constraints(self.state)  # the planes left and the prescribed velocities
        self.timer = PhaseTimer(self.device)
        self.integrator = Integrator(self.particles, s, self.params, settings, self.h, int(self._graded),
                                     self.neighbour_search, self.boundaries, self.dies, self.time_step,
                                     chunk, n_chunks, self.timer, self.device, self.heat)  # fmt: skip
        self.integrator.set_waves(mat.rho0, mat.cp, mat.cs)
        self.row_order = RowOrder(self.n)
        self.reference_fresh = True  # a new reference: its lists, L_a and dt are still to be built
        self.host_state: dict[str, Any] = {}  # monitors with state on the host (state(), load()): kept in checkpoints
        self.die_fields: dict[str, Callable[[], dict[str, np.ndarray]]] = {}  # per-vertex fields of the die frames
        self.particle_fields: dict[str, Callable[[], dict[str, np.ndarray]]] = {}  # more fields of the frames
        self.dies.check_initial_contact(body.positions, self.device)
        if skin > 0 and self.dies.ghost_names:
            raise InputError(
                f"verlet_skin = {settings.verlet_skin} with ghost dies {self.dies.ghost_names}: their planes move "
                "against the particles, which the skin's displacement check does not see; use verlet_skin = 0 with "
                "ghost dies."
            )
        moving_ghosts = [d.name for d in scene.dies if d.ghosts and not at_rest(d.velocity)]
        if settings.reference_interval != 1 and moving_ghosts:
            raise InputError(
                f"reference_interval = {settings.reference_interval} with the moving ghost dies {moving_ghosts}: "
                "their images are mirrored across the die's face where it is now, while the kernel keeps the "
                "reference of an earlier step, so the images sit in the wrong place. Use reference_interval = 1 "
                "with moving ghost dies, or kinematic contact for them (ghosts = False)."
            )
        v0 = scene.velocity0()
        self.kinetic0 = float(0.5 * np.sum(mat.rho0 * body.volumes * np.sum(v0 * v0, axis=1)))  # [J] at t = 0

    # ------------------------------------------------------------------ the step
    @on_device
    def step(self) -> None:
        """Advance one time step (METHOD.md §4)."""
        phase = self.timer
        every = self.settings.reorder_interval
        if every and self.step_count and self.step_count % every == 0:
            with phase("reorder"):
                self.reorder()  # Z-order of the particle rows
        with phase("neighbours"):
            self.dies.place_reference(self.t)  # the ghost planes of the reference at t_n
            if not self.ensure_neighbours():  # §1: lists, L_a and dt of the reference, the configuration at t_n
                self._current_time_step()  # reference kept (reference_interval > 1): dt of the current positions
        self.boundaries.set_prescribed_velocities(self.t, self.info.dt)  # §6: the three stages' values, one copy
        self.integrator.step(self.t, self.info.dt)  # §4: three SSP-RK3 stages and the commit
        if self.dies.presses:
            self.dies.drive_presses(self.t, self.info.dt, self.reductions.sum)  # §6.4: the presses' next motion
        interval = self.settings.reference_interval
        if interval and (self.step_count + 1) % interval == 0:
            with phase("commit"):
                self.integrator.update_reference()  # F, H, J, V, X of the new reference; f = h = I, j = 1
            self.reference_fresh = True
        self.t += self.info.dt
        self.step_count += 1
        if self.step_count % self.settings.health_check_interval == 0:
            self.check_health()  # NaN, J <= 0 or det F <= 0 stops the run

    def run(
        self,
        end_time: float | None = None,
        steps: int | None = None,
        callback: Callable[[Simulation], None] | None = None,
        every: int = 1,
    ) -> None:
        """Step until ``end_time`` [s] or for ``steps`` steps, or until a press ends the run (:attr:`finished`),
        calling ``callback(sim)`` every ``every`` steps."""
        if end_time is None and steps is None:
            raise InputError("run() needs end_time [s] or steps.")
        target = self.step_count + steps if steps is not None else None
        while True:
            if target is not None and self.step_count >= target:
                break
            if end_time is not None and self.t >= end_time * (1 - 1e-12):
                break
            if self.finished:  # a press ended the run
                break
            self.step()
            if callback is not None and self.step_count % every == 0:
                callback(self)

    # ------------------------------------------------------------------ neighbours and the reference
    def ensure_neighbours(self) -> bool:
        """Build neighbour lists, L_a and dt for the reference at t_n unless they are current; True if built
        (what the next step would do first, so a step after it gives the same result)."""
        if not self.reference_fresh:
            return False
        self.update_neighbours()
        self.reference_fresh = False
        return True

    @on_device
    def update_neighbours(self) -> None:
        """Neighbour lists, correction matrices L_a and the time step of the reference X, with one host
        synchronisation (:meth:`NeighbourSearch.update`)."""
        ps, planes = self.particles, self.boundaries.mirror_planes
        self.dies.place_tangent_planes(ps.X)  # ghost mesh dies: the particles' tangent planes at t_n

        def die_images(grid: wp.uint64, lists, max_count: wp.array) -> None:
            self.dies.append_images(grid, ps.X, lists, max_count)

        def correction_and_dt(lists) -> None:
            self.n_regularised.zero_()
            correction.eval_correction_matrices(ps, int(self._graded), lists, planes, self.h,
                                                self.settings.cond_limit, self.n_regularised,
                                                int(self.stretched))  # fmt: skip
            self.time_step.queue(ps.min_distance)
            if self.heat is not None:
                self.heat.find_surface(lists, planes)  # §11: the free surface that exchanges heat with the air

        metric = None
        if self.stretched:  # §3: the kernel metrics of the reference, and how far the longest of them reaches
            kernel_stretch.eval_kernel_metric(
                ps,
                self.settings.kernel_stretch,
                self._minus_stretch,
                self.reductions.chunk,
                self._stretch_chunks,
                self._minus_reach,
            )
            metric = ps.T
        max_count, regrowths = self.neighbour_search.update(ps.K, planes, die_images, correction_and_dt, metric,
                                                            self._minus_reach)  # fmt: skip
        if self.integrator.halo is not None:  # a decomposed run: the halo rows' L (and heat scale) from the owners
            self.integrator.halo.exchange(("L",))
            if self.heat is not None:
                self.integrator.halo.exchange(("conduction_scale",), self.heat.fields)
            self.integrator.halo.skip_halo_rows(self.neighbour_search.lists.count)
        self._finish_time_step(max_count, regrowths)

    def _current_time_step(self) -> None:
        """dt of P-30 from the current positions over the fixed neighbour list (between reference updates)."""
        self.integrator.current_time_step()
        self._finish_time_step(self.info.max_neighbours, self.info.regrowths)

    def _finish_time_step(self, max_count: int, regrowths: int) -> None:
        dt = self.time_step.finish(self.dies.max_speed(self.t))
        self.info = StepInfo(dt, max_count, self.capacity, regrowths, self.n_regularised)

    @on_device
    def reorder(self) -> None:
        """Sort the particle arrays along a Z-order curve of the positions at t_n (cells of one support), so that
        neighbours are near each other in memory; the lists and L_a are rebuilt at the next step. Outputs keep
        the original particle order (:attr:`particle_ids` maps rows to particles)."""
        order = self.row_order.z_order(self.state.x_n.numpy(), self.support)
        if order is not None:
            self.permute_rows(order)

    @on_device
    def permute_rows(self, order: np.ndarray) -> None:
        """Move row order[i] of every per-particle array to row i (state, die forces, constraints)."""
        rows = [*self.state.numpy_arrays(), *self.dies.rows(), *self.boundaries.rows()]
        if self.heat is not None:
            rows += self.heat.rows()
        if self._graded:  # kernel coordinates and volumes are rows of their own (on a uniform lattice X and V)
            rows += [self.particles.K, self.particles.W, self.particles.stretch]
        self.row_order.permute(order, rows)
        self.reference_fresh = True  # lists and L of the reference in its new order
        self.neighbour_search.candidates_stale = True

    @property
    def particle_ids(self) -> np.ndarray:
        """The original index (the body's order) of the particle in each row of the device arrays."""
        return self.row_order.particle_ids

    @property
    def count(self) -> wp.array:
        """Neighbour count of each particle (row) at the last neighbour build."""
        return self.neighbour_search.lists.count

    @property
    def neighbours(self) -> wp.array:
        """The (N, capacity) neighbour entries of each row (kernels/mirror.py's layout)."""
        return self.neighbour_search.lists.entries

    @property
    def capacity(self) -> int:
        """Neighbour-list capacity K (entries a row)."""
        return self.neighbour_search.capacity

    @property
    def mirror_planes(self) -> MirrorPlanes:
        """The mirror planes (symmetry planes, ghost dies, ghost mesh dies' tangent planes)."""
        return self.boundaries.mirror_planes

    @property
    def die_points(self) -> list[np.ndarray]:
        """Each die's position at t_n [m] (a flat die's face point, a mesh die's translation)."""
        return self.dies.points

    @die_points.setter
    def die_points(self, points: list[np.ndarray]) -> None:
        self.dies.points = [np.asarray(p, dtype=float) for p in points]

    @property
    def profile(self) -> dict[str, float] | None:
        """Synchronised wall time per phase of the step [s], accumulated while it is a dict (None: off)."""
        return self.timer.profile

    @profile.setter
    def profile(self, value: dict[str, float] | None) -> None:
        self.timer.profile = value

    # ------------------------------------------------------------------ diagnostics
    @on_device
    def check_health(self) -> None:
        """Stop with a SimulationError naming step, time, particle and position on NaN, J <= 0 or det F <= 0."""
        diagnostics.check_health(self)

    @on_device
    def energies(self) -> dict[str, float]:
        """The energy ledger of the modelled part at t_n [J].

        ``kinetic``, ``elastic`` (stored), ``plastic`` (work), ``external`` (work of the dies and of the
        prescribed velocities and symmetry planes since t = 0), ``contact_dissipation`` (friction and
        impact at the dies), ``numerical_dissipation`` (taken by the upwind terms), and ``balance_error``:
        initial kinetic energy + external - (kinetic + elastic + plastic + both dissipations), which
        only the time integration and the correction of the gradients leave non-zero.
        """
        return diagnostics.energies(self)

    @property
    @on_device
    def external_work(self) -> float:
        """Work done on the modelled part by the dies, prescribed velocities and symmetry planes [J]."""
        return diagnostics.external_work(self)

    @property
    def finished(self) -> str | None:
        """Why the run is over before its end time (a press reached its capacity or spent its blows), or None."""
        return self.dies.finished

    @property
    def presses(self) -> dict[str, object]:
        """The presses driving dies, by die name."""
        return {die.name: press for die, press in self.dies.presses}

    @on_device
    def die_reaction(self, name: str) -> np.ndarray:
        """Force [N] of the body on die ``name`` over the last step (the load on the press)."""
        return self.reductions.sum(self.dies.force_of(name))

    def reaction(self, name: str) -> np.ndarray:
        """Force [N] exerted on the body by the prescribed-velocity set ``name`` over the last step."""
        return self.boundaries.reaction(name, self.state.reaction.numpy(), self.row_order.order)

    def linear_momentum(self) -> np.ndarray:
        """Total linear momentum [kg m/s]."""
        return diagnostics.linear_momentum(self.state)

    def angular_momentum(self, origin: np.ndarray | None = None) -> np.ndarray:
        """Total angular momentum about ``origin`` (default the centroid) [kg m^2/s]."""
        return diagnostics.angular_momentum(self.state, origin)

    def support_monitor(self) -> dict[str, float]:
        """Particle disorder at the last neighbour build: the smallest neighbour count among the
        supported particles, how many have lost their support (fewer than 4 neighbours: L = 0),
        the largest cond(L) among the others, and how many L were regularised."""
        return diagnostics.support_monitor(self.count.numpy(), self.state.cond.numpy(), self.info.regularised)

    def die_surfaces(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(name, points [m], triangles) of each die where it is now: a mesh die's surface moved by
        its translation, a flat die as a square patch of its plane, 3 x the body's radius wide."""
        return diagnostics.die_surfaces(self)

    def positions(self) -> np.ndarray:
        """Particle positions at t_n [m] (copy), in the body's order."""
        return self.row_order.original(self.state.x_n.numpy().copy())

    def volumes(self) -> np.ndarray:
        """Particle volumes at t_n, J V0 [m^3], in the body's order."""
        s = self.state
        return self.row_order.original(s.V0.numpy() * s.J.numpy() * s.j_n.numpy())

    @on_device
    def fields(self, original_order: bool = True) -> dict[str, np.ndarray]:
        """Host copies of the output fields at t_n (SI units; pressure positive in compression), in the body's
        order (``original_order=False``: in the rows of the device arrays, as the neighbour lists index them)."""
        return diagnostics.fields(self, original_order)

    # ------------------------------------------------------------------ checkpoints
    def snapshot(self) -> dict[str, object]:
        """A host copy of the state a run continues from (arrays and metadata; no per-step scratch or stage values),
        e.g. the last state known to be good."""
        return checkpoint.snapshot(self)

    def checkpoint(self, path: str | Path, snapshot: dict[str, object] | None = None) -> None:
        """Write the state (or an earlier ``snapshot()``) atomically to ``path`` (.npz):
        a temporary file, then a rename, so that a crash never leaves a broken checkpoint."""
        checkpoint.write(path, self.snapshot() if snapshot is None else snapshot)

    @on_device
    def restore(self, path: str | Path) -> None:
        """Continue from a checkpoint of the same scene; InputError if it belongs to another one."""
        checkpoint.restore(self, path)
