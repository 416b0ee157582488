"""Warp kernels of warp-sph, one module per piece of the method (METHOD.md).

- :mod:`warp_sph.kernels.sph` -- Wendland C2 kernel and its gradient (§1)
- :mod:`warp_sph.kernels.tensor` -- small tensor algebra (tensor cross product, deviator)
- :mod:`warp_sph.kernels.neighbours` -- hash-grid neighbour lists of fixed capacity (§1)
- :mod:`warp_sph.kernels.correction` -- Bonet--Lok correction matrices L_a and the CFL distance (§1, §4)
- :mod:`warp_sph.kernels.gradients` -- corrected gradients of v and p (P-17, P-19)
- :mod:`warp_sph.kernels.fluxes` -- central fluxes and upwind dissipation D^p, D^j (P-18..26, §3)
- :mod:`warp_sph.kernels.constitutive` -- neo-Hookean stress and J2 return mapping (§5)
- :mod:`warp_sph.kernels.integrate` -- SSP-RK3 stage update, constraints, commit of the step (§4, §6)
- :mod:`warp_sph.kernels.reduce` -- deterministic chunked reductions (no float atomics), the permutation of rows
"""
