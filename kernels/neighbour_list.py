"""Fixed-capacity neighbour lists (METHOD.md §1) as one struct: the entries (mirror codes of kernels/mirror.py), the
counts and the capacity K of the rows."""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.struct
class NeighbourList:
    """Row a holds the first ``count[a]`` entries of particle a's neighbours (entries[a, k], k < capacity); a list
    that would overflow keeps its first ``capacity`` entries (the caller grows it and rebuilds)."""

    entries: wp.array2d(dtype=wp.int32)  # (N, capacity): neighbour entries (index and image code)
    count: wp.array(dtype=wp.int32)  # (N,): entries in each row
    capacity: wp.int32  # row length K
