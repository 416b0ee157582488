"""The solver, one module per responsibility (METHOD.md §4): :mod:`~warp_sph.solver.simulation` (the step),
:mod:`~warp_sph.solver.neighbours`, :mod:`~warp_sph.solver.boundaries`, :mod:`~warp_sph.solver.dies`,
:mod:`~warp_sph.solver.integrator`, :mod:`~warp_sph.solver.diagnostics`, :mod:`~warp_sph.solver.checkpoint` and
:mod:`~warp_sph.solver.device`."""

from warp_sph.solver.device import estimate_device_bytes, resolve_device
from warp_sph.solver.integrator import SSP_RK3, StepInfo
from warp_sph.solver.simulation import Simulation, material_params

__all__ = ["SSP_RK3", "Simulation", "StepInfo", "estimate_device_bytes", "material_params", "resolve_device"]
