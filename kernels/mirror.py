"""Mirror images across symmetry planes (METHOD.md §6, the ghost alternative).

A neighbour entry packs the particle index b (bits 0-27) and an image code (bits 28-30): bit i
set means "reflected across the symmetry plane normal to axis i". The image of particle b has
position s (.) X_b + (1 - s) (.) c (c the plane offsets), velocity s (.) v_b, and tensors
S A S with S = diag(s): the neighbourhood of a particle near a plane is complete, so its
kernel sums have full support.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})

INDEX_MASK = wp.constant(0x0FFFFFFF)


@wp.struct
class MirrorPlanes:
    """Symmetry planes x_i = offset[i] for the axes in the bitmask ``axes`` [m]."""

    offset: wp.vec3d
    axes: wp.int32


@wp.func
def pack_neighbour(b: wp.int32, code: wp.int32) -> wp.int32:
    """Neighbour entry of particle b seen through image ``code``."""
    return b | (code << 28)


@wp.func
def neighbour_index(entry: wp.int32) -> wp.int32:
    """Particle index of a neighbour entry."""
    return entry & INDEX_MASK


@wp.func
def image_signs(entry: wp.int32) -> wp.vec3d:
    """Reflection signs s (+1 or -1 per axis) of a neighbour entry."""
    code = (entry >> 28) & 7
    return wp.vec3d(
        wp.float64(1 - 2 * (code & 1)), wp.float64(1 - 2 * ((code >> 1) & 1)), wp.float64(1 - 2 * ((code >> 2) & 1))
    )


@wp.func
def image_point(s: wp.vec3d, x: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Reflected position s (.) x + (1 - s) (.) offset [m]."""
    one = wp.vec3d(wp.float64(1.0), wp.float64(1.0), wp.float64(1.0))
    return wp.cw_mul(s, x) + wp.cw_mul(one - s, planes.offset)


@wp.func
def image_vector(s: wp.vec3d, v: wp.vec3d) -> wp.vec3d:
    """Reflected vector s (.) v."""
    return wp.cw_mul(s, v)


@wp.func
def image_tensor(s: wp.vec3d, A: wp.mat33d) -> wp.mat33d:
    """Reflected tensor S A S, S = diag(s)."""
    return wp.cw_mul(A, wp.outer(s, s))
