"""METHOD.md §8.4: a plane longitudinal wave in a laterally constrained column travels at c_p."""

import numpy as np
import pytest

import warp_sph as ws


def test_plane_wave_speed_matches_cp(copper):
    dx, L, W = 1e-3, 80e-3, 2e-3
    planes = [("y", 0.0), ("y", W), ("z", 0.0), ("z", W)]
    body = ws.box((0, 0, 0), (L, W, W), dx, symmetry=planes, plane_layer=True)
    v0 = 0.1  # [m/s]
    ramp = 10 * dx / copper.cp  # smooth start over 10 dx of travel
    law = lambda t: (v0 * min(1.0, t / ramp), 0.0, 0.0)  # noqa: E731
    end = lambda x: x[:, 0] < 0.6 * dx  # noqa: E731
    driven = ws.PrescribedVelocity("end", end, law)
    # uniaxial strain: every particle's lateral velocity held at zero (symmetry planes alone,
    # without mirror ghosts, leave the interior layers a few per cent of lateral freedom)
    lateral = ws.PrescribedVelocity("lateral", lambda x: ~end(x), (0.0, 0.0, 0.0), components=(False, True, True))
    sim = ws.Simulation(ws.Scene(body, copper, prescribed=[driven, lateral]))
    x = body.positions[:, 0]
    stations = [25e-3, 55e-3]
    idx = [np.abs(x - s) < 0.6 * dx for s in stations]
    arrival = [None, None]
    prev = [0.0, 0.0]
    t_prev = 0.0

    def watch(s):
        nonlocal t_prev
        v = s.state.v_n.numpy()[:, 0]
        for k in range(2):
            u = v[idx[k]].mean()
            if arrival[k] is None and u >= 0.5 * v0:
                arrival[k] = t_prev + (0.5 * v0 - prev[k]) / (u - prev[k]) * (s.t - t_prev)
            prev[k] = u
        t_prev = s.t

    sim.run(end_time=(stations[1] + 20 * dx) / copper.cp, callback=watch)
    assert None not in arrival, "the front did not reach the stations"
    c = (stations[1] - stations[0]) / (arrival[1] - arrival[0])
    assert abs(c / copper.cp - 1) < 0.02, f"wave speed {c:.1f} m/s vs c_p = {copper.cp:.1f} m/s"


@pytest.mark.parametrize("floor", [0.0, 0.8])
def test_time_step_follows_p30_and_its_length_floor(copper, floor):
    """dt = alpha max(min |x_a - x_b|, floor dx) / c_p: a body squeezed to half its spacing in z halves the
    paper's dt (floor 0); a floor of 0.8 dx keeps dt at 0.8 of the unsqueezed one."""
    body = ws.box((0, 0, 0), (6e-3, 6e-3, 6e-3), 1e-3)
    body.positions[:, 2] *= 0.5  # the smallest pair distance becomes dx/2
    sim = ws.Simulation(ws.Scene(body, copper), ws.SolverSettings(cfl_length_floor=floor))
    sim.ensure_neighbours()
    length = max(0.5, floor) * body.dx
    assert sim.info.dt == pytest.approx(0.3 * length / copper.cp, rel=1e-12)
