"""Right-hand sides of the conservation laws (P-18..26, METHOD.md §2-3), one neighbour pass.

With gw = grad w_b(X_a) and the pair vectors of P-22 kept implicit,
- central momentum flux:  sum_b V_a V_b (P_a L_a + P_b L_b) gw   (equal and opposite pairs)
- upwind momentum term:   D^p_ab = S^p_ab (v^R - v^L),
  S^p_ab = 1/2 rho_ave |g_skew| [c_p n (x) n + c_s (I - n (x) n)],  g_skew = V_a V_b (L_a + L_b) gw
- volume map:             V_a dj/dt = h_a : V_a (grad v)_a + sum_b S^j_ab (p^R - p^L),
  S^j_ab = |g_skew| / (2 rho_ave c_p)   (Runcie et al. 2022, Eq. 64; METHOD.md §3 decision)
- area map (P-20):        dh/dt = f_a x (grad v)_a
with linear reconstruction U^L = U_a + 1/2 (grad U)_a (X_b - X_a), U^R = U_b - 1/2 (grad U)_b (X_b - X_a).
"""

import functools
from typing import Any

import warp as wp

from warp_sph.kernels.kernel_stretch import pair_metric, stretched_kernel_grad
from warp_sph.kernels.mirror import (
    MirrorPlanes,
    die_crossing,
    die_velocity,
    image_point,
    image_tensor,
    image_vector,
    image_velocity,
    neighbour_index,
)
from warp_sph.kernels.neighbour_list import NeighbourList
from warp_sph.kernels.particles import Particles, rows
from warp_sph.kernels.sph import wendland_c2, wendland_c2_grad
from warp_sph.kernels.tensor import tensor_cross

wp.set_module_options({"enable_backward": False})


@wp.struct
class WaveSpeeds:
    """Elastic wave speeds [m/s] and reference density [kg/m^3] of the upwind terms."""

    rho0: wp.float64
    cp: wp.float64
    cs: wp.float64


@wp.struct
class Stabilisation:
    """Switches of the upwind terms (1 on, 0 off), the reconstruction order (1 linear, 0 constant) and the artificial
    stress (on/off, its exponent, the kernel at the lattice spacing)."""

    momentum: wp.int32
    volume: wp.int32
    linear: wp.float64
    artificial: wp.int32  # the artificial stress of kernels/artificial_stress.py (1 on)
    exponent: wp.float64  # its exponent n on phi_ab = W(r_ab) / W(dx) [-]
    inv_w_dx: wp.float64  # 1 / W(dx) [m^3]


@wp.struct
class NeighbourRecord:
    """What the flux pass reads of a neighbour b, packed into one record per particle once a stage (so that one
    neighbour is one contiguous read instead of nine arrays'): reference position X [m], volume V [m^3], volume map J
    [-], pressure p [Pa], velocity v [m/s], grad p [Pa/m], correction matrix L [-], P L [Pa] and grad v [1/s]."""

    X: wp.vec3d
    V: wp.float64
    J: wp.float64
    p: wp.float64
    v: wp.vec3d
    grad_p: wp.vec3d
    L: wp.mat33d
    PL: wp.mat33d
    grad_v: wp.mat33d


@wp.struct
class CompactNeighbourRecord:
    """:class:`NeighbourRecord` with every field but the reference position in float32 (168 bytes instead of
    312): SolverSettings.compact_records. The sums, the state and the integration stay float64."""

    X: wp.vec3d
    V: wp.float32
    J: wp.float32
    p: wp.float32
    v: wp.vec3f
    grad_p: wp.vec3f
    L: wp.mat33f
    PL: wp.mat33f
    grad_v: wp.mat33f


@wp.kernel
def pack_neighbour_records(ps: Particles, records: wp.array(dtype=Any)):
    """Record a of the stage (after the stress and gradient passes), in the record type's precision."""
    a = wp.tid()
    r = records[a]
    r.X = ps.X[a]
    r.V = type(r.V)(ps.V[a])
    r.J = type(r.J)(ps.J[a])
    r.p = type(r.p)(ps.p[a])
    r.v = type(r.v)(ps.v[a])
    r.grad_p = type(r.grad_p)(ps.grad_p[a])
    r.L = type(r.L)(ps.L[a])
    r.PL = type(r.PL)(ps.PL[a])
    r.grad_v = type(r.grad_v)(ps.grad_v[a])
    records[a] = r


@wp.func
def momentum_dissipation(
    gs_norm: wp.float64, rho_ave: wp.float64, n: wp.vec3d, jump: wp.vec3d, waves: WaveSpeeds
) -> wp.vec3d:
    """D^p_ab = 1/2 rho_ave |g_skew| [c_p (n.dv) n + c_s (dv - (n.dv) n)]  [N]."""
    normal = wp.dot(n, jump) * n
    return (wp.float64(0.5) * rho_ave * gs_norm) * (waves.cp * normal + waves.cs * (jump - normal))


@wp.func
def pair_sum(
    Va: wp.float64,
    Vb: wp.float64,
    Wa: wp.float64,
    Wb: wp.float64,
    A: wp.mat33d,
    B: wp.mat33d,
    gw: wp.vec3d,
    graded: wp.int32,
) -> wp.vec3d:
    """(V_a W_b A + W_a V_b B) gw [m^2 x units of A]: V the volumes, W the kernel volumes (W = V on a uniform lattice,
    where it is V_a V_b (A + B) gw, the pair form of P-22). On a graded lattice the weights that make the corrected
    sums exact are the kernel volumes, and this mix keeps the flux the exact adjoint of the gradient (energy) and a
    constant stress force-free inside the body (tests/test_kernel_correction.py)."""
    if graded == 0:
        return (Va * Vb) * ((A + B) * gw)
    return (Va * Wb) * (A * gw) + (Wa * Vb) * (B * gw)


@wp.struct
class FluxSums:
    """Particle a's sums over (a share of) its neighbours in the flux pass: central, upwind and artificial-stress force
    [N], the upwind volume rate sum S^j (p^R - p^L) [m^3/s], the force of the lower and upper die's images [N] and
    their power [W]."""

    central: wp.vec3d
    upwind: wp.vec3d
    artificial: wp.vec3d
    volume: wp.float64
    ghost_lo: wp.vec3d
    ghost_hi: wp.vec3d
    ghost_power: wp.float64


@wp.func
def add_flux_sums(s: FluxSums, t: FluxSums) -> FluxSums:
    """Field by field s + t (two lanes' shares of one particle's neighbours)."""
    r = FluxSums()
    r.central = s.central + t.central
    r.upwind = s.upwind + t.upwind
    r.artificial = s.artificial + t.artificial
    r.volume = s.volume + t.volume
    r.ghost_lo = s.ghost_lo + t.ghost_lo
    r.ghost_hi = s.ghost_hi + t.ghost_hi
    r.ghost_power = s.ghost_power + t.ghost_power
    return r


@functools.cache
def flux_sum_lanes(
    momentum: bool, volume: bool, artificial: bool, ghosts: bool, graded: bool, stretched: bool = False
) -> wp.Kernel:
    """The flux pass's kernel for the terms a run has, compiled when first asked for: D^p (``momentum``), D^j
    (``volume``), the artificial stress, ghost dies (flat or mesh) and a graded lattice. One source, specialised:
    a term a run does not have costs it no registers (on a GPU the registers bound the pass, docs/PERFORMANCE.md
    §10), and a run with the term computes exactly what the general kernel did.

    The kernel: launched on (N, lanes) threads (one lane: one thread a particle), lane i sums the pair terms of
    P-18..26 (central flux, D^p, D^j, the ghost dies' share) of the neighbours i, i + lanes, ... of particle a in
    list order into partial[a, i]; :func:`conservation_rates` adds them. Both particles of a pair are read from the
    stage's ``records`` (:func:`pack_neighbour_records`), so that in compact records both sides are rounded alike
    (equal velocities give a zero jump). The kernel gradient gw is evaluated on the kernel coordinates K (X itself
    on a uniform lattice), the pair geometry (reconstruction, normal) on X; W are the kernel volumes of a graded
    lattice (on a uniform one W = V)."""
    upwind = momentum or volume
    code = 1 if graded else 0  # pair_sum's lattice switch

    @wp.kernel(module="unique", enable_backward=False)
    def flux_sum_lanes(
        ps: Particles,
        records: wp.array(dtype=Any),
        nl: NeighbourList,
        planes: MirrorPlanes,
        h_smooth: wp.float64,
        waves: WaveSpeeds,
        stab: Stabilisation,
        lanes: wp.int32,
        partial: wp.array2d(dtype=FluxSums),
    ):
        a, lane = wp.tid()
        ra = records[a]
        xa = ra.X
        Va = wp.float64(ra.V)
        Wa = ps.W[a]
        half_lin = wp.float64(0.5) * stab.linear
        s = FluxSums()
        for k in range(lane, nl.count[a], lanes):
            e = nl.entries[a, k]
            b = neighbour_index(e)
            rb = records[b]
            dX = image_point(e, a, rb.X, planes) - xa
            Vb = wp.float64(rb.V)
            dK = -dX  # the kernel on the kernel coordinates: on a uniform lattice they are X (no second load)
            Wb = Wa
            if wp.static(graded):
                dK = ps.K[a] - image_point(e, a, ps.K[b], planes)
                Wb = ps.W[b]
            gw = wendland_c2_grad(dK, h_smooth)
            if wp.static(stretched):  # the stretch-following kernel (kernels/kernel_stretch.py)
                T_ab = pair_metric(e, a, b, ps.T, planes)
                gw = stretched_kernel_grad(dK, T_ab, h_smooth)
                dK = T_ab * dK  # the kernel's argument, for the artificial stress's ratio
            pair = pair_sum(Va, Vb, Wa, Wb, wp.mat33d(ra.PL), image_tensor(e, a, wp.mat33d(rb.PL), planes), gw, code)
            s.central += pair
            pair_art = wp.vec3d()
            if wp.static(artificial):  # Monaghan's repulsion of pairs closing in under tension
                phi = wendland_c2(wp.length(dK), h_smooth) * stab.inv_w_dx
                RLb = image_tensor(e, a, ps.RL[b], planes)
                pair_art = wp.pow(phi, stab.exponent) * pair_sum(Va, Vb, Wa, Wb, ps.RL[a], RLb, gw, code)
                s.artificial += pair_art
            pair_up = wp.vec3d()
            if wp.static(upwind):
                La = wp.mat33d(ra.L)
                Lb = image_tensor(e, a, wp.mat33d(rb.L), planes)
                gs_norm = wp.float64(0.0)  # |g_skew|
                if wp.static(graded):
                    gs_norm = wp.length(pair_sum(Va, Vb, Wa, Wb, La, Lb, gw, code))
                else:
                    gs_norm = (Va * Vb) * wp.length((La + Lb) * gw)
                rho_ave = wp.float64(0.5) * (waves.rho0 / wp.float64(ra.J) + waves.rho0 / wp.float64(rb.J))
                if wp.static(momentum):
                    Gb = image_tensor(e, a, wp.mat33d(rb.grad_v), planes)
                    vb = image_velocity(e, a, wp.vec3d(rb.v), planes) - half_lin * (Gb * dX)
                    jump = vb - (wp.vec3d(ra.v) + half_lin * (wp.mat33d(ra.grad_v) * dX))
                    pair_up = momentum_dissipation(gs_norm, rho_ave, wp.normalize(dX), jump, waves)
                    s.upwind += pair_up
                if wp.static(volume):
                    pb = wp.float64(rb.p) - half_lin * wp.dot(image_vector(e, a, wp.vec3d(rb.grad_p), planes), dX)
                    jump_p = pb - (wp.float64(ra.p) + half_lin * wp.dot(wp.vec3d(ra.grad_p), dX))
                    s.volume += gs_norm / (wp.float64(2.0) * rho_ave * waves.cp) * jump_p
            if wp.static(ghosts):
                side = die_crossing(e, a, planes)
                if side == 2:
                    s.ghost_hi += pair + pair_up + pair_art
                    s.ghost_power += wp.dot(pair, die_velocity(e, a, planes))
                elif side == 1:
                    s.ghost_lo += pair + pair_up + pair_art
                    s.ghost_power += wp.dot(pair, die_velocity(e, a, planes))
        partial[a, lane] = s

    for record in (NeighbourRecord, CompactNeighbourRecord):
        wp.overload(flux_sum_lanes, {"records": wp.array(dtype=record)})
    return flux_sum_lanes


for _record in (NeighbourRecord, CompactNeighbourRecord):
    wp.overload(pack_neighbour_records, {"records": wp.array(dtype=_record)})


@wp.kernel
def conservation_rates(
    partial: wp.array2d(dtype=FluxSums),
    lanes: wp.int32,
    ps: Particles,
    ghost_force_lo: wp.array(dtype=wp.vec3d),
    ghost_force_hi: wp.array(dtype=wp.vec3d),
    ghost_power: wp.array(dtype=wp.float64),
):
    """The rates of particle a from its lanes' sums (added in lane order, fixed, so a run stays deterministic;
    one lane: its sums as they are): force on a [N] (central + D^p + artificial stress), its upwind part, dh/dt
    [1/s], dj/dt [1/s], and the rate [W] at which the stabilising terms take energy from particle a:
    -((D^p + A) . v_a) - p_a V_a (dj/dt)_upwind (A the artificial-stress force, zero when it is off; p_a = dU/dJ, so
    the last part is minus the rate of stored energy the D^j term causes); summed over the particles the upwind parts
    are sums of squared jumps, so non-negative.

    Ghost dies (flat: mirror planes flagged in ``planes.dies``; mesh: die images): ghost_force_lo/hi[a] the
    force [N] of the lower/upper die on a (the pair terms with images across it, central + upwind + artificial),
    ghost_power[a] the power [W] of the dies on a, central ghost force . die velocity (the upwind and artificial parts
    of the die's power are in the dissipation rate, which sums -(D + A) . v_a over the ghost pairs too)."""
    a = wp.tid()
    s = partial[a, 0]
    for i in range(1, lanes):
        s = add_flux_sums(s, partial[a, i])
    Ga = ps.grad_v[a]
    ghost_force_lo[a] = s.ghost_lo
    ghost_force_hi[a] = s.ghost_hi
    ghost_power[a] = s.ghost_power
    ps.force[a] = s.central + s.upwind + s.artificial
    ps.upwind_force[a] = s.upwind
    ps.dh_dt[a] = tensor_cross(ps.f[a], Ga)
    ps.dj_dt[a] = wp.ddot(ps.h[a], Ga) + s.volume / ps.V[a]
    ps.dissipation_rate[a] = -(wp.dot(s.upwind + s.artificial, ps.v[a]) + ps.p[a] * s.volume)


def eval_conservation_rates(
    ps: Particles,
    records: wp.array,
    graded: int,
    nl: NeighbourList,
    planes: MirrorPlanes,
    h: float,
    waves: WaveSpeeds,
    stab: Stabilisation,
    lanes: int,
    partial: wp.array,
    ghost_force_lo: wp.array,
    ghost_force_hi: wp.array,
    ghost_power: wp.array,
    stretched: bool = False,
) -> None:
    """Rates of P-18, P-20, P-21 with D^p, D^j: the stage's neighbour records packed into ``records``
    (:class:`NeighbourRecord` or :class:`CompactNeighbourRecord`, N), the pair terms on ``lanes`` threads per
    particle into ``partial`` (N, lanes), then force [N], dh/dt, dj/dt [1/s], the upwind dissipation rate [W] and
    the ghost dies' forces [N] and power [W] (h the smoothing length [m]; ``graded`` 1 on a graded lattice)."""
    n = rows(ps)
    wp.launch(pack_neighbour_records, dim=n, inputs=[ps, records])
    ghosts = planes.dies != 0 or planes.mesh_dies != 0  # flat ghost dies or ghost mesh dies
    kernel = flux_sum_lanes(bool(stab.momentum), bool(stab.volume), bool(stab.artificial), ghosts, graded != 0,
                            stretched)  # fmt: skip
    # a generic kernel: the scalars typed as its overloads declare them
    inputs = [ps, records, nl, planes, wp.float64(h), waves, stab, wp.int32(lanes), partial]
    wp.launch(kernel, dim=(n, lanes), inputs=inputs)
    wp.launch(conservation_rates, dim=n, inputs=[partial, lanes, ps, ghost_force_lo, ghost_force_hi, ghost_power])
