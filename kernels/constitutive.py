"""Simo's neo-Hookean J2 model (METHOD.md §5, P-34..40), evaluated per particle.

W = 1/2 G (tr bbar_e - 3) + 1/2 K [1/2 (J^2 - 1) - ln J],  p = K (J^2 - 1) / (2J),
s = G dev bbar_e,  tau = J p I + s. The evolved volume map J = j J_n drives the pressure, the
isochoric part of f the deviator (mixed split, METHOD.md §2). The elastic trial state comes from
the history frozen at t_n; the return map is the radial return with Newton iterations on the
hardening law k(e) = tau0 + H e + (tinf - tau0)(1 - exp(-delta e)) (P-40).
"""

import warp as wp

from warp_sph.kernels.particles import Particles, rows
from warp_sph.kernels.tensor import deviator, frobenius, identity3

wp.set_module_options({"enable_backward": False})

SQRT_2_3 = wp.constant(wp.float64(0.816496580927726))


@wp.struct
class MaterialParams:
    """Constants of the model [Pa] (delta dimensionless); plastic = 0 is purely elastic."""

    K: wp.float64
    G: wp.float64
    tau0: wp.float64
    H: wp.float64
    tinf: wp.float64
    delta: wp.float64
    plastic: wp.int32


@wp.func
def yield_stress(e: wp.float64, m: MaterialParams) -> wp.float64:
    """k(e) = tau0 + H e + (tinf - tau0)(1 - exp(-delta e))  [Pa] (P-40)."""
    return m.tau0 + m.H * e + (m.tinf - m.tau0) * (wp.float64(1.0) - wp.exp(-m.delta * e))


@wp.func
def hardening_slope(e: wp.float64, m: MaterialParams) -> wp.float64:
    """k'(e) = H + (tinf - tau0) delta exp(-delta e)  [Pa]."""
    return m.H + (m.tinf - m.tau0) * m.delta * wp.exp(-m.delta * e)


@wp.func
def radial_return(bbar_tr: wp.mat33d, e_n: wp.float64, m: MaterialParams):
    """Return map of the trial state: (deviatoric Kirchhoff s [Pa], bbar_e, e).

    bbar_e is rescaled to det = 1 (plastic flow is isochoric); s is the returned deviator, which
    lies on the yield surface to the Newton tolerance 1e-10 tau0.
    """
    s_tr = m.G * deviator(bbar_tr)
    norm_tr = frobenius(s_tr)
    if m.plastic == 0:
        return s_tr, bbar_tr, e_n
    f_tr = norm_tr - SQRT_2_3 * yield_stress(e_n, m)
    if f_tr <= wp.float64(0.0):
        return s_tr, bbar_tr, e_n
    ibar = wp.trace(bbar_tr) / wp.float64(3.0)
    mubar = m.G * ibar
    two_thirds = wp.float64(2.0) / wp.float64(3.0)
    dg = f_tr / (wp.float64(2.0) * mubar + two_thirds * hardening_slope(e_n, m))
    tol = wp.float64(1.0e-10) * m.tau0
    for _it in range(50):
        e = e_n + SQRT_2_3 * dg
        g = norm_tr - wp.float64(2.0) * mubar * dg - SQRT_2_3 * yield_stress(e, m)
        if wp.abs(g) < tol:
            break
        dg += g / (wp.float64(2.0) * mubar + two_thirds * hardening_slope(e, m))
    s = (wp.float64(1.0) - wp.float64(2.0) * mubar * dg / norm_tr) * s_tr
    bbar = s / m.G + ibar * identity3()
    bbar = wp.pow(wp.determinant(bbar), -wp.float64(1.0) / wp.float64(3.0)) * bbar
    return s, bbar, e_n + SQRT_2_3 * dg


@wp.func
def trial_isochoric_left_cauchy_green(f: wp.mat33d, bbar_n: wp.mat33d) -> wp.mat33d:
    """bbar_tr = fbar bbar_e,n fbar^T with fbar = det(f)^(-1/3) f."""
    fbar = wp.pow(wp.determinant(f), -wp.float64(1.0) / wp.float64(3.0)) * f
    return fbar * bbar_n * wp.transpose(fbar)


@wp.func
def volumetric_pressure(J: wp.float64, m: MaterialParams) -> wp.float64:
    """p = K (J^2 - 1) / (2J)  [Pa], positive in tension (P-37)."""
    return m.K * (J * J - wp.float64(1.0)) / (wp.float64(2.0) * J)


@wp.func
def stored_energy_density(J: wp.float64, bbar: wp.mat33d, m: MaterialParams) -> wp.float64:
    """W [J/m^3 of the initial configuration] (P-34)."""
    return wp.float64(0.5) * m.G * (wp.trace(bbar) - wp.float64(3.0)) + wp.float64(0.5) * m.K * (
        wp.float64(0.5) * (J * J - wp.float64(1.0)) - wp.log(J)
    )


@wp.func
def kirchhoff_update(f: wp.mat33d, J: wp.float64, bbar_n: wp.mat33d, e_n: wp.float64, m: MaterialParams):
    """Kirchhoff stress tau [Pa], bbar_e and e after the increment f, at volume map J (§5 steps 1-5)."""
    s, bbar, e = radial_return(trial_isochoric_left_cauchy_green(f, bbar_n), e_n, m)
    tau = (J * volumetric_pressure(J, m)) * identity3() + s
    return tau, bbar, e


@wp.kernel
def material_point_update(
    f: wp.array(dtype=wp.mat33d),
    J: wp.array(dtype=wp.float64),
    bbar_e: wp.array(dtype=wp.mat33d),
    e_p: wp.array(dtype=wp.float64),
    m: MaterialParams,
    tau: wp.array(dtype=wp.mat33d),
):
    """Material points driven by increments f and volume maps J: tau [Pa]; bbar_e, e_p updated in place."""
    i = wp.tid()
    t, bbar, e = kirchhoff_update(f[i], J[i], bbar_e[i], e_p[i], m)
    tau[i] = t
    bbar_e[i] = bbar
    e_p[i] = e


@wp.kernel
def piola_stress(
    ps: Particles,
    m: MaterialParams,
):
    """Stage stress: first Piola P = (tau / J_n) f^-T w.r.t. the reference [Pa], P L_a [Pa] (L_a the correction
    matrix: the flux pass gathers it once per neighbour), and p [Pa].

    The trial state comes from the history at t_n and the increment f f_n^-1 over the step.
    """
    a = wp.tid()
    fa = ps.f[a]
    J = ps.j[a] * ps.J[a]
    tau, bbar, e = kirchhoff_update(fa * wp.inverse(ps.f_n[a]), J, ps.bbar_e[a], ps.e_p[a], m)
    Pa = (tau / ps.J[a]) * wp.transpose(wp.inverse(fa))
    ps.P[a] = Pa
    ps.PL[a] = Pa * ps.L[a]
    ps.p[a] = volumetric_pressure(J, m)


def eval_piola_stress(ps: Particles, mat: MaterialParams) -> None:
    """First Piola stress P [Pa], the corrected stress P L [Pa] and the pressure p [Pa] of every particle, from the
    history frozen at t_n and the stage's f, j (METHOD.md §5)."""
    wp.launch(piola_stress, dim=rows(ps), inputs=[ps, mat])
