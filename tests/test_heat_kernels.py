"""Heat kernels (METHOD.md §11, kernels/heat.py) on small lattices, without a Simulation: the SPH Laplacian's accuracy
and order, conservation of the pair form, free-surface detection, the air and die exchange against their formulas,
the thermal time-step limit and a lumped cooling check."""

import math

import numpy as np
import pytest
import warp as wp

import warp_sph as ws
from warp_sph.kernels import contact, heat, mirror, neighbours
from warp_sph.kernels.thermal_fields import ThermalFields, ThermalParams
from warp_sph.solver.boundaries import empty_mirror_planes
from warp_sph.solver.neighbours import lattice_capacity, new_list
from warp_sph.state import ParticleState

H_OVER_DX = 1.3
SIGMA_SB = 5.670374419e-8


class Lattice:
    """Particles (K = X, W = V), mirror planes, neighbour lists and thermal fields of a small body on the CPU."""

    def __init__(self, positions, volumes, dx, planes=None, F=None, rho0=8000.0, ghost_mesh_die=None):
        self.n, self.dx, self.h = len(positions), dx, H_OVER_DX * dx
        self.X = np.asarray(positions, dtype=float)
        self.state = ParticleState.create(self.X, volumes, rho0, np.zeros_like(self.X), "cpu")
        if F is not None:
            self.state.F.assign(np.tile(F, (self.n, 1, 1)))
        self.ps = self.state.struct(self.state.X, self.state.V, wp.array(np.ones((1, 3)), dtype=wp.vec3d))
        self.planes = planes if planes is not None else empty_mirror_planes()
        self.planes.mesh_dies = 0
        self.planes.die_planes = wp.zeros(self.n, dtype=wp.int32)
        self.planes.die_point = wp.zeros((self.n, 2), dtype=wp.vec3d)
        self.planes.die_normal = wp.zeros((self.n, 2), dtype=wp.vec3d)
        self.planes.die_flat = wp.zeros((self.n, 2), dtype=wp.float64)
        support = 2.0 * self.h
        if ghost_mesh_die is not None:  # the particles' tangent planes on it, as the die set places them
            self.planes.mesh_dies = 1
            contact.eval_die_tangent_planes(ghost_mesh_die, 0, 1.05 * support, self.state.X, self.planes)
            contact.eval_die_flat_radius(ghost_mesh_die, ghost_mesh_die, support, self.state.X, self.planes)
        extent = self.X.max(axis=0) - self.X.min(axis=0)
        dim = int(np.clip(np.ceil(extent.max() / support) + 4, 8, 128))
        grid = wp.HashGrid(dim, dim, dim, dtype=wp.float64)
        grid.build(self.state.X, support)
        self.nl = new_list(self.n, 2 * lattice_capacity(support, dx))
        max_count = wp.zeros(1, dtype=wp.int32)
        unused = wp.zeros(1, dtype=wp.mat33d), wp.zeros(1, dtype=wp.float64)  # the isotropic kernel's build
        neighbours.eval_neighbour_list(grid.id, self.state.X, support, self.planes, self.nl, max_count, *unused)
        if ghost_mesh_die is not None:
            d = ghost_mesh_die
            neighbours.eval_die_images(grid.id, self.state.X, support, self.planes, d, d, self.nl, max_count)
        assert int(max_count.numpy()[0]) <= self.nl.capacity
        th = ThermalFields()
        for name in ("T_n", "T", "dT_dt", "conductivity", "capacity", "stretch", "conduction", "die_heat",
                     "air_heat", "area", "heat_from_dies", "heat_from_air", "plastic_heat", "friction_heat",
                     "contact_booked", "conduction_scale"):  # fmt: skip
            setattr(th, name, wp.zeros(self.n, dtype=wp.float64))
        th.surface = wp.zeros(self.n, dtype=wp.int32)
        th.in_contact = wp.zeros(self.n, dtype=wp.int32)
        th.normal = wp.zeros(self.n, dtype=wp.vec3d)
        self.th = th
        heat.eval_conduction_normalisation(self.ps, self.nl, self.planes, self.h, th)

    def conduction(self, T, k=1.0):
        """Q [W] for the temperatures T and conductivities k (scalars or arrays)."""
        self.th.T.assign(np.broadcast_to(np.asarray(T, dtype=float), (self.n,)).copy())
        self.th.conductivity.assign(np.broadcast_to(np.asarray(k, dtype=float), (self.n,)).copy())
        heat.eval_conduction(self.ps, self.th, self.nl, self.planes, self.h)
        return self.th.conduction.numpy().copy()

    def laplacian(self, T):
        """The SPH Laplacian [K/m^2] of T with k = 1: Q / V."""
        return self.conduction(T) / self.state.V.numpy()

    def detect(self):
        heat.eval_free_surface(self.ps, self.nl, self.planes, self.h, self.dx, self.th)
        return self.th.surface.numpy().astype(bool), self.th.normal.numpy(), self.th.area.numpy()


def box_lattice(n, dx, planes=None, shear=None, symmetry_x=False):
    """A cubic lattice of n^3 cell-centred particles in [0, n dx]^3 (optionally sheared), its lattice indices."""
    g = (np.arange(n) + 0.5) * dx
    X0 = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    F = np.eye(3) if shear is None else shear
    return Lattice(X0 @ F.T, np.full(len(X0), dx**3), dx, planes, F), np.rint(X0 / dx - 0.5).astype(int)


def thermal_params(ambient=293.15, film=0.0, emissivity=0.0, time_scale=1.0, mass_scaling=1.0, k=50.0, c=500.0):
    p = ThermalParams()
    p.time_scale, p.mass_scaling, p.taylor_quinney, p.friction_share = time_scale, mass_scaling, 0.9, 0.5
    p.ambient, p.air_film, p.emissivity, p.reference_temperature = ambient, film, emissivity, 293.15
    for name, T, v in (("k", [300.0, 1300.0], [k, 0.6 * k]), ("c", [300.0], [c]), ("alpha", [300.0], [1.2e-5])):
        setattr(p, f"{name}_temperature", wp.array(T, dtype=wp.float64))
        setattr(p, f"{name}_value", wp.array(v, dtype=wp.float64))
    return p


def planes_with(symmetry_axes=(), ghost_top_z=None):
    """Mirror planes: lower symmetry planes x_i = 0 for the axes given, a flat ghost die z = ghost_top_z above."""
    mp = empty_mirror_planes()
    for i in symmetry_axes:
        mp.axes |= mirror.axis_bit(i)
    if ghost_top_z is not None:
        mp.axes_hi |= mirror.axis_bit(2)
        mp.offset_hi = wp.vec3d(0.0, 0.0, ghost_top_z)
        mp.dies |= mirror.upper_die_bit(2)
    return mp


def cos_field(X, a):
    """T = prod_i cos(a_i x_i) and its Laplacian -|a|^2 T: an eigenfunction of every lattice-symmetric operator."""
    T = np.prod(np.cos(X * a), axis=1)
    return T, -float(np.dot(a, a)) * T


# --- (a) the Laplacian ------------------------------------------------------------------------------------------


def test_laplacian_is_exact_for_quadratics_in_the_interior():
    lat, idx = box_lattice(10, 1e-3)
    X = lat.X - 5e-3
    T = X[:, 0] ** 2 + 2.0 * X[:, 1] ** 2 + 0.5 * X[:, 2] ** 2 + X[:, 0] * X[:, 1] - 3.0 * X[:, 1] * X[:, 2]
    lap = lat.laplacian(T)
    interior = np.minimum(idx, 9 - idx).min(axis=1) >= 2  # full support: 2h = 2.6 dx < the 3rd missing layer
    err = np.abs(lap[interior] - 7.0).max() / 7.0
    assert err < 1e-9, f"interior Laplacian of a quadratic off by {err:.2e} (relative)"


def test_laplacian_converges_at_second_order_in_the_interior():
    L = 8e-3
    a = (0.5 * math.pi / L) * np.array([1.8, 1.4, 1.0])  # up to 0.9 pi / L; no interior point near a zero of T
    errs, spacings = [], []
    for n in (8, 12, 16):
        dx = L / n
        lat, idx = box_lattice(n, dx)
        T, exact = cos_field(lat.X, a)
        lap = lat.laplacian(T)
        interior = np.minimum(idx, n - 1 - idx).min(axis=1) >= 2
        rel = lap[interior] / exact[interior] - 1.0  # an eigenfunction: one relative error in the whole interior
        assert np.ptp(rel) < 1e-8 * np.abs(rel).max()
        errs.append(float(np.abs(rel).max()))
        spacings.append(dx)
    order = np.polyfit(np.log(spacings), np.log(errs), 1)[0]
    print(f"interior Laplacian of a cosine field: relative errors {errs} at dx {spacings}: order {order:.2f}")
    assert 1.8 < order < 2.3, f"measured order {order:.2f}, errors {errs}"
    assert errs[-1] < 1e-2  # 2.6%, 1.2%, 0.66%: about 0.12 (|a| h)^2


def test_laplacian_next_to_free_surface_and_symmetry_plane():
    n, dx = 12, 1e-3
    L = n * dx
    # free surface: a field of zero normal derivative on every face; the surface layer misses the outer half of
    # its support (an adiabatic boundary); the scale of its pairs with other surface particles restores the
    # conduction along the surface (conduction_normalisation): 7.3% error left in the surface layer (42% without)
    lat, idx = box_lattice(n, dx)
    T, exact = cos_field(lat.X, np.full(3, math.pi / L))
    lap = lat.laplacian(T)
    depth = np.minimum(idx, n - 1 - idx).min(axis=1)
    scale = np.abs(exact).max()
    err = [np.abs(lap - exact)[depth == d].max() / scale for d in range(4)]
    print("Laplacian error next to a free surface, layers 1-4 (relative to max |lap T|):", err)
    assert err[3] < 0.01 and err[0] < 0.08  # measured 0.0052 and 0.073
    # symmetry plane x = 0: the images complete the support, so a field even about it has the interior's error
    lat, idx = box_lattice(n, dx, planes_with(symmetry_axes=(0,)))
    a = (0.5 * math.pi / L) * np.array([0.9, 0.7, 0.5])
    T, exact = cos_field(lat.X, a)
    rel = lat.laplacian(T) / exact - 1.0  # an eigenfunction: the same relative error wherever the support is full
    far = (idx[:, 1:] >= 2).all(axis=1) & (idx[:, 1:] <= n - 3).all(axis=1)  # away from the free faces y, z
    interior = far & (idx[:, 0] >= 2) & (idx[:, 0] <= n - 3)
    plane = far & (idx[:, 0] <= 1)
    ref = np.median(rel[interior])
    print(f"relative Laplacian error: interior {ref:.3e}, next to the symmetry plane {np.abs(rel[plane]).max():.3e}")
    assert np.abs(rel[interior] - ref).max() < 1e-8 and np.abs(rel[plane] - ref).max() < 1e-8
    assert abs(ref) < 5e-3


# --- (b) conservation -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["sheared-box", "cylinder", "box-symmetry-ghost-die"])
def test_pair_sum_of_conduction_vanishes(case):
    rng = np.random.default_rng(3)
    dx = 1e-3
    if case == "sheared-box":
        F = np.eye(3)
        F[0, 1] = 0.5
        lat, _ = box_lattice(7, dx, shear=F)
    elif case == "cylinder":
        body = ws.cylinder(3.5e-3, (0.0, 5e-3), dx)
        lat = Lattice(body.positions, body.volumes, dx)
    else:  # symmetry planes are adiabatic and ghost-die images do not conduct: still a closed balance
        lat, _ = box_lattice(7, dx, planes_with(symmetry_axes=(0, 1), ghost_top_z=7.5e-3))
    Q = lat.conduction(1000.0 + 300.0 * rng.random(lat.n), 20.0 + 30.0 * rng.random(lat.n))
    assert abs(Q.sum()) <= 1e-12 * np.abs(Q).sum(), f"{case}: sum Q = {Q.sum():.3e} of sum |Q| {np.abs(Q).sum():.3e}"


def test_pair_term_is_antisymmetric_bitwise():
    dx = 1e-3
    X = np.array([[0.0, 0.0, 0.0], [0.7e-3, 1.1e-3, -0.4e-3]])  # 1.36 dx apart, within 2h
    lat = Lattice(X, np.array([0.9e-9, 1.3e-9]), dx)
    Q = lat.conduction(np.array([1234.56789, 401.2345]), np.array([27.3, 61.9]))
    assert Q[0] < 0.0 and Q[0] == -Q[1]  # the hot particle loses exactly what the cold one gains


def test_flat_ghost_die_and_symmetry_images_are_adiabatic_mirrors():
    """Images across a flat ghost die carry T_b as across a symmetry plane: they complete the support, move no heat
    across the plane in total (the die's heat comes through its conductance) and no flux at a uniform T."""
    dx = 1e-3
    ghost, _ = box_lattice(6, dx, planes_with(ghost_top_z=6.0e-3))
    rng = np.random.default_rng(1)
    T = 900.0 + 100.0 * rng.random(ghost.n)
    q = ghost.conduction(T, 30.0)
    assert abs(q.sum()) < 1e-12 * np.abs(q).sum()
    assert np.abs(ghost.conduction(np.full(ghost.n, 1234.5), 30.0)).max() == 0.0
    sym, _ = box_lattice(6, dx, planes_with(symmetry_axes=(2,)))
    assert np.abs(sym.conduction(np.full(sym.n, 1234.5), 30.0)).max() == 0.0  # uniform T: no flux anywhere


def test_ghost_mesh_die_images_do_not_conduct_and_are_no_free_surface():
    n, dx = 6, 1e-3
    g = (np.arange(n) + 0.5) * dx
    X = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    die, keep = mesh_slab((-5e-3, -5e-3, -4e-3), (11e-3, 11e-3, 0.0))  # its top face z = 0, dx/2 under the body
    ghost = Lattice(X, np.full(len(X), dx**3), dx, ghost_mesh_die=die)
    free = Lattice(X, np.full(len(X), dx**3), dx)
    assert (ghost.nl.count.numpy() > free.nl.count.numpy()).sum() > 0  # the die images are in the lists
    rng = np.random.default_rng(4)
    T = 900.0 + 100.0 * rng.random(len(X))
    np.testing.assert_array_equal(ghost.conduction(T, 30.0), free.conduction(T, 30.0))
    surface, normal, _ = ghost.detect()
    idx = np.rint(X / dx - 0.5).astype(int)
    sides = (idx[:, :2] == 0).any(axis=1) | (idx[:, :2] == n - 1).any(axis=1) | (idx[:, 2] == n - 1)
    np.testing.assert_array_equal(surface, sides)  # the bottom face is the die's (contact), not a free surface
    assert normal[surface & (idx[:, 2] == 0), 2].max() < 1e-6  # no downward part where the die is
    del keep


# --- (c) free-surface detection ---------------------------------------------------------------------------------


def lattice_classes(X0, dx, mirror_axes=()):
    """Surface particles (a missing face neighbour, not across a symmetry plane x_i = 0) and interior ones (all 26
    lattice neighbours present, images included) of a lattice set X0 [m] (undeformed positions)."""
    key = np.rint(X0 / (0.5 * dx)).astype(np.int64)
    have = {tuple(k) for k in key}

    def present(k):
        k = np.array(k)
        for i in mirror_axes:
            k[i] = abs(k[i]) if k[i] < 0 else k[i]  # the mirror image of the particle at -x across x = 0
        return tuple(k) in have

    faces = [np.array(v) * 2 for v in np.eye(3, dtype=int).tolist() + (-np.eye(3, dtype=int)).tolist()]
    cube = [
        2 * np.array((i, j, k)) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) != (0, 0, 0)
    ]
    surface = np.array([any(not present(k + e) for e in faces) for k in key])
    interior = np.array([all(present(k + e) for e in cube) for k in key])
    return surface, interior


def angle_deg(u, v):
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(u * v, axis=-1), -1.0, 1.0)))


def face_normals(idx, n, mirror_axes=()):
    """Sum of the outward unit normals of the lattice faces a particle of an n^3 box lies on."""
    N = np.zeros(idx.shape)
    for i in range(3):
        N[:, i] -= (idx[:, i] == 0) & (i not in mirror_axes)
        N[:, i] += idx[:, i] == n - 1
    return N


@pytest.mark.parametrize("shear", [0.0, 0.5])
def test_free_surface_of_a_box(shear):
    n, dx = 8, 1e-3
    F = np.eye(3)
    F[0, 1] = shear
    lat, idx = box_lattice(n, dx, shear=F)
    surface, normal, area = lat.detect()
    X0 = (idx + 0.5) * dx
    on_surface, interior = lattice_classes(X0, dx)
    assert surface[on_surface].all() and not surface[interior].any()
    assert np.array_equal(surface, on_surface)
    N = face_normals(idx, n)
    exact = N @ np.linalg.inv(F)  # F^-T N: each face's normal after the shear (rows)
    faces = np.abs(N).sum(axis=1) == 1
    edges = np.abs(N).sum(axis=1) >= 2
    ang_face, ang_edge = angle_deg(normal[faces], exact[faces]), angle_deg(normal[edges], exact[edges])
    print(f"box, shear {shear}: face normals within {ang_face.max():.1f} deg, edges/corners {ang_edge.max():.1f} deg")
    assert ang_face.max() < (6.0 if shear == 0.0 else 10.0)  # face particles next to an edge tilt
    assert ang_edge.max() < 20.0
    true_area = sum(np.linalg.norm(np.cross(F[:, j], F[:, k])) for j, k in ((1, 2), (2, 0), (0, 1))) * 2 * (n * dx) ** 2
    rel = area.sum() / true_area - 1.0
    print(f"box, shear {shear}: total face area {area.sum():.4e} m^2, {rel:+.3f} of the true area")
    assert -0.12 < rel < 0.02


def test_free_surface_with_symmetry_plane_and_ghost_die():
    n, dx = 8, 1e-3
    lat, idx = box_lattice(n, dx, planes_with(symmetry_axes=(0,), ghost_top_z=n * dx))
    surface, normal, _ = lat.detect()
    expect = ((idx[:, 0] == n - 1) | (idx[:, 1] == 0) | (idx[:, 1] == n - 1) | (idx[:, 2] == 0)).astype(bool)
    assert np.array_equal(surface, expect), "the symmetry plane x = 0 and the ghost die z = top are no free surface"
    N = face_normals(idx, n, mirror_axes=(0,))
    N[:, 2] = np.minimum(N[:, 2], 0.0)  # the top face is the die's
    assert angle_deg(normal[surface], N[surface]).max() < 20.0


@pytest.mark.parametrize("sector", ["full", "quarter"])
def test_free_surface_of_a_cylinder(sector):
    dx, R, Lz = 1e-3, 5e-3, 6e-3
    body = ws.cylinder(R, (0.0, Lz), dx, sector)
    axes = (0, 1) if sector == "quarter" else ()
    mp = empty_mirror_planes()
    for i in axes:
        mp.axes |= mirror.axis_bit(i)
    lat = Lattice(body.positions, body.volumes, dx, mp)
    surface, normal, area = lat.detect()
    on_surface, interior = lattice_classes(body.positions, dx, mirror_axes=axes)
    assert surface[on_surface].all(), f"{(on_surface & ~surface).sum()} surface particles missed"
    assert not surface[interior].any(), f"{(interior & surface).sum()} interior particles flagged"
    ambiguous = ~on_surface & ~interior  # concave staircase corners: only a diagonal neighbour missing
    print(f"cylinder {sector}: {on_surface.sum()} surface, {ambiguous.sum()} staircase corners, of which "
          f"{surface[ambiguous].sum()} flagged")  # fmt: skip
    X = body.positions
    z = X[:, 2]
    lateral = surface & (z > 1.5 * dx) & (z < Lz - 1.5 * dx)
    radial = X[lateral] * np.array([1.0, 1.0, 0.0])
    ang = angle_deg(normal[lateral], radial)
    print(f"cylinder {sector}: lateral normals within {ang.max():.1f} deg (mean {ang.mean():.1f}) of the radial")
    assert ang.max() < 25.0 and ang.mean() < 10.0
    cap = surface & (z < 0.5 * dx + 1e-9) & (np.hypot(X[:, 0], X[:, 1]) < R - 2 * dx)
    assert angle_deg(normal[cap], np.array([0.0, 0.0, -1.0])).max() < 1.0
    frac = {"full": 1.0, "quarter": 0.25}[sector]
    section = body.volumes.sum() / Lz  # the lattice's cross-section (exact_volume: the circle's)
    true_area = frac * 2.0 * math.pi * R * Lz + 2.0 * section
    rel = area.sum() / true_area - 1.0
    print(f"cylinder {sector}: total face area {rel:+.3f} of the true area")
    assert abs(rel) < 0.08


# --- (d) the air exchange and the die conductance ---------------------------------------------------------------


def mesh_slab(lo, hi):
    """A closed, outward-oriented box mesh [lo, hi] (12 triangles) as a contact.MeshDie; keeps its wp.Mesh alive."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pts = np.array([[(hi if (c >> i) & 1 else lo)[i] for i in range(3)] for c in range(8)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = np.array([t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))], dtype=np.int32)
    md = contact.MeshDie()
    md.points = wp.array(pts, dtype=wp.vec3d)
    md.triangles = wp.array(tris.reshape(-1), dtype=wp.int32)
    p32 = wp.array(pts.astype(np.float32), dtype=wp.vec3)
    mesh = wp.Mesh(points=p32, indices=md.triangles)
    md.mesh, md.offset, md.velocity = mesh.id, wp.vec3d(0.0, 0.0, 0.0), wp.vec3d(0.0, 0.0, 0.0)
    md.mu, md.friction_factor, md.reach = 0.0, 0.0, 2e-3
    return md, (p32, mesh)


@pytest.mark.parametrize("die_kind", ["plane", "mesh"])
def test_die_conductance_and_air_exchange_match_their_formulas(die_kind):
    n, dx = 6, 1e-3
    F = np.array([[1.1, 0.2, 0.0], [0.0, 0.95, 0.1], [0.05, 0.0, 0.9]])  # a deformed reference (area map)
    lat, idx = box_lattice(n, dx)
    lat.state.F.assign(np.tile(F, (lat.n, 1, 1)))
    V = dx**3 * np.linalg.det(F)
    lat.state.V.assign(np.full(lat.n, V))
    surface, _, area = lat.detect()
    rng = np.random.default_rng(7)
    T = 900.0 + 300.0 * rng.random(lat.n)
    th = lat.th
    th.T.assign(T)
    th.conductivity.fill_(30.0)
    h_c, T_die, gap = 8000.0, 523.15, 0.5 * dx
    if die_kind == "plane":
        die = contact.PlaneDie()
        die.point, die.normal = wp.vec3d(0.0, 0.0, 0.0), wp.vec3d(0.0, 0.0, 1.0)
        die.velocity, die.mu, die.friction_factor = wp.vec3d(0.0, 0.0, 0.0), 0.0, 0.0
        keep = None
    else:
        die, keep = mesh_slab((-5e-3, -5e-3, -4e-3), (11e-3, 11e-3, 0.0))
    heat.eval_clear_die_heat(th)
    heat.eval_die_heat(die, gap, h_c, T_die, lat.ps, th)
    heat.eval_die_heat(die, gap, h_c, T_die, lat.ps, th)  # two dies (here the same twice) add up
    bottom = idx[:, 2] == 0
    np.testing.assert_array_equal(th.in_contact.numpy().astype(bool), bottom)
    A_die = V / dx / np.linalg.norm(F.T @ np.array([0.0, 0.0, 1.0]))  # J V0^(2/3) / |F^T n|
    phi = lat.state.x.numpy()[:, 2]  # the half cell's conduction phi / k in series with the contact's 1 / h_c
    expect = np.where(bottom, 2.0 * A_die * (T_die - T) / (1.0 / h_c + phi / 30.0), 0.0)
    assert np.abs(th.die_heat.numpy() - expect).max() <= 1e-12 * np.abs(expect).max()
    params = thermal_params(ambient=300.0, film=15.0, emissivity=0.7)
    heat.eval_air_exchange(params, th)
    air = np.where(surface & ~bottom, area * (15.0 * (300.0 - T) + 0.7 * SIGMA_SB * (300.0**4 - T**4)), 0.0)
    assert (surface & ~bottom).sum() > 0 and (area[surface] > 0).all()
    assert np.abs(th.air_heat.numpy() - air).max() <= 1e-12 * np.abs(air).max()
    del keep


def test_properties_rate_and_thermal_time_step():
    n, dx = 5, 1e-3
    lat, _ = box_lattice(n, dx)
    th = lat.th
    params = thermal_params(time_scale=20.0, mass_scaling=4.0, k=50.0, c=480.0)
    Tn = np.linspace(250.0, 1400.0, lat.n)
    th.T_n.assign(Tn)
    heat.eval_thermal_properties(params, th)
    k = np.interp(Tn, [300.0, 1300.0], [50.0, 30.0])
    np.testing.assert_allclose(th.conductivity.numpy(), k, rtol=1e-14)
    np.testing.assert_allclose(th.capacity.numpy(), 480.0, rtol=0)
    np.testing.assert_allclose(th.stretch.numpy(), 1.0 + 1.2e-5 * (Tn - 293.15), rtol=1e-15)
    rng = np.random.default_rng(2)
    for name in ("conduction", "air_heat", "die_heat"):
        getattr(th, name).assign(rng.normal(size=lat.n))
    heat.eval_temperature_rate(lat.ps, params, th)
    q = th.conduction.numpy() + th.air_heat.numpy() + th.die_heat.numpy()
    m_phys = lat.state.mass.numpy() / 4.0
    np.testing.assert_allclose(th.dT_dt.numpy(), 20.0 * q / (m_phys * 480.0), rtol=1e-14)
    chunk = 16
    dt = heat.eval_thermal_time_step(lat.ps, params, th, dx, chunk, wp.zeros(lat.n, dtype=wp.float64),
                                     wp.zeros(-(-lat.n // chunk), dtype=wp.float64))  # fmt: skip
    rho = 8000.0 / 4.0
    assert dt == pytest.approx(heat.THERMAL_SAFETY * rho * 480.0 * dx**2 / k.max(), rel=1e-14)


def test_thermal_safety_factor_from_the_spectrum():
    c = heat.lattice_constants(H_OVER_DX)
    assert heat.THERMAL_SAFETY <= heat.thermal_time_step_factor(H_OVER_DX)  # RK3 / Gershgorin: 0.367
    d, F = heat._lattice_offsets(H_OVER_DX)  # the symbol of the infinite lattice: no wave vector beats pi (1,1,1)
    k = np.stack(np.meshgrid(*[np.linspace(0.0, math.pi, 9)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    symbol = c.laplacian_scale * (2.0 * F * (1.0 - np.cos(k @ d.T))).sum(axis=1)
    assert symbol.max() == pytest.approx(c.spectral_radius, rel=1e-12)
    # the largest eigenvalue of the conduction operator on a box with a symmetry plane: the free surfaces and the
    # plane only lower it (interlacing); power iteration from the checkerboard
    n, dx = 8, 1e-3
    lat, idx = box_lattice(n, dx, planes_with(symmetry_axes=(2,)))
    x = (-1.0) ** idx.sum(axis=1)
    lam = 0.0
    for _ in range(30):
        y = -lat.laplacian(x)
        lam = float(np.dot(x, y) / np.dot(x, x))
        x = y / np.linalg.norm(y)
    print(f"lambda_max dx^2: box {lam * dx**2:.4f}, lattice {c.spectral_radius:.4f}, Gershgorin {c.gershgorin:.4f}")
    # the free surfaces' pairs of surface particles are scaled up (conduction_normalisation): 4.18 measured, 3% above
    # the infinite lattice's 4.05, far below the Gershgorin bound
    assert 0.8 * c.spectral_radius < lam * dx**2 <= 1.05 * c.spectral_radius
    # a reference compressed to half its height at constant volume (particles 0.5 dx apart along z, 1.41 dx across):
    # the spectrum grows by 10% (4.46 / dx^2 measured on 10^3), far below the Gershgorin bound the factor rests on
    lat, idx = box_lattice(n, dx, shear=np.diag([2.0**0.5, 2.0**0.5, 0.5]))
    x = (-1.0) ** idx.sum(axis=1)
    for _ in range(60):
        y = -lat.laplacian(x)
        lam_c = float(np.dot(x, y) / np.dot(x, x))
        x = y / np.linalg.norm(y)
    lam_c *= dx**2
    print(f"lambda_max dx^2, compressed to 0.5: {lam_c:.4f}; RK3 factor {heat.RK3_REAL_LIMIT / lam_c:.3f}")
    # with each particle's normalisation the compressed lattice's Laplacian is exact for |x|^2 again, and its
    # spectrum grows to 6.10 / dx^2 (4.46 with the lattice constant): THERMAL_SAFETY keeps a factor 1.37 below RK3's
    assert lam_c < 1.55 * c.spectral_radius and heat.THERMAL_SAFETY < 0.75 * heat.RK3_REAL_LIMIT / lam_c
    # RK3 at the proposed step on the spectrum's worst mode is stable, 2x that step is not (the bound is real)
    z = -heat.THERMAL_SAFETY * c.spectral_radius
    assert abs(1 + z + z**2 / 2 + z**3 / 6) < 1.0
    z = -2.0 * heat.thermal_time_step_factor(H_OVER_DX) * c.gershgorin
    assert abs(1 + z + z**2 / 2 + z**3 / 6) > 1.0


# --- (e) lumped cooling -----------------------------------------------------------------------------------------


def test_small_cube_cools_like_the_lumped_ode():
    """Biot = h_air (L/2) / k = 2.5e-3: the cube stays uniform and its mean temperature follows
    M c dT/dt = S A h_air (T_amb - T) (A the detected face area), integrated here by forward Euler."""
    n, dx = 4, 1e-3
    lat, _ = box_lattice(n, dx)
    th = lat.th
    S, ms, film, c, k = 5.0, 3.0, 50.0, 500.0, 40.0
    params = thermal_params(ambient=300.0, film=film, emissivity=0.0, time_scale=S, mass_scaling=ms, k=k, c=c)
    _, _, area = lat.detect()
    T0 = 1200.0
    th.T_n.assign(np.full(lat.n, T0))
    th.T.assign(np.full(lat.n, T0))
    heat.eval_thermal_properties(params, th)  # k(T) from T_n, held for the run (a lumped check)
    chunk = 16
    dt = heat.eval_thermal_time_step(lat.ps, params, th, dx, chunk, wp.zeros(lat.n, dtype=wp.float64),
                                     wp.zeros(-(-lat.n // chunk), dtype=wp.float64)) / S  # fmt: skip
    heat.eval_clear_die_heat(th)
    steps = 200
    T = np.full(lat.n, T0)
    for _ in range(steps):
        th.T.assign(T)
        heat.eval_conduction(lat.ps, th, lat.nl, lat.planes, lat.h)
        heat.eval_air_exchange(params, th)
        heat.eval_temperature_rate(lat.ps, params, th)
        T = T + dt * th.dT_dt.numpy()
    M = lat.state.mass.numpy().sum() / ms
    rate = S * area.sum() * film / (M * c)
    lumped = 300.0 + (T0 - 300.0) * (1.0 - dt * rate) ** steps  # forward Euler of the lumped ODE
    mean = np.average(T, weights=lat.state.mass.numpy())
    # the corners run slightly cooler than the mean (Biot 5e-3), so the body loses a little less: 2.6e-4 measured
    assert abs(mean - lumped) < 1e-3 * (T0 - mean), f"mean {mean}, lumped {lumped}"
    biot = film * 0.5 * n * dx / k  # 2.5e-3 on the half width
    assert T.max() - T.min() < 2.0 * biot * (mean - 300.0)  # nearly uniform: 1.8 K across, 760 K above ambient
    assert T0 - mean > 1e-3  # it did cool
