"""Geometric queries on triangle meshes (wp.Mesh, float32 in the mesh's own frame)."""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.kernel
def inside_mesh(mesh: wp.uint64, q: wp.array(dtype=wp.vec3), max_dist: float, inside: wp.array(dtype=wp.int32)):
    """inside[i] = 1 where q[i] is inside the closed mesh (winding number sign)."""
    i = wp.tid()
    query = wp.mesh_query_point_sign_winding_number(mesh, q[i], max_dist)
    if query.result and query.sign < 0.0:
        inside[i] = 1
