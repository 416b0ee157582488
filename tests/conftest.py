"""Shared helpers: small scenes on the CPU device."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("WARP_CACHE_PATH", os.path.join(os.path.dirname(__file__), "..", ".warp_cache"))

import warp as wp  # noqa: E402

wp.config.quiet = True

import warp_sph as ws  # noqa: E402

COPPER_ELASTIC = ws.Material(E=117e9, nu=0.35, rho0=8930.0, name="copper-elastic")


@pytest.fixture
def copper() -> ws.Material:
    """Elastic copper (Table 2 constants without yield)."""
    return COPPER_ELASTIC


def lattice_index(positions: np.ndarray, dx: float) -> np.ndarray:
    """Integer lattice indices (N, 3) of positions on a lattice of spacing dx."""
    return np.rint((positions - positions.min(axis=0)) / dx).astype(int)
