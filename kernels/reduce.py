"""Deterministic reductions: each thread sums a fixed contiguous chunk, in index order.

No float atomics anywhere, so a sum is the same on every run of a device. The host (or a
single-thread kernel) adds the few chunk partials in a fixed order.
"""

from typing import Any

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.kernel
def chunk_sum(q: wp.array(dtype=Any), n: wp.int32, chunk: wp.int32, partial: wp.array(dtype=Any)):
    """partial[c] = sum of q[c*chunk : (c+1)*chunk] (q of float64, vec3d or mat33d)."""
    c = wp.tid()
    start = c * chunk
    if start >= n:
        return
    end = wp.min(start + chunk, n)
    s = q[start]
    for i in range(start + 1, end):
        s += q[i]
    partial[c] = s


@wp.kernel
def chunk_min(q: wp.array(dtype=wp.float64), n: wp.int32, chunk: wp.int32, partial: wp.array(dtype=wp.float64)):
    """partial[c] = min of q over chunk c."""
    c = wp.tid()
    start = c * chunk
    if start >= n:
        return
    end = wp.min(start + chunk, n)
    s = q[start]
    for i in range(start + 1, end):
        s = wp.min(s, q[i])
    partial[c] = s


@wp.kernel
def cfl_time_step(
    partial_min: wp.array(dtype=wp.float64),
    n_chunks: wp.int32,
    alpha: wp.float64,
    cp: wp.float64,
    dt_max: wp.float64,
    length_floor: wp.float64,
    dt: wp.array(dtype=wp.float64),
):
    """dt = min(alpha max(min_ab |X_a - X_b|, length_floor) / c_p, dt_max)  [s] (P-30; floor 0: the paper's),
    one thread."""
    s = partial_min[0]
    for c in range(1, n_chunks):
        s = wp.min(s, partial_min[c])
    dt[0] = wp.min(alpha * wp.max(s, length_floor) / cp, dt_max)


@wp.kernel
def gather_rows(src: wp.array(dtype=Any), order: wp.array(dtype=wp.int32), dst: wp.array(dtype=Any)):
    """dst[i] = src[order[i]]: a permutation of per-particle rows (the particle order of Simulation.reorder)."""
    i = wp.tid()
    dst[i] = src[order[i]]


def eval_chunk_sum(q: wp.array, chunk: int, partial: wp.array) -> None:
    """Sums of ``q`` over fixed chunks of ``chunk`` rows into ``partial`` (one row a chunk)."""
    wp.launch(chunk_sum, dim=partial.shape[0], inputs=[q, q.shape[0], chunk, partial])


def eval_chunk_min(q: wp.array, chunk: int, partial: wp.array) -> None:
    """Minima of ``q`` over fixed chunks of ``chunk`` rows into ``partial`` (one row a chunk)."""
    wp.launch(chunk_min, dim=partial.shape[0], inputs=[q, q.shape[0], chunk, partial])


def eval_cfl_time_step(
    partial_min: wp.array, alpha: float, cp: float, dt_max: float, length_floor: float, dt: wp.array
) -> None:
    """dt [s] of P-30 into ``dt[0]`` from the chunk minima of the nearest-neighbour distances [m]."""
    wp.launch(cfl_time_step, dim=1, inputs=[partial_min, partial_min.shape[0], alpha, cp, dt_max, length_floor, dt])


def eval_gather_rows(src: wp.array, order: wp.array, dst: wp.array) -> None:
    """dst[i] = src[order[i]] for every row of ``order`` (a permutation, or the rows a halo message packs)."""
    wp.launch(gather_rows, dim=order.shape[0], inputs=[src, order, dst])


@wp.kernel
def scatter_rows(src: wp.array(dtype=Any), rows: wp.array(dtype=wp.int32), dst: wp.array(dtype=Any)):
    """dst[rows[i]] = src[i]: a received halo message unpacked into its rows (warp_sph/parallel/halo.py)."""
    i = wp.tid()
    dst[rows[i]] = src[i]


def eval_scatter_rows(src: wp.array, rows: wp.array, dst: wp.array) -> None:
    """dst[rows[i]] = src[i] for every row of ``rows``."""
    wp.launch(scatter_rows, dim=rows.shape[0], inputs=[src, rows, dst])


@wp.kernel
def masked_rows(q: wp.array(dtype=Any), mask: wp.array(dtype=wp.float64), out: wp.array(dtype=Any)):
    """out[i] = mask[i] q[i]: a per-particle field with the rows of mask 0 (a decomposed run's halo rows) left out
    of a sum."""
    i = wp.tid()
    out[i] = q[i] * mask[i]


for _dtype in (wp.float64, wp.vec3d):
    wp.overload(masked_rows, {"q": wp.array(dtype=_dtype), "out": wp.array(dtype=_dtype)})


def eval_masked_rows(q: wp.array, mask: wp.array, out: wp.array) -> None:
    """``out`` = ``mask`` (0 or 1 a row) times ``q`` (float64 or vec3d rows)."""
    wp.launch(masked_rows, dim=q.shape[0], inputs=[q, mask, out])
