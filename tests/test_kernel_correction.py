"""METHOD.md §8.1: the corrected gradient reproduces linear fields exactly, corners included."""

import numpy as np
import pytest

import warp_sph as ws


def bodies():
    dx = 1e-3
    yield "box", ws.box((0, 0, 0), (8e-3, 6e-3, 5e-3), dx)
    yield "quarter-cylinder-layers", ws.cylinder(4e-3, (0.0, 6e-3), dx, "quarter", symmetry_z=[0.0], plane_layer=True)
    yield "quarter-cylinder-mirror", ws.cylinder(4e-3, (0.0, 6e-3), dx, "quarter", symmetry_z=[0.0])


@pytest.mark.parametrize("name,body", list(bodies()))
def test_corrected_gradient_is_exact_for_linear_fields(name, body, copper):
    sim = ws.Simulation(ws.Scene(body, copper))
    sim.update_neighbours()
    s = sim.state
    X = s.X.numpy().copy()
    # sum_b V_b (X_b - X_a) (x) grad~ w_b(X_a) = I: the gradient of the position field
    s.v.assign(X)
    sim.integrator.gradients()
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
    sim.integrator.gradients()
    G, gp = s.grad_v.numpy(), s.grad_p.numpy()
    assert np.abs(G - A).max() < 1e-10 * np.abs(A).max()
    assert np.abs(gp - c).max() < 1e-10 * max(np.abs(c).max(), 1.0)
    # boundary (corner) particles have the fewest neighbours and are still exact
    counts = sim.count.numpy()
    if not body.symmetry_planes or body.plane_layer:
        assert counts.min() < 0.35 * counts.max(), "the body should contain corner particles"
    assert sim.info.regularised == 0


def graded_rod(copper, dx=0.5e-3):
    """A quarter rod with layers dx/3 apart for |z| < 1.5 mm, back to dx over the next 3 mm (total Lagrangian)."""
    grading = ws.AxialGrading(1.0 / 3.0, 1.5e-3, 3e-3)
    body = ws.cylinder(3e-3, (0.0, 9e-3), dx, "quarter", symmetry_z=[0.0], z_grading=grading)
    sim = ws.Simulation(ws.Scene(body, copper), ws.SolverSettings(reference_interval=0))
    sim.update_neighbours()
    return body, sim


def test_graded_lattice_gradients_are_exact_where_the_map_is_linear(copper):
    body, sim = graded_rod(copper)
    s = sim.state
    X = s.X.numpy().copy()
    A = np.diag([0.3, -1.2, 0.7])  # symmetric about the three planes
    s.v.assign(X @ A.T)
    sim.integrator.gradients()
    err = np.abs(s.grad_v.numpy() - A).max(axis=(1, 2)) / np.abs(A).max()
    support_k = 2.0 * sim.h  # in kernel coordinates
    xi = body.kernel_positions[:, 2]
    g = ws.AxialGrading(1.0 / 3.0, 1.5e-3, 3e-3)
    fine = xi < g.xi_of_z(1.5e-3) - support_k
    coarse = xi > g.xi_of_z(4.5e-3) + support_k
    assert fine.sum() > 50 and coarse.sum() > 50
    assert err[fine].max() < 1e-10 and err[coarse].max() < 1e-10
    # in the ramp the map is curved over a support: a second-order error, small at this ramp length
    assert err.max() < 0.02, f"largest relative gradient error in the ramp {err.max():.2e}"
    assert sim.info.regularised == 0


def test_graded_lattice_keeps_a_constant_stress_force_free(copper):
    # the constant-stress patch test: with the kernel, its volumes and M on the uniform lattice the interior pair
    # sums cancel as on a uniform lattice (with M from the X differences they left ~6% of P / r0 in the ramp)
    body, sim = graded_rod(copper)
    s = sim.state
    P = np.diag([0.0, 0.0, 700e6])  # [Pa]
    s.PL.assign(np.einsum("ij,njk->nik", P, s.L.numpy()))
    for arr in (s.v, s.p, s.grad_v, s.grad_p):
        arr.zero_()
    sim.integrator.rates()
    X = s.X.numpy()
    reach = 2.0 * sim.h + body.dx  # a support beyond the outermost particles: surface forces are real
    inside = (np.hypot(X[:, 0], X[:, 1]) < 3e-3 - reach) & (X[:, 2] < 9e-3 - reach)
    density = np.abs(s.force.numpy()[inside, 2]) / s.V.numpy()[inside]
    assert inside.sum() > 50
    # round-off (~1e-13 P / R measured); the X-difference M of the first version left ~6e-2 P / R in the ramp
    assert density.max() < 1e-9 * 700e6 / 3e-3, f"largest force density {density.max():.3e} N/m^3"
