"""Kinematic Coulomb contact of particles against rigid dies (METHOD.md §6).

A die is given by its signed distance phi (positive on the workpiece side) and its outward
normal n = grad phi. For a particle with phi < gap (gap = dx/2) the normal approach of the
relative velocity is removed (impulse -m (v_rel . n) n), the tangential relative velocity is
stopped up to Coulomb's cap mu |normal impulse| (mu = 0: frictionless; mu = inf: sticking, the
relative sliding removed whenever the particle is in contact), and the
position is projected back to phi = gap. This is the infinite-impedance limit of the Riemann
contact of Runcie et al. (2022). The force on the die is minus the impulses over the stage time
step, weighted with the stage's share of the full step.
"""

import warp as wp

from kernels.constitutive import MaterialParams, yield_stress

wp.set_module_options({"enable_backward": False})

STICKING = wp.constant(wp.float64(1.0e299))  # mu at or above this: sticking (mu = inf)
CONTACT_TOL = wp.constant(wp.float64(1.0 + 1.0e-6))


@wp.struct
class PlaneDie:
    """A flat die: a point on its face [m], its unit normal into the workpiece, its velocity [m/s],
    Coulomb mu [-] and Tresca friction factor m [-] (0: none)."""

    point: wp.vec3d
    normal: wp.vec3d
    velocity: wp.vec3d
    mu: wp.float64
    friction_factor: wp.float64


@wp.func
def contact_response(
    v: wp.vec3d, x: wp.vec3d, phi: wp.float64, n: wp.vec3d, v_die: wp.vec3d, mu: wp.float64, gap: wp.float64
):
    """(velocity, position, velocity change) after kinematic Coulomb contact.

    A particle is in contact while phi < gap (1 + 1e-6): one projected onto phi = gap on the last
    stage stays in contact despite round-off.
    """
    if phi >= gap * CONTACT_TOL:
        return v, x, wp.vec3d()
    v_rel = v - v_die
    vn = wp.dot(v_rel, n)
    vt = v_rel - vn * n
    dv = wp.vec3d()
    if mu >= STICKING:
        dv = -vt  # sticking: no relative sliding while in contact
    if vn < wp.float64(0.0):
        dv = dv - vn * n
        if mu < STICKING:
            vt_norm = wp.length(vt)
            cap = mu * (-vn)
            if vt_norm <= cap:
                dv = dv - vt
            elif vt_norm > wp.float64(0.0):
                dv = dv - (cap / vt_norm) * vt
    return v + dv, x + wp.max(gap - phi, wp.float64(0.0)) * n, dv


@wp.func
def tresca_friction(v_rel: wp.vec3d, dv: wp.vec3d, n: wp.vec3d, cap: wp.float64) -> wp.vec3d:
    """Velocity change with the tangential part replaced by Tresca's: sliding stopped up to cap [m/s]."""
    dv_n = wp.dot(dv, n) * n
    vt = v_rel - wp.dot(v_rel, n) * n
    vt_norm = wp.length(vt)
    if vt_norm <= cap:
        return dv_n - vt
    return dv_n - (cap / vt_norm) * vt


@wp.kernel
def tresca_capacity(
    m_factor: wp.float64,
    bdt: wp.float64,
    mat: MaterialParams,
    mass: wp.array(dtype=wp.float64),
    V: wp.array(dtype=wp.float64),
    e_p: wp.array(dtype=wp.float64),
    cap: wp.array(dtype=wp.float64),
):
    """cap_a = m k(e_a) / sqrt(3) * V_a^(2/3) * B dt / m_a: the Tresca limit on the sliding velocity change [m/s]."""
    a = wp.tid()
    k = yield_stress(e_p[a], mat) / wp.sqrt(wp.float64(3.0))
    cap[a] = m_factor * k * wp.pow(V[a], wp.float64(2.0) / wp.float64(3.0)) * bdt / mass[a]


@wp.kernel
def plane_die_contact(
    die: PlaneDie,
    gap: wp.float64,
    weight_over_bdt: wp.float64,
    mass: wp.array(dtype=wp.float64),
    tresca_cap: wp.array(dtype=wp.float64),
    v: wp.array(dtype=wp.vec3d),
    x: wp.array(dtype=wp.vec3d),
    die_force: wp.array(dtype=wp.vec3d),
):
    """Contact with a flat die; die_force[a] accumulates the force of particle a on the die [N].

    ``tresca_cap[a]`` is the largest tangential velocity change the Tresca shear stress m k can
    give particle a in this stage, m k A_a B dt / m_a [m/s] (used when the die's factor m > 0).
    """
    a = wp.tid()
    xa = x[a]
    phi = wp.dot(xa - die.point, die.normal)
    v_new, x_new, dv = contact_response(v[a], xa, phi, die.normal, die.velocity, die.mu, gap)
    if phi < gap * CONTACT_TOL:
        if die.friction_factor > wp.float64(0.0):
            dv = tresca_friction(v[a] - die.velocity, dv, die.normal, tresca_cap[a])
            v_new = v[a] + dv
        v[a] = v_new
        x[a] = x_new
        die_force[a] = die_force[a] - (weight_over_bdt * mass[a]) * dv
