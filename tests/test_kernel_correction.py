"""METHOD.md §8.1: the corrected gradient reproduces linear fields exactly, corners included."""

import numpy as np
import pytest

import warp_sph as ws


def bodies():
    dx = 1e-3
    yield "box", ws.box((0, 0, 0), (8e-3, 6e-3, 5e-3), dx)
    yield "quarter-cylinder-layers", ws.cylinder(4e-3, (0.0, 6e-3), dx, "quarter", symmetry_z=[0.0], plane_layer=True)
    yield "quarter-cylinder-mirror", ws.cylinder(4e-3, (0.0, 6e-3), dx, "quarter", symmetry_z=[0.0])
    # layers dx/3 apart near the mid-plane, dx from 4 mm on: the kernel on the uniform lattice they were mapped from
    graded = ws.AxialGrading(1.0 / 3.0, 1.5e-3, 2.5e-3)
    yield "quarter-cylinder-graded", ws.cylinder(4e-3, (0.0, 8e-3), dx, "quarter", symmetry_z=[0.0], z_grading=graded)


@pytest.mark.parametrize("name,body", list(bodies()))
def test_corrected_gradient_is_exact_for_linear_fields(name, body, copper):
    settings = ws.SolverSettings(reference_interval=0 if body.kernel_positions is not None else 1)
    sim = ws.Simulation(ws.Scene(body, copper), settings)
    sim.update_neighbours()
    s = sim.state
    X = s.X.numpy().copy()
    # sum_b V_b (X_b - X_a) (x) grad~ w_b(X_a) = I: the gradient of the position field
    s.v.assign(X)
    sim._gradients()
    G = s.grad_v.numpy()
    err = np.abs(G - np.eye(3)).max()
    assert err < 1e-12, f"{name}: max |sum V (X_b - X_a) (x) grad~w - I| = {err:.2e}"
    if body.symmetry_planes and not body.plane_layer:
        # mirror images carry mirrored fields: a linear field must respect the symmetry
        A, c = np.diag([0.3, -1.2, 0.7]), np.zeros(3)
    else:
        A = np.array([[0.3, -1.2, 0.7], [2.0, 0.1, -0.4], [-0.5, 0.9, 1.6]])
        c = np.array([0.2, -0.1, 0.3])
    s.v.assign(X @ A.T + (0.0 if body.symmetry_planes else 1.0))
    s.p.assign(X @ c + 5.0)
    sim._gradients()
    G, gp = s.grad_v.numpy(), s.grad_p.numpy()
    assert np.abs(G - A).max() < 1e-10 * np.abs(A).max()
    assert np.abs(gp - c).max() < 1e-10 * max(np.abs(c).max(), 1.0)
    # boundary (corner) particles have the fewest neighbours and are still exact
    counts = sim.count.numpy()
    if not body.symmetry_planes or body.plane_layer:
        assert counts.min() < 0.35 * counts.max(), "the body should contain corner particles"
    assert sim.info.regularised == 0
