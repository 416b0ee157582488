"""Geometric queries on triangle meshes (wp.Mesh, float32 BVH in the mesh's own frame; distances and heights
recomputed in float64): inside tests, signed distance, die-face heights (the cavity monitors, warp_sph/cavity.py)."""

import warp as wp

from warp_sph.kernels.contact import closest_point_on_triangle

wp.set_module_options({"enable_backward": False})


@wp.kernel
def inside_mesh(mesh: wp.uint64, q: wp.array(dtype=wp.vec3), max_dist: float, inside: wp.array(dtype=wp.int32)):
    """inside[i] = 1 where q[i] is inside the closed mesh (winding number sign)."""
    i = wp.tid()
    query = wp.mesh_query_point_sign_winding_number(mesh, q[i], max_dist)
    if query.result and query.sign < 0.0:
        inside[i] = 1


@wp.func
def face_vertex(
    points: wp.array(dtype=wp.vec3d), triangles: wp.array(dtype=wp.int32), face: wp.int32, k: wp.int32
) -> wp.vec3d:
    """Vertex k (0, 1, 2) of triangle ``face`` [m], in float64."""
    return points[triangles[3 * face + k]]


@wp.func
def nearest_on_face(
    xl: wp.vec3d, points: wp.array(dtype=wp.vec3d), triangles: wp.array(dtype=wp.int32), face: wp.int32
) -> wp.vec3d:
    """The point of triangle ``face`` nearest to xl [m], recomputed in float64 (the BVH query that found the face
    runs in float32)."""
    p0 = face_vertex(points, triangles, face, 0)
    return closest_point_on_triangle(
        xl, p0, face_vertex(points, triangles, face, 1), face_vertex(points, triangles, face, 2)
    )


@wp.kernel
def signed_distance(
    mesh: wp.uint64,
    points: wp.array(dtype=wp.vec3d),
    triangles: wp.array(dtype=wp.int32),
    offset: wp.vec3d,
    reach: wp.float32,
    x: wp.array(dtype=wp.vec3d),
    phi: wp.array(dtype=wp.float64),
):
    """phi[a]: signed distance [m] of x[a] from the die surface translated by ``offset``, negative inside
    (sign by winding number, the nearest point recomputed in float64); 1e30 beyond ``reach``."""
    a = wp.tid()
    xl = x[a] - offset
    q = wp.mesh_query_point_sign_winding_number(mesh, wp.vec3(xl), reach, 2.0, 0.5)
    if not q.result:
        phi[a] = wp.float64(1.0e30)
        return
    d = wp.length(xl - nearest_on_face(xl, points, triangles, q.face))
    if q.sign < 0.0:
        d = -d
    phi[a] = d


@wp.kernel
def face_height(
    mesh: wp.uint64,
    points: wp.array(dtype=wp.vec3d),
    triangles: wp.array(dtype=wp.int32),
    xy: wp.array(dtype=wp.vec2d),
    z_start: wp.float64,
    direction: wp.float64,
    z: wp.array(dtype=wp.float64),
    hit: wp.array(dtype=wp.int32),
):
    """z[i]: height [m] where a vertical ray from (x, y, z_start), going up (direction +1) or down (-1),
    first meets the mesh (in its own frame): the face of a height-field die facing the other die. The
    float32 BVH finds the triangle; the height is that of its plane over (x, y) in float64."""
    i = wp.tid()
    p = xy[i]
    start = wp.vec3(wp.float32(p[0]), wp.float32(p[1]), wp.float32(z_start))
    q = wp.mesh_query_ray(mesh, start, wp.vec3(0.0, 0.0, wp.float32(direction)), 1.0e3)
    if q.result:
        t = 3 * q.face
        p0 = points[triangles[t]]
        n = wp.cross(points[triangles[t + 1]] - p0, points[triangles[t + 2]] - p0)
        zi = z_start + direction * wp.float64(q.t)
        if wp.abs(n[2]) > wp.float64(1.0e-9) * wp.length(n):  # not a vertical wall
            zi = p0[2] - (n[0] * (p[0] - p0[0]) + n[1] * (p[1] - p0[1])) / n[2]
        z[i] = zi
        hit[i] = 1
    else:
        hit[i] = 0


@wp.kernel
def nearest_surface_point(
    mesh: wp.uint64,
    points: wp.array(dtype=wp.vec3d),
    triangles: wp.array(dtype=wp.int32),
    offset: wp.vec3d,
    reach: wp.float32,
    x: wp.array(dtype=wp.vec3d),
    y: wp.array(dtype=wp.vec3d),
    normal: wp.array(dtype=wp.vec3d),
    found: wp.array(dtype=wp.int32),
):
    """y[a]: the point of the die surface (its own frame; the die translated by ``offset``) nearest to x[a], and the
    unit normal of its triangle (by the winding), in float64; found[a] = 0 beyond ``reach``."""
    a = wp.tid()
    xl = x[a] - offset
    q = wp.mesh_query_point_no_sign(mesh, wp.vec3(xl), reach)
    if not q.result:
        found[a] = 0
        return
    p0 = face_vertex(points, triangles, q.face, 0)
    y[a] = nearest_on_face(xl, points, triangles, q.face)
    normal[a] = wp.normalize(wp.cross(face_vertex(points, triangles, q.face, 1) - p0,
                                      face_vertex(points, triangles, q.face, 2) - p0))  # fmt: skip
    found[a] = 1
