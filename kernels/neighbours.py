"""Neighbour search (METHOD.md §1): hash-grid query into a fixed-capacity (N, K) list.

Entry k of particle a is ``neighbours[a, k]``. The caller picks the memory order (kernels index through the
array's strides): particle-major on the CPU (one thread walks its row), neighbour-major on a GPU (the threads of
a warp, consecutive a, read consecutive words at each k: coalesced).

Every pass of a step reads the list; nothing re-queries the grid. A particle with more
neighbours than the capacity stores the first K (``count`` stays within the list, so the passes after
it stay in bounds) and reports its true count in ``max_count``, so the caller sees the overflow
(``max_count`` > K), grows the capacity and rebuilds: never silent truncation.
"""

import warp as wp

from warp_sph.kernels.contact import FLAT_TOL, MeshDie, die_distance
from warp_sph.kernels.kernel_stretch import pair_metric
from warp_sph.kernels.mirror import (
    DIE_IMAGE_FLAG,
    IMAGE_CODES,
    UPPER_SHIFT,
    MirrorPlanes,
    code_reflections,
    code_upper,
    has_die_plane,
    image_point,
    neighbour_index,
    pack_neighbour,
    plane_value,
    reflect_across,
    reflect_point,
    reflection_signs,
)
from warp_sph.kernels.neighbour_list import NeighbourList

wp.set_module_options({"enable_backward": False})


@wp.kernel
def displacement_since_build(
    X: wp.array(dtype=wp.vec3d), X_built: wp.array(dtype=wp.vec3d), minus_displacement: wp.array(dtype=wp.float64)
):
    """-|X_a - X_built[a]| [m], as :func:`select_neighbours` books it: the skin's check between builds (a decomposed
    run decides with it, before the next build, whether the candidates are rebuilt)."""
    a = wp.tid()
    minus_displacement[a] = -wp.length(X[a] - X_built[a])


@wp.func
def image_code_valid(code: wp.int32, planes: MirrorPlanes) -> wp.bool:
    """Whether image code (reflection bits 0-2, upper-plane bits 3-5) names planes that exist."""
    r = code_reflections(code)
    hi = code_upper(code)
    return (hi & ~r) == 0 and (hi & ~planes.axes_hi) == 0 and ((r & ~hi) & ~planes.axes) == 0


@wp.kernel
def build_neighbour_list(
    grid: wp.uint64,
    X: wp.array(dtype=wp.vec3d),
    radius: wp.float64,
    planes: MirrorPlanes,
    nl: NeighbourList,
    max_count: wp.array(dtype=wp.int32),
    T: wp.array(dtype=wp.mat33d),
    minus_reach: wp.array(dtype=wp.float64),
    stretched: wp.int32,
):
    """All particles and mirror images b != a with |X_a - X_b| < radius (the support 2h) [m]; with the
    stretch-following kernel (``stretched`` = 1; kernels/kernel_stretch.py) those found within the support times
    the largest stretch (-minus_reach[0], on the device) that lie within the support of the pair's metric,
    |T_ab (X_a - X_b)| < radius.

    The images of b near a are the particles near the image of a: the grid is queried at each
    reflection of X_a that lies within twice the support of X_a, i.e. wherever X_a is within the support
    of the plane(s) crossed (an image of b can be within reach of a particle that is half to one support
    from the plane). Per axis: no reflection, across its lower plane, or across its upper plane, so a
    body thinner than two supports between two planes sees both.
    """
    a = wp.tid()
    xa = X[a]
    n = int(0)
    tiny = wp.float64(1.0e-9) * radius
    reach = radius
    if stretched != 0:
        reach = -minus_reach[0] * radius
    for code in range(IMAGE_CODES):  # reflection bits, and which of them cross the axis' upper plane
        if image_code_valid(code, planes):
            s = reflection_signs(code_reflections(code))
            q = reflect_point(s, xa, plane_value(code_upper(code), planes.offset, planes.offset_hi))
            if wp.length(q - xa) < wp.float64(2.0) * reach:  # a within the support of the plane(s) crossed
                query = wp.hash_grid_query(grid, q, reach)
                b = int(0)
                while wp.hash_grid_query_next(query, b):
                    d = wp.length(X[b] - q)
                    if d < reach and d > tiny:
                        e = pack_neighbour(b, code)
                        inside = True
                        if stretched != 0:
                            dX = xa - image_point(e, a, X[b], planes)
                            inside = wp.length(pair_metric(e, a, b, T, planes) * dX) < radius
                        if inside:
                            if n < nl.capacity:
                                nl.entries[a, n] = e
                            n += 1
    nl.count[a] = wp.min(n, nl.capacity)
    wp.atomic_max(max_count, 0, n)


@wp.kernel
def select_neighbours(
    X: wp.array(dtype=wp.vec3d),
    X_built: wp.array(dtype=wp.vec3d),
    radius: wp.float64,
    planes: MirrorPlanes,
    candidates: NeighbourList,
    nl: NeighbourList,
    max_count: wp.array(dtype=wp.int32),
    minus_displacement: wp.array(dtype=wp.float64),
):
    """Verlet skin: the entries of a's candidate list (built with the support plus a skin, at X_built) within the
    support ``radius`` of X_a now [m], in the candidates' order; and -|X_a - X_built[a]| [m] (negated, so that a
    chunked minimum gives the largest displacement since the candidates were built: the list is complete while
    it is below half the skin)."""
    a = wp.tid()
    xa = X[a]
    n = int(0)
    tiny = wp.float64(1.0e-9) * radius
    for k in range(candidates.count[a]):
        e = candidates.entries[a, k]
        d = wp.length(image_point(e, a, X[neighbour_index(e)], planes) - xa)
        if d < radius and d > tiny:
            if n < nl.capacity:
                nl.entries[a, n] = e
            n += 1
    nl.count[a] = wp.min(n, nl.capacity)
    wp.atomic_max(max_count, 0, n)
    minus_displacement[a] = -wp.length(xa - X_built[a])


@wp.func
def inside_die(slot: wp.int32, x: wp.vec3d, die0: MeshDie, die1: MeshDie) -> wp.bool:
    """Whether x lies inside the solid of ghost mesh die ``slot`` (0 or 1)."""
    phi = wp.float64(0.0)
    if slot == 0:
        phi, n = die_distance(die0, x)
    else:
        phi, n = die_distance(die1, x)
    return phi < wp.float64(0.0)


@wp.func
def append_images_across_plane(
    a: wp.int32,
    slot: wp.int32,
    n: wp.int32,
    grid: wp.uint64,
    X: wp.array(dtype=wp.vec3d),
    radius: wp.float64,
    planes: MirrorPlanes,
    die0: MeshDie,
    die1: MeshDie,
    capacity: wp.int32,
    neighbours: wp.array2d(dtype=wp.int32),
) -> wp.int32:
    """Append to a's list (holding n entries) the images across a's tangent plane (c_a, n_a) on ghost mesh die
    ``slot``: every particle b (and each of its symmetry-plane images y_b) on the workpiece side of the plane whose
    reflection R_a (y_b - c_a) + c_a lies within the support of X_a and inside that die's solid (at an edge of a die
    the reflections that would fall outside it, in front of a free surface, are left out). Returns the new count
    (which may exceed ``capacity``: an overflow, grown by the caller)."""
    xa = X[a]
    ca = planes.die_point[a, slot]
    na = planes.die_normal[a, slot]
    q0 = reflect_across(xa, ca, na)
    tiny = wp.float64(1.0e-9) * radius
    flat = planes.die_flat[a, slot]  # within this distance of c_a the die is the plane: images behind it are inside
    shallow = wp.float64(2.0) * FLAT_TOL * radius  # twice the flatness tolerance of die_flat_radius
    for code in range(IMAGE_CODES):
        if image_code_valid(code, planes):
            s = reflection_signs(code_reflections(code))
            c = plane_value(code_upper(code), planes.offset, planes.offset_hi)
            q = reflect_point(s, q0, c)  # the images of b near a are the b near this point
            if wp.length(q - xa) < wp.float64(2.0) * radius:
                query = wp.hash_grid_query(grid, q, radius)
                b = int(0)
                while wp.hash_grid_query_next(query, b):
                    y = reflect_point(s, X[b], c)
                    depth = wp.dot(y - ca, na)
                    if depth > wp.float64(0.0):
                        img = reflect_across(y, ca, na)
                        d = wp.length(img - xa)
                        if d < radius and d > tiny:
                            inside = depth > shallow and wp.length(img - ca) < flat
                            if not inside:
                                inside = inside_die(slot, img, die0, die1)  # the mesh query
                            if inside:
                                if n < capacity:
                                    neighbours[a, n] = pack_neighbour(b | DIE_IMAGE_FLAG, code | (slot << UPPER_SHIFT))
                                n += 1
    return n


@wp.kernel
def append_die_images(
    grid: wp.uint64,
    X: wp.array(dtype=wp.vec3d),
    radius: wp.float64,
    planes: MirrorPlanes,
    die0: MeshDie,
    die1: MeshDie,
    nl: NeighbourList,
    max_count: wp.array(dtype=wp.int32),
):
    """Append the images across ghost mesh dies to the lists of :func:`build_neighbour_list`: for a particle a,
    :func:`append_images_across_plane` for each of its tangent planes (one on each ghost mesh die within its
    reach: none, one or two). ``die0``, ``die1``: the ghost mesh dies of slots 0 and 1 at t_n (die1 = die0 when
    there is one)."""
    a = wp.tid()
    if planes.die_planes[a] == 0:
        return
    n = nl.count[a]
    for slot in range(planes.mesh_dies):
        if has_die_plane(planes, a, slot):
            n = append_images_across_plane(a, slot, n, grid, X, radius, planes, die0, die1, nl.capacity, nl.entries)
    nl.count[a] = wp.min(n, nl.capacity)
    wp.atomic_max(max_count, 0, n)


def eval_neighbour_list(
    grid: wp.uint64,
    X: wp.array,
    radius: float,
    planes: MirrorPlanes,
    nl: NeighbourList,
    max_count: wp.array,
    T: wp.array,
    minus_reach: wp.array,
    stretched: bool = False,
) -> None:
    """The lists of all particles and mirror images within ``radius`` [m] of each X_a [m], from the hash grid built
    on X; the largest true count into ``max_count[0]`` (preset to 0). ``stretched``: the stretch-following kernel,
    with the metrics ``T`` and minus the largest stretch in ``minus_reach[0]`` (unread otherwise: one row each)."""
    wp.launch(build_neighbour_list, dim=X.shape[0],
              inputs=[grid, X, radius, planes, nl, max_count, T, minus_reach, int(stretched)])  # fmt: skip


def eval_displacement_since_build(X: wp.array, X_built: wp.array, minus_displacement: wp.array) -> None:
    """-|X_a - X_built[a]| [m] of every row (as the selection books it)."""
    wp.launch(displacement_since_build, dim=X.shape[0], inputs=[X, X_built, minus_displacement])


def eval_select_neighbours(
    X: wp.array,
    X_built: wp.array,
    radius: float,
    planes: MirrorPlanes,
    candidates: NeighbourList,
    nl: NeighbourList,
    max_count: wp.array,
    minus_displacement: wp.array,
) -> None:
    """The lists within ``radius`` [m] selected from the Verlet candidates, and -|X_a - X_built[a]| [m]."""
    wp.launch(
        select_neighbours,
        dim=X.shape[0],
        inputs=[X, X_built, radius, planes, candidates, nl, max_count, minus_displacement],
    )


def eval_die_images(
    grid: wp.uint64,
    X: wp.array,
    radius: float,
    planes: MirrorPlanes,
    die0: MeshDie,
    die1: MeshDie,
    nl: NeighbourList,
    max_count: wp.array,
) -> None:
    """Append the images across the particles' ghost-mesh-die tangent planes to the lists
    (:func:`append_die_images`)."""
    wp.launch(append_die_images, dim=X.shape[0], inputs=[grid, X, radius, planes, die0, die1, nl, max_count])
