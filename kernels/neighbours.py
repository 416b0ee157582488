"""Neighbour search (METHOD.md §1): hash-grid query into a fixed-capacity (N, K) list.

Every pass of a step reads the list; nothing re-queries the grid. A particle with more
neighbours than the capacity stores the first K and reports its true count, so the caller sees
the overflow (``max_count`` > K), grows the capacity and rebuilds: never silent truncation.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.kernel
def build_neighbour_list(
    grid: wp.uint64,
    X: wp.array(dtype=wp.vec3d),
    radius: wp.float64,
    capacity: wp.int32,
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    max_count: wp.array(dtype=wp.int32),
):
    """All b != a with |X_a - X_b| < radius (the kernel support 2h) [m]."""
    a = wp.tid()
    xa = X[a]
    query = wp.hash_grid_query(grid, xa, radius)
    b = int(0)
    n = int(0)
    while wp.hash_grid_query_next(query, b):
        if b != a:
            if wp.length(X[b] - xa) < radius:
                if n < capacity:
                    neighbours[a, n] = b
                n += 1
    count[a] = n
    wp.atomic_max(max_count, 0, n)
