"""Neighbour lists: overflow grows the capacity and redoes the build, never truncates."""

import numpy as np

import warp_sph as ws


def test_capacity_overflow_grows_and_gives_identical_results(copper):
    body = ws.box((0, 0, 0), (6e-3, 5e-3, 4e-3), 1e-3)
    rng = np.random.default_rng(5)
    v0 = rng.normal(scale=1.0, size=(body.count, 3))
    runs = {}
    for cap in (4, 0):
        sim = ws.Simulation(ws.Scene(body, copper, initial_velocity=v0), ws.SolverSettings(neighbour_capacity=cap))
        sim.step()
        if cap == 4:
            assert sim.info.regrowths >= 1 and sim.capacity >= sim.info.max_neighbours > 4
        sim.run(steps=5)
        runs[cap] = sim.state.numpy()
        assert sim.count.numpy().max() <= sim.capacity
    for name in ("x", "v", "F", "J"):
        np.testing.assert_array_equal(runs[4][name], runs[0][name], err_msg=name)


def test_instability_stops_with_step_time_and_particle(copper):
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 4e-3), 1e-3)
    sim = ws.Simulation(ws.Scene(body, copper))
    sim.run(steps=2)
    J = sim.state.J.numpy().copy()
    J[17] = np.nan  # a forced fault
    sim.state.J.assign(J)
    try:
        sim.step()
    except ws.SimulationError as exc:
        msg = str(exc)
        assert "step 3" in msg and "particle" in msg and "t = " in msg
    else:
        raise AssertionError("a NaN in J must stop the run")


def test_memory_estimate_covers_the_allocations(copper):
    body = ws.box((0, 0, 0), (6e-3, 5e-3, 4e-3), 1e-3)
    sim = ws.Simulation(ws.Scene(body, copper))
    allocated = sum(a.capacity for a in sim.state.numpy_arrays())
    allocated += sim.neighbours.capacity + sim.count.capacity
    estimate = ws.solver.estimate_device_bytes(sim.n, sim.capacity)
    assert allocated <= estimate < 1.3 * allocated + 200_000


def test_mirror_images_reach_every_particle_within_the_support_of_a_plane(copper):
    """Particles 1.3-2.6 dx from a mirror plane see the images of the first layers (a regression: the search
    once queried images only for particles within half a support, leaving the second layer 71 of 80)."""
    body = ws.box((0, 0, 0), (8e-3, 8e-3, 8e-3), 1e-3, symmetry=[("z", 0.0)])
    sim = ws.Simulation(ws.Scene(body, copper))
    sim.ensure_neighbours()
    x, count = body.positions, sim.count.numpy()
    column = (np.abs(x[:, 0] - 4.5e-3) < 1e-9) & (np.abs(x[:, 1] - 4.5e-3) < 1e-9)
    interior = count[column & (np.abs(x[:, 2] - 4.5e-3) < 1e-9)][0]
    for z in (0.5e-3, 1.5e-3, 2.5e-3):  # the layers within the support (2.6 dx) of the plane
        assert count[column & (np.abs(x[:, 2] - z) < 1e-9)][0] == interior, z
