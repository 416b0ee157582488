"""Corrected SPH gradients (P-17): (grad T)_a = sum_b V_b (T_b - T_a) (x) L_a grad w_b(X_a).

The velocity gradient is also the rate of the incremental deformation gradient (P-19):
V_a df_a/dt = sum_b 1/2 (v_b - v_a) (x) g_ab = V_a (grad v)_a.
"""

import warp as wp

from kernels.mirror import MirrorPlanes, image_point, image_velocity, neighbour_index
from kernels.sph import wendland_c2_grad

wp.set_module_options({"enable_backward": False})


@wp.kernel
def velocity_and_pressure_gradients(
    K: wp.array(dtype=wp.vec3d),
    V: wp.array(dtype=wp.float64),
    L: wp.array(dtype=wp.mat33d),
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    planes: MirrorPlanes,
    h: wp.float64,
    v: wp.array(dtype=wp.vec3d),
    p: wp.array(dtype=wp.float64),
    grad_v: wp.array(dtype=wp.mat33d),
    grad_p: wp.array(dtype=wp.vec3d),
):
    """grad v [1/s] and grad p [Pa/m] in the reference configuration of the step (the kernel on the kernel
    coordinates K: X itself on a uniform lattice)."""
    a = wp.tid()
    ka = K[a]
    va = v[a]
    pa = p[a]
    La = L[a]
    gv = wp.mat33d()
    gp = wp.vec3d()
    for k in range(count[a]):
        e = neighbours[a, k]
        b = neighbour_index(e)
        gw = V[b] * (La * wendland_c2_grad(ka - image_point(e, a, K[b], planes), h))
        gv += wp.outer(image_velocity(e, a, v[b], planes) - va, gw)
        gp += (p[b] - pa) * gw
    grad_v[a] = gv
    grad_p[a] = gp
