"""Particle generation: lattice fills of boxes, cylinders and closed triangle surfaces."""

import math

import meshio
import numpy as np
import pytest

import warp_sph as ws


def icosphere(radius: float, subdivisions: int = 3):
    t = (1 + 5**0.5) / 2
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
         [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]  # fmt: skip
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
         [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
         [8, 6, 7], [9, 8, 1]]  # fmt: skip
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(subdivisions):
        cache, faces = {}, []
        for a, b, c in f:
            mids = []
            for i, j in ((a, b), (b, c), (c, a)):
                key = (min(i, j), max(i, j))
                if key not in cache:
                    m = verts[i] + verts[j]
                    verts.append(m / np.linalg.norm(m))
                    cache[key] = len(verts) - 1
                mids.append(cache[key])
            ab, bc, ca = mids
            faces += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        f = faces
    return radius * np.array(verts), np.array(f)


def test_fill_of_a_closed_stl_surface(tmp_path):
    pts, tri = icosphere(10e-3)
    path = tmp_path / "sphere.stl"
    meshio.write(path, meshio.Mesh(pts, [("triangle", tri)]))
    body = ws.from_surface(path, 1e-3)
    r = np.linalg.norm(body.positions, axis=1)
    assert r.max() < 10e-3 and r.max() > 9e-3
    exact = abs(ws.particles.mesh_volume(*ws.particles.read_surface(path)))
    assert abs(body.volume / exact - 1) < 1e-12, "volumes scaled to the enclosed volume"
    assert abs(exact / (4 / 3 * math.pi * 1e-6) - 1) < 0.01
    assert abs(body.count * 1e-9 / exact - 1) < 0.03, "one particle per dx^3 inside"
    # symmetry alignment: the half sphere x >= 0 by mirror images sits dx/2 off the plane
    half = ws.from_surface(path, 1e-3, symmetry=[("x", float(pts[:, 0].min()))])
    assert half.symmetry_planes and np.all(half.positions[:, 0] > pts[:, 0].min())


def test_open_surface_is_refused(tmp_path):
    pts, tri = icosphere(5e-3, 1)
    path = tmp_path / "open.stl"
    meshio.write(path, meshio.Mesh(pts, [("triangle", tri[:-3])]))
    with pytest.raises(ws.InputError, match="not watertight"):
        ws.from_surface(path, 1e-3)


@pytest.mark.parametrize("sector,frac", [("full", 1.0), ("half", 0.5), ("quarter", 0.25)])
def test_cylinder_sectors(sector, frac):
    body = ws.cylinder(5e-3, (0.0, 4e-3), 0.5e-3, sector=sector)
    assert abs(body.volume / (frac * math.pi * 25e-6 * 4e-3) - 1) < 1e-12
    assert abs(body.count * 0.125e-9 / body.volume - 1) < 0.05


def test_bad_dx_is_refused_before_any_work():
    with pytest.raises(ws.InputError, match="too large"):
        ws.box((0, 0, 0), (1e-3, 1e-3, 1e-3), 1e-3)
    with pytest.raises(ws.InputError, match="positive"):
        ws.box((0, 0, 0), (1e-3, 1e-3, 1e-3), -1e-4)


def test_isolated_and_flat_particles_get_a_regularised_correction(copper):
    # a single sheet of particles (M singular across it) plus one particle far away
    g = 1e-3 * np.arange(6)
    sheet = np.stack([a.ravel() for a in np.meshgrid(g, g, [0.0], indexing="ij")], axis=1)
    body = ws.Body(np.vstack([sheet, [[0.1, 0.1, 0.1]]]), np.full(37, 1e-9), 1e-3)
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=np.tile([0.0, 0.0, 1.0], (37, 1))))
    sim.run(steps=5)
    assert sim.info.regularised == 37
    assert np.all(np.isfinite(sim.state.v_n.numpy())) and np.all(np.isfinite(sim.state.L.numpy()))
    np.testing.assert_array_equal(sim.state.L.numpy()[-1], 0.0)  # the isolated particle has no gradient


@pytest.mark.parametrize("section", ["rings", "rim"])
def test_ring_section_fills_the_disc_with_hoop_neighbours(section):
    """cylinder(section="rings" or "rim"): exact volume, the outline a ring at r0 - dr/2, and in a quarter the
    mirror images across x = 0 and y = 0 complete each ring with equal angular steps."""
    r0, dx, length = 3.2e-3, 0.4e-3, 4.0e-3
    body = ws.cylinder(r0, (0.0, length), dx, sector="quarter", section=section)
    assert abs(body.volumes.sum() / (0.25 * np.pi * r0**2 * length) - 1.0) < 1e-12
    x = body.positions[body.positions[:, 2] == body.positions[:, 2].min()]
    r, theta = np.hypot(x[:, 0], x[:, 1]), np.arctan2(x[:, 1], x[:, 0])
    assert abs(r.max() - (r0 - 0.5 * dx)) < 1e-12
    ring_radii = r0 - dx * np.array([0.5, 1.5]) if section == "rim" else np.unique(np.round(r, 12))
    if section == "rim":  # the square core inside r0 - 2 dx carries the exact area of that disc
        core = r <= r0 - 2 * dx + 1e-12
        layer = body.volumes[body.positions[:, 2] == body.positions[:, 2].min()]
        assert abs(layer[core].sum() / layer.sum() - ((r0 - 2 * dx) / r0) ** 2) < 1e-12
    for ring in ring_radii:
        t = np.sort(theta[np.isclose(r, ring)])
        full = np.sort(np.concatenate([t, np.pi - t, -t, t - np.pi]))  # with the mirror images
        steps = np.diff(np.concatenate([full, [full[0] + 2 * np.pi]]))
        assert np.allclose(steps, steps[0]), f"ring r = {ring:.2e} m unevenly spaced"
        assert 0.7 * dx < ring * steps[0] < 1.45 * dx or len(t) == 1


def test_spatial_order_keeps_neighbours_close_in_memory_and_the_solution_unchanged():
    body = ws.box((0, 0, 0), (6e-3, 6e-3, 6e-3), 1e-3)
    perm = np.random.default_rng(3).permutation(body.count)
    shuffled = body.reordered(perm)
    ordered = shuffled.in_spatial_order()
    total = perm[ws.particles.morton_order(shuffled.positions, body.dx)]  # ordered[k] is body[total[k]]
    np.testing.assert_array_equal(ordered.positions, body.positions[total])

    def mean_step(b: ws.Body) -> float:  # distance between particles adjacent in memory [dx]
        return float(np.mean(np.linalg.norm(np.diff(b.positions, axis=0), axis=1)) / b.dx)

    assert mean_step(ordered) < 1.6 < 3.0 < mean_step(shuffled)  # Z-order: mostly one-cell steps

    def velocity(x: np.ndarray) -> np.ndarray:  # a function of position, so that it follows the particles
        return 20.0 * np.stack([np.sin(400 * x[:, 1]), np.cos(300 * x[:, 2]), np.sin(500 * x[:, 0])], axis=1)

    runs = []
    for b in (body, ordered):
        sim = ws.Simulation(ws.Scene(b, ws.Material.copper(), initial_velocity=velocity))
        sim.run(steps=30)
        runs.append((sim.positions(), sim.state.v_n.numpy(), sim.fields()["peeq"]))
    (x0, v0, e0), (x1, v1, e1) = runs
    assert e0.max() > 0.0  # it yields: the return map is part of the comparison
    # the same solution up to the order of the neighbour sums (round-off)
    np.testing.assert_allclose(x1, x0[total], rtol=0, atol=1e-12 * 6e-3)
    np.testing.assert_allclose(v1, v0[total], rtol=0, atol=1e-10 * np.abs(v0).max())
    np.testing.assert_allclose(e1, e0[total], rtol=0, atol=1e-10 * e0.max())
    with pytest.raises(ws.InputError, match="permutation"):
        body.reordered(np.zeros(body.count, dtype=int))
    with pytest.raises(ws.InputError, match="cell size must be positive"):
        body.in_spatial_order(cell=0.0)


def _pulled_block(reorder: int, graph: bool = True) -> ws.Simulation:
    """One eighth of a copper block (mirror planes x, y, z = 0), its top layer pulled up at 5 m/s, a corner set
    pushed sideways (a per-particle velocity), a yielding initial velocity field, the particles in random order:
    every kind of per-particle row."""
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 6e-3), 1e-3, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)])
    body = body.reordered(np.random.default_rng(5).permutation(body.count))
    top = body.positions[:, 2] > 5e-3
    pull = ws.PrescribedVelocity("pull", top, (0.0, 0.0, 5.0))
    side = (body.positions[:, 2] < 1e-3) & (body.positions[:, 0] > 3e-3)
    push = ws.PrescribedVelocity("push", side, np.full((int(side.sum()), 3), (0.5, 0.0, 0.0)), (True, False, False))

    def velocity(x: np.ndarray) -> np.ndarray:  # a function of position (it follows the particles): yields at once
        return 20.0 * np.stack([np.sin(400 * x[:, 1]), np.cos(300 * x[:, 2]), np.sin(500 * x[:, 0])], axis=1)

    scene = ws.Scene(body, ws.Material.copper(), prescribed=[pull, push], initial_velocity=velocity)
    return ws.Simulation(scene, ws.SolverSettings(reorder_interval=reorder, graph=graph))


def test_periodic_reordering_changes_the_rows_not_the_solution(tmp_path):
    """SolverSettings.reorder_interval: the rows are re-sorted along a Z-order curve every 10 steps, while every
    output stays in the body's order and the solution changes by round-off only (the sums run in another order:
    measured ~1e-16 relative); a checkpoint written between two re-sorts resumes to the bit."""
    plain, sorted_ = _pulled_block(0), _pulled_block(10)
    plain.run(steps=35)
    sorted_.run(steps=35)
    ids = sorted_.particle_ids
    assert sorted(ids) == list(range(sorted_.n)) and not np.array_equal(ids, np.arange(sorted_.n))
    xs = sorted_.state.x_n.numpy()  # rows now near each other in space (cells of one support: 0.6 of random)
    assert np.mean(np.linalg.norm(np.diff(xs, axis=0), axis=1)) < 0.7 * np.mean(
        np.linalg.norm(np.diff(plain.state.x_n.numpy(), axis=0), axis=1)
    )
    np.testing.assert_allclose(sorted_.positions(), plain.positions(), rtol=0, atol=1e-12 * 6e-3)
    f0, f1 = plain.fields(), sorted_.fields()
    assert f0["peeq"].max() > 0.0
    for key in ("displacement", "velocity", "pressure", "peeq", "neighbours"):
        np.testing.assert_allclose(f1[key], f0[key], rtol=0, atol=1e-10 * max(np.abs(f0[key]).max(), 1e-30))
    for name in ("pull", "push"):
        np.testing.assert_allclose(sorted_.reaction(name), plain.reaction(name), rtol=1e-9)
    e0, e1 = plain.energies(), sorted_.energies()
    for key in ("kinetic", "elastic", "plastic", "external"):
        assert e1[key] == pytest.approx(e0[key], rel=1e-10)
    # resume across re-sorts: checkpoint at step 35 (rows sorted at 10, 20, 30), continue to 50 both ways
    sorted_.checkpoint(tmp_path / "c.npz")
    sorted_.run(steps=15)
    again = _pulled_block(10)
    again.restore(tmp_path / "c.npz")
    assert np.array_equal(again.particle_ids, ids)
    again.run(steps=15)
    np.testing.assert_array_equal(again.positions(), sorted_.positions())
    np.testing.assert_array_equal(again.particle_ids, sorted_.particle_ids)
    with pytest.raises(ws.InputError, match="reorder_interval"):
        ws.SolverSettings(reorder_interval=-1)


def test_axial_grading_maps_a_uniform_lattice_to_finer_layers_near_the_plane():
    g = ws.AxialGrading(0.5, 2e-3, 3e-3)
    xi = np.linspace(-15e-3, 15e-3, 3001)
    z = g.z_of_xi(xi)
    assert np.all(np.diff(z) > 0) and np.allclose(g.z_of_xi(-xi), -z, rtol=0, atol=1e-18)  # monotone, odd
    assert np.abs(g.xi_of_z(z) - xi).max() < 1e-15
    slope_fd = np.gradient(z, xi, edge_order=2)  # dz/dxi: 0.5, a smoothstep to 1, 1; continuous
    assert np.abs(slope_fd - g.slope(xi)).max() < 1e-4
    assert abs(g.z_of_xi(g._xi1 + g._w) - 5e-3) < 1e-15  # the ramp ends fine_length + ramp_length from the plane
    dx = 0.5e-3
    body = ws.cylinder(3e-3, (0.0, 12e-3), dx, "quarter", symmetry_z=[0.0], node_z=[12e-3], z_grading=g)
    layers = np.unique(body.positions[:, 2])
    gaps = np.diff(layers)
    assert abs(layers[0] - 0.25 * dx) < 0.02 * dx and np.allclose(gaps[:3], 0.5 * dx, rtol=2e-2)  # fitted to the length
    assert np.allclose(gaps[-3:], dx, rtol=2e-2) and abs(layers[-1] - 12e-3) < 1e-12
    assert abs(body.min_spacing - gaps.min()) < 1e-15
    assert abs(body.volume / (0.25 * math.pi * 9e-6 * 12e-3) - 1) < 1e-12
    # each layer's volume follows its thickness; the kernel positions are the uniform lattice
    per_layer = np.array([body.volumes[body.positions[:, 2] == zk].sum() for zk in layers])
    assert abs(per_layer[0] / per_layer[-2] - 0.5) < 0.02
    kz = np.unique(body.kernel_positions[:, 2])
    assert np.allclose(np.diff(kz), np.diff(kz)[0], rtol=1e-9) and abs(np.diff(kz)[0] / dx - 1) < 0.05
    assert np.array_equal(body.kernel_positions[:, :2], body.positions[:, :2])
    # the cells in kernel coordinates (volume over stretch) are the uniform lattice's: a fine layer's as a coarse one's
    kper = np.array([body.kernel_volumes[body.positions[:, 2] == zk].sum() for zk in layers])
    assert abs(kper[0] / kper[-2] - 1) < 1e-9 and body.kernel_volumes.shape == (body.count,)
    assert ws.cylinder(3e-3, (0.0, 12e-3), dx, "quarter").kernel_volumes is None


def test_graded_lattice_is_refused_where_its_kernel_would_be_wrong(copper):
    g = ws.AxialGrading(0.5, 1e-3, 1e-3)
    with pytest.raises(ws.InputError, match="z = 0"):
        ws.cylinder(3e-3, (-4e-3, 4e-3), 0.5e-3, "quarter", symmetry_z=[-4e-3], z_grading=g)
    with pytest.raises(ws.InputError, match="ratio"):
        ws.AxialGrading(1.5, 1e-3, 1e-3)
    with pytest.raises(ws.InputError, match="without kernel_positions"):
        ws.Body(np.zeros((2, 3)), np.ones(2), 1e-3, kernel_stretch=np.ones((2, 3)))
    with pytest.raises(ws.InputError, match="needs kernel_stretch"):
        ws.Body(np.zeros((2, 3)), np.ones(2), 1e-3, kernel_positions=np.zeros((2, 3)))
    body = ws.cylinder(3e-3, (0.0, 4e-3), 0.5e-3, "quarter", symmetry_z=[0.0], z_grading=g)
    with pytest.raises(ws.InputError, match="reference_interval=0"):
        ws.Simulation(ws.Scene(body, copper), ws.SolverSettings(reference_interval=1))


@pytest.mark.parametrize("lanes", [1, 4])  # one thread per particle, or four sharing its neighbours
def test_graded_lattice_conserves_momentum(copper, lanes):
    g = ws.AxialGrading(1.0 / 3.0, 1e-3, 1.5e-3)
    body = ws.cylinder(2.5e-3, (-5e-3, 5e-3), 0.5e-3, "quarter", z_grading=g)  # free ends, planes x = 0, y = 0
    rng = np.random.default_rng(3)
    v0 = rng.normal(scale=1.0, size=(body.count, 3))
    v0[:, :2] = 0.0  # the two planes hold the x and y momenta; z is free
    settings = ws.SolverSettings(reference_interval=0, neighbour_lanes=lanes)
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0), settings)
    pz0, scale = sim.linear_momentum()[2], np.sum(sim.state.mass.numpy() * np.linalg.norm(v0, axis=1))
    sim.run(steps=100)
    assert abs(sim.linear_momentum()[2] - pz0) / scale < 1e-12  # equal and opposite pair terms
