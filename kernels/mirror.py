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

Ghost mesh dies: a particle a within a support of a triangle-mesh die with ``ghosts`` has a tangent plane on
it, the nearest point c_a of the die at t_n and the die's normal n_a there (into the workpiece); a particle
within a support of both ghost mesh dies (a flash gap, a thin web) has one on each. With bit 25 an entry of a's
list names the image of its particle b (reflected across the planes of its code as above) across a's own plane
on die k, k in bit 29: R_a (y - c_a) + c_a with R_a = I - 2 n_a n_a^T, velocity R_a (u - w) + w (w the die's
velocity) and tensors R_a A R_a: each particle sees its neighbourhood mirrored in its local die planes, so the
images of two particles near a die edge do not pile up on each other (images across each neighbour's own plane
would). The image functions therefore take a, the particle whose sum it is. (Bits 29-31 of a die image carry no
upper-plane bits: ghost mesh dies do not mix with flat ghost dies, the only upper planes.)
"""

import warp as wp

wp.set_module_options({"enable_backward": False})

# The bit layout of a neighbour entry (32-bit int), named here and used through these names and helpers only:
#   bits 0-24   INDEX_MASK          the particle index b
#   bit 25      DIE_IMAGE_BIT       the image of b across the list's particle's die tangent plane
#   bits 26-31  the image code at CODE_SHIFT: reflection bits (AXES_MASK, one per axis) and, UPPER_SHIFT above
#               them, which of those reflections cross the axis' upper plane; a die image's bit 29
#               (DIE_SLOT_BIT) names its ghost mesh die instead
INDEX_BITS = 25
INDEX_MASK = wp.constant((1 << INDEX_BITS) - 1)
MAX_PARTICLES = 1 << INDEX_BITS
DIE_IMAGE_BIT = 25  # the entry is b's image across its die tangent plane
DIE_IMAGE_FLAG = wp.constant(1 << DIE_IMAGE_BIT)
CODE_SHIFT = wp.constant(26)  # the image code: reflection bits (26-28) and their upper-plane bits (29-31)
AXES_MASK = wp.constant(7)  # one bit per axis x, y, z
UPPER_SHIFT = wp.constant(3)  # the upper-plane bits above the reflection bits (in a code and in MirrorPlanes.dies)
IMAGE_CODES = wp.constant(1 << (2 * 3))  # number of image codes (reflection and upper-plane bits)
DIE_SLOT_BIT = wp.constant(CODE_SHIFT + UPPER_SHIFT)  # of a die image: the ghost mesh die (0 or 1) of the plane


def axis_bit(axis: int) -> int:
    """Bit of axis i (0, 1, 2: x, y, z) in a mask of axes (``MirrorPlanes.axes``, reflection bits)."""
    return 1 << axis


def upper_die_bit(axis: int) -> int:
    """Bit of ``MirrorPlanes.dies`` marking the upper plane of axis i as a ghost die (the lower: axis_bit)."""
    return 1 << (UPPER_SHIFT + axis)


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
    dies: wp.int32  # bits 0-2: lower planes that are ghost dies, bits 3-5 (UPPER_SHIFT): upper ones
    mesh_dies: wp.int32  # number of ghost mesh dies (0: the arrays below are unused)
    die_planes: wp.array(dtype=wp.int32)  # per particle: bit k set if it has a tangent plane on ghost mesh die k
    die_point: wp.array2d(dtype=wp.vec3d)  # [particle, die]: nearest point c of the die at t_n [m]
    die_normal: wp.array2d(dtype=wp.vec3d)  # [particle, die]: the die's unit normal there, into the workpiece
    die_flat: wp.array2d(dtype=wp.float64)  # [particle, die]: radius [m] about die_point where the die is that plane
    mesh_velocity_0: wp.vec3d  # velocity of ghost mesh die 0 [m/s] (by value: set per stage, no copy)
    mesh_velocity_1: wp.vec3d  # velocity of ghost mesh die 1 [m/s]


@wp.func
def code_reflections(code: wp.int32) -> wp.int32:
    """The reflection bits (one per axis) of an image code."""
    return code & AXES_MASK


@wp.func
def code_upper(code: wp.int32) -> wp.int32:
    """The upper-plane bits (one per axis) of an image code."""
    return (code >> UPPER_SHIFT) & AXES_MASK


@wp.func
def reflection_signs(reflections: wp.int32) -> wp.vec3d:
    """Reflection signs s (+1 or -1 per axis) of the reflection bits of an image code."""
    r = reflections
    return wp.vec3d(wp.float64(1 - 2 * (r & 1)), wp.float64(1 - 2 * ((r >> 1) & 1)), wp.float64(1 - 2 * ((r >> 2) & 1)))


@wp.func
def mesh_die_velocity(planes: MirrorPlanes, slot: wp.int32) -> wp.vec3d:
    """Velocity of ghost mesh die ``slot`` (0 or 1) [m/s]."""
    if slot == 1:
        return planes.mesh_velocity_1
    return planes.mesh_velocity_0


@wp.func
def is_die_image(entry: wp.int32) -> wp.bool:
    """Whether the entry names an image across a ghost mesh die's tangent plane."""
    return ((entry >> DIE_IMAGE_BIT) & 1) == 1


@wp.func
def die_image_slot(entry: wp.int32) -> wp.int32:
    """The ghost mesh die (0 or 1) across whose tangent plane of the list's particle a die image is reflected."""
    return (entry >> DIE_SLOT_BIT) & 1


@wp.func
def has_die_plane(planes: MirrorPlanes, a: wp.int32, slot: wp.int32) -> wp.bool:
    """Whether particle a has a tangent plane on ghost mesh die ``slot``."""
    return ((planes.die_planes[a] >> slot) & 1) == 1


@wp.func
def reflect_across(x: wp.vec3d, c: wp.vec3d, n: wp.vec3d) -> wp.vec3d:
    """x reflected across the plane through c with unit normal n: x - 2 ((x - c) . n) n."""
    return x - wp.float64(2.0) * wp.dot(x - c, n) * n


@wp.func
def householder(n: wp.vec3d) -> wp.mat33d:
    """R = I - 2 n n^T (a reflection: R = R^T = R^-1)."""
    return wp.identity(3, dtype=wp.float64) - wp.float64(2.0) * wp.outer(n, n)


@wp.func
def die_crossing(entry: wp.int32, a: wp.int32, planes: MirrorPlanes) -> wp.int32:
    """2 if the entry's image crosses an upper ghost-die plane (or ghost mesh die 1), 1 a lower one (or ghost
    mesh die 0), 0 none."""
    if is_die_image(entry):
        return die_image_slot(entry) + 1
    crossed = code_reflections(entry >> CODE_SHIFT)
    upper = code_upper(entry >> CODE_SHIFT)
    if (crossed & upper & (planes.dies >> UPPER_SHIFT)) != 0:
        return 2
    if (crossed & ~upper & planes.dies & AXES_MASK) != 0:
        return 1
    return 0


@wp.func
def die_velocity(entry: wp.int32, a: wp.int32, planes: MirrorPlanes) -> wp.vec3d:
    """Velocity [m/s] of the ghost-die planes the entry's image crosses (along their axes; 0 elsewhere), or of
    the ghost mesh die."""
    if is_die_image(entry):
        return mesh_die_velocity(planes, die_image_slot(entry))
    crossed = code_reflections(entry >> CODE_SHIFT)
    upper = code_upper(entry >> CODE_SHIFT)
    w = wp.vec3d()
    for i in range(3):
        if (crossed >> i) & 1 == 1:
            if (upper >> i) & 1 == 1:
                if (planes.dies >> (UPPER_SHIFT + i)) & 1 == 1:
                    w[i] = planes.velocity_hi[i]
            elif (planes.dies >> i) & 1 == 1:
                w[i] = planes.velocity[i]
    return w


@wp.func
def pack_neighbour(b: wp.int32, code: wp.int32) -> wp.int32:
    """Neighbour entry of particle b seen through image ``code`` (reflection bits 0-2, upper-plane bits 3-5)."""
    return b | (code << CODE_SHIFT)


@wp.func
def neighbour_index(entry: wp.int32) -> wp.int32:
    """Particle index of a neighbour entry."""
    return entry & INDEX_MASK


@wp.func
def image_signs(entry: wp.int32) -> wp.vec3d:
    """Reflection signs s (+1 or -1 per axis) of a neighbour entry."""
    return reflection_signs(code_reflections(entry >> CODE_SHIFT))


@wp.func
def image_upper(entry: wp.int32) -> wp.int32:
    """Bitmask of the axes whose upper plane the entry's image crosses (none for a die image: bit 29 is its die)."""
    if is_die_image(entry):
        return 0
    return code_upper(entry >> CODE_SHIFT)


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
def image_point(entry: wp.int32, a: wp.int32, x: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Position [m] of the image of x (the position of the entry's particle) in particle a's list."""
    c = plane_value(image_upper(entry), planes.offset, planes.offset_hi)
    y = reflect_point(image_signs(entry), x, c)
    if is_die_image(entry):
        k = die_image_slot(entry)
        y = reflect_across(y, planes.die_point[a, k], planes.die_normal[a, k])
    return y


@wp.func
def image_velocity(entry: wp.int32, a: wp.int32, v: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Velocity [m/s] of the image: s (.) v + (1 - s) (.) 2 w, w the velocities of the planes crossed (then
    R_a (u - w) + w across the ghost mesh die of a moving at w)."""
    w = plane_value(image_upper(entry), planes.velocity, planes.velocity_hi)
    u = reflect_point(image_signs(entry), v, w)  # s v + (1 - s) w: -v + 2 w on a reflected axis
    if is_die_image(entry):
        k = die_image_slot(entry)
        u = reflect_across(u, mesh_die_velocity(planes, k), planes.die_normal[a, k])
    return u


@wp.func
def image_vector(entry: wp.int32, a: wp.int32, g: wp.vec3d, planes: MirrorPlanes) -> wp.vec3d:
    """Reflected vector (gradients, normals: no plane velocity): R_a S g."""
    y = wp.cw_mul(image_signs(entry), g)
    if is_die_image(entry):
        n = planes.die_normal[a, die_image_slot(entry)]
        y = y - wp.float64(2.0) * wp.dot(y, n) * n
    return y


@wp.func
def image_tensor(entry: wp.int32, a: wp.int32, A: wp.mat33d, planes: MirrorPlanes) -> wp.mat33d:
    """Reflected tensor R_a S A S R_a, S = diag(s) (R_a = I without a ghost mesh die)."""
    s = image_signs(entry)
    B = wp.cw_mul(A, wp.outer(s, s))
    if is_die_image(entry):
        R = householder(planes.die_normal[a, die_image_slot(entry)])
        B = R * B * R
    return B
