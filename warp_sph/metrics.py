"""Field-quality metrics computed from a simulation's particles and neighbour lists."""

from __future__ import annotations

import numpy as np

from warp_sph.kernels.mirror import AXES_MASK, CODE_SHIFT, DIE_IMAGE_BIT, DIE_SLOT_BIT, INDEX_MASK, UPPER_SHIFT
from warp_sph.solver import Simulation


def _neighbour_positions(sim: Simulation, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Neighbour indices, their positions [m] (mirror images reflected) and the validity mask."""
    raw = sim.neighbours.numpy()  # (N, K): row a holds a's neighbours
    count = sim.count.numpy()
    nbr = raw & INDEX_MASK
    code = (raw >> CODE_SHIFT) & AXES_MASK  # reflected axes
    die = ((raw >> DIE_IMAGE_BIT) & 1) == 1  # then across the ghost mesh die's tangent plane (c, n) of row a
    # the axes reflected across their upper plane (a die image has none: its DIE_SLOT_BIT is the die)
    upper = np.where(die, 0, (raw >> (CODE_SHIFT + UPPER_SHIFT)) & AXES_MASK)
    signs = np.stack([1 - 2 * ((code >> k) & 1) for k in range(3)], axis=-1).astype(float)
    lo = np.array(sim.mirror_planes.offset, dtype=float)
    hi = np.array(sim.mirror_planes.offset_hi, dtype=float)
    offset = np.where(np.stack([(upper >> k) & 1 for k in range(3)], axis=-1) == 1, hi, lo)
    xb = signs * x[nbr] + (1.0 - signs) * offset
    if die.any():
        rows = np.broadcast_to(np.arange(raw.shape[0])[:, None], raw.shape)[die]
        slot = (raw[die] >> DIE_SLOT_BIT) & 1  # the die whose tangent plane of row a it is
        c, n = sim.mirror_planes.die_point.numpy()[rows, slot], sim.mirror_planes.die_normal.numpy()[rows, slot]
        xb[die] -= 2.0 * np.sum((xb[die] - c) * n, axis=-1)[:, None] * n
    valid = np.arange(raw.shape[1])[None, :] < count[:, None]
    return nbr, xb, valid


def linear_fit_residual(sim: Simulation, q: np.ndarray) -> np.ndarray:
    """|q_a - q_fit(x_a)| per particle, q_fit the weighted least-squares linear fit of q over a's neighbours
    (a itself left out; mirror images at their reflected positions carry their particle's value).

    A linear field gives 0 everywhere, a free surface included; a smooth field gives its curvature over a
    kernel radius; a 2dx checkerboard of amplitude A gives about 2A. NaN where a particle has fewer than 4
    neighbours (no fit). Units of q."""
    sim.ensure_neighbours()  # the lists of the current configuration
    x = sim.state.x_n.numpy()
    nbr, xb, valid = _neighbour_positions(sim, x)
    d = xb - x[:, None, :]  # [n, k, 3]
    r = np.linalg.norm(d, axis=-1)
    w = np.where(valid, np.clip(1.0 - r / sim.support, 0.0, None) ** 2, 0.0)
    basis = np.concatenate([np.ones_like(r)[..., None], d / sim.dx], axis=-1)  # [n, k, 4], scaled for conditioning
    A = np.einsum("nk,nki,nkj->nij", w, basis, basis)
    b = np.einsum("nk,nki,nk->ni", w, basis, q[nbr])
    ok = (valid.sum(axis=1) >= 4) & (np.linalg.cond(A) < 1e8)
    c0 = np.full(len(q), np.nan)
    if ok.any():
        c0[ok] = np.linalg.solve(A[ok], b[ok][..., None])[:, 0, 0]
    return np.abs(q - c0)


def checkerboard_index(sim: Simulation, field: str = "pressure") -> float:
    """Pressure (or other field) checkerboarding as a number [-].

    The mean over particles of |q_a - q_fit(x_a)| (:func:`linear_fit_residual`: the deviation of q_a
    from the linear fit of q over its neighbours) divided by the spread of q (its 5-95% range). Linear
    fields, also at free surfaces and die faces, give 0; a smooth field gives a small value (its
    curvature over a kernel radius); a 2dx checkerboard gives a value of order 1.
    """
    q = sim.fields(original_order=False)[field]  # in the rows the neighbour lists index
    spread = float(np.percentile(q, 95) - np.percentile(q, 5))
    if spread <= 0:
        return 0.0
    return float(np.nanmean(linear_fit_residual(sim, q)) / spread)
