"""Three-stage SSP Runge--Kutta (P-27..29) with constraints, and the commit of a step (METHOD.md §4, §6).

Each stage computes u_new = A u^n + B (u + dt R(u)) for u = {v, x, f, h, j} (f^n = h^n = I,
j^n = 1), then enforces the kinematic constraints on the new velocity and position:
symmetry planes (x.n = offset, v.n = 0) and prescribed velocity components. The force each
constraint exerts, m (v_new - v_free) / (B dt), is accumulated with the stage's weight W in the
full step (1/6, 1/6, 2/3), so ``reaction`` holds the step-averaged constraint force [N].
"""

import warp as wp

from warp_sph.kernels.constitutive import MaterialParams, radial_return, trial_isochoric_left_cauchy_green, yield_stress
from warp_sph.kernels.tensor import identity3

wp.set_module_options({"enable_backward": False})


@wp.struct
class StageCoefficients:
    """u_new = A u^n + B (u + dt R(u)); W is this stage's weight in the full step."""

    A: wp.float64
    B: wp.float64
    W: wp.float64


@wp.struct
class Constraints:
    """Kinematic constraints: per-particle plane bitmask and prescribed-velocity group (-1 none).

    The prescribed velocity of particle a in group g is group_velocity[g] (uniform, updated each
    stage) + particle_velocity[a] (constant per particle) [m/s].
    """

    plane_mask: wp.array(dtype=wp.int32)
    plane_normal: wp.array(dtype=wp.vec3d)
    plane_offset: wp.array(dtype=wp.float64)
    n_planes: wp.int32
    group: wp.array(dtype=wp.int32)
    group_velocity: wp.array(dtype=wp.vec3d)
    group_components: wp.array(dtype=wp.int32)
    particle_velocity: wp.array(dtype=wp.vec3d)


@wp.func
def enforce_constraints(a: wp.int32, v: wp.vec3d, x: wp.vec3d, c: Constraints):
    """Velocity and position after symmetry planes and prescribed velocities."""
    mask = c.plane_mask[a]
    if mask != 0:
        for k in range(c.n_planes):
            if (mask >> k) & 1 != 0:
                n = c.plane_normal[k]
                v = v - wp.dot(v, n) * n
                x = x - (wp.dot(x, n) - c.plane_offset[k]) * n
    g = c.group[a]
    if g >= 0:
        comps = c.group_components[g]
        vg = c.group_velocity[g] + c.particle_velocity[a]
        for i in range(3):
            if (comps >> i) & 1 != 0:
                v[i] = vg[i]
    return v, x


@wp.kernel
def rk_stage_update(
    coef: StageCoefficients,
    dt: wp.array(dtype=wp.float64),
    mass: wp.array(dtype=wp.float64),
    v_n: wp.array(dtype=wp.vec3d),
    x_n: wp.array(dtype=wp.vec3d),
    f_n: wp.array(dtype=wp.mat33d),
    h_n: wp.array(dtype=wp.mat33d),
    j_n: wp.array(dtype=wp.float64),
    force: wp.array(dtype=wp.vec3d),
    grad_v: wp.array(dtype=wp.mat33d),
    dh_dt: wp.array(dtype=wp.mat33d),
    dj_dt: wp.array(dtype=wp.float64),
    dissipation_rate: wp.array(dtype=wp.float64),
    constraints: Constraints,
    v: wp.array(dtype=wp.vec3d),
    x: wp.array(dtype=wp.vec3d),
    f: wp.array(dtype=wp.mat33d),
    h: wp.array(dtype=wp.mat33d),
    j: wp.array(dtype=wp.float64),
    reaction: wp.array(dtype=wp.vec3d),
    boundary_work: wp.array(dtype=wp.float64),
    numerical_dissipation: wp.array(dtype=wp.float64),
):
    """One SSP-RK3 stage for particle a, in place (each thread owns its particle).

    Energy ledger, with the stage weight W: the work of the constraint force on the particle,
    m (v_new - v_free) / (B dt) . v_new W dt [J], and the upwind dissipation, rate W dt [J]."""
    a = wp.tid()
    A = coef.A
    B = coef.B
    step = dt[0]
    v_free = A * v_n[a] + B * (v[a] + step * force[a] / mass[a])
    x_free = A * x_n[a] + B * (x[a] + step * v[a])
    f[a] = A * f_n[a] + B * (f[a] + step * grad_v[a])
    h[a] = A * h_n[a] + B * (h[a] + step * dh_dt[a])
    j[a] = A * j_n[a] + B * (j[a] + step * dj_dt[a])
    v_new, x_new = enforce_constraints(a, v_free, x_free, constraints)
    v[a] = v_new
    x[a] = x_new
    reaction[a] = reaction[a] + (coef.W * mass[a] / (B * step)) * (v_new - v_free)
    boundary_work[a] = boundary_work[a] + (coef.W * mass[a] / B) * wp.dot(v_new - v_free, v_new)
    numerical_dissipation[a] = numerical_dissipation[a] + coef.W * step * dissipation_rate[a]


@wp.kernel
def commit_step(
    m: MaterialParams,
    V0: wp.array(dtype=wp.float64),
    x: wp.array(dtype=wp.vec3d),
    v: wp.array(dtype=wp.vec3d),
    f: wp.array(dtype=wp.mat33d),
    h: wp.array(dtype=wp.mat33d),
    j: wp.array(dtype=wp.float64),
    x_n: wp.array(dtype=wp.vec3d),
    v_n: wp.array(dtype=wp.vec3d),
    f_n: wp.array(dtype=wp.mat33d),
    h_n: wp.array(dtype=wp.mat33d),
    j_n: wp.array(dtype=wp.float64),
    bbar_e: wp.array(dtype=wp.mat33d),
    e_p: wp.array(dtype=wp.float64),
    plastic_work: wp.array(dtype=wp.float64),
):
    """End of step: history from u^{n+1} (increment f f_n^-1, METHOD.md §5), and u^{n+1} becomes u^n.

    The plastic work V0 int tau : d^p = V0 int k(e) de [J] grows by the trapezoidal rule.
    """
    a = wp.tid()
    fa = f[a]
    s, bbar, e = radial_return(trial_isochoric_left_cauchy_green(fa * wp.inverse(f_n[a]), bbar_e[a]), e_p[a], m)
    e_n = e_p[a]
    if e > e_n:
        k_mid = wp.float64(0.5) * (yield_stress(e_n, m) + yield_stress(e, m))
        plastic_work[a] = plastic_work[a] + V0[a] * k_mid * (e - e_n)
    bbar_e[a] = bbar
    e_p[a] = e
    x_n[a] = x[a]
    v_n[a] = v[a]
    f_n[a] = fa
    h_n[a] = h[a]
    j_n[a] = j[a]


@wp.kernel
def update_reference(
    V0: wp.array(dtype=wp.float64),
    X: wp.array(dtype=wp.vec3d),
    x_n: wp.array(dtype=wp.vec3d),
    F: wp.array(dtype=wp.mat33d),
    H: wp.array(dtype=wp.mat33d),
    J: wp.array(dtype=wp.float64),
    V: wp.array(dtype=wp.float64),
    f: wp.array(dtype=wp.mat33d),
    h: wp.array(dtype=wp.mat33d),
    j: wp.array(dtype=wp.float64),
    f_n: wp.array(dtype=wp.mat33d),
    h_n: wp.array(dtype=wp.mat33d),
    j_n: wp.array(dtype=wp.float64),
):
    """New reference = the configuration at t_n: F = f F, H = h H, J = j J (P-10), V = J V0, X = x_n,
    and the incremental maps back to f = h = I, j = 1."""
    a = wp.tid()
    F[a] = f_n[a] * F[a]
    H[a] = h_n[a] * H[a]
    Jn = j_n[a] * J[a]
    J[a] = Jn
    V[a] = Jn * V0[a]
    X[a] = x_n[a]
    f[a] = identity3()
    h[a] = identity3()
    j[a] = wp.float64(1.0)
    f_n[a] = identity3()
    h_n[a] = identity3()
    j_n[a] = wp.float64(1.0)
