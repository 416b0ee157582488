"""Flat dies by mirror ghosts (FlatDie(ghosts=True), METHOD.md §6 the ghost alternative)."""

import numpy as np
import pytest

import warp_sph as ws
from tests.test_compression import analytic_force
from warp_sph.dies import FlatDie
from warp_sph.runner import smoothstep_ramp


def test_body_moving_with_a_ghost_die_does_not_deform(copper):
    """Galilean invariance: the images of a body translating with the die move with it (v' = -v + 2w)."""
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    w = -10.0
    top = FlatDie("top", point=(0, 0, 4e-3), normal=(0, 0, -1), velocity=(0, 0, w), ghosts=True)
    v0 = np.zeros((body.count, 3))
    v0[:, 2] = w
    sim = ws.Simulation(ws.Scene(body, copper, dies=[top], initial_velocity=v0))
    sim.run(steps=3)
    assert np.abs(sim.state.grad_v.numpy()).max() == 0.0
    assert np.abs(sim.state.v_n.numpy()[:, 2] - w).max() == 0.0
    assert np.abs(sim.die_reaction("top")).max() == 0.0


def test_fixed_ghost_die_is_a_symmetry_plane(copper):
    """A ghost die at rest gives the same motion as a mirror symmetry plane in its place."""

    def run(die: bool) -> np.ndarray:
        body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3, symmetry=[] if die else [("z", 0.0)])
        v0 = np.zeros((body.count, 3))
        v0[:, 2] = -5.0 * np.sin(np.pi * body.positions[:, 0] / 4e-3)
        dies = [FlatDie("floor", point=(0, 0, 0), normal=(0, 0, 1), ghosts=True)] if die else []
        sim = ws.Simulation(ws.Scene(body, copper, dies=dies, initial_velocity=v0))
        sim.run(steps=20)
        return sim.positions()

    np.testing.assert_allclose(run(True), run(False), rtol=0, atol=1e-15)


def test_frictionless_upsetting_with_a_ghost_die():
    """One eighth of a 10 mm cube (mirror planes x, y, z = 0), a cell-centred lattice, the top die a moving
    ghost plane at the face: the force follows F = k(e) A0 H0/h within 1% to 30% height reduction, every
    layer carries the homogeneous plastic strain within 2%, and the energy ledger closes within 1%."""
    mat = ws.Material.copper()
    dx, W, H = 1e-3, 5e-3, 5e-3
    body = ws.box((0, 0, 0), (W, W, H), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)])
    speed, ramp = 10.0, 20e-6
    v_die, u_die = smoothstep_ramp(speed, ramp)
    top = FlatDie("top", point=(0, 0, H), normal=(0, 0, -1), velocity=lambda t: (0, 0, -v_die(t)), ghosts=True)
    sim = ws.Simulation(ws.Scene(body, mat, dies=[top]), ws.SolverSettings(volume_dissipation=False))
    ratio, force = [], []

    def record(s):
        ratio.append(1 - u_die(s.t) / H)
        force.append(4 * s.die_reaction("top")[2])

    sim.run(end_time=ramp + (0.3 * H - u_die(ramp)) / speed, callback=record, every=10)
    ratio, force = np.array(ratio), np.array(force)
    ref = analytic_force(ratio, (2 * W) ** 2, mat)
    window = (ratio < 0.96) & (ratio >= 0.7)
    err = np.abs(force[window] / ref[window] - 1)
    print(f"ghost-die upsetting: max force error {err.max():.3%} for H/H0 in [0.7, 0.96]")
    assert ratio.min() < 0.701 and err.max() < 0.01, f"max force error {err.max():.2%}"
    peeq, z0 = sim.fields()["peeq"], body.positions[:, 2]
    e = np.log(1 / ratio[-1]) - 0.01  # less the elastic part and the last record's lag
    for z in np.unique(z0):
        assert abs(peeq[z0 == z].mean() / e - 1) < 0.02, f"layer z0 = {z}: PEEQ {peeq[z0 == z].mean():.4f}"
    en = sim.energies()
    assert abs(en["balance_error"]) < 0.01 * en["external"], f"balance {en['balance_error'] / en['external']:.2%}"
    assert sim.positions()[:, 2].max() < H - u_die(sim.t), "no particle beyond the die face"


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"normal": (0, 1, 1)}, "along x, y or z"),
        ({"normal": (0, 0, -1), "velocity": (1.0, 0, 0)}, "along its normal"),
    ],
)
def test_bad_ghost_dies_are_refused(kwargs, message):
    with pytest.raises(ws.InputError, match=message):
        FlatDie("top", point=(0, 0, 4e-3), ghosts=True, **kwargs)


def test_ghost_die_too_close_is_refused(copper):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)  # top layer at 3.5 mm
    die = FlatDie("top", point=(0, 0, 3.6e-3), normal=(0, 0, -1), ghosts=True)
    with pytest.raises(ws.InputError, match="dx/2"):
        ws.Simulation(ws.Scene(body, copper, dies=[die]))


def test_coulomb_friction_on_a_ghost_die_raises_the_load_and_closes_the_ledger():
    """The same cube upset by 10% with mu = 0.3 on the ghost die: the top layer spreads less than without
    friction, the load is higher (the friction hill), friction dissipates, and the ledger still closes."""
    mat = ws.Material.copper()
    dx, W, H = 1e-3, 5e-3, 5e-3

    def upset(mu: float):
        body = ws.box((0, 0, 0), (W, W, H), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)])
        v_die, u_die = smoothstep_ramp(10.0, 20e-6)
        top = FlatDie("top", (0, 0, H), (0, 0, -1), velocity=lambda t: (0, 0, -v_die(t)), mu=mu, ghosts=True)
        sim = ws.Simulation(ws.Scene(body, mat, dies=[top]), ws.SolverSettings(volume_dissipation=False))
        sim.run(end_time=20e-6 + (0.1 * H - u_die(20e-6)) / 10.0)
        top_layer = body.positions[:, 2] > H - dx
        spread = sim.positions()[top_layer, 0].max()
        return sim, 4 * sim.die_reaction("top")[2], spread

    free, f_free, spread_free = upset(0.0)
    fric, f_fric, spread_fric = upset(0.3)
    assert spread_fric < spread_free - 0.05 * dx, (spread_fric, spread_free)
    assert f_fric > 1.01 * f_free, (f_fric, f_free)
    e = fric.energies()
    assert e["contact_dissipation"] > 0.005 * e["external"]
    assert abs(e["balance_error"]) < 0.01 * e["external"], f"balance {e['balance_error'] / e['external']:.2%}"


def _upset_flat_block(friction: dict, reduction: float = 0.3):
    """One eighth of a 16 x 16 x 4 mm block (dx 1 mm: two layers in the half height) upset by ``reduction``
    between ghost dies with ``friction``: (die force of the full block [N], frictionless force k(e) A [N],
    sticking slab-method force [N]). The slab estimate for a square of side a and height h with tau = k:
    mean pressure k(e) (1 + a / (3 sqrt(3) h)) (the friction hill over the mean distance a/6 to an edge)."""
    mat = ws.Material.copper()
    dx, W, H = 1e-3, 8e-3, 2e-3
    body = ws.box((0, 0, 0), (W, W, H), dx, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)])
    v_die, u_die = smoothstep_ramp(10.0, 10e-6)
    top = FlatDie("top", (0, 0, H), (0, 0, -1), velocity=lambda t: (0, 0, -v_die(t)), ghosts=True, **friction)
    sim = ws.Simulation(ws.Scene(body, mat, dies=[top]), ws.SolverSettings(volume_dissipation=False))
    sim.run(end_time=10e-6 + (reduction * H - u_die(10e-6)) / 10.0)
    h = H - u_die(sim.t)
    a = 2 * W * np.sqrt(H / h)
    frictionless = mat.yield_stress(np.log(H / h)) * a * a
    return 4 * sim.die_reaction("top")[2], frictionless, frictionless * (1 + a / (3 * np.sqrt(3) * 2 * h))


def test_ghost_die_friction_never_exceeds_the_shear_yield_stress():
    """Sticking on a flat block (half height / side 1:8, 30% upset): the friction stress is capped at k, so the
    load stays near the sticking slab estimate (measured +7% at two layers per half height; without the cap
    the stuck layers lock the block: 33 times the estimate). Tresca m = 1 is the same law as mu = inf, and
    Coulomb mu = 0.3 lies between frictionless and sticking."""
    stick, free, slab = _upset_flat_block({"mu": float("inf")})
    print(f"sticking: F = {stick:.4e} N, slab {slab:.4e} N ({stick / slab - 1:+.1%}), frictionless {free:.4e} N")
    assert 0.9 * slab < stick < 1.12 * slab
    tresca, _, _ = _upset_flat_block({"friction_factor": 1.0})
    assert tresca == pytest.approx(stick, rel=1e-12)
    coulomb, _, _ = _upset_flat_block({"mu": 0.3})
    assert 1.05 * free < coulomb < stick


def test_the_ledger_closes_when_a_ghost_die_comes_into_contact():
    """A ghost die starting 1 mm (one dx) above the block comes into contact at 10 m/s: the images act from a
    support away, with a large velocity jump, so the upwind terms of the ghost pairs are large. The die's work
    is its central pair force times its velocity (the upwind part is the dissipation's): the ledger closes
    within 1% (measured 0.3%; with the upwind part in the die's work the error was 22-99%)."""
    mat = ws.Material.copper()
    body = ws.box((0, 0, 0), (6e-3, 6e-3, 4e-3), 1e-3, symmetry=[("x", 0.0), ("y", 0.0), ("z", 0.0)])
    v_die, u_die = smoothstep_ramp(10.0, 10e-6)
    top = FlatDie("top", (0, 0, 5e-3), (0, 0, -1), velocity=lambda t: (0, 0, -v_die(t)), ghosts=True)
    sim = ws.Simulation(ws.Scene(body, mat, dies=[top]))
    sim.run(end_time=10e-6 + (1.2e-3 - u_die(10e-6)) / 10.0)
    e = sim.energies()
    assert e["external"] > 0.5 * e["plastic"] > 0
    assert abs(e["balance_error"]) < 0.01 * e["external"], f"balance {e['balance_error'] / e['external']:.2%}"


def test_moving_ghost_die_needs_the_reference_renewed_every_step(copper):
    """A moving ghost die mirrors across its face where it is now: with a kept reference the images would sit where
    the die was, so such a set-up is refused before any step; a ghost die at rest (a rigid wall) is accepted."""
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    moving = FlatDie("top", point=(0, 0, 4e-3), normal=(0, 0, -1), velocity=(0, 0, -1.0), ghosts=True)
    for interval in (0, 5):
        with pytest.raises(ws.InputError, match="moving ghost dies \\['top'\\]"):
            ws.Simulation(ws.Scene(body, copper, dies=[moving]), ws.SolverSettings(reference_interval=interval))
    wall = FlatDie("floor", point=(0, 0, 0), normal=(0, 0, 1), ghosts=True)
    sim = ws.Simulation(ws.Scene(body, copper, dies=[wall]), ws.SolverSettings(reference_interval=0))
    assert sim.dies.ghost_names == ["floor"]
