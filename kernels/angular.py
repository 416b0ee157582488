"""Angular-momentum projection of the upwind force (METHOD.md §3).

The c_s part of D^p exerts a net torque on a free body. Per stage: lambda = -I_c^-1 sum_a r_a x D_a
with r_a = x_a - x_c, I_c = sum_a m_a (|r_a|^2 I - r_a (x) r_a); then m_a lambda x r_a is added to
each particle's force. Moments are accumulated about the origin in fixed chunks (deterministic)
and shifted to the centroid with the parallel-axis theorem.
"""

import warp as wp

from warp_sph.kernels.tensor import identity3

wp.set_module_options({"enable_backward": False})


@wp.kernel
def angular_moments(
    mass: wp.array(dtype=wp.float64),
    x: wp.array(dtype=wp.vec3d),
    upwind_force: wp.array(dtype=wp.vec3d),
    n: wp.int32,
    chunk: wp.int32,
    p_mass: wp.array(dtype=wp.float64),
    p_first: wp.array(dtype=wp.vec3d),
    p_inertia: wp.array(dtype=wp.mat33d),
    p_torque: wp.array(dtype=wp.vec3d),
    p_force: wp.array(dtype=wp.vec3d),
):
    """Chunk sums of m, m x, m (|x|^2 I - x (x) x), x x D and D about the origin."""
    c = wp.tid()
    start = c * chunk
    end = wp.min(start + chunk, n)
    sm = wp.float64(0.0)
    s1 = wp.vec3d()
    si = wp.mat33d()
    st = wp.vec3d()
    sf = wp.vec3d()
    for i in range(start, end):
        mi = mass[i]
        xi = x[i]
        sm += mi
        s1 += mi * xi
        si += mi * (wp.dot(xi, xi) * identity3() - wp.outer(xi, xi))
        st += wp.cross(xi, upwind_force[i])
        sf += upwind_force[i]
    p_mass[c] = sm
    p_first[c] = s1
    p_inertia[c] = si
    p_torque[c] = st
    p_force[c] = sf


@wp.kernel
def angular_multiplier(
    p_mass: wp.array(dtype=wp.float64),
    p_first: wp.array(dtype=wp.vec3d),
    p_inertia: wp.array(dtype=wp.mat33d),
    p_torque: wp.array(dtype=wp.vec3d),
    p_force: wp.array(dtype=wp.vec3d),
    n_chunks: wp.int32,
    centroid: wp.array(dtype=wp.vec3d),
    multiplier: wp.array(dtype=wp.vec3d),
):
    """One thread: centroid x_c and lambda = -I_c^-1 (torque about x_c)  [1/s^2]."""
    sm = wp.float64(0.0)
    s1 = wp.vec3d()
    si = wp.mat33d()
    st = wp.vec3d()
    sf = wp.vec3d()
    for c in range(n_chunks):
        sm += p_mass[c]
        s1 += p_first[c]
        si += p_inertia[c]
        st += p_torque[c]
        sf += p_force[c]
    xc = s1 / sm
    inertia_c = si - sm * (wp.dot(xc, xc) * identity3() - wp.outer(xc, xc))
    torque_c = st - wp.cross(xc, sf)
    centroid[0] = xc
    multiplier[0] = -(wp.inverse(inertia_c) * torque_c)


@wp.kernel
def apply_angular_correction(
    mass: wp.array(dtype=wp.float64),
    x: wp.array(dtype=wp.vec3d),
    centroid: wp.array(dtype=wp.vec3d),
    multiplier: wp.array(dtype=wp.vec3d),
    force: wp.array(dtype=wp.vec3d),
):
    """force_a += m_a lambda x (x_a - x_c)  [N]."""
    a = wp.tid()
    force[a] = force[a] + mass[a] * wp.cross(multiplier[0], x[a] - centroid[0])
