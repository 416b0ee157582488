"""Mirror images across symmetry planes and flat ghost dies (METHOD.md §6, the ghost alternative).

A neighbour entry packs the particle index b (bits 0-25) and an image code: bit 26 + i set means
"reflected across a plane normal to axis i", bit 29 + i that this plane is the axis' upper plane
(``offset_hi``) rather than its lower one (``offset``); ``dies`` marks the planes that are flat ghost dies
(the pair forces across them are the die's force on the body). An axis has a lower plane (a symmetry plane or
a ghost die), an upper plane (a ghost die), or both. The image of particle b has position
s (.) X_b + (1 - s) (.) c (c the offsets of the planes crossed), velocity s (.) v_b + (1 - s) (.) 2 w
(w the normal velocities of the planes: 0 for symmetry planes, the die's for a moving ghost die), and
tensors S A S with S = diag(s): the neighbourhood of a particle near a plane is complete, so its
kernel sums have full support.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})

INDEX_BITS = 26
INDEX_MASK = wp.constant(0x03FFFFFF)
MAX_PARTICLES = 1 << INDEX_BITS


@wp.struct
class MirrorPlanes:
    """Planes x_i = offset[i] for the axes in the bitmask ``axes`` and x_i = offset_hi[i] for those in
    ``axes_hi`` [m]; ``velocity`` / ``velocity_hi`` their velocities along their axes [m/s]."""

    offset: wp.vec3d
    axes: wp.int32
    offset_hi: wp.vec3d
    axes_hi: wp.int32
    velocity: wp.vec3d
    velocity_hi: wp.vec3d
    dies: wp.int32  # bits 0-2: lower planes that are ghost dies, bits 3-5: upper planes that are


@wp.func
def die_crossing(entry: wp.int32, planes: MirrorPlanes) -> wp.int32:
    """2 if the entry's image crosses an upper ghost-die plane, 1 a lower one, 0 none."""
    crossed = (entry >> 26) & 7
    upper = (entry >> 29) & 7
    if (crossed & upper & (planes.dies >> 3)) != 0:
        return 2
    if (crossed & ~upper & planes.dies & 7) != 0:
        return 1
    return 0


@wp.func
def die_velocity(entry: wp.int32, planes: MirrorPlanes) -> wp.vec3d:
    """Velocity [m/s] of the ghost-die planes the entry's image crosses (along their axes; 0 elsewhere)."""
    crossed = (entry >> 26) & 7
    upper = (entry >> 29) & 7
    w = wp.vec3d()
    for i in range(3):
        if (crossed >> i) & 1 == 1:
            if (upper >> i) & 1 == 1:
                if (planes.dies >> (3 + i)) & 1 == 1:
                    w[i] = planes.velocity_hi[i]
            elif (planes.dies >> i) & 1 == 1:
                w[i] = planes.velocity[i]
    return w


@wp.func
def pack_neighbour(b: wp.int32, code: wp.int32) -> wp.int32:
    """Neighbour entry of particle b seen through image ``code`` (reflection bits 0-2, upper-plane bits 3-5)."""
    return b | (code << 26)


@wp.func
def neighbour_index(entry: wp.int32) -> wp.int32:
    """Particle index of a neighbour entry."""
    return entry & INDEX_MASK


@wp.func
def image_signs(entry: wp.int32) -> wp.vec3d:
    """Reflection signs s (+1 or -1 per axis) of a neighbour entry."""
    code = (entry >> 26) & 7
    return wp.vec3d(
        wp.float64(1 - 2 * (code & 1)), wp.float64(1 - 2 * ((code >> 1) & 1)), wp.float64(1 - 2 * ((code >> 2) & 1))
    )


@wp.func
def image_upper(entry: wp.int32) -> wp.int32:
    """Bitmask of the axes whose upper plane the entry's image crosses."""
    return (entry >> 29) & 7


@wp.func
def plane_value(hi: wp.int32, lower: wp.vec3d, upper: wp.vec3d) -> wp.vec3d:
    """Per axis i, upper[i] where bit i of ``hi`` is set, else lower[i]."""
    out = lower
    for i in range(3):
        if (hi >> i) & 1 == 1:
            out[i] = upper[i]
    return out


@wp.func
def reflect_point(s: wp.vec3d, x: wp.vec3d, c: wp.vec3d) -> wp.vec3d:
    """Reflected position s (.) x + (1 - s) (.) c [m]."""
    one = wp.vec3d(wp.float64(1.0), wp.float64(1.0), wp.float64(1.0))
    return wp.cw_mul(s, x) + wp.cw_mul(one - s, c)


@wp.func
def image_point(entry: wp.int32, x: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Position [m] of the image of x that the neighbour entry names."""
    c = plane_value(image_upper(entry), planes.offset, planes.offset_hi)
    return reflect_point(image_signs(entry), x, c)


@wp.func
def image_velocity(entry: wp.int32, v: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Velocity [m/s] of the image: s (.) v + (1 - s) (.) 2 w, w the velocities of the planes crossed."""
    w = plane_value(image_upper(entry), planes.velocity, planes.velocity_hi)
    return reflect_point(image_signs(entry), v, w)  # s v + (1 - s) w: -v + 2 w on a reflected axis


@wp.func
def image_vector(s: wp.vec3d, v: wp.vec3d) -> wp.vec3d:
    """Reflected vector s (.) v (gradients, normals: no plane velocity)."""
    return wp.cw_mul(s, v)


@wp.func
def image_tensor(s: wp.vec3d, A: wp.mat33d) -> wp.mat33d:
    """Reflected tensor S A S, S = diag(s)."""
    return wp.cw_mul(A, wp.outer(s, s))
