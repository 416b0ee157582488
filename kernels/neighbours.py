"""Neighbour search (METHOD.md §1): hash-grid query into a fixed-capacity (N, K) list.

Every pass of a step reads the list; nothing re-queries the grid. A particle with more
neighbours than the capacity stores the first K and reports its true count, so the caller sees
the overflow (``max_count`` > K), grows the capacity and rebuilds: never silent truncation.
"""

import warp as wp

from kernels.mirror import MirrorPlanes, image_point, pack_neighbour

wp.set_module_options({"enable_backward": False})


@wp.kernel
def build_neighbour_list(
    grid: wp.uint64,
    X: wp.array(dtype=wp.vec3d),
    radius: wp.float64,
    planes: MirrorPlanes,
    capacity: wp.int32,
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    max_count: wp.array(dtype=wp.int32),
):
    """All particles and mirror images b != a with |X_a - X_b| < radius (the support 2h) [m].

    The images of b near a are the particles near the image of a: the grid is queried at each
    reflection of X_a that lies within the support of X_a.
    """
    a = wp.tid()
    xa = X[a]
    n = int(0)
    tiny = wp.float64(1.0e-9) * radius
    for code in range(8):
        if (code & planes.axes) == code:
            s = wp.vec3d(
                wp.float64(1 - 2 * (code & 1)),
                wp.float64(1 - 2 * ((code >> 1) & 1)),
                wp.float64(1 - 2 * ((code >> 2) & 1)),
            )
            q = image_point(s, xa, planes)
            if wp.length(q - xa) < radius:
                query = wp.hash_grid_query(grid, q, radius)
                b = int(0)
                while wp.hash_grid_query_next(query, b):
                    d = wp.length(X[b] - q)
                    if d < radius and d > tiny:
                        if n < capacity:
                            neighbours[a, n] = pack_neighbour(b, code)
                        n += 1
    count[a] = n
    wp.atomic_max(max_count, 0, n)
