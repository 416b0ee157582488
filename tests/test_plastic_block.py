"""A homogeneous block in uniaxial tension follows the analytic force curve."""

import numpy as np

import warp_sph as ws
from warp_sph.runner import smoothstep_ramp

# Linear hardening strong enough (H > k) that homogeneous tension stays stable to 20% strain
# (the necking steel reaches Considere's point at 12% and would neck in the block instead).
HARD = ws.Material(E=200e9, nu=0.3, rho0=7850.0, tau0=300e6, H=1.5e9, name="hardening-steel")


def analytic_force(stretch: np.ndarray, area0: float, mat: ws.Material) -> np.ndarray:
    """Uniaxial stress: F = A0 tau / lam with tau = k(e), e = ln(lam) - tau / E (Kirchhoff)."""
    tau = np.full_like(stretch, mat.tau0)
    for _ in range(50):
        e = np.maximum(np.log(stretch) - tau / mat.E, 0.0)
        tau = np.array([mat.yield_stress(x) for x in e])
    return area0 * tau / stretch


def test_block_in_uniaxial_tension_follows_the_analytic_curve():
    dx, W, L = 1e-3, 4e-3, 6e-3
    # one eighth of a 8 x 8 x 12 mm block: mirror planes x = 0, y = 0, z = 0; the top layer pulled
    body = ws.box((0, 0, 0), (W, W, L), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)], node_faces=[("z", L)])
    v_top, u_top = smoothstep_ramp(10.0, 20e-6)  # 10 m/s reached smoothly: quasi-static
    top = ws.PrescribedVelocity("top", lambda x: x[:, 2] > L - 1e-6, lambda t: (0, 0, v_top(t)), (False, False, True))
    # D^j off: in slow loading it lets det F drift from J (measured -12% force at 20% with it on)
    settings = ws.SolverSettings(volume_dissipation=False)
    sim = ws.Simulation(ws.Scene(body, HARD, prescribed=[top]), settings)
    strain, force = [], []

    def record(s):
        strain.append(u_top(s.t) / L)
        force.append(4 * s.reaction("top")[2])  # full cross-section 2W x 2W

    t_end = 20e-6 + (0.2 * L - u_top(20e-6)) / 10.0
    sim.run(end_time=t_end, callback=record, every=10)
    strain, force = np.array(strain), np.array(force)
    ref = analytic_force(1 + strain, (2 * W) ** 2, HARD)
    window = (strain > 0.02) & (strain <= 0.2)
    err = np.abs(force[window] / ref[window] - 1)
    assert strain.max() > 0.199
    assert err.max() < 0.02, f"force vs analytic: max error {err.max():.3%}"
