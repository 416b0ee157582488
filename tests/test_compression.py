"""A block between frictionless dies follows homogeneous upsetting, F = k(e) A0 H0/h."""

import numpy as np

import warp_sph as ws
from warp_sph.dies import FlatDie
from warp_sph.runner import smoothstep_ramp


def analytic_force(h_ratio: np.ndarray, area0: float, mat: ws.Material) -> np.ndarray:
    """F = k(e) A0 H0/h with e = ln(H0/h) - k/E (plastic strain of the homogeneous upsetting)."""
    k = np.full_like(h_ratio, mat.tau0)
    for _ in range(50):
        e = np.maximum(np.log(1 / h_ratio) - k / mat.E, 0.0)
        k = np.array([mat.yield_stress(x) for x in e])
    return k * area0 / h_ratio


def test_frictionless_upsetting_matches_the_analytic_force():
    mat = ws.Material.copper()
    dx, W, H = 1e-3, 5e-3, 5e-3  # one eighth of a 10 x 10 x 10 mm block (mirror planes x, y, z = 0)
    # a particle layer on the face under the die (half volume), the die face dx/2 beyond it: a
    # cell-centred layer dx/2 below the die instead gives a 9-14% too high force (docs/VALIDATION.md)
    body = ws.box((0, 0, 0), (W, W, H), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)], node_faces=[("z", H)])
    speed, ramp = 10.0, 20e-6
    v_die, u_die = smoothstep_ramp(speed, ramp)
    die_z0 = H + 0.5 * dx
    top = FlatDie("top", point=(0, 0, die_z0), normal=(0, 0, -1), velocity=lambda t: (0, 0, -v_die(t)), mu=0.0)
    sim = ws.Simulation(ws.Scene(body, mat, dies=[top]), ws.SolverSettings(volume_dissipation=False))
    ratio, force = [], []

    def record(s):
        ratio.append(1 - u_die(s.t) / H)
        force.append(4 * s.die_reaction("top")[2])  # full 10 x 10 mm section; the body pushes the die up (+z)

    sim.run(end_time=ramp + (0.3 * H - u_die(ramp)) / speed, callback=record, every=10)
    ratio, force = np.array(ratio), np.array(force)
    ref = analytic_force(ratio, (2 * W) ** 2, mat)
    window = (ratio < 0.98) & (ratio >= 0.7)
    err = np.abs(force[window] / ref[window] - 1)
    assert ratio.min() < 0.701
    print(f"frictionless upsetting: max force error {err.max():.3%} for H/H0 in [0.7, 0.98]")
    assert err.max() < 0.03, f"die force vs F = k A0 H0/h: max error {err.max():.2%}"
    z = sim.state.X.numpy()[:, 2]
    assert z.max() <= sim.die_points[0][2] - 0.5 * dx + 1e-12, "no particle closer than dx/2 to the die"
    # energy ledger: the die's work is accounted for by kinetic + stored + plastic + dissipations
    e = sim.energies()
    print({k: f"{v:.4e}" for k, v in e.items()})
    assert e["external"] > 0 and e["plastic"] > 0.5 * e["external"]
    assert abs(e["balance_error"]) < 0.01 * e["external"], (
        f"energy balance error {e['balance_error'] / e['external']:.2%}"
    )
    assert e["contact_dissipation"] < 0.01 * e["external"], "frictionless dies dissipate only by impacts"
