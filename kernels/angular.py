"""Angular-momentum projection of the upwind force (METHOD.md §3).

The c_s part of D^p exerts a net torque on a free body. Per stage: lambda = -I_c^-1 sum_a r_a x D_a
with r_a = x_a - x_c, I_c = sum_a m_a (|r_a|^2 I - r_a (x) r_a); then m_a lambda x r_a is added to
each particle's force. Moments are accumulated about the origin in fixed chunks (deterministic)
and shifted to the centroid with the parallel-axis theorem.
"""

from dataclasses import dataclass

import warp as wp

from warp_sph.kernels.particles import Particles, rows
from warp_sph.kernels.tensor import identity3

wp.set_module_options({"enable_backward": False})


@wp.kernel
def angular_moments(
    ps: Particles,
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
        mi = ps.mass[i]
        xi = ps.x[i]
        sm += mi
        s1 += mi * xi
        si += mi * (wp.dot(xi, xi) * identity3() - wp.outer(xi, xi))
        st += wp.cross(xi, ps.upwind_force[i])
        sf += ps.upwind_force[i]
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
    ps: Particles,
    centroid: wp.array(dtype=wp.vec3d),
    multiplier: wp.array(dtype=wp.vec3d),
):
    """force_a += m_a lambda x (x_a - x_c)  [N]."""
    a = wp.tid()
    ps.force[a] = ps.force[a] + ps.mass[a] * wp.cross(multiplier[0], ps.x[a] - centroid[0])


@dataclass
class AngularSums:
    """Scratch of the projection: chunk sums (one row a chunk) and the centroid and multiplier (one row)."""

    mass: wp.array  # float64 [kg]
    first: wp.array  # vec3d, sum m x [kg m]
    inertia: wp.array  # mat33d, about the origin [kg m^2]
    torque: wp.array  # vec3d, of the upwind force about the origin [N m]
    force: wp.array  # vec3d, upwind force [N]
    centroid: wp.array  # vec3d [m]
    multiplier: wp.array  # vec3d, lambda [1/s^2]

    @classmethod
    def zeros(cls, n_chunks: int) -> "AngularSums":
        """Zeroed scratch for ``n_chunks`` chunks (on the current device)."""
        vec = [wp.zeros(n_chunks, dtype=wp.vec3d) for _ in range(3)]
        return cls(
            wp.zeros(n_chunks, dtype=wp.float64),
            vec[0],
            wp.zeros(n_chunks, dtype=wp.mat33d),
            vec[1],
            vec[2],
            wp.zeros(1, dtype=wp.vec3d),
            wp.zeros(1, dtype=wp.vec3d),
        )


def eval_angular_projection(ps: Particles, chunk: int, n_chunks: int, sums: AngularSums) -> None:
    """Remove the net torque of the upwind force (METHOD.md §3): moments in ``n_chunks`` chunks of ``chunk``
    particles, the multiplier on one thread, then the correction of every particle's force."""
    n = rows(ps)
    wp.launch(
        angular_moments,
        dim=n_chunks,
        inputs=[ps, n, chunk, sums.mass, sums.first, sums.inertia, sums.torque, sums.force],
    )
    wp.launch(
        angular_multiplier,
        dim=1,
        inputs=[sums.mass, sums.first, sums.inertia, sums.torque, sums.force, n_chunks, sums.centroid, sums.multiplier],
    )
    wp.launch(apply_angular_correction, dim=n, inputs=[ps, sums.centroid, sums.multiplier])
