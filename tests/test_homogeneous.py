"""METHOD.md §8.3: a homogeneous stretch keeps f, j and stress uniform; f(P-19) = kinematic f; h = cof f."""

import numpy as np
import pytest

import warp_sph as ws


def cof(A):
    return np.linalg.det(A)[:, None, None] * np.linalg.inv(A).transpose(0, 2, 1)


def test_homogeneous_stretch_patch(copper):
    body = ws.box((0, 0, 0), (6e-3, 6e-3, 6e-3), 1e-3)
    D = np.array([[200.0, 30.0, 0.0], [-10.0, -80.0, 40.0], [0.0, 20.0, -60.0]])  # velocity gradient [1/s]
    v_field = body.positions @ D.T  # each particle keeps its velocity: x(t) = (I + t D) X
    scene = ws.Scene(body, copper, prescribed=[ws.PrescribedVelocity("all", np.ones(body.count, bool), v_field)])
    sim = ws.Simulation(scene)
    sim.run(steps=30)
    s = sim.state
    F_exact = np.eye(3) + sim.t * D
    F = s.F.numpy()
    # the kinematic deformation gradient: positions are exactly (I + tD) X
    assert np.abs(s.X.numpy() - body.positions @ F_exact.T).max() < 1e-15
    assert np.abs(F - F_exact).max() < 1e-12, "f of P-19 must equal the kinematic f"
    J = s.J.numpy()
    assert np.ptp(J) < 1e-12, "j stays uniform"
    # J evolves by h : grad v (no D^j for a uniform pressure); close to det F to O(dt^2) per step
    assert abs(J[0] - np.linalg.det(F_exact)) < 1e-9
    P = s.P.numpy()
    assert np.abs(P - P.mean(axis=0)).max() < 1e-9 * np.abs(P).max(), "stress stays uniform"
    assert np.abs(P).max() > 1e5, "the patch is stressed (test is not trivial)"
    # h = cof f (exact here since grad v is constant through each step)
    sim.update_neighbours()
    for stage, (A, B, W, _te, _to) in enumerate(ws.solver.SSP_RK3):
        sim.integrator.stress()
        sim.integrator.gradients()
        sim.integrator.rates()
        sim.integrator.stage_update(stage, A, B, W)
    f, h = s.f.numpy(), s.h.numpy()
    dtG = sim.info.dt * np.abs(D).max()
    assert np.abs(h - cof(f)).max() < max(1e-13, dtG**2)
    assert np.abs(s.H.numpy() - cof(F)).max() < 1e-10


@pytest.mark.parametrize("interval", [7, 1000])
def test_patch_with_a_kept_reference(copper, interval):
    """A reference kept over several steps (total-Lagrangian windows) gives the same exact kinematics."""
    body = ws.box((0, 0, 0), (6e-3, 6e-3, 6e-3), 1e-3)
    D = np.array([[200.0, 30.0, 0.0], [-10.0, -80.0, 40.0], [0.0, 20.0, -60.0]])
    v_field = body.positions @ D.T
    scene = ws.Scene(body, copper, prescribed=[ws.PrescribedVelocity("all", np.ones(body.count, bool), v_field)])
    sim = ws.Simulation(scene, ws.SolverSettings(reference_interval=interval))
    sim.run(steps=30)
    F_exact = np.eye(3) + sim.t * D
    F_now = np.einsum("aij,ajk->aik", sim.state.f_n.numpy(), sim.state.F.numpy())
    assert np.abs(F_now - F_exact).max() < 1e-12
    assert np.abs(sim.positions() - body.positions @ F_exact.T).max() < 1e-15
    J_now = sim.state.J.numpy() * sim.state.j_n.numpy()
    assert np.ptp(J_now) < 1e-12 and abs(J_now[0] - np.linalg.det(F_exact)) < 1e-9
