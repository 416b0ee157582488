"""Mirror images across symmetry planes and flat ghost dies (METHOD.md §6, the ghost alternative).

A neighbour entry packs the particle index b (bits 0-24), bit 25 for "the image of b across its die
tangent plane" (ghost mesh dies, below), and an image code: bit 26 + i set means
"reflected across a plane normal to axis i", bit 29 + i that this plane is the axis' upper plane
(``offset_hi``) rather than its lower one (``offset``); ``dies`` marks the planes that are flat ghost dies
(the pair forces across them are the die's force on the body). An axis has a lower plane (a symmetry plane or
a ghost die), an upper plane (a ghost die), or both. The image of particle b has position
s (.) X_b + (1 - s) (.) c (c the offsets of the planes crossed), velocity s (.) v_b + (1 - s) (.) 2 w
(w the normal velocities of the planes: 0 for symmetry planes, the die's for a moving ghost die), and
tensors S A S with S = diag(s): the neighbourhood of a particle near a plane is complete, so its
kernel sums have full support.

Ghost mesh dies: a particle b within reach of a triangle-mesh die with ``ghosts`` has a tangent plane,
the nearest point c_b of the die at t_n and the die's normal n_b there (into the workpiece); with bit 25
the entry names b's image across that plane, R_b (X_b - c_b) + c_b with R_b = I - 2 n_b n_b^T, velocity
R_b (v_b - w) + w (w the die's velocity) and tensors R_b A R_b, then reflected across the planes of its
code as above (a die that is symmetric about the symmetry planes, as a quarter model needs, makes the two
reflections commute).
"""

import warp as wp

wp.set_module_options({"enable_backward": False})

INDEX_BITS = 25
INDEX_MASK = wp.constant(0x01FFFFFF)
MAX_PARTICLES = 1 << INDEX_BITS
DIE_IMAGE_BIT = 25  # the entry is b's image across its die tangent plane
DIE_IMAGE_FLAG = wp.constant(1 << DIE_IMAGE_BIT)
CODE_SHIFT = 26  # the reflection code (bits 26-28) and its upper-plane bits (29-31)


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
    mesh_dies: wp.int32  # number of ghost mesh dies (0: the arrays below are unused)
    die_slot: wp.array(dtype=wp.int32)  # per particle: the ghost mesh die (0 or 1) whose plane it has, -1 none
    die_point: wp.array(dtype=wp.vec3d)  # per particle: nearest point c of that die at t_n [m]
    die_normal: wp.array(dtype=wp.vec3d)  # per particle: the die's unit normal there, into the workpiece
    die_velocity: wp.array(dtype=wp.vec3d)  # per ghost mesh die: its velocity [m/s]


@wp.func
def is_die_image(entry: wp.int32) -> wp.bool:
    """Whether the entry names an image across a ghost mesh die's tangent plane."""
    return ((entry >> 25) & 1) == 1


@wp.func
def reflect_across(x: wp.vec3d, c: wp.vec3d, n: wp.vec3d) -> wp.vec3d:
    """x reflected across the plane through c with unit normal n: x - 2 ((x - c) . n) n."""
    return x - wp.float64(2.0) * wp.dot(x - c, n) * n


@wp.func
def householder(n: wp.vec3d) -> wp.mat33d:
    """R = I - 2 n n^T (a reflection: R = R^T = R^-1)."""
    return wp.identity(3, dtype=wp.float64) - wp.float64(2.0) * wp.outer(n, n)


@wp.func
def die_crossing(entry: wp.int32, planes: MirrorPlanes) -> wp.int32:
    """2 if the entry's image crosses an upper ghost-die plane (or ghost mesh die 1), 1 a lower one (or ghost
    mesh die 0), 0 none."""
    if is_die_image(entry):
        return planes.die_slot[entry & INDEX_MASK] + 1
    crossed = (entry >> 26) & 7
    upper = (entry >> 29) & 7
    if (crossed & upper & (planes.dies >> 3)) != 0:
        return 2
    if (crossed & ~upper & planes.dies & 7) != 0:
        return 1
    return 0


@wp.func
def die_velocity(entry: wp.int32, planes: MirrorPlanes) -> wp.vec3d:
    """Velocity [m/s] of the ghost-die planes the entry's image crosses (along their axes; 0 elsewhere), or of
    the ghost mesh die."""
    if is_die_image(entry):
        return planes.die_velocity[planes.die_slot[entry & INDEX_MASK]]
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
    """Position [m] of the image of x (the position of the entry's particle) that the neighbour entry names."""
    if is_die_image(entry):
        b = entry & INDEX_MASK
        x = reflect_across(x, planes.die_point[b], planes.die_normal[b])
    c = plane_value(image_upper(entry), planes.offset, planes.offset_hi)
    return reflect_point(image_signs(entry), x, c)


@wp.func
def image_velocity(entry: wp.int32, v: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Velocity [m/s] of the image: s (.) v + (1 - s) (.) 2 w, w the velocities of the planes crossed (after
    R (v - w) + w across a ghost mesh die moving at w)."""
    if is_die_image(entry):
        b = entry & INDEX_MASK
        w_die = planes.die_velocity[planes.die_slot[b]]
        v = reflect_across(v, w_die, planes.die_normal[b])
    w = plane_value(image_upper(entry), planes.velocity, planes.velocity_hi)
    return reflect_point(image_signs(entry), v, w)  # s v + (1 - s) w: -v + 2 w on a reflected axis


@wp.func
def image_vector(entry: wp.int32, g: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Reflected vector (gradients, normals: no plane velocity): S R g."""
    if is_die_image(entry):
        n = planes.die_normal[entry & INDEX_MASK]
        g = g - wp.float64(2.0) * wp.dot(g, n) * n
    return wp.cw_mul(image_signs(entry), g)


@wp.func
def image_tensor(entry: wp.int32, A: wp.mat33d, planes: MirrorPlanes) -> wp.mat33d:
    """Reflected tensor S R A R S, S = diag(s) (R = I without a ghost mesh die)."""
    if is_die_image(entry):
        R = householder(planes.die_normal[entry & INDEX_MASK])
        A = R * A * R
    s = image_signs(entry)
    return wp.cw_mul(A, wp.outer(s, s))
