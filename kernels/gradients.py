"""Corrected SPH gradients (P-17): (grad T)_a = sum_b V_b (T_b - T_a) (x) L_a grad w_b(X_a).

The velocity gradient is also the rate of the incremental deformation gradient (P-19):
V_a df_a/dt = sum_b 1/2 (v_b - v_a) (x) g_ab = V_a (grad v)_a.
"""

import functools

import warp as wp

from kernels.mirror import MirrorPlanes, image_point, image_velocity, neighbour_index
from kernels.reduce import block_sum
from kernels.sph import wendland_c2_grad

wp.set_module_options({"enable_backward": False})


@wp.struct
class GradientSums:
    """Particle a's corrected gradients, or a lane's share of them: grad v [1/s] and grad p [Pa/m]."""

    grad_v: wp.mat33d
    grad_p: wp.vec3d


@wp.func
def gradient_sums(
    a: wp.int32,
    first: wp.int32,
    stride: wp.int32,
    X: wp.array(dtype=wp.vec3d),
    V: wp.array(dtype=wp.float64),
    L: wp.array(dtype=wp.mat33d),
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    planes: MirrorPlanes,
    h: wp.float64,
    v: wp.array(dtype=wp.vec3d),
    p: wp.array(dtype=wp.float64),
) -> GradientSums:
    """P-17 for v and p summed over a's neighbours first, first + stride, ..."""
    xa = X[a]
    va = v[a]
    pa = p[a]
    La = L[a]
    s = GradientSums()
    for k in range(first, count[a], stride):
        e = neighbours[a, k]
        b = neighbour_index(e)
        gw = V[b] * (La * wendland_c2_grad(xa - image_point(e, a, X[b], planes), h))
        s.grad_v += wp.outer(image_velocity(e, a, v[b], planes) - va, gw)
        s.grad_p += (p[b] - pa) * gw
    return s


@functools.cache
def velocity_and_pressure_gradients_kernel(lanes_per_particle: bool):
    """The gradient pass: one thread per particle (False) or a block of lanes per particle (True, launched with
    ``wp.launch_tiled``; the lanes' sums added in a fixed tree order)."""

    @wp.kernel
    def velocity_and_pressure_gradients(
        X: wp.array(dtype=wp.vec3d),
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
        """grad v [1/s] and grad p [Pa/m] in the reference configuration of the step."""
        if wp.static(lanes_per_particle):
            a, lane = wp.tid()
            s = gradient_sums(a, lane, wp.block_dim(), X, V, L, neighbours, count, planes, h, v, p)
            s.grad_v = block_sum(s.grad_v)
            s.grad_p = block_sum(s.grad_p)
            if lane != 0:
                return
        else:
            a = wp.tid()
            s = gradient_sums(a, 0, 1, X, V, L, neighbours, count, planes, h, v, p)
        grad_v[a] = s.grad_v
        grad_p[a] = s.grad_p

    return velocity_and_pressure_gradients
