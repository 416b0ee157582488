"""Field-quality metrics computed from a simulation's particles and neighbour lists."""

from __future__ import annotations

import numpy as np

from warp_sph.stepper import Simulation


def checkerboard_index(sim: Simulation, field: str = "pressure") -> float:
    """Pressure (or other field) checkerboarding as a number [-].

    The mean over particles of |q_a - mean of q over a's real neighbours|, divided by the spread
    of q (its 5-95% range). A smooth field gives a small value (the neighbour mean differs from
    q_a only by the curvature over a kernel radius); a 2dx checkerboard gives a value of order 1.
    """
    q = sim.fields()[field]
    nbr = sim.neighbours.numpy() & 0x0FFFFFFF  # mirror images carry the same value as their particle
    count = sim.count.numpy()
    k = np.arange(nbr.shape[1])[None, :] < count[:, None]
    mean_nbr = np.where(count > 0, np.sum(np.where(k, q[nbr], 0.0), axis=1) / np.maximum(count, 1), q)
    spread = float(np.percentile(q, 95) - np.percentile(q, 5))
    if spread <= 0:
        return 0.0
    return float(np.mean(np.abs(q - mean_nbr)) / spread)
