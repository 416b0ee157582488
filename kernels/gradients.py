"""Corrected SPH gradients (P-17): (grad T)_a = sum_b V_b (T_b - T_a) (x) L_a grad w_b(X_a).

The velocity gradient is also the rate of the incremental deformation gradient (P-19):
V_a df_a/dt = sum_b 1/2 (v_b - v_a) (x) g_ab = V_a (grad v)_a.
"""

import warp as wp

from warp_sph.kernels.mirror import MirrorPlanes, image_point, image_velocity, neighbour_index
from warp_sph.kernels.sph import wendland_c2_grad

wp.set_module_options({"enable_backward": False})


@wp.struct
class GradientSums:
    """Particle a's corrected-gradient sums over (a share of) its neighbours: grad v [1/s], grad p [Pa/m]."""

    gv: wp.mat33d
    gp: wp.vec3d


@wp.kernel
def gradient_sum_lanes(
    K: wp.array(dtype=wp.vec3d),
    V: wp.array(dtype=wp.float64),
    L: wp.array(dtype=wp.mat33d),
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    planes: MirrorPlanes,
    h: wp.float64,
    v: wp.array(dtype=wp.vec3d),
    p: wp.array(dtype=wp.float64),
    lanes: wp.int32,
    partial: wp.array2d(dtype=GradientSums),
):
    """The gradient pass on ``lanes`` threads per particle (launched on (N, lanes); one lane: one thread per
    particle): lane i sums P-17 for v and p over the neighbours i, i + lanes, ... of a in list order into
    partial[a, i] (the kernel on the kernel coordinates K: X itself on a uniform lattice)."""
    a, lane = wp.tid()
    ka = K[a]
    va = v[a]
    pa = p[a]
    La = L[a]
    s = GradientSums()
    for k in range(lane, count[a], lanes):
        e = neighbours[a, k]
        b = neighbour_index(e)
        gw = V[b] * (La * wendland_c2_grad(ka - image_point(e, a, K[b], planes), h))
        s.gv += wp.outer(image_velocity(e, a, v[b], planes) - va, gw)
        s.gp += (p[b] - pa) * gw
    partial[a, lane] = s


@wp.kernel
def velocity_and_pressure_gradients(
    partial: wp.array2d(dtype=GradientSums),
    lanes: wp.int32,
    grad_v: wp.array(dtype=wp.mat33d),
    grad_p: wp.array(dtype=wp.vec3d),
):
    """grad v [1/s] and grad p [Pa/m] of a in the reference configuration of the step: its lanes' sums added in lane
    order (fixed: deterministic; one lane: its sums as they are)."""
    a = wp.tid()
    gv = partial[a, 0].gv
    gp = partial[a, 0].gp
    for i in range(1, lanes):
        gv += partial[a, i].gv
        gp += partial[a, i].gp
    grad_v[a] = gv
    grad_p[a] = gp
