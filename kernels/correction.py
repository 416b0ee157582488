"""Bonet--Lok kernel correction (METHOD.md §1) and the CFL pair distance (P-30).

L_a = [ sum_b V_b grad w_b(X_a) (x) (X_b - X_a) ]^-1 makes the corrected gradient exact for
linear fields. Ill-conditioned particles (coplanar neighbours, a surface corner) get a Tikhonov
regularised inverse and are counted; a particle with fewer than MIN_SUPPORT neighbours has lost
its support (torn off, launched away) and gets L_a = 0: no gradient of its own and no stress
of its own on its neighbours, which still act on it through their own L_b. (With one or two
neighbours at the edge of the support, M_a is tiny and its inverse would turn the few remaining
pairs into stiff springs: measured, a particle 0.9 of the support from a corner blew up.)
"""

import warp as wp

from warp_sph.kernels.kernel_stretch import pair_metric, stretched_kernel_grad
from warp_sph.kernels.mirror import MirrorPlanes, image_point, neighbour_index
from warp_sph.kernels.neighbour_list import NeighbourList
from warp_sph.kernels.particles import Particles, rows
from warp_sph.kernels.sph import wendland_c2_grad
from warp_sph.kernels.tensor import frobenius, identity3

wp.set_module_options({"enable_backward": False})

MIN_SUPPORT = wp.constant(4)  # fewest neighbours that can span the three directions


@wp.func
def regularised_inverse(M: wp.mat33d, cond_limit: wp.float64) -> wp.mat33d:
    """(M^T M + eps^2 I)^-1 M^T with eps = |M| / cond_limit: finite for any M."""
    eps = frobenius(M) / cond_limit
    return wp.inverse(wp.transpose(M) * M + (eps * eps) * identity3()) * wp.transpose(M)


@wp.kernel
def correction_matrix(
    ps: Particles,
    graded: wp.int32,
    stretched: wp.int32,
    nl: NeighbourList,
    planes: MirrorPlanes,
    h: wp.float64,
    cond_limit: wp.float64,
    n_regularised: wp.array(dtype=wp.int32),
):
    """L_a, its Frobenius condition number |M||L|, and min_b |X_a - X_b| [m].

    On a graded lattice (``graded`` = 1; warp_sph.particles.AxialGrading) the kernel, the weights W (kernel volumes)
    and M live on the uniform lattice K the body was mapped from, and L_a = diag(1 / stretch_a) M_a^-1 with
    ``stretch_a`` the map's local spacing ratios dX/dK: exact gradients of fields linear in X where the map is
    locally linear (the fine and the coarse zones), second-order errors in its ramp, and a constant stress
    force-free inside the body (the pair sums of kernels/fluxes.py then cancel as on a uniform lattice; with M
    from the X differences they would not, by ~6% of the stress over the ramp at r0/8, measured)."""
    a = wp.tid()
    xa = ps.X[a]
    ka = ps.K[a]
    M = wp.mat33d()
    dmin = wp.float64(1.0e30)
    for k in range(nl.count[a]):
        e = nl.entries[a, k]
        b = neighbour_index(e)
        d = xa - image_point(e, a, ps.X[b], planes)
        dk = d
        if graded != 0:  # the kernel coordinates (on a uniform lattice they are X)
            dk = ka - image_point(e, a, ps.K[b], planes)
        gw = wendland_c2_grad(dk, h)
        if stretched != 0:  # the stretch-following kernel (kernels/kernel_stretch.py)
            gw = stretched_kernel_grad(dk, pair_metric(e, a, b, ps.T, planes), h)
        M += ps.W[b] * wp.outer(gw, -dk)
        dmin = wp.min(dmin, wp.length(d))
    ps.min_distance[a] = dmin
    norm_m = frobenius(M)
    if norm_m == wp.float64(0.0) or nl.count[a] < MIN_SUPPORT:
        ps.L[a] = wp.mat33d()
        ps.cond[a] = wp.float64(1.0e30)
        wp.atomic_add(n_regularised, 0, 1)
        return
    # |det M| against |M|^3 / cond_limit^3 detects near-singular M before inverting it
    det_m = wp.determinant(M)
    limit = norm_m / cond_limit
    inv = wp.mat33d()
    if wp.abs(det_m) > limit * limit * limit:
        inv = wp.inverse(M)
    c = norm_m * frobenius(inv)
    if wp.abs(det_m) <= limit * limit * limit or c > cond_limit:
        inv = regularised_inverse(M, cond_limit)
        c = norm_m * frobenius(inv)
        wp.atomic_add(n_regularised, 0, 1)
    if graded != 0:
        st = ps.stretch[a]
        inv = wp.diag(wp.vec3d(wp.float64(1.0) / st[0], wp.float64(1.0) / st[1], wp.float64(1.0) / st[2])) * inv
    ps.L[a] = inv
    ps.cond[a] = c


@wp.kernel
def pair_min_distance(
    ps: Particles,
    nl: NeighbourList,
    planes: MirrorPlanes,
):
    """min_b |x_a - x_b| over the (fixed) neighbour list in the current configuration [m] (CFL)."""
    a = wp.tid()
    xa = ps.x_n[a]
    dmin = wp.float64(1.0e30)
    for k in range(nl.count[a]):
        e = nl.entries[a, k]
        dmin = wp.min(dmin, wp.length(xa - image_point(e, a, ps.x_n[neighbour_index(e)], planes)))
    ps.min_distance[a] = dmin


def eval_correction_matrices(
    ps: Particles,
    graded: int,
    nl: NeighbourList,
    planes: MirrorPlanes,
    h: float,
    cond_limit: float,
    n_regularised: wp.array,
    stretched: int = 0,
) -> None:
    """Correction matrices L_a, cond(L_a) and the nearest-neighbour distances [m] of the reference; the count of
    regularised L_a is added to ``n_regularised[0]`` (h the smoothing length [m]; ``stretched`` 1: the
    stretch-following kernel)."""
    wp.launch(correction_matrix, dim=rows(ps),
              inputs=[ps, graded, stretched, nl, planes, h, cond_limit, n_regularised])  # fmt: skip


def eval_pair_min_distance(ps: Particles, nl: NeighbourList, planes: MirrorPlanes) -> None:
    """Nearest-neighbour distances [m] at t_n over the fixed neighbour lists (the CFL length between references)."""
    wp.launch(pair_min_distance, dim=rows(ps), inputs=[ps, nl, planes])
