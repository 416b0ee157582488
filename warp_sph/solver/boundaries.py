"""Boundaries of the body (METHOD.md §6): symmetry planes as mirror images or as constraints, and prescribed
velocities, with their stage values."""

from __future__ import annotations

import numpy as np
import warp as wp

from warp_sph.errors import InputError
from warp_sph.kernels import integrate, mirror
from warp_sph.scene import Scene
from warp_sph.solver.integrator import SSP_RK3
from warp_sph.state import ParticleState


def empty_mirror_planes() -> mirror.MirrorPlanes:
    """Mirror planes with no plane (the ghost dies' fields are filled by the die set)."""
    mp = mirror.MirrorPlanes()
    mp.offset = wp.vec3d(0.0, 0.0, 0.0)
    mp.offset_hi = wp.vec3d(0.0, 0.0, 0.0)
    mp.velocity = wp.vec3d(0.0, 0.0, 0.0)
    mp.velocity_hi = wp.vec3d(0.0, 0.0, 0.0)
    mp.axes = 0
    mp.axes_hi = 0
    mp.dies = 0
    return mp


class Boundaries:
    """Symmetry planes and prescribed velocities of a scene (on the current device).

    The symmetry planes become mirror planes (:attr:`mirror_planes`, the lower plane of their axis) unless the body
    has plane layers; those left are enforced as constraints, as are the prescribed velocities
    (:meth:`build_constraints`, after the die set has added its ghost planes).

    Args:
        scene: The scene (body, planes, prescribed velocities).
        dx: Lattice spacing [m].
    """

    def __init__(self, scene: Scene, dx: float) -> None:
        self.scene, self.dx = scene, dx
        self.mirror_planes = empty_mirror_planes()
        self.planes = self._mirror_symmetry_planes(self.mirror_planes)  # the planes enforced as constraints

    def _mirror_symmetry_planes(self, mp: mirror.MirrorPlanes) -> list:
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

    def build_constraints(self, state: ParticleState) -> None:
        """The constraints of the planes left and of the prescribed velocities, shared by the three stages (each with
        its own group velocities); the initial velocity of ``state`` made to honour them."""
        n, x0, planes = len(self.scene.body.positions), self.scene.body.positions, self.planes
        mask = np.zeros(n, dtype=np.int32)
        for k, pl in enumerate(planes):
            on = np.abs(x0 @ pl.normal - pl.offset) < 1e-6 * self.dx
            mask[on] |= 1 << k
        group = np.full(n, -1, dtype=np.int32)
        particle_velocity = np.zeros((n, 3))
        self.group_masks: dict[str, np.ndarray] = {}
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
        c.plane_mask = wp.array(mask, dtype=wp.int32)
        c.plane_normal = wp.array(np.array([p.normal for p in planes] or [[0.0, 0, 0]]), dtype=wp.vec3d)
        c.plane_offset = wp.array(np.array([p.offset for p in planes] or [0.0]), dtype=wp.float64)
        c.n_planes = len(planes)
        c.group = wp.array(group, dtype=wp.int32)
        ng = max(1, len(self.scene.prescribed))
        self._group_velocity = wp.zeros(3 * ng, dtype=wp.vec3d)  # the three stages' rows
        bits = [pv.component_bits for pv in self.scene.prescribed] or [0]
        c.group_components = wp.array(np.array(bits, dtype=np.int32), dtype=wp.int32)
        c.particle_velocity = wp.array(particle_velocity, dtype=wp.vec3d)
        self._rows = [c.plane_mask, c.group, c.particle_velocity]  # per particle: moved by a reordering
        self.stage_constraints = []
        for stage in range(3):
            cs = integrate.Constraints()
            for name in ("plane_mask", "plane_normal", "plane_offset", "n_planes", "group", "group_components",
                         "particle_velocity"):  # fmt: skip
                setattr(cs, name, getattr(c, name))
            cs.group_velocity = self._group_velocity[stage * ng : (stage + 1) * ng]
            self.stage_constraints.append(cs)
        # host staging buffer of the three stages' group velocities (pinned on a GPU machine: copied without a sync
        # or an allocation; it is rewritten only after the step's synchronisation, when the last copy is done)
        pinned = wp.get_device().is_cuda
        self._group_velocity_staging = wp.zeros(3 * ng, dtype=wp.vec3d, device="cpu", pinned=pinned)
        # the initial velocity honours the constraints
        v0 = state.v.numpy()
        for k, pl in enumerate(planes):
            on = (mask >> k) & 1 == 1
            v0[on] -= np.outer(v0[on] @ pl.normal, pl.normal)
        for g, pv in enumerate(self.scene.prescribed):
            sel = group == g
            val = pv.value(0.0) + particle_velocity[sel]
            for i, on in enumerate(pv.components):
                if on:
                    v0[sel, i] = val[:, i]
        state.v.assign(v0)
        state.v_n.assign(v0)

    def rows(self) -> list[wp.array]:
        """The per-particle arrays of the constraints (moved with the particles by a reordering)."""
        return self._rows

    def set_prescribed_velocities(self, t: float, dt: float) -> None:
        """The prescribed group velocities at the three stages' output times (t [s] the step's start, dt [s] its
        length), in one host-to-device copy."""
        if not self.scene.prescribed:
            return
        host = self._group_velocity_staging.numpy().reshape(3, -1, 3)  # a view of the staging buffer
        for stage, (_, _, _, _, t_out) in enumerate(SSP_RK3):
            for g, pv in enumerate(self.scene.prescribed):
                host[stage, g] = pv.value(t + t_out * dt)
        wp.copy(self._group_velocity, self._group_velocity_staging)

    def reaction(self, name: str, reaction: np.ndarray, order: np.ndarray | None) -> np.ndarray:
        """Force [N] on the body by the prescribed-velocity set ``name``: the sum of the per-row constraint forces
        ``reaction`` (N, 3) [N] over its particles (``order``: the original particle of each row, or None)."""
        if name not in self.group_masks:
            raise InputError(f"no prescribed-velocity set '{name}': the sets are {list(self.group_masks)}.")
        mask = self.group_masks[name] if order is None else self.group_masks[name][order]
        return np.sum(reaction[mask], axis=0)
