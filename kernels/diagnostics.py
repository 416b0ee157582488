"""Per-particle diagnostics: health check, energies, output fields."""

import warp as wp

from warp_sph.kernels.constitutive import MaterialParams, stored_energy_density, volumetric_pressure
from warp_sph.kernels.tensor import deviator, frobenius

wp.set_module_options({"enable_backward": False})


@wp.kernel
def check_health(
    x: wp.array(dtype=wp.vec3d),
    v: wp.array(dtype=wp.vec3d),
    F: wp.array(dtype=wp.mat33d),
    J: wp.array(dtype=wp.float64),
    f_n: wp.array(dtype=wp.mat33d),
    j_n: wp.array(dtype=wp.float64),
    first_bad: wp.array(dtype=wp.int32),
):
    """first_bad[0] = lowest index with NaN/Inf in x, v, F, J, or J <= 0, or det F <= 0 (at t_n)."""
    a = wp.tid()
    Fa = f_n[a] * F[a]
    Ja = j_n[a] * J[a]
    ok = wp.isfinite(x[a]) and wp.isfinite(v[a]) and wp.isfinite(Fa) and wp.isfinite(Ja)
    if ok:
        ok = Ja > wp.float64(0.0) and wp.determinant(Fa) > wp.float64(0.0)
    if not ok:
        wp.atomic_min(first_bad, 0, a)


@wp.kernel
def particle_energies(
    m: MaterialParams,
    mass: wp.array(dtype=wp.float64),
    V0: wp.array(dtype=wp.float64),
    v: wp.array(dtype=wp.vec3d),
    J: wp.array(dtype=wp.float64),
    j_n: wp.array(dtype=wp.float64),
    bbar_e: wp.array(dtype=wp.mat33d),
    kinetic: wp.array(dtype=wp.float64),
    stored: wp.array(dtype=wp.float64),
):
    """Kinetic 1/2 m |v|^2 and stored elastic V0 W(J, bbar_e) energies [J] at t_n."""
    a = wp.tid()
    kinetic[a] = wp.float64(0.5) * mass[a] * wp.dot(v[a], v[a])
    stored[a] = V0[a] * stored_energy_density(j_n[a] * J[a], bbar_e[a], m)


@wp.kernel
def output_fields(
    m: MaterialParams,
    J: wp.array(dtype=wp.float64),
    j_n: wp.array(dtype=wp.float64),
    bbar_e: wp.array(dtype=wp.mat33d),
    pressure: wp.array(dtype=wp.float64),
    von_mises: wp.array(dtype=wp.float64),
):
    """Pressure -tr(sigma)/3 [Pa] (positive in compression) and von Mises stress [Pa] at t_n."""
    a = wp.tid()
    Ja = j_n[a] * J[a]
    pressure[a] = -volumetric_pressure(Ja, m)
    von_mises[a] = wp.sqrt(wp.float64(1.5)) * frobenius(m.G * deviator(bbar_e[a])) / Ja
