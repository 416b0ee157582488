"""Rigid dies as the solver drives them (METHOD.md §6): one interface over flat and mesh dies, each kinematic
(contact projection at a gap of dx/2) or by mirror ghosts (ghost planes, or tangent planes on a mesh).

The only place that tells die types apart: :func:`solver_die` picks the class of a scene's die once, and the
:class:`DieSet` calls the same methods on every die (placement, per-stage motion, contact and friction, ghost
forces, tangent planes, output surfaces, the initial-contact check).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import warp as wp

from warp_sph import dies as scene_dies
from warp_sph.errors import InputError
from warp_sph.kernels import contact, neighbours
from warp_sph.kernels.constitutive import MaterialParams
from warp_sph.kernels.mirror import MirrorPlanes, axis_bit, upper_die_bit
from warp_sph.kernels.neighbour_list import NeighbourList
from warp_sph.kernels.particles import Particles
from warp_sph.presses import Press
from warp_sph.scene import Scene
from warp_sph.settings import SolverSettings

_SIDES = ("lo", "hi")  # the ghost dies' pair forces are booked as below ("lo") and above ("hi") the body


class SolverDie:
    """A die of the scene with its kernel-side struct (velocity and position filled in each stage) and its force on
    the body, per particle [N] (zeroed at each step). Kinematic contact unless a subclass says otherwise."""

    ghosts = False
    register_order = 0  # ghost mesh dies register after the flat ghost dies (their checks see those)

    def __init__(self, spec: scene_dies.FlatDie | scene_dies.MeshDie, index: int, dieset: DieSet) -> None:
        self.spec, self.index, self.name = spec, index, spec.name
        self.force = wp.zeros(dieset.n, dtype=wp.vec3d)
        self.struct = self._make_struct(dieset)
        self.struct.mu = spec.mu if math.isfinite(spec.mu) else 1.0e300
        self.struct.friction_factor = spec.friction_factor

    def _make_struct(self, dieset: DieSet) -> contact.PlaneDie | contact.MeshDie:
        raise NotImplementedError

    @property
    def has_friction(self) -> bool:
        """Whether the die has Coulomb or Tresca friction."""
        return self.spec.mu > 0 or self.spec.friction_factor > 0

    def register(self, dieset: DieSet, planes: MirrorPlanes) -> None:
        """Claim the mirror planes or tangent-plane slot of a ghost die (nothing for a kinematic one)."""

    def place_reference(self, planes: MirrorPlanes, point: np.ndarray, t: float) -> None:
        """Set the ghost planes of the reference configuration, the die at ``point`` [m] at time t [s]."""

    def begin_stage(self, planes: MirrorPlanes, point_n: np.ndarray, t: float) -> None:
        """Set the ghost planes of a stage evaluated at time t [s] (planes at t_n's ``point_n`` [m])."""

    def book_ghost_forces(self, dieset: DieSet, weight: float, work_weight: float) -> None:
        """Add the stage's ghost pair forces [N] and work [J] (a ghost die)."""

    def contact(self, dieset: DieSet, point: np.ndarray, t: float, w_bdt: float, w_b: float, bdt: float) -> None:
        """Contact after a stage's update: the die at ``point`` [m] moving at its velocity of time t [s]; the
        impulses weighted by ``w_bdt`` = W / (B dt) [1/s] and ``w_b`` = W / B, the stage step B dt = ``bdt`` [s]."""
        self._kinematic(dieset, dieset.gap, point, t, w_bdt, w_b, bdt)

    def _kinematic(
        self, dieset: DieSet, gap: float, point: np.ndarray, t: float, w_bdt: float, w_b: float, bdt: float
    ) -> None:
        """Kinematic contact at ``gap`` [m] (the die's position already set)."""
        dd = self.struct
        dd.velocity = wp.vec3d(*self.spec.velocity_at(t))
        if self.spec.friction_factor > 0:
            contact.eval_tresca_capacity(self.spec.friction_factor, bdt, dieset.params, dieset.ps, dieset.tresca_cap)
        contact.eval_die_contact(dd, gap, w_bdt, w_b, dieset.ps, dieset.tresca_cap, self.force)

    def graph_safe(self) -> bool:
        """Whether its stages can be replayed from a captured graph: positions and weights integrated on the host
        change at each stage unless the die rests and acts through frictionless ghost planes (a rigid wall)."""
        return False

    def inside(self, x: np.ndarray, point: np.ndarray, device: str) -> np.ndarray:
        """Boolean mask of the points x (N, 3) [m] inside the die at ``point`` [m]."""
        raise NotImplementedError

    def surface(self, point: np.ndarray, centre: np.ndarray, extent: float) -> tuple[np.ndarray, np.ndarray]:
        """(points [m], triangles) of the die's surface at ``point`` [m] (a flat die: a square patch about the body's
        ``centre`` [m], ``extent`` [m] from it)."""
        raise NotImplementedError


def ghost_friction_arrays(dieset: DieSet, side: str, die_force: wp.array) -> contact.FrictionArrays:
    """The arrays a ghost die's friction reads and updates: its pair forces of ``side`` and its force ``die_force``
    (built once: the state is updated in place, never reallocated)."""
    s, arrays = dieset.ps, contact.FrictionArrays()
    arrays.mass, arrays.ghost_force, arrays.P, arrays.f = s.mass, dieset.ghost_force[side], s.P, s.f
    arrays.j, arrays.e_p, arrays.v_n, arrays.v = s.j, s.e_p, s.v_n, s.v
    arrays.die_force, arrays.work, arrays.dissipation = die_force, s.die_work, s.contact_dissipation
    arrays.T_n = s.T_n
    return arrays


def book_ghost_forces(dieset: DieSet, side: str, die_force: wp.array, weight: float, work_weight: float) -> None:
    """A ghost die's force [N] from the stage's pair forces of ``side``, and the work [J] (work_weight 0: none)."""
    contact.eval_ghost_die_update(weight, work_weight, dieset.dt, dieset.ghost_force[side], dieset.ghost_power,
                                  die_force, dieset.ps.die_work)  # fmt: skip


class FlatKinematicDie(SolverDie):
    """A flat die with kinematic contact."""

    def _make_struct(self, dieset: DieSet) -> contact.PlaneDie:
        dd = contact.PlaneDie()
        dd.normal = wp.vec3d(*self.spec.normal)
        return dd

    def _kinematic(
        self, dieset: DieSet, gap: float, point: np.ndarray, t: float, w_bdt: float, w_b: float, bdt: float
    ) -> None:
        self.struct.point = wp.vec3d(*point)
        super()._kinematic(dieset, gap, point, t, w_bdt, w_b, bdt)

    def inside(self, x: np.ndarray, point: np.ndarray, device: str) -> np.ndarray:
        return self.spec.distance(x, point) < 0.0

    def surface(self, point: np.ndarray, centre: np.ndarray, extent: float) -> tuple[np.ndarray, np.ndarray]:
        n = self.spec.normal
        c = centre - np.dot(centre - point, n) * n
        u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(n, u)
        pts = np.array([c + extent * (a * u + b * w) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
        return pts, np.array([[0, 1, 2], [0, 2, 3]])


class FlatGhostDie(FlatKinematicDie):
    """A flat die by mirror ghosts: a mirror plane that moves with the die (the lower or upper plane of its axis);
    the normal force comes from the pair terms across the face, friction from :func:`contact.ghost_friction`."""

    ghosts = True

    def __init__(self, spec: scene_dies.FlatDie, index: int, dieset: DieSet) -> None:
        super().__init__(spec, index, dieset)
        self.axis, self.upper = spec.ghost_axis
        self.side = "hi" if self.upper else "lo"
        self.friction_arrays = ghost_friction_arrays(dieset, self.side, self.force)

    def register(self, dieset: DieSet, planes: MirrorPlanes) -> None:
        i, upper, die = self.axis, self.upper, self.spec
        taken = next((g for g in dieset.ghosts if isinstance(g, FlatGhostDie) and g.side == self.side), None)
        if taken is not None:
            raise InputError(
                f"ghost dies '{taken.name}' and '{die.name}' both lie on the "
                f"{'upper' if upper else 'lower'} side: one ghost die below and one above the body at most."
            )
        if (planes.axes if not upper else planes.axes_hi) & axis_bit(i):
            raise InputError(f"ghost die '{die.name}' lies on the axis of a symmetry plane: use kinematic contact.")
        gap = die.distance(dieset.body_positions)
        if gap.min() < 0.25 * dieset.dx:
            raise InputError(
                f"ghost die '{die.name}': particles come {gap.min():.3e} m from its face; the first layer belongs "
                f"dx/2 = {0.5 * dieset.dx:.3e} m from it (a cell-centred lattice)."
            )
        if upper:
            planes.axes_hi |= axis_bit(i)
            planes.dies |= upper_die_bit(i)
        else:
            planes.axes |= axis_bit(i)
            planes.dies |= axis_bit(i)

    def place_reference(self, planes: MirrorPlanes, point: np.ndarray, t: float) -> None:
        """The plane offset at the die's position ``point`` [m], its velocity at time t [s]."""
        i = self.axis
        vel = float(self.spec.velocity_at(t)[i])
        if self.upper:
            off, v = list(planes.offset_hi), list(planes.velocity_hi)
            off[i], v[i] = float(point[i]), vel
            planes.offset_hi, planes.velocity_hi = wp.vec3d(*off), wp.vec3d(*v)
        else:
            off, v = list(planes.offset), list(planes.velocity)
            off[i], v[i] = float(point[i]), vel
            planes.offset, planes.velocity = wp.vec3d(*off), wp.vec3d(*v)

    def begin_stage(self, planes: MirrorPlanes, point_n: np.ndarray, t: float) -> None:
        self.place_reference(planes, point_n, t)  # the plane of t_n (the reference), the stage's velocity

    def book_ghost_forces(self, dieset: DieSet, weight: float, work_weight: float) -> None:
        book_ghost_forces(dieset, self.side, self.force, weight, work_weight)

    def contact(self, dieset: DieSet, point: np.ndarray, t: float, w_bdt: float, w_b: float, bdt: float) -> None:
        """Friction only: the normal force comes from the pair terms across the face (:meth:`book_ghost_forces`)."""
        if self.has_friction:
            self.struct.velocity = wp.vec3d(*self.spec.velocity_at(t))
            self.struct.point = wp.vec3d(*point)
            contact.eval_ghost_die_friction(self.struct, w_bdt, w_b, bdt, dieset.params, self.friction_arrays)

    def graph_safe(self) -> bool:
        die = self.spec
        if die.mu != 0 or die.friction_factor != 0:
            return False
        return scene_dies.at_rest(die.velocity)


class MeshKinematicDie(SolverDie):
    """A triangle-mesh die with kinematic contact (a wp.Mesh in the die's own frame, moved by translation)."""

    def _make_struct(self, dieset: DieSet) -> contact.MeshDie:
        md, pts = contact.MeshDie(), self.spec.points
        md.points = wp.array(pts, dtype=wp.vec3d)
        md.triangles = wp.array(self.spec.triangles.reshape(-1), dtype=wp.int32)
        # the BVH is built on float32 points: keep them (and the Mesh) alive with the struct
        self._points32 = wp.array(pts.astype(np.float32), dtype=wp.vec3)
        self._mesh = wp.Mesh(points=self._points32, indices=md.triangles)
        md.mesh = self._mesh.id
        md.reach = max(4.0 * dieset.gap, 1.05 * dieset.support) if self.ghosts else 4.0 * dieset.gap
        return md

    def _kinematic(
        self, dieset: DieSet, gap: float, point: np.ndarray, t: float, w_bdt: float, w_b: float, bdt: float
    ) -> None:
        dd = self.struct
        dd.offset = wp.vec3d(*point)
        reach = dd.reach  # the contact needs phi < gap only: a query that looks no farther is cheaper
        dd.reach = 1.01 * gap
        super()._kinematic(dieset, gap, point, t, w_bdt, w_b, bdt)
        dd.reach = reach

    def inside(self, x: np.ndarray, point: np.ndarray, device: str) -> np.ndarray:
        return self.spec.inside(x, point, device=device)

    def surface(self, point: np.ndarray, centre: np.ndarray, extent: float) -> tuple[np.ndarray, np.ndarray]:
        return self.spec.surface_at(point)


class MeshGhostDie(MeshKinematicDie):
    """A mesh die by mirror ghosts: per-particle tangent planes on it (slot 0 or 1, the pair forces booked as "lo"
    and "hi"), kinematic contact only as a backstop at dx/4 (where a particle's planes do not cover a die it
    nears: edges and corners of the dies)."""

    ghosts = True
    register_order = 1

    def __init__(self, spec: scene_dies.MeshDie, index: int, dieset: DieSet) -> None:
        super().__init__(spec, index, dieset)
        self.slot = sum(isinstance(d, MeshGhostDie) for d in dieset.dies)  # the ghost mesh dies before it
        self.side = _SIDES[min(self.slot, 1)]
        self.friction_arrays = ghost_friction_arrays(dieset, self.side, self.force)

    def register(self, dieset: DieSet, planes: MirrorPlanes) -> None:
        name = self.spec.name
        if self.slot == 2:
            raise InputError(f"ghost mesh die '{name}': at most two mesh dies can have ghosts=True.")
        if any(isinstance(g, FlatGhostDie) for g in dieset.ghosts):
            raise InputError(f"ghost mesh die '{name}': flat ghost dies and ghost mesh dies do not mix.")
        if dieset.reference_interval != 1:
            raise InputError(
                f"ghost mesh die '{name}' needs the reference updated every step "
                f"(SolverSettings.reference_interval = 1, not {dieset.reference_interval})."
            )

    def begin_stage(self, planes: MirrorPlanes, point_n: np.ndarray, t: float) -> None:
        """The die's velocity at time t [s] (the images' velocity reflection)."""
        vel = wp.vec3d(*self.spec.velocity_at(t))
        if self.slot == 0:
            planes.mesh_velocity_0 = vel
        else:
            planes.mesh_velocity_1 = vel

    def book_ghost_forces(self, dieset: DieSet, weight: float, work_weight: float) -> None:
        book_ghost_forces(dieset, self.side, self.force, weight, work_weight)

    def place_tangent_planes(self, dieset: DieSet, point: np.ndarray, X: wp.array) -> None:
        """Tangent planes on this die at ``point`` [m] of the particles at X [m] within a support of it."""
        self.struct.offset = wp.vec3d(*point)
        contact.eval_die_tangent_planes(self.struct, self.slot, dieset.support, X, dieset.planes)

    def contact(self, dieset: DieSet, point: np.ndarray, t: float, w_bdt: float, w_b: float, bdt: float) -> None:
        """Friction on the particles' tangent planes on this die, then kinematic contact at dx/4 as a backstop."""
        if self.has_friction:
            self.struct.velocity = wp.vec3d(*self.spec.velocity_at(t))
            contact.eval_ghost_mesh_die_friction(self.struct, self.slot, dieset.planes, w_bdt, w_b, bdt,
                                                 dieset.params, self.friction_arrays)  # fmt: skip
        self._kinematic(dieset, dieset.gap * 0.5, point, t, w_bdt, w_b, bdt)


def solver_die(spec: scene_dies.FlatDie | scene_dies.MeshDie) -> type[SolverDie]:
    """The class that drives a scene's die (the one place that tells the die types apart)."""
    mesh = isinstance(spec, scene_dies.MeshDie)
    if getattr(spec, "ghosts", False):
        return MeshGhostDie if mesh else FlatGhostDie
    return MeshKinematicDie if mesh else FlatKinematicDie


class DieSet:
    """The dies of a scene (on the current device): their positions [m], integrated on the host with the
    particles' RK combination, their forces on the body, and the ghost dies' planes in the mirror planes.

    Args:
        scene: The scene (its dies and body).
        settings: The solver settings (the reference interval ghost mesh dies need).
        dx: Lattice spacing [m]; the kinematic contact gap is dx/2.
        support: Support radius 2h [m].
        planes: The mirror planes (symmetry planes set); the ghost dies add theirs.
        ps: The particle arrays.
        params: The material.
        dt: The time step [s] on the device (one row).
    """

    def __init__(
        self,
        scene: Scene,
        settings: SolverSettings,
        dx: float,
        support: float,
        planes: MirrorPlanes,
        ps: Particles,
        params: MaterialParams,
        dt: wp.array,
    ) -> None:
        self.n, self.dx, self.support, self.gap = len(scene.body.positions), dx, support, 0.5 * dx
        self.body_positions, self.reference_interval = scene.body.positions, settings.reference_interval
        self.planes, self.ps, self.params, self.dt = planes, ps, params, dt
        self.points = [np.array(d.point, dtype=float) for d in scene.dies]  # positions [m] at t_n
        self.start_points = [p.copy() for p in self.points]
        self.ghost_force = {side: wp.zeros(self.n, dtype=wp.vec3d) for side in _SIDES}
        self.ghost_power = wp.zeros(self.n, dtype=wp.float64)
        self.tresca_cap = wp.zeros(self.n, dtype=wp.float64)
        self.dies: list[SolverDie] = []
        for k, spec in enumerate(scene.dies):
            self.dies.append(solver_die(spec)(spec, k, self))
        self.ghosts: list[SolverDie] = []  # registered ones; then in the scene's order: the first books the work
        for die in sorted(self.dies, key=lambda d: d.register_order):
            die.register(self, planes)
            if die.ghosts:
                self.ghosts.append(die)
        self.ghosts = [d for d in self.dies if d.ghosts]
        for die in self.dies:
            die.place_reference(planes, np.asarray(die.spec.point, dtype=float), 0.0)
        self.mesh_ghosts = [d for d in self.ghosts if isinstance(d, MeshGhostDie)]
        self.presses = [(d, d.spec.velocity) for d in self.dies if isinstance(d.spec.velocity, Press)]
        for die, press in self.presses:
            press.where = f"press of die '{die.name}'"
        size = self.n if self.mesh_ghosts else 1
        planes.mesh_dies = len(self.mesh_ghosts)
        planes.die_planes = wp.zeros(size, dtype=wp.int32)
        planes.die_point = wp.zeros((size, 2), dtype=wp.vec3d)
        planes.die_normal = wp.zeros((size, 2), dtype=wp.vec3d)
        planes.die_flat = wp.zeros((size, 2), dtype=wp.float64)
        planes.mesh_velocity_0 = wp.vec3d(0.0, 0.0, 0.0)
        planes.mesh_velocity_1 = wp.vec3d(0.0, 0.0, 0.0)

    def __len__(self) -> int:
        return len(self.dies)

    @property
    def ghost_names(self) -> list[str]:
        """Names of the dies modelled by mirror ghosts."""
        return [d.name for d in self.ghosts]

    def rows(self) -> list[wp.array]:
        """The per-particle arrays of the dies (their forces: moved with the particles by a reordering)."""
        return [d.force for d in self.dies]

    def check_initial_contact(self, x: np.ndarray, device: str) -> None:
        """Refuse particles at x (N, 3) [m] that start inside a die (before any step)."""
        for die, point in zip(self.dies, self.points, strict=True):
            inside = die.inside(x, point, device)
            if np.any(inside):
                a = int(np.flatnonzero(inside)[0])
                raise InputError(
                    f"{int(inside.sum())} particles start inside die '{die.name}' (the first, {a}, at "
                    f"({x[a, 0]:.4e}, {x[a, 1]:.4e}, {x[a, 2]:.4e}) m): move the die or the body so that "
                    f"they are at least dx/2 = {self.gap:.3e} m apart."
                )

    def max_speed(self, t: float) -> float:
        """The largest die speed at time t [s] [m/s] (0 without dies)."""
        return max((float(np.linalg.norm(d.spec.velocity_at(t))) for d in self.dies), default=0.0)

    def graph_safe(self) -> bool:
        """Whether every die allows a captured step (:meth:`SolverDie.graph_safe`)."""
        return all(d.graph_safe() for d in self.dies)

    def drive_presses(self, t: float, dt: float, total: Callable[[wp.array], np.ndarray]) -> None:
        """Hand each press its die's force over the step from t [s] over dt [s] (``total`` sums a per-particle force
        [N]) and its stroke at t + dt: the press sets its motion of the next step (METHOD.md §6.4)."""
        for die, press in self.presses:
            stroke = float((self.points[die.index] - self.start_points[die.index]) @ press.direction)
            press.end_step(t, dt, total(die.force), stroke)

    @property
    def finished(self) -> str | None:
        """Why a press ended the run (capacity reached, blows spent), or None."""
        return next((p.finished for _, p in self.presses if p.finished), None)

    def force_of(self, name: str) -> wp.array:
        """The per-particle force [N] of the body on die ``name`` over the last step."""
        for die in self.dies:
            if die.name == name:
                return die.force
        raise InputError(f"no die '{name}': the dies are {[d.name for d in self.dies]}.")

    # -- the reference configuration (the neighbour build)
    def place_reference(self, t: float) -> None:
        """The ghost planes of the reference at t_n = t [s]."""
        for die, point in zip(self.dies, self.points, strict=True):
            die.place_reference(self.planes, point, t)

    def place_tangent_planes(self, X: wp.array) -> None:
        """Tangent planes of the ghost mesh dies at their positions of t_n for the reference X [m] (= x_n), and the
        half ball behind each in which an image needs no mesh query."""
        if not self.mesh_ghosts:
            return
        self.planes.die_planes.zero_()
        for die in self.mesh_ghosts:
            die.place_tangent_planes(self, self.points[die.index], X)
        die0, die1 = self._mesh_slots()
        contact.eval_die_flat_radius(die0, die1, self.support, X, self.planes)

    def append_images(self, grid: wp.uint64, X: wp.array, lists: NeighbourList, max_count: wp.array) -> None:
        """Append the images across the particles' tangent planes on the ghost mesh dies to the neighbour lists."""
        if not self.mesh_ghosts:
            return
        die0, die1 = self._mesh_slots()
        neighbours.eval_die_images(grid, X, self.support, self.planes, die0, die1, lists, max_count)

    def _mesh_slots(self) -> tuple[contact.MeshDie, contact.MeshDie]:
        """The structs of ghost mesh slots 0 and 1 (slot 0 twice when there is one)."""
        return self.mesh_ghosts[0].struct, self.mesh_ghosts[min(1, len(self.mesh_ghosts) - 1)].struct

    # -- a step
    def begin_step(self) -> None:
        """Zero the dies' forces; keep their positions of t_n for the stages."""
        for die in self.dies:
            die.force.zero_()
        self._points_n = [p.copy() for p in self.points]
        self._points_stage = [p.copy() for p in self.points]

    def begin_stage(self, t: float) -> None:
        """The ghost planes of a stage evaluated at time t [s]: planes of t_n (the reference), stage velocities."""
        for die, point in zip(self.dies, self._points_n, strict=True):
            die.begin_stage(self.planes, point, t)

    def book_ghost_forces(self, weight: float) -> None:
        """The ghost dies' forces and work after a stage, weighted by the stage's share ``weight`` of the step (the
        work once: the ghost power sums over both sides)."""
        for n, die in enumerate(self.ghosts):
            die.book_ghost_forces(self, weight, weight if n == 0 else 0.0)

    def advance(self, A: float, B: float, dt: float, t: float) -> None:
        """Die positions by the stage's RK combination u = A u_n + B (u + dt v(t)), dt [s], t [s] the stage's
        evaluation time (a die at rest stays where it is, to the bit)."""
        for k, die in enumerate(self.dies):
            vel = np.asarray(die.spec.velocity_at(t), dtype=float)
            if np.any(vel):
                self._points_stage[k] = A * self._points_n[k] + B * (self._points_stage[k] + dt * vel)

    def contact(self, t: float, weight_over_bdt: float, bdt: float, dt: float) -> None:
        """Contact of every die at its stage position, velocities of the stage's output time t [s]; the impulses
        weighted by W / (B dt) = ``weight_over_bdt`` [1/s], B dt = ``bdt`` [s] of the step dt [s]."""
        weight_over_b = weight_over_bdt * dt
        for die, point in zip(self.dies, self._points_stage, strict=True):
            die.contact(self, point, t, weight_over_bdt, weight_over_b, bdt)

    def end_step(self) -> None:
        """The stage positions become the positions at t_n+1."""
        self.points = self._points_stage
