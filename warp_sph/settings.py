"""Solver settings (METHOD.md §1, §3, §4) with validation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from warp_sph.errors import InputError


@dataclass
class SolverSettings:
    """Numerical settings of a run.

    Attributes:
        device: Warp device, ``"cpu"`` or ``"cuda:0"``.
        h_over_dx: Smoothing length over particle spacing [-] (support radius 2h).
        cfl: CFL number alpha of P-30 [-].
        momentum_dissipation: Upwind term D^p of the momentum equation on/off.
        volume_dissipation: Upwind term D^j of the volume map on/off.
        reconstruction: ``"linear"`` (MUSCL, default) or ``"constant"`` states at the pair midpoint.
        angular_momentum_projection: Remove the net torque of D^p (only for unconstrained bodies).
        neighbour_capacity: Initial neighbour-list width K; 0 picks one from h/dx. It grows on overflow.
        cond_limit: Condition number of M_a above which L_a is regularised [-].
        dt_max: Upper bound on the time step [s].
        health_check_interval: Check for NaN, J <= 0, det F <= 0 every this many steps.
        grid_dim: Hash-grid cells per axis; 0 picks one from the body size.
        reference_interval: Steps between updates of the reference configuration (neighbours,
            L_a, F = f F_n): 1 is the paper's updated Lagrangian scheme; N > 1 keeps a
            total-Lagrangian reference for N steps; 0 never updates it (total Lagrangian: kernel
            gradients that do not see the stretch, so no tensile instability; for moderate
            distortion, e.g. necking, not for forging with large flow).
        mass_scaling: Factor on the density [-] for quasi-static processes: inertia grows by it and
            the wave speeds fall by its square root, so the time step grows by sqrt(factor); 1 is
            physical. Check that kinetic energy stays small against internal energy (ke_over_ie).
        cfl_length_floor: Lower bound on the length of P-30 as a fraction of dx [-]: dt = alpha
            max(min |x_a - x_b|, cfl_length_floor dx) / c_p (dx: the finest spacing of a graded lattice).
            0 (default) is the paper's rule. The
            stable step of the scheme is set by the smoothing length h, which stays 1.3 dx; where
            a forging squeezes a few particle pairs together at a die corner, the paper's rule lets
            those pairs shrink dt tenfold (docs/VALIDATION.md §4 measures 0.5 as stable and
            result-neutral there).
        verlet_skin: Verlet skin as a fraction of dx [-]: the hash grid and candidate lists of radius 2h + skin
            are rebuilt only once some particle has moved more than half the skin since they were built; the
            neighbour lists (selected from the candidates), L_a, the kernel values and the reference are still
            those of the current configuration at every step, so the result is that of the plain rebuild up to
            the summation order. 0 (default) queries the grid at every step. Not with ghost dies.
        reorder_interval: Steps between re-sorts of the particle arrays along a Z-order curve of the current
            positions (cells of one support), so that neighbours stay near each other in memory as the body
            flows (gathers on a GPU); 0 (default) never. Every output (positions(), fields(), frames,
            checkpoints, reactions) stays in the particles' original order; the solution changes by round-off
            only (the sums run in another order).
        graph: Replay the three RK stages and the commit of a step from a captured graph (CUDA graph on
            a GPU, Warp's recorded launch list on the CPU) where the step allows it (no rigid or ghost
            dies): the same kernels in the same order, so the same result to the bit, with one launch
            instead of about fifteen per step. False launches every kernel from Python.
        neighbour_lanes: Threads per particle in the two neighbour passes (gradients, fluxes) [-]: lane i sums
            the neighbours i, i + lanes, ... and the lanes' sums are added in lane order, so a run stays
            deterministic; the result is that of one lane up to the summation order (round-off). 1 (default):
            one thread walks all of a particle's neighbours. More lanes shorten the chain of dependent loads
            per thread, for runs too small to fill a GPU (a few thousand to ~1e5 particles); see
            docs/PERFORMANCE.md for the measured effect.
        compact_records: Store the copies of the neighbours' fields that the flux pass reads (velocity, pressure,
            their gradients, L, P L, volume, J; not the positions) in float32, halving the bytes it gathers a
            pair, while every sum, the state and the integration stay float64. False (default): float64 records,
            the same numbers as reading the fields themselves. docs/PERFORMANCE.md measures its speed and its
            effect on results.
        time_scale: How many times faster than the real process the run is driven (the scene's speeds already
            multiplied by it) [-]: what depends on real time, heat flows and the strain rate of a rate-dependent
            flow stress, sees the simulated time multiplied by it (METHOD.md §11). 1: real time.
        artificial_stress: Factor eps [-] of the artificial stress against the tensile instability of the
            updated-Lagrangian kernel (METHOD.md §3, artificial stress; Monaghan 2000, Gray et al. 2001): where a
            principal stress is tensile, pairs closing in below the lattice spacing repel each other with eps times
            that stress.
            0 (default): off.
        artificial_stress_exponent: Exponent n [-] on the kernel ratio W(r) / W(dx) of that repulsion (4, as
            Gray et al.).
        kernel_stretch: The largest stretch [-] the kernel follows (METHOD.md §3, the stretch-following kernel):
            where the body has stretched since t = 0 (an eigenvalue lambda > 1 of V = sqrt(F F^T)), each pair's
            kernel is stretched with it, up to this factor, so that the neighbours a stretch pulls apart stay in
            each other's support; compressed directions keep the isotropic kernel. 1 (default): the isotropic
            kernel of the paper.
    """

    device: str = "cpu"
    h_over_dx: float = 1.3
    cfl: float = 0.3
    momentum_dissipation: bool = True
    volume_dissipation: bool = True
    reconstruction: Literal["linear", "constant"] = "linear"
    angular_momentum_projection: bool = False
    neighbour_capacity: int = 0
    cond_limit: float = 1.0e8
    dt_max: float = math.inf
    health_check_interval: int = 1
    grid_dim: int = 0
    reference_interval: int = 1
    mass_scaling: float = 1.0
    cfl_length_floor: float = 0.0
    verlet_skin: float = 0.0
    reorder_interval: int = 0
    graph: bool = True
    neighbour_lanes: int = 1
    compact_records: bool = False
    time_scale: float = 1.0
    artificial_stress: float = 0.0
    artificial_stress_exponent: float = 4.0
    kernel_stretch: float = 1.0

    def __post_init__(self) -> None:
        if not (self.mass_scaling >= 1.0 and math.isfinite(self.mass_scaling)):
            raise InputError(f"mass_scaling = {self.mass_scaling} must be >= 1 (1: physical density).")
        if not (0.0 <= self.cfl_length_floor <= 1.0):
            raise InputError(f"cfl_length_floor = {self.cfl_length_floor} must lie in [0, 1] (of dx; 0: P-30).")
        if not (0.5 <= self.h_over_dx <= 4.0):
            raise InputError(f"h_over_dx = {self.h_over_dx} is outside [0.5, 4]: the method is tuned for 1.3.")
        if not (0.0 < self.cfl <= 1.0):
            raise InputError(f"cfl = {self.cfl} must lie in (0, 1]: the paper uses 0.3.")
        if self.reconstruction not in ("linear", "constant"):
            raise InputError(f"reconstruction '{self.reconstruction}' unknown: use 'linear' or 'constant'.")
        if self.neighbour_capacity < 0:
            raise InputError("neighbour_capacity must be >= 0 (0 picks one from h/dx).")
        if self.reference_interval < 0:
            raise InputError("reference_interval must be >= 0 steps (1: every step, as in the paper; 0: never).")
        if self.health_check_interval < 1:
            raise InputError("health_check_interval must be >= 1 step.")
        if not self.dt_max > 0:
            raise InputError(f"dt_max = {self.dt_max} s must be positive.")
        if not (0.0 <= self.verlet_skin <= 2.0):
            raise InputError(f"verlet_skin = {self.verlet_skin} must lie in [0, 2] (of dx; 0: no skin).")
        if not (isinstance(self.neighbour_lanes, int) and 1 <= self.neighbour_lanes <= 64):
            raise InputError(f"neighbour_lanes = {self.neighbour_lanes!r} must be an integer in [1, 64] (1: one thread "
                             "per particle).")  # fmt: skip
        if not (self.time_scale > 0 and math.isfinite(self.time_scale)):
            raise InputError(f"time_scale = {self.time_scale} must be a positive number (1: real time).")
        if not (0.0 <= self.artificial_stress <= 1.0):
            raise InputError(f"artificial_stress = {self.artificial_stress} must lie in [0, 1] (0: off; 0.2-0.5 "
                             "is the published range).")  # fmt: skip
        if not (1.0 <= self.artificial_stress_exponent <= 12.0):
            raise InputError(f"artificial_stress_exponent = {self.artificial_stress_exponent} must lie in [1, 12] "
                             "(4 is the published value).")  # fmt: skip
        if not (1.0 <= self.kernel_stretch <= 8.0):
            raise InputError(f"kernel_stretch = {self.kernel_stretch} must lie in [1, 8] (1: the isotropic kernel).")
        if self.reorder_interval < 0:
            raise InputError("reorder_interval must be >= 0 steps (0: keep the particle order).")
        if not self.cond_limit > 1:
            raise InputError(f"cond_limit = {self.cond_limit} must exceed 1.")
