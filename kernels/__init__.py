"""Warp kernels of warp-sph, one module per piece of the method (METHOD.md).

- :mod:`kernels.sph` -- Wendland C2 kernel and its gradient (§1)
- :mod:`kernels.tensor` -- small tensor algebra (tensor cross product, deviator)
- :mod:`kernels.neighbours` -- hash-grid neighbour lists of fixed capacity (§1)
- :mod:`kernels.correction` -- Bonet--Lok correction matrices L_a and the CFL distance (§1, §4)
- :mod:`kernels.gradients` -- corrected gradients of v and p (P-17, P-19)
- :mod:`kernels.fluxes` -- central fluxes and upwind dissipation D^p, D^j (P-18..26, §3)
- :mod:`kernels.constitutive` -- neo-Hookean stress and J2 return mapping (§5)
- :mod:`kernels.integrate` -- SSP-RK3 stage update, constraints, commit of the step (§4, §6)
- :mod:`kernels.reduce` -- deterministic chunked reductions (no float atomics), the permutation of particle rows
"""
