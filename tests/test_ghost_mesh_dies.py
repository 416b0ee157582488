"""Mesh dies by mirror ghosts (MeshDie(ghosts=True)): images across each particle's die tangent plane."""

import sys
from pathlib import Path

import numpy as np
import pytest
import warp as wp

import warp_sph as ws
from tests.test_contact import box_mesh
from warp_sph.dies import FlatDie, MeshDie
from warp_sph.kernels import contact, mirror
from warp_sph.runner import smoothstep_ramp


def _rotation(axis, angle: float) -> np.ndarray:
    """Rotation matrix about ``axis`` by ``angle`` [rad] (Rodrigues)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _upset_cube(kind: str, mu: float, reduction: float = 0.1):
    """One eighth of a 10 mm cube (mirror planes x, y, z = 0) upset by ``reduction`` at 10 m/s by a top die at
    z = 5 mm: a flat ghost die, or a ghost mesh die (a box whose lower face is the die face)."""
    mat = ws.Material.copper()
    dx, W, H = 1e-3, 5e-3, 5e-3
    body = ws.box((0, 0, 0), (W, W, H), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)])
    v_die, u_die = smoothstep_ramp(10.0, 20e-6)

    def vel(t):
        return (0, 0, -v_die(t))

    if kind == "flat":
        top = FlatDie("top", point=(0, 0, H), normal=(0, 0, -1), velocity=vel, mu=mu, ghosts=True)
    else:
        top = MeshDie("top", box_mesh((-2e-2, -2e-2, H), (2e-2, 2e-2, H + 1e-2)), velocity=vel, mu=mu, ghosts=True)
    sim = ws.Simulation(ws.Scene(body, mat, dies=[top]), ws.SolverSettings(volume_dissipation=False))
    force = []
    sim.run(
        end_time=20e-6 + (reduction * H - u_die(20e-6)) / 10.0,
        callback=lambda s: force.append(s.die_reaction("top")),
        every=10,
    )
    return sim, np.array(force)


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_a_flat_mesh_die_with_ghosts_is_the_flat_ghost_die(mu):
    """The same upsetting with the die face as a triangle mesh: its tangent planes are the flat die's plane, so
    the motion and the die force are the flat ghost die's to round-off (measured 6e-17 m, 1e-13)."""
    flat, f_flat = _upset_cube("flat", mu)
    mesh, f_mesh = _upset_cube("mesh", mu)
    assert mesh.step_count == flat.step_count
    np.testing.assert_allclose(mesh.positions(), flat.positions(), rtol=0, atol=1e-14)
    np.testing.assert_allclose(f_mesh[1:, 2], f_flat[1:, 2], rtol=1e-10)
    em, ef = mesh.energies(), flat.energies()
    assert em["contact_dissipation"] == pytest.approx(ef["contact_dissipation"], rel=1e-9, abs=1e-12)


def _oblique_upsetting(Q: np.ndarray, steps: int = 60):
    """A 6 x 6 x 4 mm block (dx 1 mm, no symmetry planes) between two ghost mesh dies, the upper moving down at
    5 m/s, the whole set-up rotated by Q: (positions rotated back [m], die force rotated back [N])."""
    mat = ws.Material.copper()
    base = ws.box((0, 0, 0), (6e-3, 6e-3, 4e-3), 1e-3)
    body = ws.Body(base.positions @ Q.T, base.volumes, base.dx)

    def die(name, lo, hi, w):
        pts, tri = box_mesh(lo, hi)
        return MeshDie(name, (pts @ Q.T, tri), velocity=tuple(Q @ np.array([0.0, 0.0, w])), ghosts=True)

    dies = [die("bottom", (-1e-2, -1e-2, -1e-2), (2e-2, 2e-2, 0.0), 0.0),
            die("top", (-1e-2, -1e-2, 4e-3), (2e-2, 2e-2, 1.4e-2), -5.0)]  # fmt: skip
    sim = ws.Simulation(ws.Scene(body, mat, dies=dies), ws.SolverSettings(dt_max=2e-8))
    sim.run(steps=steps)
    return sim.positions() @ Q, sim.die_reaction("top") @ Q


def test_ghost_mesh_dies_are_objective():
    """Rotating the whole problem (body and dies, 37 degrees about (1, 2, 0.5)) rotates the solution: images
    across tangent planes of any orientation, positions to 1e-12 of dx, the die force to 1e-9."""
    x0, f0 = _oblique_upsetting(np.eye(3))
    x1, f1 = _oblique_upsetting(_rotation((1.0, 2.0, 0.5), np.radians(37.0)))
    assert f0[2] > 0  # the block pushes the upper die up
    np.testing.assert_allclose(x1, x0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(f1, f0, rtol=0, atol=1e-9 * abs(f0[2]))


def test_a_body_moving_with_an_oblique_ghost_mesh_die_does_not_deform(copper):
    """Galilean invariance at an oblique die: the images of a body translating with the die move with it."""
    Q = _rotation((0.3, -1.0, 0.2), 0.6)
    base = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    body = ws.Body(base.positions @ Q.T, base.volumes, base.dx)
    w = Q @ np.array([0.0, 0.0, -10.0])
    pts, tri = box_mesh((-1e-2, -1e-2, 4e-3), (1e-2, 1e-2, 1.4e-2))
    top = MeshDie("top", (pts @ Q.T, tri), velocity=tuple(w), ghosts=True)
    sim = ws.Simulation(ws.Scene(body, copper, dies=[top], initial_velocity=np.tile(w, (body.count, 1))))
    sim.run(steps=3)
    assert np.abs(sim.state.grad_v.numpy()).max() < 1e-9 * 10.0 / 1e-3
    assert np.abs(sim.die_reaction("top")).max() < 1e-9


def test_ghost_mesh_dies_are_checked(copper):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    pts, tri = box_mesh((-1e-2, -1e-2, 4e-3), (1e-2, 1e-2, 1.4e-2))
    dies = [MeshDie(f"d{k}", (pts + [0, 0, 1e-3 * k], tri), ghosts=True) for k in range(3)]
    with pytest.raises(ws.InputError, match="at most two"):
        ws.Simulation(ws.Scene(body, copper, dies=dies))
    mixed = [dies[0], FlatDie("floor", point=(0, 0, 0), normal=(0, 0, 1), ghosts=True)]
    with pytest.raises(ws.InputError, match="do not mix"):
        ws.Simulation(ws.Scene(body, copper, dies=mixed))
    with pytest.raises(ws.InputError, match="reference_interval"):
        ws.Simulation(ws.Scene(body, copper, dies=dies[:1]), ws.SolverSettings(reference_interval=0))


# ---- the half ball behind a tangent plane in which an image needs no mesh query (kernels/contact.py) ----------
def _flat_radii(die: MeshDie, c: np.ndarray, n, radius: float, phi: float) -> np.ndarray:
    """die_flat of particles at distance phi [m] in front of the die surface points c [m] (normal n)."""
    c = np.atleast_2d(np.asarray(c, float))
    normals = np.broadcast_to(np.asarray(n, float), c.shape)
    md = contact.MeshDie()
    md.points = wp.array(die.points, dtype=wp.vec3d)
    md.triangles = wp.array(die.triangles.reshape(-1).astype(np.int32), dtype=wp.int32)
    keep = wp.array(die.points.astype(np.float32), dtype=wp.vec3)
    mesh = wp.Mesh(points=keep, indices=md.triangles)
    md.mesh, md.offset, md.reach = mesh.id, wp.vec3d(0.0, 0.0, 0.0), 1.0
    mp = mirror.MirrorPlanes()
    mp.die_planes = wp.ones(len(c), dtype=wp.int32)  # a plane on die 0 each
    mp.die_point = wp.array(np.stack([c, c], axis=1), dtype=wp.vec3d)
    mp.die_normal = wp.array(np.stack([normals, normals], axis=1), dtype=wp.vec3d)
    mp.die_flat = wp.zeros((len(c), 2), dtype=wp.float64)
    X = wp.array(c + phi * normals, dtype=wp.vec3d)
    wp.launch(contact.die_flat_radius, dim=len(c), inputs=[md, md, radius, X, mp])
    assert not np.any(mp.die_flat.numpy()[:, 1]), "no plane on die 1: no radius"
    return mp.die_flat.numpy()[:, 0]


def test_the_flat_radius_is_the_distance_to_the_die_surface_behind_the_plane():
    """On the top face of a box die the half ball reaches to the nearest edge (the side faces go behind the face's
    plane) or the back face, at most support + phi; on the hub's bottom web it is not bounded by the walls that
    rise in front of the web (concave die corners) but by the chamfer at the boss hole's rim (a convex edge, at
    r = 13 mm on the web face z = -1.25 mm), and it is 0 where it would spare no query (under support / 4)."""
    box = MeshDie("box", box_mesh((-0.05, -0.05, -0.02), (0.05, 0.05, 0.0)))
    rho = _flat_radii(box, [[0.03, 0, 0], [0.0, 0, 0], [0.045, 0, 0], [0.0, 0.0, 0.0]], (0, 0, 1), 0.02, 0.005)
    np.testing.assert_allclose(rho[:3], [0.02, 0.02, 0.005], rtol=1e-12)  # edge, back face (0.02 < cap), edge
    rho = _flat_radii(box, [[0.0, 0.0, 0.0]], (0, 0, 1), 0.01, 0.002)
    assert rho[0] == pytest.approx(0.012, rel=1e-12)  # the cap, radius + phi
    hub = MeshDie("bottom", str(Path(__file__).resolve().parents[1] / "scenes" / "dies" / "hub_bottom.stl"))
    r = np.array([38e-3, 30e-3, 14e-3, 13.5e-3])
    c = np.c_[r * np.cos(0.3), r * np.sin(0.3), np.full(len(r), -1.25e-3)]
    rho = _flat_radii(hub, c, (0, 0, 1), 2.6e-3, 0.5e-3)
    assert rho[0] == pytest.approx(3.1e-3, rel=1e-12)  # 2 mm from the web-edge wall in front: the cap
    assert rho[1] == pytest.approx(3.1e-3, rel=1e-12)
    assert 0.95e-3 < rho[2] < 1.05e-3  # 1 mm from the chamfer's upper edge (6 deg draft: a little more)
    assert rho[3] == 0.0  # 0.5 mm < support / 4


@wp.kernel
def _no_flat_radius(
    die0: contact.MeshDie, die1: contact.MeshDie, radius: wp.float64, X: wp.array(dtype=wp.vec3d),
    planes: mirror.MirrorPlanes,
):  # fmt: skip
    """die_flat_radius with every radius 0: a mesh query for every image."""
    a = wp.tid()
    planes.die_flat[a, 0] = wp.float64(0.0)
    planes.die_flat[a, 1] = wp.float64(0.0)


def test_the_flat_radius_shortcut_finds_the_same_die_images(monkeypatch, tmp_path):
    """The hub at dx = 2 mm on its bottom die: the neighbour lists with the half-ball shortcut are those of a mesh
    query for every image (die_flat forced to 0), entry by entry."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))
    import complex_die_forging as cd

    args = cd.parser().parse_args(["--dx", "2e-3", "--ghost-dies", "--end-time", "1e-4", "--out", str(tmp_path)])
    sim = cd.build(args)[0].sim
    n = sim.count.numpy()
    lists = sim.neighbours.numpy()
    assert int(np.sum(sim.mirror_planes.die_flat.numpy() > 0)) > 100  # the shortcut is taken
    monkeypatch.setattr(contact, "die_flat_radius", _no_flat_radius)
    sim.update_neighbours()
    assert np.array_equal(sim.count.numpy(), n)
    assert np.array_equal(sim.neighbours.numpy(), lists)
    assert not np.any(sim.mirror_planes.die_flat.numpy())


def _squeezed_gap(kind: str, steps: int) -> ws.Simulation:
    """A copper slab two particle layers thick (dx = 0.75 mm, a quarter with mirror planes x, y = 0) between a
    fixed bottom die at z = 0 and a top die at z = 1.5 mm moving down at 10 m/s, mu = 0.1 on both: flat ghost dies,
    or ghost mesh dies (boxes with the same faces)."""
    dx, gap, w = 0.75e-3, 1.5e-3, 4.5e-3
    body = ws.box((0, 0, 0), (w, w, gap), dx, symmetry=[("x", 0.0), ("y", 0.0)])
    v_die, _ = smoothstep_ramp(10.0, 20e-6)

    def vel(t):
        return (0, 0, -v_die(t))

    if kind == "flat":
        dies = [FlatDie("bottom", point=(0, 0, 0), normal=(0, 0, 1), mu=0.1, ghosts=True),
                FlatDie("top", point=(0, 0, gap), normal=(0, 0, -1), velocity=vel, mu=0.1, ghosts=True)]  # fmt: skip
    else:
        dies = [MeshDie("bottom", box_mesh((-2e-2, -2e-2, -gap), (2e-2, 2e-2, 0.0)), mu=0.1, ghosts=True),
                MeshDie("top", box_mesh((-2e-2, -2e-2, gap), (2e-2, 2e-2, 2 * gap)), velocity=vel, mu=0.1,
                        ghosts=True)]  # fmt: skip
    sim = ws.Simulation(ws.Scene(body, ws.Material.copper(), dies=dies))
    sim.run(steps=steps)
    return sim


def test_a_particle_between_two_ghost_mesh_dies_has_a_plane_on_each():
    """In a gap thinner than two supports every particle is within reach of both ghost mesh dies: it carries a
    tangent plane on each and sees the images across both, so two flat mesh dies two particle layers apart are
    the two flat ghost dies (positions to 1e-12 of dx, the dies' forces to 1e-10 relative), friction included.
    (With the plane of the nearest die only, validation/thin_gap_ghosts.py measured the squeezing force 15% low
    at two layers and up to 8% off at three.)"""
    flat, mesh = _squeezed_gap("flat", 300), _squeezed_gap("mesh", 300)
    assert np.all(mesh.mirror_planes.die_planes.numpy() == 3), "every particle has a plane on both dies"
    assert mesh.step_count == flat.step_count and abs(mesh.t - flat.t) <= 1e-12 * flat.t
    assert np.abs(mesh.positions() - flat.positions()).max() <= 1e-12 * mesh.dx
    for name in ("top", "bottom"):
        fa, fb = flat.die_reaction(name), mesh.die_reaction(name)
        assert np.abs(fa[2]) > 1e3, "the slab is squeezed"
        assert np.abs(fa - fb).max() <= 1e-10 * np.abs(fa).max(), f"the {name} die's force"
    assert flat.fields()["peeq"].max() > 1e-3, "it yields"
