"""The Warp device a run uses: its check, the scope set once per entry point, memory estimates, phase timing."""

from __future__ import annotations

import contextlib
import functools
import time
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
import warp as wp

from warp_sph.errors import InputError
from warp_sph.state import ParticleState

F = TypeVar("F", bound=Callable[..., Any])


def resolve_device(name: str) -> str:
    """Check that a Warp device exists and return its alias; ``cuda`` names the first GPU (under mpiexec each rank
    maps it to a GPU of its own first, :meth:`warp_sph.parallel.Comm.device`). Raises InputError naming the
    available devices otherwise."""
    wp.init()
    available = [d.alias for d in wp.get_devices()]
    if name == "cuda" and wp.get_cuda_device_count() > 0:
        return wp.get_cuda_device(0).alias
    if name not in available:
        gpus = " ('cuda': the first GPU)" if wp.get_cuda_device_count() > 0 else ""
        raise InputError(f"device '{name}' is not available here: use one of {', '.join(available)}{gpus}.")
    return name


def on_device(method: F) -> F:
    """Run a method of an object with a ``device`` attribute inside ``wp.ScopedDevice(self.device)``: the launches
    and allocations below it need no ``device=`` of their own."""

    @functools.wraps(method)
    def scoped(self, *args, **kwargs):
        with wp.ScopedDevice(self.device):
            return method(self, *args, **kwargs)

    return scoped  # type: ignore[return-value]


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


def check_memory(device: str, n: int, need: int) -> None:
    """Refuse, before allocating, a run of n particles needing ``need`` bytes that cannot fit in the device's free
    memory (CUDA devices; the CPU is not checked)."""
    dev = wp.get_device(device)
    if not dev.is_cuda:
        return
    free = dev.free_memory
    if need > 0.9 * free:
        fit = int(0.9 * free / (need / n))
        raise InputError(
            f"{n} particles need about {need / 2**30:.1f} GiB on {device}, {free / 2**30:.1f} GiB "
            f"is free: about {fit} particles fit; use a larger dx (particle count ~ 1/dx^3)."
        )


class PhaseTimer:
    """Synchronised wall time [s] of named phases of the step, added to ``profile[name]`` while ``profile`` is a
    dict (None: no timing, no synchronisation)."""

    def __init__(self, device: str) -> None:
        self.device = device
        self.profile: dict[str, float] | None = None

    def __call__(self, name: str) -> contextlib.AbstractContextManager:
        """A context that times its block as phase ``name``."""
        if self.profile is None:
            return contextlib.nullcontext()
        return self._timed(name)

    @contextlib.contextmanager
    def _timed(self, name: str):
        wp.synchronize_device(self.device)
        t0 = time.perf_counter()
        try:
            yield
        finally:
            wp.synchronize_device(self.device)
            self.profile[name] = self.profile.get(name, 0.0) + time.perf_counter() - t0
