"""Per-particle arrays on the device, float64 (METHOD.md §2)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
import warp as wp

from warp_sph.kernels.particles import Particles


@dataclass
class ParticleState:
    """State of the particles, each array of length N on one device.

    Committed at t_n: ``X`` reference positions [m], ``v_n`` velocity [m/s], ``F``, ``H``, ``J``
    deformation gradient, area map, volume map [-], ``V`` volume J V0 [m^3], ``bbar_e``
    isochoric elastic left Cauchy--Green tensor and ``e_p`` equivalent plastic strain (history),
    ``plastic_work`` the plastic work done on the particle so far [J]; the energy ledger so far [J]:
    ``boundary_work`` (work of symmetry planes and prescribed velocities on the particle),
    ``die_work`` (work of the dies on it), ``contact_dissipation`` (friction and impact at the
    dies) and ``numerical_dissipation`` (taken by the upwind terms).
    Stage values: ``x`` [m], ``v`` [m/s], incremental maps ``f``, ``h``, ``j`` [-] from the
    reference configuration ``X``; ``x_n``, ``f_n``, ``h_n``, ``j_n`` their values at t_n (the
    reference is the configuration at t_n when it is updated every step, as in the paper).
    Constant: ``mass`` [kg], ``V0`` [m^3].
    Scratch of a stage: ``L`` correction matrix, ``P`` first Piola stress [Pa], ``PL`` = P L [Pa] (the
    corrected stress the flux pass gathers from each neighbour), ``p`` pressure
    [Pa], ``grad_v`` [1/s], ``grad_p`` [Pa/m], ``force`` [N], ``upwind_force`` [N],
    ``dh_dt`` [1/s], ``dj_dt`` [1/s], ``dissipation_rate`` of the upwind terms [W];
    ``reaction`` constraint force of the step [N];
    ``cond`` condition number of L [-]; ``min_distance`` nearest-neighbour distance [m].
    """

    X: wp.array
    x_n: wp.array
    x: wp.array
    v_n: wp.array
    v: wp.array
    F: wp.array
    H: wp.array
    J: wp.array
    V: wp.array
    V0: wp.array
    mass: wp.array
    f: wp.array
    h: wp.array
    j: wp.array
    f_n: wp.array
    h_n: wp.array
    j_n: wp.array
    bbar_e: wp.array
    e_p: wp.array
    plastic_work: wp.array
    boundary_work: wp.array
    die_work: wp.array
    contact_dissipation: wp.array
    numerical_dissipation: wp.array
    L: wp.array
    cond: wp.array
    min_distance: wp.array
    P: wp.array
    PL: wp.array
    p: wp.array
    grad_v: wp.array
    grad_p: wp.array
    force: wp.array
    upwind_force: wp.array
    dh_dt: wp.array
    dj_dt: wp.array
    dissipation_rate: wp.array
    reaction: wp.array

    #: Recomputed in every step before they are read (the correction matrix, its condition number and the nearest
    #: distances by the neighbour update, the rest by the stage passes): a checkpoint leaves them out.
    SCRATCH: ClassVar[tuple[str, ...]] = (
        "L", "cond", "min_distance", "P", "PL", "p", "grad_v", "grad_p", "force", "upwind_force", "dh_dt", "dj_dt",
        "dissipation_rate",
    )  # fmt: skip
    #: Between steps the stage values equal their values at t_n (``commit_step`` copies them): a checkpoint keeps the
    #: latter only and :meth:`load` restores the former from them.
    STAGE_AT_STEP: ClassVar[dict[str, str]] = {"x": "x_n", "v": "v_n", "f": "f_n", "h": "h_n", "j": "j_n"}

    @classmethod
    def create(
        cls, positions: np.ndarray, volumes: np.ndarray, rho0: float, velocity: np.ndarray, device: str
    ) -> ParticleState:
        """Initial state: undeformed (F = H = I, J = 1, bbar_e = I, e_p = 0)."""
        n = len(positions)
        eye = np.tile(np.eye(3), (n, 1, 1))

        def vec(a: np.ndarray) -> wp.array:
            return wp.array(np.ascontiguousarray(a, dtype=np.float64), dtype=wp.vec3d, device=device)

        def mat(a: np.ndarray) -> wp.array:
            return wp.array(np.ascontiguousarray(a, dtype=np.float64), dtype=wp.mat33d, device=device)

        def sca(a: np.ndarray) -> wp.array:
            return wp.array(np.ascontiguousarray(a, dtype=np.float64), dtype=wp.float64, device=device)

        zeros3 = np.zeros((n, 3))
        return cls(
            X=vec(positions), x_n=vec(positions), x=vec(positions), v_n=vec(velocity), v=vec(velocity),
            F=mat(eye), H=mat(eye), J=sca(np.ones(n)), V=sca(volumes), V0=sca(volumes),
            mass=sca(rho0 * volumes), f=mat(eye), h=mat(eye), j=sca(np.ones(n)),
            f_n=mat(eye), h_n=mat(eye), j_n=sca(np.ones(n)),
            bbar_e=mat(eye), e_p=sca(np.zeros(n)), plastic_work=sca(np.zeros(n)),
            boundary_work=sca(np.zeros(n)), die_work=sca(np.zeros(n)), contact_dissipation=sca(np.zeros(n)),
            numerical_dissipation=sca(np.zeros(n)),
            L=mat(eye), cond=sca(np.ones(n)), min_distance=sca(np.zeros(n)),
            P=mat(np.zeros((n, 3, 3))), PL=mat(np.zeros((n, 3, 3))), p=sca(np.zeros(n)),
            grad_v=mat(np.zeros((n, 3, 3))),
            grad_p=vec(zeros3), force=vec(zeros3), upwind_force=vec(zeros3),
            dh_dt=mat(np.zeros((n, 3, 3))), dj_dt=sca(np.zeros(n)),
            dissipation_rate=sca(np.zeros(n)), reaction=vec(zeros3),
        )  # fmt: skip

    def struct(self, K: wp.array, W: wp.array, stretch: wp.array) -> Particles:
        """The kernels' struct of these arrays (the same arrays: updated in place, never reallocated), with the
        kernel coordinates K [m], kernel volumes W [m^3] and the stretch dX/dK (kernels/particles.py)."""
        ps = Particles()
        for f in fields(self):
            setattr(ps, f.name, getattr(self, f.name))
        ps.K, ps.W, ps.stretch = K, W, stretch
        return ps

    def numpy_arrays(self) -> list[wp.array]:
        """The device arrays, in field order."""
        return [getattr(self, f.name) for f in fields(self)]

    def numpy(self) -> dict[str, np.ndarray]:
        """Host copies of every array (copies: on the CPU device ``.numpy()`` is a view)."""
        return {f.name: getattr(self, f.name).numpy().copy() for f in fields(self)}

    def committed(self) -> dict[str, np.ndarray]:
        """Host copies of the arrays a run needs to continue between steps: every array but :attr:`SCRATCH` and the
        stage values (:attr:`STAGE_AT_STEP`)."""
        skip = (*self.SCRATCH, *self.STAGE_AT_STEP)
        return {f.name: getattr(self, f.name).numpy().copy() for f in fields(self) if f.name not in skip}

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        """Overwrite the arrays from host copies (e.g. a checkpoint); a stage value it lacks is set to its value at
        t_n (:attr:`STAGE_AT_STEP`)."""
        for f in fields(self):
            if f.name in arrays:
                getattr(self, f.name).assign(arrays[f.name])
        for stage, at_step in self.STAGE_AT_STEP.items():
            if stage not in arrays:
                wp.copy(getattr(self, stage), getattr(self, at_step))
