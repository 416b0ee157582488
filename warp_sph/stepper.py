"""The Updated Lagrangian upwind SPH stepper (METHOD.md §4), the same code on every Warp device.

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
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import warp as wp

from warp_sph.dies import MeshDie
from warp_sph.errors import InputError, SimulationError
from warp_sph.kernels import (
    angular,
    constitutive,
    contact,
    correction,
    diagnostics,
    fluxes,
    gradients,
    integrate,
    mirror,
    neighbours,
    reduce,
)
from warp_sph.particles import morton_order
from warp_sph.scene import Scene
from warp_sph.settings import SolverSettings
from warp_sph.state import ParticleState

# Shu--Osher SSP-RK3: (A, B, weight in the full step, stage evaluation time / dt, stage output time / dt)
SSP_RK3 = (
    (0.0, 1.0, 1.0 / 6.0, 0.0, 1.0),
    (0.75, 0.25, 1.0 / 6.0, 1.0, 0.5),
    (1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 0.5, 1.0),
)


def resolve_device(name: str) -> str:
    """Check that a Warp device exists; raise InputError naming the available ones otherwise."""
    wp.init()
    available = [d.alias for d in wp.get_devices()]
    if name not in available:
        raise InputError(f"device '{name}' is not available here: use one of {', '.join(available)}.")
    return name


def estimate_device_bytes(n: int, capacity: int, n_dies: int = 0, candidate_capacity: int = 0, lanes: int = 1) -> int:
    """Device memory a run of n particles with neighbour capacity K needs [bytes].

    Per particle: every ParticleState array (counted from the dataclass itself, float64), one vec3
    force per die, the neighbour list (K int32) and its count, the Tresca scratch, output scratch
    (2 float64) and the hash grid (4 int32); with a Verlet skin the candidate list (``candidate_capacity``
    int32), its count, the positions it was built at and the displacement scratch; the partial sums of the two
    neighbour passes on ``lanes`` threads per particle (26 float64 a lane); plus a 5% margin for the allocator's
    rounding.
    """
    one = ParticleState.create(np.zeros((1, 3)), np.ones(1), 1.0, np.zeros((1, 3)), "cpu")
    state = sum(a.capacity for a in one.numpy_arrays())
    per_particle = state + n_dies * 24 + 4 * capacity + 4 + 8 + 2 * 8 + 4 * 4
    if candidate_capacity:
        per_particle += 4 * candidate_capacity + 4 + 24 + 8
    per_particle += lanes * 26 * 8
    return int(1.05 * n * per_particle) + 1024 * (8 + 24 * 4 + 72)


def material_params(material) -> constitutive.MaterialParams:
    """The kernel-side struct of a :class:`~warp_sph.material.Material`."""
    m = constitutive.MaterialParams()
    m.K = material.K
    m.G = material.G
    m.tau0 = material.tau0 if material.plastic else 1.0e300
    m.H = material.H
    m.tinf = material.saturation_stress if material.plastic else 1.0e300
    m.delta = material.delta
    m.plastic = 1 if material.plastic else 0
    return m


class _PhaseTimer:
    """Adds the synchronised wall time of a block to ``totals[name]`` [s]."""

    def __init__(self, totals: dict[str, float], name: str, device: str) -> None:
        self.totals, self.name, self.device = totals, name, device

    def __enter__(self) -> None:
        wp.synchronize_device(self.device)
        self.t0 = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        wp.synchronize_device(self.device)
        self.totals[self.name] = self.totals.get(self.name, 0.0) + time.perf_counter() - self.t0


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


class Simulation:
    """A run of one scene with given settings on one device.

    Example:
        >>> sim = Simulation(scene, SolverSettings(device="cpu"))
        >>> sim.run(end_time=1e-5)
    """

    def __init__(self, scene: Scene, settings: SolverSettings | None = None) -> None:
        self.scene = scene
        self.settings = settings or SolverSettings()
        self.device = resolve_device(self.settings.device)
        body, mat = scene.body, scene.material
        if self.settings.mass_scaling != 1.0:  # quasi-static mass scaling: the density the dynamics see
            mat = dataclasses.replace(mat, rho0=mat.rho0 * self.settings.mass_scaling)
        self.n = body.count
        if body.kernel_positions is not None and (self.settings.reference_interval != 0 or scene.dies):
            raise InputError(
                "a graded lattice (Body.kernel_positions, e.g. cylinder(..., z_grading=...)) keeps its kernel on the "
                "lattice it was mapped from, so it needs the reference kept from the start and no dies: use "
                "SolverSettings(reference_interval=0) and a scene without dies, or a uniform lattice."
            )
        if self.n > mirror.MAX_PARTICLES:
            raise InputError(f"{self.n} particles: at most {mirror.MAX_PARTICLES} (the neighbour lists' index bits).")
        self.dx = body.dx
        self.h = self.settings.h_over_dx * body.dx
        self.support = 2.0 * self.h
        self.material = mat
        self.params = material_params(mat)
        d = self.device

        self.t = 0.0
        self.step_count = 0
        self.wall_s = 0.0  # wall time [s] spent reaching this state over all legs of a resumed run (set by the runner)
        # the options a scene script was started with that decide the solution (set by the runner, kept in
        # checkpoints so that --resume can refuse other ones)
        self.run_options: dict[str, object] | None = None
        self.info = StepInfo()
        self._order: np.ndarray | None = None  # original particle of each row (None: the body's order)
        self._scratch: dict[object, wp.array] = {}  # one row buffer per dtype for reorder()

        # neighbours: capacity from the lattice count in the support sphere, grown on overflow
        r = self.support / body.dx
        self.capacity = self.settings.neighbour_capacity or int(math.ceil(1.3 * 4.0 / 3.0 * math.pi * r**3)) + 8
        self._check_memory(len(scene.dies))  # before allocating anything on the device
        self.state = ParticleState.create(body.positions, body.volumes, mat.rho0, scene.velocity0(), d)
        # kernel coordinates: the kernel's argument (METHOD.md §1 with X); X itself on a uniform lattice, the
        # lattice a graded body was mapped from otherwise (fixed: total Lagrangian only, checked below)
        self._graded = body.kernel_positions is not None
        self.K = self.state.X if not self._graded else wp.array(body.kernel_positions, dtype=wp.vec3d, device=d)
        # kernel volumes: the weights of the kernel sums (V itself on a uniform lattice; a graded lattice's cells
        # in kernel coordinates, so that a constant stress stays force-free, kernels/fluxes.py)
        self.W = self.state.V if not self._graded else wp.array(body.kernel_volumes, dtype=wp.float64, device=d)
        stretch = body.kernel_stretch if self._graded else np.ones((1, 3))  # dX/dK per axis (kernels/correction.py)
        self.stretch = wp.array(stretch, dtype=wp.vec3d, device=d)
        self.min_spacing = body.min_spacing  # the finest lattice spacing [m] (dx on a uniform lattice)
        self._graph_unavailable = False  # set when this device cannot capture the step (then: plain launches)
        self._alloc_neighbours(self.capacity)
        kpos = body.positions if body.kernel_positions is None else body.kernel_positions
        extent = kpos.max(axis=0) - kpos.min(axis=0)
        dim = self.settings.grid_dim or int(np.clip(np.ceil(extent.max() / self.support) + 4, 8, 128))
        self.grid = wp.HashGrid(dim, dim, dim, device=d, dtype=wp.float64)
        self.max_count = wp.zeros(1, dtype=wp.int32, device=d)
        self.n_regularised = wp.zeros(1, dtype=wp.int32, device=d)
        self.first_bad = wp.zeros(1, dtype=wp.int32, device=d)

        # deterministic reductions: fixed chunks
        self.n_chunks = min(1024, self.n)
        self.chunk = -(-self.n // self.n_chunks)
        self.n_chunks = -(-self.n // self.chunk)
        self.partial_min = wp.zeros(self.n_chunks, dtype=wp.float64, device=d)
        self.dt = wp.zeros(1, dtype=wp.float64, device=d)

        # angular-momentum projection buffers
        self._ang = {
            "p_mass": wp.zeros(self.n_chunks, dtype=wp.float64, device=d),
            "p_first": wp.zeros(self.n_chunks, dtype=wp.vec3d, device=d),
            "p_inertia": wp.zeros(self.n_chunks, dtype=wp.mat33d, device=d),
            "p_torque": wp.zeros(self.n_chunks, dtype=wp.vec3d, device=d),
            "p_force": wp.zeros(self.n_chunks, dtype=wp.vec3d, device=d),
            "centroid": wp.zeros(1, dtype=wp.vec3d, device=d),
            "multiplier": wp.zeros(1, dtype=wp.vec3d, device=d),
        }

        self.waves = fluxes.WaveSpeeds()
        self.waves.rho0, self.waves.cp, self.waves.cs = mat.rho0, mat.cp, mat.cs
        self.stab = fluxes.Stabilisation()
        self.stab.momentum = int(self.settings.momentum_dissipation)
        self.stab.volume = int(self.settings.volume_dissipation)
        self.stab.linear = 1.0 if self.settings.reconstruction == "linear" else 0.0
        self._build_constraints()
        self.profile: dict[str, float] | None = None
        self._reference_fresh = True
        # dies: positions integrated on the host with the particles' RK combination
        self._partial_vec = wp.zeros(self.n_chunks, dtype=wp.vec3d, device=d)
        self._partial_sca = wp.zeros(self.n_chunks, dtype=wp.float64, device=d)
        self.die_points = [np.array(dd.point, dtype=float) for dd in scene.dies]
        self.die_force = [wp.zeros(self.n, dtype=wp.vec3d, device=d) for _ in scene.dies]
        self._ghost_force = {side: wp.zeros(self.n, dtype=wp.vec3d, device=d) for side in ("lo", "hi")}
        self._ghost_power = wp.zeros(self.n, dtype=wp.float64, device=d)
        self.lanes = self.settings.neighbour_lanes  # threads per particle in the two neighbour passes
        # the lanes' partial sums (scratch; added in lane order by the kernels that write the gradients and rates)
        self._gradient_lanes = wp.zeros((self.n, self.lanes), dtype=gradients.GradientSums, device=d)
        self._flux_lanes = wp.zeros((self.n, self.lanes), dtype=fluxes.FluxSums, device=d)
        self.contact_gap = 0.5 * body.dx
        self._tresca_cap = wp.zeros(self.n, dtype=wp.float64, device=d)
        self._die_structs = [self._die_struct(die) for die in scene.dies]
        self._check_initial_contact()
        self._init_verlet_skin()
        v0 = scene.velocity0()
        self.kinetic0 = float(0.5 * np.sum(mat.rho0 * body.volumes * np.sum(v0 * v0, axis=1)))  # [J] at t = 0

    # ------------------------------------------------------------------ set-up
    def _init_verlet_skin(self) -> None:
        """Candidate lists of the Verlet skin (SolverSettings.verlet_skin), built at the first step."""
        self.candidate_builds = 0
        self._skin = self.settings.verlet_skin * self.dx
        self._candidates_stale = True
        if self._skin <= 0:
            return
        ghosts = [die.name for die in self.scene.dies if getattr(die, "ghosts", False)]
        if ghosts:
            raise InputError(
                f"verlet_skin = {self.settings.verlet_skin} with ghost dies {ghosts}: their planes move against the "
                "particles, which the skin's displacement check does not see; use verlet_skin = 0 with ghost dies."
            )
        d = self.device
        self._alloc_candidates(self._candidate_capacity_for(self._skin))
        self._X_built = wp.zeros(self.n, dtype=wp.vec3d, device=d)
        self._minus_displacement = wp.zeros(self.n, dtype=wp.float64, device=d)
        self._max_candidates = wp.zeros(1, dtype=wp.int32, device=d)
        self._partial_displacement = wp.zeros(self.n_chunks, dtype=wp.float64, device=d)

    def _die_struct(self, die) -> contact.PlaneDie | contact.MeshDie:
        """The kernel-side description of a die (velocity, position filled in each stage)."""
        if isinstance(die, MeshDie):
            md = contact.MeshDie()
            pts = die.points
            md.points = wp.array(pts, dtype=wp.vec3d, device=self.device)
            md.triangles = wp.array(die.triangles.reshape(-1), dtype=wp.int32, device=self.device)
            # the BVH is built on float32 points: keep them (and the Mesh) alive with the struct
            die._wp_points = wp.array(pts.astype(np.float32), dtype=wp.vec3, device=self.device)
            die._wp_mesh = wp.Mesh(points=die._wp_points, indices=md.triangles)
            md.mesh = die._wp_mesh.id
            md.reach = max(4.0 * self.contact_gap, 1.05 * self.support) if die.ghosts else 4.0 * self.contact_gap
            dd = md
        else:
            dd = contact.PlaneDie()
            dd.normal = wp.vec3d(*die.normal)
        dd.mu = die.mu if math.isfinite(die.mu) else 1.0e300
        dd.friction_factor = die.friction_factor
        return dd

    def _check_initial_contact(self) -> None:
        """Refuse a scene whose particles start inside a die (before any step)."""
        x = self.scene.body.positions
        for k, die in enumerate(self.scene.dies):
            if isinstance(die, MeshDie):
                inside = die.inside(x, self.die_points[k], device=self.device)
            else:
                inside = die.distance(x, self.die_points[k]) < 0.0
            if np.any(inside):
                a = int(np.flatnonzero(inside)[0])
                raise InputError(
                    f"{int(inside.sum())} particles start inside die '{die.name}' (the first, {a}, at "
                    f"({x[a, 0]:.4e}, {x[a, 1]:.4e}, {x[a, 2]:.4e}) m): move the die or the body so that "
                    f"they are at least dx/2 = {self.contact_gap:.3e} m apart."
                )

    def _check_memory(self, n_dies: int) -> None:
        """Refuse, before allocating, a run that cannot fit in the device's free memory."""
        dev = wp.get_device(self.device)
        if not dev.is_cuda:
            return
        skin = self.settings.verlet_skin * self.dx
        candidates = self._candidate_capacity_for(skin) if skin > 0 else 0
        need = estimate_device_bytes(self.n, self.capacity, n_dies, candidates, self.settings.neighbour_lanes)
        free = dev.free_memory
        if need > 0.9 * free:
            fit = int(0.9 * free / (need / self.n))
            raise InputError(
                f"{self.n} particles need about {need / 2**30:.1f} GiB on {self.device}, {free / 2**30:.1f} GiB "
                f"is free: about {fit} particles fit; use a larger dx (particle count ~ 1/dx^3)."
            )

    def _phase(self, name: str) -> contextlib.AbstractContextManager:
        """Times a phase of the step (device-synchronised) when ``self.profile`` is a dict."""
        if self.profile is None:
            return contextlib.nullcontext()
        return _PhaseTimer(self.profile, name, self.device)

    def _alloc_neighbours(self, capacity: int) -> None:
        self._graph = None  # a captured step refers to the old lists
        self.capacity = capacity
        self.neighbours = self._new_list(capacity)
        self.count = wp.zeros(self.n, dtype=wp.int32, device=self.device)

    def _new_list(self, capacity: int) -> wp.array:
        """An (N, capacity) int32 list indexed [a, k]: neighbour-major in memory on a GPU (a strided view: a warp
        reads consecutive words at each k), particle-major on the CPU (a thread walks its own row)."""
        if self._neighbour_major():
            return wp.zeros((capacity, self.n), dtype=wp.int32, device=self.device).transpose()
        return wp.zeros((self.n, capacity), dtype=wp.int32, device=self.device)

    def _neighbour_major(self) -> bool:
        """Memory order of the neighbour lists: neighbour-major on a GPU, particle-major on the CPU."""
        return wp.get_device(self.device).is_cuda

    def _build_mirror_planes(self) -> list:
        """Symmetry planes handled by mirror images (all of them unless the body has plane layers)."""
        mp = mirror.MirrorPlanes()
        mp.offset = wp.vec3d(0.0, 0.0, 0.0)
        mp.offset_hi = wp.vec3d(0.0, 0.0, 0.0)
        mp.velocity = wp.vec3d(0.0, 0.0, 0.0)
        mp.velocity_hi = wp.vec3d(0.0, 0.0, 0.0)
        mp.axes = 0
        mp.axes_hi = 0
        mp.dies = 0
        self.mirror_planes = mp
        planes = self._mirror_symmetry_planes(mp)
        self._build_ghost_dies(mp)
        self._build_ghost_mesh_dies(mp)
        return planes

    def _build_ghost_mesh_dies(self, mp) -> None:
        """Mesh dies with ``ghosts``: per-particle tangent planes (slot 0 and 1, forces booked as "lo" and "hi")."""
        d, n = self.device, self.n
        self._ghost_mesh: dict[int, int] = {}  # slot -> die index
        for k, die in enumerate(self.scene.dies):
            if isinstance(die, MeshDie) and die.ghosts:
                if len(self._ghost_mesh) == 2:
                    raise InputError(f"ghost mesh die '{die.name}': at most two mesh dies can have ghosts=True.")
                if self._ghost_dies:
                    raise InputError(f"ghost mesh die '{die.name}': flat ghost dies and ghost mesh dies do not mix.")
                if self.settings.reference_interval != 1:
                    raise InputError(
                        f"ghost mesh die '{die.name}' needs the reference updated every step "
                        f"(SolverSettings.reference_interval = 1, not {self.settings.reference_interval})."
                    )
                self._ghost_mesh[len(self._ghost_mesh)] = k
        size = n if self._ghost_mesh else 1
        mp.mesh_dies = len(self._ghost_mesh)
        mp.die_planes = wp.zeros(size, dtype=wp.int32, device=d)
        mp.die_point = wp.zeros((size, 2), dtype=wp.vec3d, device=d)
        mp.die_normal = wp.zeros((size, 2), dtype=wp.vec3d, device=d)
        mp.die_flat = wp.zeros((size, 2), dtype=wp.float64, device=d)
        mp.mesh_velocity_0 = wp.vec3d(0.0, 0.0, 0.0)
        mp.mesh_velocity_1 = wp.vec3d(0.0, 0.0, 0.0)

    def _ghost_sides(self) -> dict[str, int]:
        """Die index of the ghost die whose pair forces are booked as "lo" and "hi" (flat or mesh)."""
        return self._ghost_dies or {("lo", "hi")[slot]: k for slot, k in self._ghost_mesh.items()}

    def _place_die_tangent_planes(self) -> None:
        """Tangent planes of the ghost mesh dies at their positions of t_n for the reference X (= x_n)."""
        s, mp = self.state, self.mirror_planes
        mp.die_planes.zero_()
        for slot, k in self._ghost_mesh.items():
            dd = self._die_structs[k]
            dd.offset = wp.vec3d(*self.die_points[k])
            wp.launch(
                contact.die_tangent_planes,
                dim=self.n,
                inputs=[dd, slot, self.support, s.X, mp],
                device=self.device,
            )
        dies = [self._die_structs[self._ghost_mesh[slot]] for slot in (0, min(1, len(self._ghost_mesh) - 1))]
        # the half ball behind each tangent plane in which an image needs no mesh query (append_die_images)
        wp.launch(contact.die_flat_radius, dim=self.n, inputs=[*dies, self.support, s.X, mp], device=self.device)

    def _set_ghost_mesh_velocities(self, t: float) -> None:
        """Velocities of the ghost mesh dies at time t [s] (the images' velocity reflection)."""
        for slot, k in self._ghost_mesh.items():
            vel = wp.vec3d(*self.scene.dies[k].velocity_at(t))
            if slot == 0:
                self.mirror_planes.mesh_velocity_0 = vel
            else:
                self.mirror_planes.mesh_velocity_1 = vel

    def _build_ghost_dies(self, mp) -> None:
        """Flat dies with ``ghosts``: mirror planes that move with the die (at most one below and one above)."""
        self._ghost_dies: dict[str, int] = {}  # "lo"/"hi" -> die index
        self._friction_cache: dict[int, contact.FrictionArrays] = {}  # die index -> its ghost-friction arrays
        x0 = self.scene.body.positions
        for k, die in enumerate(self.scene.dies):
            if isinstance(die, MeshDie) or not getattr(die, "ghosts", False):
                continue
            i, upper = die.ghost_axis
            side = "hi" if upper else "lo"
            if side in self._ghost_dies:
                raise InputError(
                    f"ghost dies '{self.scene.dies[self._ghost_dies[side]].name}' and '{die.name}' both lie on the "
                    f"{'upper' if upper else 'lower'} side: one ghost die below and one above the body at most."
                )
            if (mp.axes if not upper else mp.axes_hi) & mirror.axis_bit(i):
                raise InputError(f"ghost die '{die.name}' lies on the axis of a symmetry plane: use kinematic contact.")
            gap = die.distance(x0)
            if gap.min() < 0.25 * self.dx:
                raise InputError(
                    f"ghost die '{die.name}': particles come {gap.min():.3e} m from its face; the first layer belongs "
                    f"dx/2 = {0.5 * self.dx:.3e} m from it (a cell-centred lattice)."
                )
            self._ghost_dies[side] = k
            if upper:
                mp.axes_hi |= mirror.axis_bit(i)
                mp.dies |= mirror.upper_die_bit(i)
            else:
                mp.axes |= mirror.axis_bit(i)
                mp.dies |= mirror.axis_bit(i)
        self._place_ghost_dies([np.asarray(d.point, dtype=float) for d in self.scene.dies], 0.0)

    def _place_ghost_dies(self, die_points: list[np.ndarray], t: float) -> None:
        """Plane offsets of the ghost dies at their positions ``die_points`` [m], velocities at time t [s]."""
        mp = self.mirror_planes
        for side, k in self._ghost_dies.items():
            die = self.scene.dies[k]
            i, _ = die.ghost_axis
            vel = float(die.velocity_at(t)[i])
            if side == "hi":
                off, v = list(mp.offset_hi), list(mp.velocity_hi)
                off[i], v[i] = float(die_points[k][i]), vel
                mp.offset_hi, mp.velocity_hi = wp.vec3d(*off), wp.vec3d(*v)
            else:
                off, v = list(mp.offset), list(mp.velocity)
                off[i], v[i] = float(die_points[k][i]), vel
                mp.offset, mp.velocity = wp.vec3d(*off), wp.vec3d(*v)

    def _mirror_symmetry_planes(self, mp) -> list:
        """The symmetry planes as mirror planes (the lower plane of their axis); returns those that are not."""
        if self.scene.body.plane_layer:
            return self.scene.planes
        offset = [0.0, 0.0, 0.0]
        x0 = self.scene.body.positions
        for pl in self.scene.planes:
            i = "xyz".index(pl.axis)
            if mp.axes & mirror.axis_bit(i):
                raise InputError(
                    f"two mirror symmetry planes normal to {pl.axis}: keep one, or build the body with "
                    "plane_layer=True."
                )
            side = np.sign(x0[:, i] - pl.offset)
            if np.any(side == 0) or np.any(side != side[0]):
                raise InputError(
                    f"particles lie on or on both sides of the symmetry plane {pl.axis} = {pl.offset} m: "
                    "build the body with symmetry=... so that the lattice sits dx/2 off the plane."
                )
            offset[i] = pl.offset
            mp.axes |= mirror.axis_bit(i)
        mp.offset = wp.vec3d(*offset)
        return []

    def _build_constraints(self) -> None:
        d, x0 = self.device, self.scene.body.positions
        planes = self._build_mirror_planes()
        mask = np.zeros(self.n, dtype=np.int32)
        for k, pl in enumerate(planes):
            on = np.abs(x0 @ pl.normal - pl.offset) < 1e-6 * self.dx
            mask[on] |= 1 << k
        group = np.full(self.n, -1, dtype=np.int32)
        particle_velocity = np.zeros((self.n, 3))
        self.group_masks = {}
        for g, pv in enumerate(self.scene.prescribed):
            sel = pv.mask(x0)
            if np.any(group[sel] >= 0):
                raise InputError(f"prescribed velocity '{pv.name}' overlaps another set: give disjoint selections.")
            group[sel] = g
            self.group_masks[pv.name] = sel
            if pv.per_particle:
                vel = np.asarray(pv.velocity, dtype=float)
                if vel.shape != (int(sel.sum()), 3):
                    raise InputError(
                        f"prescribed velocity '{pv.name}': {vel.shape} velocities for {int(sel.sum())} particles; "
                        "give one (vx, vy, vz) per selected particle."
                    )
                particle_velocity[sel] = vel
        c = integrate.Constraints()  # the fields the three stages share; each stage gets its own group velocities
        c.plane_mask = wp.array(mask, dtype=wp.int32, device=d)
        c.plane_normal = wp.array(np.array([p.normal for p in planes] or [[0.0, 0, 0]]), dtype=wp.vec3d, device=d)
        c.plane_offset = wp.array(np.array([p.offset for p in planes] or [0.0]), dtype=wp.float64, device=d)
        c.n_planes = len(planes)
        c.group = wp.array(group, dtype=wp.int32, device=d)
        ng = max(1, len(self.scene.prescribed))
        self._group_velocity = wp.zeros(3 * ng, dtype=wp.vec3d, device=d)  # the three stages' rows
        bits = [pv.component_bits for pv in self.scene.prescribed] or [0]
        c.group_components = wp.array(np.array(bits, dtype=np.int32), dtype=wp.int32, device=d)
        c.particle_velocity = wp.array(particle_velocity, dtype=wp.vec3d, device=d)
        self._constraint_rows = [c.plane_mask, c.group, c.particle_velocity]  # per particle: moved by reorder()
        self._stage_constraints = []
        for stage in range(3):
            cs = integrate.Constraints()
            for name in ("plane_mask", "plane_normal", "plane_offset", "n_planes", "group", "group_components",
                         "particle_velocity"):  # fmt: skip
                setattr(cs, name, getattr(c, name))
            cs.group_velocity = self._group_velocity[stage * ng : (stage + 1) * ng]
            self._stage_constraints.append(cs)
        # host staging buffer of the three stages' group velocities (pinned on a GPU machine: copied without a sync
        # or an allocation; it is rewritten only after the step's synchronisation, when the last copy is done)
        pinned = wp.get_device(d).is_cuda
        self._group_velocity_staging = wp.zeros(3 * ng, dtype=wp.vec3d, device="cpu", pinned=pinned)
        # the initial velocity honours the constraints
        v0 = self.state.v.numpy()
        for k, pl in enumerate(planes):
            on = (mask >> k) & 1 == 1
            v0[on] -= np.outer(v0[on] @ pl.normal, pl.normal)
        for g, pv in enumerate(self.scene.prescribed):
            sel = group == g
            val = pv.value(0.0) + particle_velocity[sel]
            for i, on in enumerate(pv.components):
                if on:
                    v0[sel, i] = val[:, i]
        self.state.v.assign(v0)
        self.state.v_n.assign(v0)

    # ------------------------------------------------------------------ the step
    def step(self) -> None:
        """Advance one time step (METHOD.md §4)."""
        phase = self._phase
        every = self.settings.reorder_interval
        if every and self.step_count and self.step_count % every == 0:
            with phase("reorder"):
                self.reorder()
        with phase("neighbours"):
            if self._ghost_dies:
                self._place_ghost_dies(self.die_points, self.t)  # the ghost planes of the reference at t_n
            if not self.ensure_neighbours():  # §1: the reference configuration is the one at t_n
                self._current_time_step()  # reference kept (reference_interval > 1)
        self._set_prescribed_velocities(self.t, self.info.dt)  # §6: the three stages' values, one copy
        if self._graph_eligible():
            self._launch_step_graph()
        else:
            self.die_points = self._stages_and_commit()
        interval = self.settings.reference_interval
        if interval and (self.step_count + 1) % interval == 0:
            with phase("commit"):
                self._update_reference()  # F, H, J, V, X of the new reference; f = h = I, j = 1
            self._reference_fresh = True
        self.t += self.info.dt
        self.step_count += 1
        if self.step_count % self.settings.health_check_interval == 0:
            self.check_health()

    def _stages_and_commit(self) -> list[np.ndarray]:
        """The three SSP-RK3 stages and the commit (§4 steps 2-3); the die positions at t_n+1."""
        phase = self._phase
        self.state.reaction.zero_()
        for f in self.die_force:
            f.zero_()
        dt = self.info.dt
        die_n = [p.copy() for p in self.die_points]
        die_stage = [p.copy() for p in self.die_points]
        for stage, (A, B, W, t_eval, t_out) in enumerate(SSP_RK3):
            if self._ghost_dies:
                self._place_ghost_dies(die_n, self.t + t_eval * dt)  # planes of t_n (the reference), stage velocity
            if self._ghost_mesh:
                self._set_ghost_mesh_velocities(self.t + t_eval * dt)
            with phase("stress"):
                self._stress()  # §5: constitutive update from the history frozen at t_n
            with phase("gradients"):
                self._gradients()  # P-17/P-19: grad v, grad p
            with phase("rates"):
                self._rates()  # P-18, P-20, P-21 with D^p, D^j
                if self._ghost_dies or self._ghost_mesh:
                    self._ghost_die_forces(W)  # dies by mirror ghosts (§6, the ghost alternative)
            if self.settings.angular_momentum_projection:
                with phase("angular"):
                    self._project_angular_momentum()  # §3
            with phase("update"):
                self._rk_update(stage, A, B, W)  # P-27..29 and constraints (§6)
            if self.scene.dies:
                with phase("contact"):
                    for k, die in enumerate(self.scene.dies):  # die positions by the same RK stage
                        vel = np.asarray(die.velocity_at(self.t + t_eval * dt), dtype=float)
                        if np.any(vel):  # (a die at rest stays where it is, to the bit)
                            die_stage[k] = A * die_n[k] + B * (die_stage[k] + dt * vel)
                    self._contact(die_stage, self.t + t_out * dt, W / (B * dt), B * dt)  # §6 rigid dies
        with phase("commit"):
            self._commit()  # history from u^{n+1}; u^{n+1} becomes u^n
        return die_stage

    def _graph_eligible(self) -> bool:
        """Whether this step's stages can be replayed from a captured graph: every launch of
        :meth:`_stages_and_commit` then reads only device arrays and values fixed at capture. Moving dies and
        friction take positions and weights integrated on the host at each stage, so only dies at rest that
        act through frictionless ghost planes (a rigid wall) allow it; phase profiling times each launch."""
        if not self.settings.graph or self.profile is not None or self._graph_unavailable:
            return False
        return all(self._at_rest_frictionless_ghost(d) for d in self.scene.dies)

    @staticmethod
    def _at_rest_frictionless_ghost(die) -> bool:
        if isinstance(die, MeshDie) or not getattr(die, "ghosts", False) or die.mu != 0 or die.friction_factor != 0:
            return False
        return not callable(die.velocity) and not np.any(np.asarray(die.velocity, dtype=float))

    def _launch_step_graph(self) -> None:
        """Replay the stages and the commit from a graph, captured on first use (and after the neighbour
        lists were reallocated): the same launches in the same order, so the same result to the bit."""
        if self._graph is None:
            try:
                with wp.ScopedCapture(device=self.device) as capture:
                    self._stages_and_commit()  # recorded, not run
            except Exception as err:  # a device or driver that cannot capture: launch one by one from now on
                self._graph_unavailable = True
                warnings.warn(
                    f"graph capture failed on {self.device} ({err}); the step launches its kernels one by one "
                    "(the same result, more launch overhead). SolverSettings(graph=False) silences this.",
                    RuntimeWarning,
                    stacklevel=3,
                )
                self._stages_and_commit()
                return
            self._graph = capture.graph
        wp.capture_launch(self._graph)

    def reorder(self) -> None:
        """Sort the particle arrays along a Z-order curve of the positions at t_n (cells of one support), so that
        neighbours are near each other in memory; the lists and L_a are rebuilt at the next step. Outputs keep
        the original particle order (:attr:`particle_ids` maps rows to particles)."""
        order = morton_order(self.state.x_n.numpy(), self.support)
        if not np.array_equal(order, np.arange(self.n)):
            self._permute(order)

    @property
    def particle_ids(self) -> np.ndarray:
        """The original index (the body's order) of the particle in each row of the device arrays."""
        return np.arange(self.n) if self._order is None else self._order.copy()

    def _permute(self, order: np.ndarray) -> None:
        """Move row order[i] of every per-particle array to row i (state, die forces, constraints)."""
        idx = wp.array(np.asarray(order, dtype=np.int32), dtype=wp.int32, device=self.device)
        rows = [*self.state.numpy_arrays(), *self.die_force, *self._constraint_rows]
        if self._graded:  # kernel coordinates and volumes are rows of their own (on a uniform lattice X and V)
            rows += [self.K, self.W, self.stretch]
        for arr in rows:
            tmp = self._scratch.get(arr.dtype)
            if tmp is None:
                tmp = self._scratch[arr.dtype] = wp.empty(self.n, dtype=arr.dtype, device=self.device)
            wp.launch(reduce.gather_rows, dim=self.n, inputs=[arr, idx, tmp], device=self.device)
            wp.copy(arr, tmp)
        self._order = np.asarray(order) if self._order is None else self._order[order]
        if np.array_equal(self._order, np.arange(self.n)):
            self._order = None
        self._reference_fresh = True  # lists and L of the reference in its new order
        self._candidates_stale = True

    def _original(self, a: np.ndarray) -> np.ndarray:
        """Rows of a per-particle host array put back into the original particle order."""
        if self._order is None:
            return a
        out = np.empty_like(a)
        out[self._order] = a
        return out

    def ensure_neighbours(self) -> bool:
        """Build neighbour lists, L_a and dt for the reference at t_n unless they are current; True if built
        (what the next step would do first, so a step after it gives the same result)."""
        if not self._reference_fresh:
            return False
        self.update_neighbours()
        self._reference_fresh = False
        return True

    def update_neighbours(self) -> None:
        """Neighbour lists, correction matrices L_a and the time step of the reference X.

        One host synchronisation: the overflow flag and dt are read together after the correction and the
        CFL reduction have been queued (the lists never overflow their rows, see kernels/neighbours.py); on
        an overflow the capacity grows and the three passes are redone. With a Verlet skin the lists are
        selected from candidate lists (support + skin) that are rebuilt only once some particle has moved more
        than half the skin since they were built (checked at the same synchronisation; then the passes are
        redone on fresh candidates)."""
        s, d = self.state, self.device
        skin = self.settings.verlet_skin > 0
        if not skin:
            self.grid.build(self.K, self.support)
        if self._ghost_mesh:
            self._place_die_tangent_planes()
        regrowths = 0
        while True:
            self.max_count.zero_()
            if skin:
                if self._candidates_stale:
                    self._build_candidates()
                wp.launch(
                    neighbours.select_neighbours,
                    dim=self.n,
                    inputs=[self.K, self._X_built, self.support, self.mirror_planes, self._candidates,
                            self._candidate_count, self.capacity],
                    outputs=[self.neighbours, self.count, self.max_count, self._minus_displacement],
                    device=d,
                )  # fmt: skip
            else:
                wp.launch(
                    neighbours.build_neighbour_list,
                    dim=self.n,
                    inputs=[self.grid.id, self.K, self.support, self.mirror_planes, self.capacity],
                    outputs=[self.neighbours, self.count, self.max_count],
                    device=d,
                )
            if self._ghost_mesh:
                dies = [self._die_structs[self._ghost_mesh[slot]] for slot in (0, min(1, len(self._ghost_mesh) - 1))]
                wp.launch(
                    neighbours.append_die_images,
                    dim=self.n,
                    inputs=[self.grid.id, s.X, self.support, self.mirror_planes, *dies, self.capacity],
                    outputs=[self.neighbours, self.count, self.max_count],
                    device=d,
                )
            self.n_regularised.zero_()
            wp.launch(
                correction.correction_matrix,
                dim=self.n,
                inputs=[s.X, self.K, self.W, self.stretch, int(self._graded), self.neighbours, self.count,
                        self.mirror_planes, self.h, self.settings.cond_limit],
                outputs=[s.L, s.cond, s.min_distance, self.n_regularised],
                device=d,
            )  # fmt: skip
            self._launch_cfl_time_step()
            max_count = int(self.max_count.numpy()[0])  # the step's host synchronisation
            if skin and self._largest_displacement() > 0.5 * self._skin:
                self._candidates_stale = True  # a pair may have entered the support unseen: fresh candidates
                continue
            if max_count <= self.capacity:
                break
            self._alloc_neighbours(int(math.ceil(1.25 * max_count)))  # grow and redo: never truncate
            regrowths += 1
        self._finish_time_step(max_count, regrowths)

    def _build_candidates(self) -> None:
        """Hash grid and candidate lists of radius support + skin at the current kernel coordinates (grown on
        overflow)."""
        radius = self.support + self._skin
        self.grid.build(self.K, radius)
        while True:
            self._max_candidates.zero_()
            wp.launch(
                neighbours.build_neighbour_list,
                dim=self.n,
                inputs=[self.grid.id, self.K, radius, self.mirror_planes, self._candidate_capacity],
                outputs=[self._candidates, self._candidate_count, self._max_candidates],
                device=self.device,
            )
            most = int(self._max_candidates.numpy()[0])
            if most <= self._candidate_capacity:
                break
            self._alloc_candidates(int(math.ceil(1.25 * most)))
        wp.copy(self._X_built, self.K)
        self._candidates_stale = False
        self.candidate_builds += 1

    def _candidate_capacity_for(self, skin: float) -> int:
        """Initial candidate-list width: the lattice count in the sphere of radius 2h + skin [m], with margin."""
        r = (self.support + skin) / self.dx
        return int(math.ceil(1.3 * 4.0 / 3.0 * math.pi * r**3)) + 8

    def _alloc_candidates(self, capacity: int) -> None:
        self._candidate_capacity = capacity
        self._candidates = self._new_list(capacity)
        self._candidate_count = wp.zeros(self.n, dtype=wp.int32, device=self.device)

    def _largest_displacement(self) -> float:
        """max_a |X_a - X_built[a]| [m] (a deterministic chunked reduction)."""
        wp.launch(
            reduce.chunk_min,
            dim=self.n_chunks,
            inputs=[self._minus_displacement, self.n, self.chunk, self._partial_displacement],
            device=self.device,
        )
        return -float(np.min(self._partial_displacement.numpy()))

    def _launch_cfl_time_step(self) -> None:
        """dt = alpha min |x_a - x_b| / c_p (P-30) from s.min_distance into self.dt, on the device."""
        d = self.device
        wp.launch(
            reduce.chunk_min,
            dim=self.n_chunks,
            inputs=[self.state.min_distance, self.n, self.chunk, self.partial_min],
            device=d,
        )
        wp.launch(
            reduce.cfl_time_step,
            dim=1,
            inputs=[
                self.partial_min,
                self.n_chunks,
                self.settings.cfl,
                self.material.cp,
                self.settings.dt_max,
                self.settings.cfl_length_floor * self.min_spacing,
            ],
            outputs=[self.dt],
            device=d,
        )

    def _finish_time_step(self, max_count: int, regrowths: int) -> None:
        """dt on the host, a fallback where P-30 gives none, capped by dt_max and the die speeds."""
        dt = float(self.dt.numpy()[0])
        if not (dt > 0 and math.isfinite(dt)):
            dt = (
                self.settings.dt_max
                if math.isfinite(self.settings.dt_max)
                else self.settings.cfl * self.dx / self.material.cp
            )
            self.dt.fill_(dt)
        # no die may move more than dx/4 in a step (it would tunnel through the contact gap of dx/2)
        die_speed = max((float(np.linalg.norm(d.velocity_at(self.t))) for d in self.scene.dies), default=0.0)
        if die_speed > 0 and dt * die_speed > 0.25 * self.dx:
            dt = 0.25 * self.dx / die_speed
            self.dt.fill_(dt)
        self.info = StepInfo(dt, max_count, self.capacity, regrowths, self.n_regularised)

    def _stress(self) -> None:
        s = self.state
        wp.launch(
            constitutive.piola_stress,
            dim=self.n,
            inputs=[s.f, s.f_n, s.j, s.J, s.bbar_e, s.e_p, self.params, s.L],
            outputs=[s.P, s.PL, s.p],
            device=self.device,
        )

    def _gradients(self) -> None:
        """P-17 / P-19: grad v and grad p, the neighbour sums on ``lanes`` threads per particle, then added."""
        s = self.state
        wp.launch(gradients.gradient_sum_lanes, dim=(self.n, self.lanes),
                  inputs=[self.K, self.W, s.L, self.neighbours, self.count, self.mirror_planes, self.h, s.v, s.p,
                          self.lanes],
                  outputs=[self._gradient_lanes], device=self.device)  # fmt: skip
        wp.launch(gradients.velocity_and_pressure_gradients, dim=self.n, inputs=[self._gradient_lanes, self.lanes],
                  outputs=[s.grad_v, s.grad_p], device=self.device)  # fmt: skip

    def _rates(self) -> None:
        """P-18, P-20, P-21 with D^p and D^j: the pair terms on ``lanes`` threads per particle, then the rates."""
        s = self.state
        wp.launch(fluxes.flux_sum_lanes, dim=(self.n, self.lanes),
                  inputs=[s.X, self.K, s.V, self.W, int(self._graded), s.J, s.L, self.neighbours, self.count,
                          self.mirror_planes, self.h, self.waves, self.stab, s.v, s.PL, s.p, s.grad_v, s.grad_p,
                          self.lanes],
                  outputs=[self._flux_lanes], device=self.device)  # fmt: skip
        wp.launch(fluxes.conservation_rates, dim=self.n,
                  inputs=[self._flux_lanes, self.lanes, s.V, s.v, s.p, s.grad_v, s.f, s.h],
                  outputs=[s.force, s.upwind_force, s.dh_dt, s.dj_dt, s.dissipation_rate, self._ghost_force["lo"],
                           self._ghost_force["hi"], self._ghost_power],
                  device=self.device)  # fmt: skip

    def _ghost_die_forces(self, W: float) -> None:
        """Ghost dies after a stage: their forces and work, weighted by the stage's share W of the step."""
        for n, (side, k) in enumerate(self._ghost_sides().items()):
            wp.launch(
                contact.ghost_die_update,
                dim=self.n,
                inputs=[W, W if n == 0 else 0.0, self.dt, self._ghost_force[side], self._ghost_power],
                outputs=[self.die_force[k], self.state.die_work],
                device=self.device,
            )

    def _project_angular_momentum(self) -> None:
        s, a, d = self.state, self._ang, self.device
        wp.launch(
            angular.angular_moments,
            dim=self.n_chunks,
            inputs=[s.mass, s.x, s.upwind_force, self.n, self.chunk],
            outputs=[a["p_mass"], a["p_first"], a["p_inertia"], a["p_torque"], a["p_force"]],
            device=d,
        )
        wp.launch(
            angular.angular_multiplier,
            dim=1,
            inputs=[a["p_mass"], a["p_first"], a["p_inertia"], a["p_torque"], a["p_force"], self.n_chunks],
            outputs=[a["centroid"], a["multiplier"]],
            device=d,
        )
        wp.launch(
            angular.apply_angular_correction,
            dim=self.n,
            inputs=[s.mass, s.x, a["centroid"], a["multiplier"]],
            outputs=[s.force],
            device=d,
        )

    def _set_prescribed_velocities(self, t: float, dt: float) -> None:
        """The prescribed group velocities at the three stages' output times, in one host-to-device copy."""
        if not self.scene.prescribed:
            return
        host = self._group_velocity_staging.numpy().reshape(3, -1, 3)  # a view of the staging buffer
        for stage, (_, _, _, _, t_out) in enumerate(SSP_RK3):
            for g, pv in enumerate(self.scene.prescribed):
                host[stage, g] = pv.value(t + t_out * dt)
        wp.copy(self._group_velocity, self._group_velocity_staging)

    def _rk_update(self, stage: int, A: float, B: float, W: float) -> None:
        s = self.state
        coef = integrate.StageCoefficients()
        coef.A, coef.B, coef.W = A, B, W
        wp.launch(
            integrate.rk_stage_update,
            dim=self.n,
            inputs=[
                coef,
                self.dt,
                s.mass,
                s.v_n,
                s.x_n,
                s.f_n,
                s.h_n,
                s.j_n,
                s.force,
                s.grad_v,
                s.dh_dt,
                s.dj_dt,
                s.dissipation_rate,
                self._stage_constraints[stage],
            ],
            outputs=[s.v, s.x, s.f, s.h, s.j, s.reaction, s.boundary_work, s.numerical_dissipation],
            device=self.device,
        )

    def _contact(self, die_points: list[np.ndarray], t: float, weight_over_bdt: float, bdt: float) -> None:
        s = self.state
        weight_over_b = weight_over_bdt * self.info.dt
        for k, die in enumerate(self.scene.dies):
            dd = self._die_structs[k]
            if getattr(die, "ghosts", False):  # normal force from the pair terms across the face (_ghost_die_forces)
                if die.mu > 0 or die.friction_factor > 0:
                    dd.velocity = wp.vec3d(*die.velocity_at(t))
                    if isinstance(die, MeshDie):  # the particles' tangent planes on this die
                        slot = next(sl for sl, kk in self._ghost_mesh.items() if kk == k)
                        kernel, head = contact.ghost_mesh_die_friction, [dd, slot, self.mirror_planes]
                        side = ("lo", "hi")[slot]
                    else:
                        dd.point = wp.vec3d(*die_points[k])
                        kernel, head = contact.ghost_die_friction, [dd]
                        side = "hi" if die.ghost_axis[1] else "lo"
                    arrays = self._friction_arrays(k, side)
                    wp.launch(
                        kernel,
                        dim=self.n,
                        inputs=[*head, wp.float64(weight_over_bdt), wp.float64(weight_over_b), wp.float64(bdt),
                                self.params, arrays],
                        device=self.device,
                    )  # fmt: skip
                if not isinstance(die, MeshDie):
                    continue
            gap = self.contact_gap
            if getattr(die, "ghosts", False):  # a ghost mesh die: kinematic contact only as a backstop at dx/4
                gap *= 0.5  # (where a particle's planes do not cover a die it nears: edges and corners of the dies)
            if isinstance(die, MeshDie):
                dd.offset = wp.vec3d(*die_points[k])
                reach = dd.reach  # the contact needs phi < gap only: a query that looks no farther is cheaper
                dd.reach = 1.01 * gap
            else:
                dd.point = wp.vec3d(*die_points[k])
            dd.velocity = wp.vec3d(*die.velocity_at(t))
            if die.friction_factor > 0:
                wp.launch(
                    contact.tresca_capacity,
                    dim=self.n,
                    inputs=[die.friction_factor, bdt, self.params, s.mass, s.V, s.e_p],
                    outputs=[self._tresca_cap],
                    device=self.device,
                )
            wp.launch(
                contact.die_contact,
                dim=self.n,
                inputs=[
                    dd,
                    wp.float64(gap),
                    wp.float64(weight_over_bdt),
                    wp.float64(weight_over_b),
                    s.mass,
                    self._tresca_cap,
                    s.v_n,
                ],
                outputs=[s.v, s.x, self.die_force[k], s.die_work, s.contact_dissipation],
                device=self.device,
            )
            if isinstance(die, MeshDie):
                dd.reach = reach

    def _friction_arrays(self, k: int, side: str) -> contact.FrictionArrays:
        """The arrays of die k's ghost friction (built once: the state is updated in place, never reallocated)."""
        cache = self._friction_cache
        if k not in cache:
            s, arrays = self.state, contact.FrictionArrays()
            arrays.mass, arrays.ghost_force, arrays.P, arrays.f = s.mass, self._ghost_force[side], s.P, s.f
            arrays.j, arrays.e_p, arrays.v_n, arrays.v = s.j, s.e_p, s.v_n, s.v
            arrays.die_force, arrays.work, arrays.dissipation = self.die_force[k], s.die_work, s.contact_dissipation
            cache[k] = arrays
        return cache[k]

    def _sum(self, arr: wp.array) -> float | np.ndarray:
        """Deterministic sum of a float64 or vec3d array: fixed chunks on the device, then the partials
        on the host (a float, or 3 numbers for a vec3d array)."""
        partial = self._partial_vec if arr.dtype == wp.vec3d else self._partial_sca
        wp.launch(reduce.chunk_sum, dim=self.n_chunks, inputs=[arr, self.n, self.chunk, partial], device=self.device)
        total = np.sum(partial.numpy(), axis=0)
        return total if arr.dtype == wp.vec3d else float(total)

    def die_reaction(self, name: str) -> np.ndarray:
        """Force [N] of the body on die ``name`` over the last step (the load on the press)."""
        for k, die in enumerate(self.scene.dies):
            if die.name == name:
                return self._sum(self.die_force[k])
        raise InputError(f"no die '{name}': the dies are {[d.name for d in self.scene.dies]}.")

    def _commit(self) -> None:
        s = self.state
        wp.launch(
            integrate.commit_step,
            dim=self.n,
            inputs=[self.params, s.V0, s.x, s.v, s.f, s.h, s.j],
            outputs=[s.x_n, s.v_n, s.f_n, s.h_n, s.j_n, s.bbar_e, s.e_p, s.plastic_work],
            device=self.device,
        )

    def _update_reference(self) -> None:
        s = self.state
        wp.launch(
            integrate.update_reference,
            dim=self.n,
            inputs=[s.V0],
            outputs=[s.X, s.x_n, s.F, s.H, s.J, s.V, s.f, s.h, s.j, s.f_n, s.h_n, s.j_n],
            device=self.device,
        )

    def _current_time_step(self) -> None:
        """dt of P-30 from the current positions over the fixed neighbour list (between reference updates)."""
        s = self.state
        wp.launch(
            correction.pair_min_distance,
            dim=self.n,
            inputs=[s.x_n, self.neighbours, self.count, self.mirror_planes],
            outputs=[s.min_distance],
            device=self.device,
        )
        self._launch_cfl_time_step()
        self._finish_time_step(self.info.max_neighbours, self.info.regrowths)

    # ------------------------------------------------------------------ driving
    def run(
        self,
        end_time: float | None = None,
        steps: int | None = None,
        callback: Callable[[Simulation], None] | None = None,
        every: int = 1,
    ) -> None:
        """Step until ``end_time`` [s] or for ``steps`` steps, calling ``callback(sim)`` every ``every`` steps."""
        if end_time is None and steps is None:
            raise InputError("run() needs end_time [s] or steps.")
        target = self.step_count + steps if steps is not None else None
        while True:
            if target is not None and self.step_count >= target:
                break
            if end_time is not None and self.t >= end_time * (1 - 1e-12):
                break
            self.step()
            if callback is not None and self.step_count % every == 0:
                callback(self)

    def check_health(self) -> None:
        """Stop with a SimulationError naming step, time, particle and position on NaN, J <= 0 or det F <= 0."""
        s = self.state
        self.first_bad.fill_(self.n)
        wp.launch(
            diagnostics.check_health,
            dim=self.n,
            inputs=[s.x_n, s.v_n, s.F, s.J, s.f_n, s.j_n],
            outputs=[self.first_bad],
            device=self.device,
        )
        bad = int(self.first_bad.numpy()[0])
        if bad < self.n:
            pos = s.x_n.numpy()[bad]
            J = float(s.J.numpy()[bad] * s.j_n.numpy()[bad])
            pid = bad if self._order is None else int(self._order[bad])
            raise SimulationError(
                f"unstable at step {self.step_count}, t = {self.t:.6e} s: particle {pid} at "
                f"({pos[0]:.4e}, {pos[1]:.4e}, {pos[2]:.4e}) m has J = {J:.4e} or a non-finite state. "
                f"Likely causes: time step too large (cfl = {self.settings.cfl}), too few neighbours "
                f"(max {self.info.max_neighbours}), or a boundary moving too fast for dt = {self.info.dt:.3e} s."
            )

    # ------------------------------------------------------------------ checkpoints
    def snapshot(self) -> dict[str, object]:
        """A host copy of the state a run continues from (arrays and metadata; no per-step scratch or stage values),
        e.g. the last state known to be good."""
        arrays = {f"state_{k}": self._original(v) for k, v in self.state.committed().items()}  # the body's order
        for k, f in enumerate(self.die_force):
            arrays[f"die_force_{k}"] = self._original(f.numpy().copy())
        if self._order is not None:
            arrays["row_order"] = self._order.astype(np.int64)
        meta = {
            "scene": self.scene.name,
            "particles": self.n,
            "t": self.t,
            "step_count": self.step_count,
            "capacity": self.capacity,
            "die_points": [p.tolist() for p in self.die_points],
            "reference_fresh": self._reference_fresh,
            "wall_s": self.wall_s,
            "run_options": self.run_options,
        }
        return {"meta": meta, "arrays": arrays}

    def checkpoint(self, path: str | Path, snapshot: dict[str, object] | None = None) -> None:
        """Write the state (or an earlier ``snapshot()``) atomically to ``path`` (.npz):
        a temporary file, then a rename, so that a crash never leaves a broken checkpoint."""
        import io as _io

        from warp_sph.io import atomic_write_bytes

        snap = self.snapshot() if snapshot is None else snapshot
        buf = _io.BytesIO()
        np.savez(buf, meta=np.array(json.dumps(snap["meta"])), **snap["arrays"])
        atomic_write_bytes(Path(path), buf.getvalue())

    def restore(self, path: str | Path) -> None:
        """Continue from a checkpoint of the same scene; InputError if it belongs to another one."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"no checkpoint at '{path}': resume from the --out folder of an earlier run.")
        with np.load(path) as data:
            meta = json.loads(str(data["meta"]))
            if meta["scene"] != self.scene.name or meta["particles"] != self.n:
                raise InputError(
                    f"checkpoint '{path}' is of scene '{meta['scene']}' with {meta['particles']} particles, not "
                    f"'{self.scene.name}' with {self.n}: resume with the same scene and --dx."
                )
            if self._order is not None:  # back to the body's order first (the constraint rows follow it)
                self._permute(np.argsort(self._order))
            self.state.load({k[6:]: data[k] for k in data.files if k.startswith("state_")})
            for k, f in enumerate(self.die_force):
                f.assign(data[f"die_force_{k}"])
            if "row_order" in data.files:  # the rows as they were when it was written: the same sums
                self._permute(np.asarray(data["row_order"]))
        self.t, self.step_count = float(meta["t"]), int(meta["step_count"])
        self.wall_s = float(meta.get("wall_s", 0.0))  # 0 for checkpoints written before it was kept
        self.die_points = [np.array(p) for p in meta["die_points"]]
        if meta["capacity"] != self.capacity:
            self._alloc_neighbours(int(meta["capacity"]))
        self._candidates_stale = True
        self.update_neighbours()  # neighbour lists and L of the restored reference
        self._reference_fresh = bool(meta.get("reference_fresh", True))

    # ------------------------------------------------------------------ diagnostics
    def energies(self) -> dict[str, float]:
        """The energy ledger of the modelled part at t_n [J].

        ``kinetic``, ``elastic`` (stored), ``plastic`` (work), ``external`` (work of the dies and of the
        prescribed velocities and symmetry planes since t = 0), ``contact_dissipation`` (friction and
        impact at the dies), ``numerical_dissipation`` (taken by the upwind terms), and ``balance_error``:
        initial kinetic energy + external - (kinetic + elastic + plastic + both dissipations), which
        only the time integration and the correction of the gradients leave non-zero.
        """
        s, d = self.state, self.device
        ke = wp.zeros(self.n, dtype=wp.float64, device=d)
        se = wp.zeros(self.n, dtype=wp.float64, device=d)
        wp.launch(
            diagnostics.particle_energies,
            dim=self.n,
            inputs=[self.params, s.mass, s.V0, s.v_n, s.J, s.j_n, s.bbar_e],
            outputs=[ke, se],
            device=d,
        )
        e = {
            "kinetic": self._sum(ke),
            "elastic": self._sum(se),
            "plastic": self._sum(s.plastic_work),
            "external": self._sum(s.die_work) + self._sum(s.boundary_work),
            "contact_dissipation": self._sum(s.contact_dissipation),
            "numerical_dissipation": self._sum(s.numerical_dissipation),
        }
        accounted = e["kinetic"] + e["elastic"] + e["plastic"] + e["contact_dissipation"] + e["numerical_dissipation"]
        e["balance_error"] = self.kinetic0 + e["external"] - accounted
        return e

    @property
    def external_work(self) -> float:
        """Work done on the modelled part by the dies, prescribed velocities and symmetry planes [J]."""
        return self._sum(self.state.die_work) + self._sum(self.state.boundary_work)

    def linear_momentum(self) -> np.ndarray:
        """Total linear momentum [kg m/s]."""
        return np.sum(self.state.mass.numpy()[:, None] * self.state.v_n.numpy(), axis=0)

    def angular_momentum(self, origin: np.ndarray | None = None) -> np.ndarray:
        """Total angular momentum about ``origin`` (default the centroid) [kg m^2/s]."""
        m, x, v = self.state.mass.numpy(), self.state.x_n.numpy(), self.state.v_n.numpy()
        o = np.sum(m[:, None] * x, axis=0) / m.sum() if origin is None else np.asarray(origin)
        return np.sum(m[:, None] * np.cross(x - o, v), axis=0)

    def reaction(self, name: str) -> np.ndarray:
        """Force [N] exerted on the body by the prescribed-velocity set ``name`` over the last step."""
        if name not in self.group_masks:
            raise InputError(f"no prescribed-velocity set '{name}': the sets are {list(self.group_masks)}.")
        mask = self.group_masks[name] if self._order is None else self.group_masks[name][self._order]
        return np.sum(self.state.reaction.numpy()[mask], axis=0)

    def support_monitor(self) -> dict[str, float]:
        """Particle disorder at the last neighbour build: the smallest neighbour count among the
        supported particles, how many have lost their support (fewer than 4 neighbours: L = 0),
        the largest cond(L) among the others, and how many L were regularised."""
        count, cond = self.count.numpy(), self.state.cond.numpy()
        supported = count >= 4
        return {
            "min_neighbours": int(count[supported].min()) if supported.any() else 0,
            "unsupported_particles": int((~supported).sum()),
            "max_cond_L": float(cond[supported].max()) if supported.any() else float("inf"),
            "regularised_L": int(self.info.regularised),
        }

    def die_surfaces(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(name, points [m], triangles) of each die where it is now: a mesh die's surface moved by
        its translation, a flat die as a square patch of its plane, 3 x the body's radius wide."""
        out = []
        x = self.state.x_n.numpy()
        centre = x.mean(axis=0)
        extent = 1.5 * (float(np.max(np.linalg.norm(x - centre, axis=1))) + 2 * self.dx)  # covers mirrored parts
        for k, die in enumerate(self.scene.dies):
            if isinstance(die, MeshDie):
                pts, tri = die.surface_at(self.die_points[k])
            else:
                n = die.normal
                c = centre - np.dot(centre - self.die_points[k], n) * n
                u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
                u /= np.linalg.norm(u)
                w = np.cross(n, u)
                pts = np.array([c + extent * (a * u + b * w) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
                tri = np.array([[0, 1, 2], [0, 2, 3]])
            out.append((die.name, pts, tri))
        return out

    def positions(self) -> np.ndarray:
        """Particle positions at t_n [m] (copy), in the body's order."""
        return self._original(self.state.x_n.numpy().copy())

    def volumes(self) -> np.ndarray:
        """Particle volumes at t_n, J V0 [m^3], in the body's order."""
        s = self.state
        return self._original(s.V0.numpy() * s.J.numpy() * s.j_n.numpy())

    def fields(self, original_order: bool = True) -> dict[str, np.ndarray]:
        """Host copies of the output fields at t_n (SI units; pressure positive in compression), in the body's
        order (``original_order=False``: in the rows of the device arrays, as the neighbour lists index them)."""
        s, d = self.state, self.device
        pr = wp.zeros(self.n, dtype=wp.float64, device=d)
        vm = wp.zeros(self.n, dtype=wp.float64, device=d)
        wp.launch(
            diagnostics.output_fields,
            dim=self.n,
            inputs=[self.params, s.J, s.j_n, s.bbar_e],
            outputs=[pr, vm],
            device=d,
        )
        x = s.x_n.numpy().copy()
        out = {
            "position": x,
            "displacement": x - self.scene.body.positions[self.particle_ids],
            "velocity": s.v_n.numpy().copy(),
            "pressure": pr.numpy().copy(),
            "von_mises": vm.numpy().copy(),
            "peeq": s.e_p.numpy().copy(),
            "J": s.J.numpy() * s.j_n.numpy(),
            "neighbours": self.count.numpy().copy(),
        }
        return {k: self._original(v) for k, v in out.items()} if original_order else out
