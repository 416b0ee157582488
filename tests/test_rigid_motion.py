"""METHOD.md §8.2: rigid translation and rotation give zero stress and zero upwind dissipation."""

import numpy as np

import warp_sph as ws


def block(copper, velocity):
    body = ws.box((0, 0, 0), (6e-3, 5e-3, 4e-3), 1e-3)
    return ws.Simulation(ws.Scene(body, copper, initial_velocity=velocity))


def test_rigid_translation_keeps_zero_stress_and_dissipation(copper):
    v0 = np.array([3.0, -1.0, 2.0])
    sim = block(copper, lambda x: np.tile(v0, (len(x), 1)))
    x0 = sim.state.X.numpy().copy()
    sim.run(steps=50)
    s = sim.state
    scale = copper.rho0 * copper.cp * np.linalg.norm(v0) * sim.dx**2  # upwind force scale [N]
    assert np.abs(s.upwind_force.numpy()).max() < 1e-10 * scale
    assert np.abs(s.P.numpy()).max() < 1e-10 * copper.G * np.linalg.norm(v0) / copper.cp
    assert np.abs(s.J.numpy() - 1.0).max() < 1e-13
    assert np.allclose(s.v_n.numpy(), v0, rtol=0, atol=1e-12)
    assert np.allclose(s.X.numpy() - x0, v0 * sim.t, rtol=0, atol=1e-15)


def test_rigid_rotation_gives_no_dissipation_and_no_stress(copper):
    omega = np.array([200.0, -100.0, 300.0])  # [rad/s]
    sim = block(copper, lambda x: np.cross(omega, x - x.mean(axis=0)))
    sim.update_neighbours()
    s = sim.state
    sim.integrator.stress()
    sim.integrator.gradients()
    sim.integrator.rates()
    W = np.array([[0, -omega[2], omega[1]], [omega[2], 0, -omega[0]], [-omega[1], omega[0], 0]])
    assert np.abs(s.grad_v.numpy() - W).max() < 1e-10 * np.abs(W).max()
    vmax = np.linalg.norm(omega) * 5e-3
    scale = copper.rho0 * copper.cp * vmax * sim.dx**2
    assert np.abs(s.upwind_force.numpy()).max() < 1e-10 * scale, "D^p must vanish for a rigid rotation"
    assert np.abs(s.dj_dt.numpy()).max() < 1e-10 * np.linalg.norm(omega), "dj/dt = tr W = 0"
    # a finite rotation of 40 degrees as the incremental map: zero Kirchhoff stress
    th = np.deg2rad(40.0)
    axis = omega / np.linalg.norm(omega)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
    s.f.assign(np.tile(R, (sim.n, 1, 1)))
    sim.integrator.stress()
    assert np.abs(s.P.numpy()).max() < 1e-10 * copper.G
    assert np.abs(s.p.numpy()).max() < 1e-10 * copper.G
