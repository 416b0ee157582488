"""Packing of a decomposed run's halo messages on the device (warp_sph/parallel/halo.py): the rows a rank sends,
gathered into one contiguous buffer, and the rows it receives, scattered from one."""

from typing import Any

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.kernel
def gather_rows(field: wp.array(dtype=Any), rows: wp.array(dtype=wp.int32), buffer: wp.array(dtype=Any)):
    """buffer[i] = field[rows[i]]."""
    i = wp.tid()
    buffer[i] = field[rows[i]]


@wp.kernel
def scatter_rows(buffer: wp.array(dtype=Any), rows: wp.array(dtype=wp.int32), field: wp.array(dtype=Any)):
    """field[rows[i]] = buffer[i]."""
    i = wp.tid()
    field[rows[i]] = buffer[i]


for _dtype in (wp.float64, wp.vec3d, wp.mat33d):
    wp.overload(gather_rows, {"field": wp.array(dtype=_dtype), "buffer": wp.array(dtype=_dtype)})
    wp.overload(scatter_rows, {"buffer": wp.array(dtype=_dtype), "field": wp.array(dtype=_dtype)})


def eval_gather_rows(field: wp.array, rows: wp.array, buffer: wp.array) -> None:
    """The rows ``rows`` of ``field`` into ``buffer`` (float64, vec3d or mat33d rows)."""
    wp.launch(gather_rows, dim=rows.shape[0], inputs=[field, rows, buffer])


def eval_scatter_rows(buffer: wp.array, rows: wp.array, field: wp.array) -> None:
    """``buffer`` into the rows ``rows`` of ``field``."""
    wp.launch(scatter_rows, dim=rows.shape[0], inputs=[buffer, rows, field])
