"""METHOD.md §8.4: a plane longitudinal wave in a laterally constrained column travels at c_p."""

import numpy as np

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
