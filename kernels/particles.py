"""The particle arrays the kernels read and write, as one struct (METHOD.md §2; fields as in
:class:`warp_sph.state.ParticleState`, which builds it, plus the kernel coordinates of METHOD.md §1)."""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.struct
class Particles:
    """Per-particle arrays of length N [SI units]: committed at t_n, stage values, constants and stage scratch (see
    :class:`warp_sph.state.ParticleState`); ``K`` the kernel coordinates [m] and ``W`` the kernel volumes [m^3]
    (X and V themselves on a uniform lattice), ``stretch`` dX/dK per axis (one row on a uniform lattice), ``T_n`` the
    temperature at t_n [K] of a hot run (one row in an isothermal one: MaterialParams.temperature holds it), ``RL``
    the artificial stress times the correction matrix [Pa] (one unread row where it is off)."""

    X: wp.array(dtype=wp.vec3d)  # reference positions [m]
    x_n: wp.array(dtype=wp.vec3d)  # positions at t_n [m]
    x: wp.array(dtype=wp.vec3d)  # stage positions [m]
    v_n: wp.array(dtype=wp.vec3d)  # velocity at t_n [m/s]
    v: wp.array(dtype=wp.vec3d)  # stage velocity [m/s]
    F: wp.array(dtype=wp.mat33d)  # deformation gradient of the reference [-]
    H: wp.array(dtype=wp.mat33d)  # area map of the reference [-]
    J: wp.array(dtype=wp.float64)  # volume map of the reference [-]
    V: wp.array(dtype=wp.float64)  # volume J V0 [m^3]
    V0: wp.array(dtype=wp.float64)  # initial volume [m^3]
    mass: wp.array(dtype=wp.float64)  # [kg]
    f: wp.array(dtype=wp.mat33d)  # incremental deformation gradient from X (stage) [-]
    h: wp.array(dtype=wp.mat33d)  # incremental area map (stage) [-]
    j: wp.array(dtype=wp.float64)  # incremental volume map (stage) [-]
    f_n: wp.array(dtype=wp.mat33d)  # f at t_n [-]
    h_n: wp.array(dtype=wp.mat33d)  # h at t_n [-]
    j_n: wp.array(dtype=wp.float64)  # j at t_n [-]
    bbar_e: wp.array(dtype=wp.mat33d)  # isochoric elastic left Cauchy-Green tensor (history) [-]
    e_p: wp.array(dtype=wp.float64)  # equivalent plastic strain (history) [-]
    plastic_work: wp.array(dtype=wp.float64)  # [J]
    boundary_work: wp.array(dtype=wp.float64)  # work of symmetry planes and prescribed velocities [J]
    die_work: wp.array(dtype=wp.float64)  # work of the dies [J]
    contact_dissipation: wp.array(dtype=wp.float64)  # [J]
    numerical_dissipation: wp.array(dtype=wp.float64)  # taken by the upwind terms [J]
    L: wp.array(dtype=wp.mat33d)  # correction matrix [-]
    cond: wp.array(dtype=wp.float64)  # condition number of L [-]
    min_distance: wp.array(dtype=wp.float64)  # nearest-neighbour distance [m]
    P: wp.array(dtype=wp.mat33d)  # first Piola stress [Pa]
    PL: wp.array(dtype=wp.mat33d)  # P L [Pa]
    p: wp.array(dtype=wp.float64)  # pressure [Pa]
    grad_v: wp.array(dtype=wp.mat33d)  # [1/s]
    grad_p: wp.array(dtype=wp.vec3d)  # [Pa/m]
    force: wp.array(dtype=wp.vec3d)  # [N]
    upwind_force: wp.array(dtype=wp.vec3d)  # [N]
    dh_dt: wp.array(dtype=wp.mat33d)  # [1/s]
    dj_dt: wp.array(dtype=wp.float64)  # [1/s]
    dissipation_rate: wp.array(dtype=wp.float64)  # of the upwind terms [W]
    reaction: wp.array(dtype=wp.vec3d)  # constraint force of the step [N]
    K: wp.array(dtype=wp.vec3d)  # kernel coordinates [m]
    W: wp.array(dtype=wp.float64)  # kernel volumes [m^3]
    stretch: wp.array(dtype=wp.vec3d)  # dX/dK per axis [-]
    T_n: wp.array(dtype=wp.float64)  # temperature at t_n [K] (hot forging; unread in an isothermal run)
    RL: wp.array(dtype=wp.mat33d)  # artificial stress R L [Pa] (kernels/artificial_stress.py; one row when off)
    T: wp.array(dtype=wp.mat33d)  # kernel metric S^-1 of the stretch-following kernel [-] (kernels/kernel_stretch.py)


def rows(ps: Particles) -> int:
    """Number of particles N."""
    return ps.mass.shape[0]
