"""The stretch-following kernel (METHOD.md §3): a pair's kernel evaluated on T_ab (X_a - X_b) instead of X_a - X_b.

Per particle, from the deformation since t = 0 (F at the reference), V^2 = F F^T = Q diag(lambda^2) Q^T and
S = Q diag(s) Q^T with s_i = min(max(lambda_i, 1), s_max): the stretch the kernel follows, only where the body has
stretched and at most s_max. The metric T = S^-1. A pair uses the mean T_ab = (T_a + T_b) / 2 (b's mirrored for an
image), so that w_ab = W(|T_ab (X_a - X_b)|) is the same for both and its gradients are equal and opposite:
grad_a w_ab = T_ab grad W(T_ab (X_a - X_b)). Along a stretched direction the support reaches s times further, so the
neighbours the stretch pulls apart stay in it; the correction L_a keeps the gradients exact for linear fields
whatever the kernel's shape.
"""

import warp as wp

from warp_sph.kernels import reduce
from warp_sph.kernels.mirror import MirrorPlanes, image_tensor
from warp_sph.kernels.particles import Particles, rows
from warp_sph.kernels.sph import wendland_c2_grad

wp.set_module_options({"enable_backward": False})


@wp.func
def pair_metric(e: wp.int32, a: wp.int32, b: wp.int32, T: wp.array(dtype=wp.mat33d), planes: MirrorPlanes) -> wp.mat33d:
    """T_ab = (T_a + T_b') / 2 [-], T_b' the metric of b's image in entry e of a's list."""
    return wp.float64(0.5) * (T[a] + image_tensor(e, a, T[b], planes))


@wp.func
def stretched_kernel_grad(d: wp.vec3d, T: wp.mat33d, h: wp.float64) -> wp.vec3d:
    """grad_d W(|T d|) = T grad W(T d) [1/m^4] for a symmetric metric T (d = X_a - X_b)."""
    return T * wendland_c2_grad(T * d, h)


@wp.kernel
def kernel_metric(ps: Particles, s_max: wp.float64, minus_stretch: wp.array(dtype=wp.float64)):
    """T_a = S_a^-1 from F_a (module docstring); minus_stretch[a] = -max_i s_i (for the largest reach)."""
    a = wp.tid()
    F = ps.F[a]
    Q, mu = wp.eig3(F * wp.transpose(F))
    inv = wp.mat33d()
    largest = wp.float64(1.0)
    for i in range(3):
        s = wp.min(wp.max(wp.sqrt(wp.max(mu[i], wp.float64(0.0))), wp.float64(1.0)), s_max)
        inv[i, i] = wp.float64(1.0) / s
        largest = wp.max(largest, s)
    ps.T[a] = Q * inv * wp.transpose(Q)
    minus_stretch[a] = -largest


def eval_kernel_metric(
    ps: Particles, s_max: float, minus_stretch: wp.array, chunk: int, partial: wp.array, minus_reach: wp.array
) -> None:
    """Every particle's kernel metric T (``ps.T``) and its largest stretch, negated, into ``minus_stretch``; their
    minimum (minus the largest stretch of all) into ``minus_reach[0]``, on the device: over chunks of ``chunk``
    rows into ``partial``, then over the chunks."""
    wp.launch(kernel_metric, dim=rows(ps), inputs=[ps, wp.float64(s_max), minus_stretch])
    reduce.eval_chunk_min(minus_stretch, chunk, partial)
    reduce.eval_chunk_min(partial, partial.shape[0], minus_reach)
