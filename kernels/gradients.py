"""Corrected SPH gradients (P-17): (grad T)_a = sum_b V_b (T_b - T_a) (x) L_a grad w_b(X_a).

The velocity gradient is also the rate of the incremental deformation gradient (P-19):
V_a df_a/dt = sum_b 1/2 (v_b - v_a) (x) g_ab = V_a (grad v)_a.
"""

import functools

import warp as wp

from warp_sph.kernels.kernel_stretch import pair_metric, stretched_kernel_grad
from warp_sph.kernels.mirror import MirrorPlanes, image_point, image_velocity, neighbour_index
from warp_sph.kernels.neighbour_list import NeighbourList
from warp_sph.kernels.particles import Particles, rows
from warp_sph.kernels.sph import wendland_c2_grad

wp.set_module_options({"enable_backward": False})


@wp.struct
class GradientSums:
    """Particle a's corrected-gradient sums over (a share of) its neighbours: grad v [1/s], grad p [Pa/m]."""

    gv: wp.mat33d
    gp: wp.vec3d


@functools.cache
def gradient_sum_lanes(stretched: bool = False) -> wp.Kernel:
    """The gradient pass's kernel, compiled when first asked for: with the isotropic kernel, or (``stretched``) with
    the stretch-following kernel of kernels/kernel_stretch.py, which the isotropic pass then holds no registers for.

    The kernel: launched on (N, lanes) threads (one lane: one thread per particle), lane i sums P-17 for v and p
    over the neighbours i, i + lanes, ... of a in list order into partial[a, i] (the kernel on the kernel
    coordinates K: X itself on a uniform lattice)."""

    @wp.kernel(module="unique", enable_backward=False)
    def gradient_sum_lanes(
        ps: Particles,
        nl: NeighbourList,
        planes: MirrorPlanes,
        h: wp.float64,
        lanes: wp.int32,
        partial: wp.array2d(dtype=GradientSums),
    ):
        a, lane = wp.tid()
        ka = ps.K[a]
        va = ps.v[a]
        pa = ps.p[a]
        La = ps.L[a]
        s = GradientSums()
        for k in range(lane, nl.count[a], lanes):
            e = nl.entries[a, k]
            b = neighbour_index(e)
            dk = ka - image_point(e, a, ps.K[b], planes)
            g = wendland_c2_grad(dk, h)
            if wp.static(stretched):  # the stretch-following kernel (kernels/kernel_stretch.py)
                g = stretched_kernel_grad(dk, pair_metric(e, a, b, ps.T, planes), h)
            gw = ps.W[b] * (La * g)
            s.gv += wp.outer(image_velocity(e, a, ps.v[b], planes) - va, gw)
            s.gp += (ps.p[b] - pa) * gw
        partial[a, lane] = s

    return gradient_sum_lanes


@wp.kernel
def velocity_and_pressure_gradients(
    partial: wp.array2d(dtype=GradientSums),
    lanes: wp.int32,
    ps: Particles,
):
    """grad v [1/s] and grad p [Pa/m] of a in the reference configuration of the step: its lanes' sums added in lane
    order (fixed: deterministic; one lane: its sums as they are)."""
    a = wp.tid()
    gv = partial[a, 0].gv
    gp = partial[a, 0].gp
    for i in range(1, lanes):
        gv += partial[a, i].gv
        gp += partial[a, i].gp
    ps.grad_v[a] = gv
    ps.grad_p[a] = gp


def eval_gradients(
    ps: Particles, nl: NeighbourList, planes: MirrorPlanes, h: float, lanes: int, partial: wp.array, stretched: int = 0
) -> None:
    """Corrected gradients grad v [1/s] and grad p [Pa/m] (P-17, P-19): the neighbour sums on ``lanes`` threads per
    particle into ``partial`` (N, lanes), then added in lane order; h the smoothing length [m]."""
    n = rows(ps)
    wp.launch(gradient_sum_lanes(bool(stretched)), dim=(n, lanes), inputs=[ps, nl, planes, h, lanes, partial])
    wp.launch(velocity_and_pressure_gradients, dim=n, inputs=[partial, lanes, ps])
