"""The stretch-following kernel (SolverSettings.kernel_stretch, METHOD.md §3, kernels/kernel_stretch.py)."""

import sys
from pathlib import Path

import numpy as np
import pytest
import warp as wp

import warp_sph as ws
from warp_sph.kernels import kernel_stretch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validation"))


def test_metric_follows_the_stretch_up_to_its_limit_and_not_the_compression(copper):
    """T = S^-1, S = Q diag(clip(lambda, 1, s_max)) Q^T of V = sqrt(F F^T): a stretch of 2 along a rotated axis
    with the lateral contraction of 1/sqrt(2) gives T = 1/2 along that axis and 1 across it (s_max = 3); s_max = 1.5
    caps it at 1/1.5."""
    body = ws.box((0, 0, 0), (3e-3, 3e-3, 3e-3), 1e-3)
    c, s = np.cos(0.4), np.sin(0.4)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    V = R @ np.diag([2.0, 2**-0.5, 2**-0.5]) @ R.T
    Rot = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(0.3), -np.sin(0.3)], [0.0, np.sin(0.3), np.cos(0.3)]])
    F = V @ Rot  # a rotation of the material does not change the stretch
    for limit, along in ((3.0, 0.5), (1.5, 1 / 1.5)):
        sim = ws.Simulation(ws.Scene(body, copper), ws.SolverSettings(kernel_stretch=limit))
        sim.state.F.assign(np.tile(F, (body.count, 1, 1)))
        minus, reach = wp.zeros(body.count, dtype=wp.float64), wp.zeros(1, dtype=wp.float64)
        chunks = wp.zeros(-(-body.count // 4), dtype=wp.float64)
        kernel_stretch.eval_kernel_metric(sim.particles, limit, minus, 4, chunks, reach)
        expect = R @ np.diag([along, 1.0, 1.0]) @ R.T
        assert np.abs(sim.particles.T.numpy() - expect).max() < 1e-13
        assert np.allclose(minus.numpy(), -min(2.0, limit), rtol=0, atol=1e-13)
        assert abs(reach.numpy()[0] + min(2.0, limit)) < 1e-13  # the largest stretch of all, on the device


def test_off_by_default_and_refused_where_it_does_not_apply_yet(copper):
    assert ws.SolverSettings().kernel_stretch == 1.0
    with pytest.raises(ws.InputError, match="kernel_stretch = 0.5 must lie in"):
        ws.SolverSettings(kernel_stretch=0.5)
    body = ws.box((0, 0, 0), (3e-3, 3e-3, 3e-3), 1e-3)
    with pytest.raises(ws.InputError, match="Verlet skin"):
        ws.Simulation(ws.Scene(body, copper), ws.SolverSettings(kernel_stretch=2.0, verlet_skin=0.3))


def pulled(strain: float, stretch: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Strain, force error against A0 tau/lambda, and the largest layer gap ratio of the block of
    validation/tension_block_study.py pulled by a mirror plane to ``strain`` with ``kernel_stretch = stretch``."""
    import tension_block_study as study

    rows = study.run(0.0, 1.3, strain, 25, stretch, "die")
    e = np.array([r["strain"] for r in rows])
    err = np.array([r["force_error"] for r in rows])
    return e, err, max(r["layer_gap_ratio"] for r in rows)


def test_stretched_block_keeps_the_analytic_force(copper):
    """The stretch-following kernel in every pass (neighbour build, L, gradients, fluxes) on a block pulled by a
    mirror plane to 12% strain, where the metric already shrinks the pulled axis to 1/1.12: the force stays on
    A0 tau/lambda (measured +0.07% at 10%; bound 0.3%) and the layers stay uniform (gap ratio 1.000; bound 1.01)."""
    e, err, gap = pulled(0.12, 4.0)
    assert abs(e[-1] - 0.12) < 0.005
    assert np.abs(err[e > 0.05]).max() < 0.003
    assert gap < 1.01


@pytest.mark.slow
def test_block_pulled_by_a_ghost_die_stays_uniform_past_where_the_isotropic_kernel_tears():
    """A block in uniaxial tension (validation/tension_block_study.py --pull die), reference renewed every step.
    Measured (CPU): the isotropic kernel follows the analytic force within 0.15% to 26% strain and tears at 30%
    (force below half the analytic at 35%); the stretch-following kernel (s_max = 4) stays within 0.27% to 50%, its
    layer gaps within 10% of their mean (1.02 at 40%, 1.045 at 45%, 1.09 at 50%). Bounds: 0.3% for the isotropic
    kernel to 25% and torn by 36%; 0.4% and a gap ratio of 1.05 for the stretch-following one to 42%."""
    e, err, _ = pulled(0.36, 1.0)
    assert np.abs(err[(e > 0.05) & (e < 0.25)]).max() < 0.003
    assert err[-1] < -0.5  # torn by 36%
    e, err, gap = pulled(0.42, 4.0)
    assert abs(e[-1] - 0.42) < 0.01
    assert np.abs(err[e > 0.05]).max() < 0.004
    assert gap < 1.05
