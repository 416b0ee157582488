"""Neighbour records: what the stage's neighbour passes gather from each neighbour b, packed into one struct.

The gradient pass (P-17, P-19) and the flux pass (P-18..26) read, for each of ~80 neighbours of each
particle, nine per-particle quantities. Kept in nine arrays those gathers touch about 16 of the device's
32-byte memory sectors per neighbour (a float64 alone costs a full sector; a vec3d straddles two in half of
the rows); packed, after the pass that produced them, into two records of 64 and 256 bytes they touch 10:
the passes are bound by where their gathers land, not by their flops (docs/PERFORMANCE.md). The records are
copies: the same numbers in the same arithmetic, so the step is the same to the bit.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.struct
class Site:
    """Neighbour b as both passes see it (64 B): reference position X [m], volume V [m^3], stage velocity v
    [m/s], pressure p [Pa]."""

    X: wp.vec3d
    V: wp.float64
    v: wp.vec3d
    p: wp.float64


@wp.struct
class FluxSite:
    """What the flux pass gathers besides the site (256 B): correction matrix L [-], corrected stress PL [Pa],
    velocity gradient grad_v [1/s], pressure gradient grad_p [Pa/m], volume map J_n at t_n [-]; ``pad`` [-]
    rounds the record to eight sectors (never read)."""

    L: wp.mat33d
    PL: wp.mat33d
    grad_v: wp.mat33d
    grad_p: wp.vec3d
    J_n: wp.float64
    pad: wp.float64


@wp.kernel
def pack_sites(
    X: wp.array(dtype=wp.vec3d),
    V: wp.array(dtype=wp.float64),
    v: wp.array(dtype=wp.vec3d),
    p: wp.array(dtype=wp.float64),
    sites: wp.array(dtype=Site),
):
    """sites[a] = (X_a, V_a, v_a, p_a), after the stress pass of a stage."""
    a = wp.tid()
    s = Site()
    s.X = X[a]
    s.V = V[a]
    s.v = v[a]
    s.p = p[a]
    sites[a] = s


@wp.kernel
def pack_flux_sites(
    L: wp.array(dtype=wp.mat33d),
    PL: wp.array(dtype=wp.mat33d),
    grad_v: wp.array(dtype=wp.mat33d),
    grad_p: wp.array(dtype=wp.vec3d),
    J_n: wp.array(dtype=wp.float64),
    flux_sites: wp.array(dtype=FluxSite),
):
    """flux_sites[a] = (L_a, P_a L_a, grad v_a, grad p_a, J_n,a), after the gradient pass of a stage."""
    a = wp.tid()
    s = FluxSite()
    s.L = L[a]
    s.PL = PL[a]
    s.grad_v = grad_v[a]
    s.grad_p = grad_p[a]
    s.J_n = J_n[a]
    s.pad = wp.float64(0.0)
    flux_sites[a] = s
