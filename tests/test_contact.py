"""Kinematic Coulomb contact with flat dies (METHOD.md §6)."""

import math

import numpy as np
import pytest
import warp as wp

import warp_sph as ws
from warp_sph.dies import FlatDie, box_surface
from warp_sph.kernels import contact


def box_mesh(lo, hi):
    """A closed, outward-oriented box surface (8 points, 12 triangles) [m]."""
    return box_surface(lo, hi)


def die_struct(kind, mu, die_velocity, reach=2e-3):
    """A floor z = 0 (normal +z): a PlaneDie, or a MeshDie whose top face is z = 0."""
    if kind == "plane":
        die = contact.PlaneDie()
        die.point, die.normal = wp.vec3d(0.0, 0.0, 0.0), wp.vec3d(0.0, 0.0, 1.0)
    else:
        pts, tri = box_mesh((-0.05, -0.05, -0.02), (0.05, 0.05, 0.0))
        die = contact.MeshDie()
        die.points = wp.array(pts, dtype=wp.vec3d)
        die.triangles = wp.array(tri.reshape(-1), dtype=wp.int32)
        keep = wp.array(pts.astype(np.float32), dtype=wp.vec3)
        die_struct.keep = (keep, wp.Mesh(points=keep, indices=die.triangles))
        die.mesh = die_struct.keep[1].id
        die.offset, die.reach = wp.vec3d(0.0, 0.0, 0.0), reach
    die.velocity, die.mu = wp.vec3d(*die_velocity), mu if math.isfinite(mu) else 1e300
    die.friction_factor = 0.0
    return die


def contact_kernel(v, x, mu, die_velocity=(0.0, 0.0, 0.0), gap=0.5e-3, kind="plane", ledger=False):
    """Apply the die contact once to particles (N, 3) on a floor z = 0 (normal +z)."""
    die = die_struct(kind, mu, die_velocity)
    n = len(v)
    va, xa, vn = wp.array(v, dtype=wp.vec3d), wp.array(x, dtype=wp.vec3d), wp.array(v, dtype=wp.vec3d)
    force = wp.zeros(n, dtype=wp.vec3d)
    work, dissipation = wp.zeros(n, dtype=wp.float64), wp.zeros(n, dtype=wp.float64)
    mass = wp.array(np.ones(n), dtype=wp.float64)
    cap = wp.zeros(n, dtype=wp.float64)
    wp.launch(
        contact.die_contact,
        dim=n,
        inputs=[die, wp.float64(gap), wp.float64(1.0), wp.float64(1.0), mass, cap, vn],
        outputs=[va, xa, force, work, dissipation],
    )
    if ledger:
        return va.numpy(), xa.numpy(), force.numpy(), work.numpy(), dissipation.numpy()
    return va.numpy(), xa.numpy(), force.numpy()


@pytest.mark.parametrize("kind", ["plane", "mesh"])
@pytest.mark.parametrize("mu", [0.0, 0.3, math.inf])
def test_single_particles(mu, kind):
    rng = np.random.default_rng(0)
    v = rng.normal(size=(200, 3))
    x = np.c_[rng.uniform(-1, 1, (200, 2)) * 1e-3, rng.uniform(-0.2e-3, 1.0e-3, 200)]
    v_new, x_new, f = contact_kernel(v, x, mu, kind=kind)
    inside = x[:, 2] < 0.5e-3
    approaching = inside & (v[:, 2] < 0)
    assert np.all(x_new[:, 2] >= 0.5e-3 - 1e-15), "projected back to the gap dx/2"
    np.testing.assert_array_equal(v_new[~inside], v[~inside])
    assert np.all(v_new[approaching, 2] >= -1e-15), "the normal approach is removed"
    dvn = v_new[approaching, 2] - v[approaching, 2]
    dvt = np.linalg.norm(v_new[approaching, :2] - v[approaching, :2], axis=1)
    vt = np.linalg.norm(v[approaching, :2], axis=1)
    if mu == 0.0:
        np.testing.assert_allclose(v_new[:, :2], v[:, :2], rtol=0, atol=0)
    elif math.isinf(mu):
        np.testing.assert_allclose(v_new[approaching, :2], 0.0, atol=1e-15)
    else:
        assert np.all(dvt <= mu * dvn * (1 + 1e-12)), "Coulomb: |dv_t| <= mu |dv_n|"
        assert np.all(dvt <= vt * (1 + 1e-12)), "friction never reverses the sliding"
    np.testing.assert_allclose(f, -(v_new - v), atol=1e-15)  # force on the die = -impulse / dt


@pytest.mark.parametrize("kind", ["plane", "mesh"])
@pytest.mark.parametrize("mu", [0.0, 0.3, math.inf])
def test_contact_energy_ledger(mu, kind):
    """die work - contact dissipation = kinetic-energy change of each particle, dissipation >= 0."""
    rng = np.random.default_rng(1)
    v = rng.normal(size=(200, 3))
    x = np.c_[rng.uniform(-1, 1, (200, 2)) * 1e-3, rng.uniform(-0.2e-3, 1.0e-3, 200)]
    vd = (0.3, -0.2, 0.5)
    v_new, _, _, work, diss = contact_kernel(v, x, mu, die_velocity=vd, kind=kind, ledger=True)
    dke = 0.5 * (np.sum(v_new**2, axis=1) - np.sum(v**2, axis=1))
    np.testing.assert_allclose(work - diss, dke, rtol=0, atol=1e-13)
    assert np.all(diss >= -1e-14), f"contact creates energy: {diss.min():.3e} J"
    assert diss.sum() > 0.01, "contact with friction or impact dissipates"


def test_mesh_die_matches_the_flat_die_on_a_face_edge_and_corner():
    """Near a face a mesh die is the flat die; beyond an edge the normal points away from the edge."""
    x = np.array([[0.0, 0.0, 0.2e-3], [0.05 + 0.3e-3, 0.0, 0.3e-3]])
    v = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, -1.0]])
    v_new, x_new, _ = contact_kernel(v, x, 0.0, kind="mesh")
    np.testing.assert_allclose(x_new[0], [0.0, 0.0, 0.5e-3], atol=1e-12)
    np.testing.assert_allclose(v_new[0], [0.0, 0.0, 0.0], atol=1e-15)
    n = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)  # from the edge (0.05, y, 0) to the particle
    assert np.linalg.norm(x_new[1] - [0.05, 0.0, 0.0]) == pytest.approx(0.5e-3, rel=1e-9)
    assert np.dot(v_new[1], n) == pytest.approx(0.0, abs=1e-12), "the approach along the edge normal is removed"


def test_frictionless_landing_keeps_tangential_momentum(copper):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    v0 = np.tile([2.0, 0.0, -1.0], (body.count, 1))
    die = FlatDie("floor", point=(0, 0, -1e-6), normal=(0, 0, 1), mu=0.0)
    sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0, dies=[die]))
    p0 = sim.linear_momentum()
    for _ in range(60):
        sim.step()
        assert abs(sim.die_reaction("floor")[0]) < 1e-9
    p = sim.linear_momentum()
    assert abs(p[0] - p0[0]) < 1e-12 * abs(p0[0])
    assert p[2] > p0[2], "the floor pushed the block back"
    assert sim.state.X.numpy()[:, 2].min() >= -1e-6 + 0.5 * sim.dx - 1e-12


def test_sticking_die_carries_the_contact_layer(copper):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    vd = np.array([0.5, 0.0, -0.5])  # the top die slides and presses
    top = FlatDie("top", point=(0, 0, 4e-3 + 1e-9), normal=(0, 0, -1), velocity=vd, mu=math.inf)
    floor = FlatDie("floor", point=(0, 0, -1e-9), normal=(0, 0, 1), mu=math.inf)
    sim = ws.Simulation(ws.Scene(body, copper, dies=[top, floor]))
    sim.run(steps=200)
    ux = sim.state.X.numpy()[:, 0] - sim.scene.body.positions[:, 0]
    top_layer = sim.scene.body.positions[:, 2] > 3e-3
    bottom_layer = sim.scene.body.positions[:, 2] < 1e-3
    die_ux = vd[0] * sim.t
    # the contact layers follow their dies (contact is lost only in the instants of elastic rebound)
    assert abs(ux[top_layer].mean() / die_ux - 1) < 0.1, f"top layer {ux[top_layer].mean() / die_ux:.3f} of the die"
    assert abs(ux[bottom_layer].mean() / die_ux) < 0.1, f"bottom layer {ux[bottom_layer].mean() / die_ux:.3f}"


def test_a_very_fast_die_reduces_the_time_step_and_does_not_tunnel(copper):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    speed = 2000.0  # [m/s]: at cfl = 1 a CFL step (dx / c_p) would carry the die 0.44 dx
    top = FlatDie("hammer", point=(0, 0, 4e-3 + 1e-9), normal=(0, 0, -1), velocity=(0, 0, -speed), mu=0.0)
    floor = FlatDie("floor", point=(0, 0, -1e-9), normal=(0, 0, 1), mu=0.0)
    sim = ws.Simulation(ws.Scene(body, copper, dies=[top, floor]), ws.SolverSettings(cfl=1.0))
    sim.step()
    assert sim.info.dt * speed <= 0.25 * sim.dx * (1 + 1e-12), "the die moves at most dx/4 per step"
    assert sim.info.dt < 1.0 * 1e-3 / copper.cp, "the die, not the CFL condition, set the step"
    for _ in range(10):
        sim.step()
        z = sim.state.X.numpy()[:, 2]
        assert z.max() <= sim.die_points[0][2] - 0.5 * sim.dx + 1e-12, "a particle is inside the hammer"


def test_tresca_friction_caps_the_shear_at_m_k():
    mat = ws.Material.copper()
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    m = 0.4
    die = FlatDie("floor", point=(0, 0, 0), normal=(0, 0, 1), friction_factor=m)  # in contact from the start
    v0 = np.tile([50.0, 0.0, -1.0], (body.count, 1))  # fast sliding: the Tresca limit governs
    sim = ws.Simulation(ws.Scene(body, mat, initial_velocity=v0, dies=[die]))
    sim.step()
    f = sim.die_reaction("floor")
    bottom = sim.scene.body.positions[:, 2] < 1e-3
    area = np.sum(sim.state.V0.numpy()[bottom] ** (2 / 3))
    tau = m * mat.tau0 / np.sqrt(3)
    assert abs(np.hypot(f[0], f[1]) / (tau * area) - 1) < 1e-6, "shear force = m k A while sliding"
    with pytest.raises(ws.InputError, match="friction factor"):
        FlatDie("bad", point=(0, 0, 0), normal=(0, 0, 1), friction_factor=1.5)
