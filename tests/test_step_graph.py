"""The optimised step (stages replayed from a captured graph, one host synchronisation per step) against the
plain one (every kernel launched from Python): the same result to the bit on the CPU device (the graph replays the
same launches in the same order, so nothing less than equality is expected)."""

import numpy as np
import pytest

import warp_sph as ws
from warp_sph.kernels import fluxes


def _pulled_block(copper: ws.Material) -> ws.Scene:
    """A plastic copper block on two symmetry planes, its top layer pulled up with a time-dependent speed,
    a random velocity on top: symmetry images, prescribed velocities at the three stage times, the return map."""
    dx = 1.0e-3
    planes = [("x", 0.0), ("y", 0.0)]
    body = ws.box((0, 0, 0), (5 * dx, 5 * dx, 6 * dx), dx, symmetry=planes, node_faces=[("z", 6 * dx)])
    top = ws.PrescribedVelocity("top", lambda x: x[:, 2] > 5.9 * dx, lambda t: (0.0, 0.0, 40.0 + 2.0e7 * t),
                                components=(False, False, True))  # fmt: skip
    v0 = np.random.default_rng(3).normal(scale=2.0, size=(body.count, 3))
    return ws.Scene(body, copper, prescribed=[top], initial_velocity=v0, name="pulled-block")


def _run(scene: ws.Scene, graph: bool, steps: int, regrow_at: int | None = None, **kw) -> ws.Simulation:
    sim = ws.Simulation(scene, ws.SolverSettings(device="cpu", graph=graph, **kw))
    for k in range(steps):
        if k == regrow_at:  # new neighbour arrays: a captured graph must not be replayed on the old ones
            sim.neighbour_search.allocate(sim.capacity + 7)
            sim.reference_fresh = True
        sim.step()
    return sim


@pytest.mark.parametrize("kw", [{}, {"reference_interval": 3, "angular_momentum_projection": True}])
def test_graph_replay_reproduces_the_plain_step(kw: dict) -> None:
    scene = _pulled_block(ws.Material.copper())
    plain = _run(scene, False, 12, regrow_at=6, **kw)
    replay = _run(scene, True, 12, regrow_at=6, **kw)
    assert replay.integrator.graph is not None, "the pulled block is eligible for the replayed step"
    assert plain.t == replay.t and plain.step_count == replay.step_count
    a, b = plain.state.numpy(), replay.state.numpy()
    moved = np.abs(a["x_n"] - scene.body.positions).max()
    assert moved > 1e-6, "the test problem moves"
    for name in a:
        assert np.array_equal(a[name], b[name]), f"state '{name}' differs between the plain and the replayed step"
    assert np.array_equal(plain.reaction("top"), replay.reaction("top"))
    assert plain.energies() == replay.energies()
    assert a["e_p"].max() > 0, "the return map acted"


def test_graph_replay_with_a_ghost_wall_at_rest(copper: ws.Material) -> None:
    """A block thrown at a frictionless ghost wall (the Taylor bar's wall): replayed, and equal to the bit."""
    dx = 1.0e-3
    body = ws.box((0, 0, 0), (4 * dx, 4 * dx, 4 * dx), dx, symmetry=[("x", 0.0)])
    wall = ws.dies.FlatDie("wall", point=(0, 0, 0), normal=(0, 0, 1), ghosts=True)
    scene = ws.Scene(
        body, ws.Material.copper(), dies=[wall], initial_velocity=np.tile([0.0, 0.0, -60.0], (body.count, 1))
    )
    plain, replay = _run(scene, False, 8), _run(scene, True, 8)
    assert replay.integrator.graph is not None and plain.integrator.graph is None
    a, b = plain.state.numpy(), replay.state.numpy()
    for name in a:
        assert np.array_equal(a[name], b[name]), f"state '{name}' differs between the plain and the replayed step"
    fa, fb = plain.die_reaction("wall"), replay.die_reaction("wall")
    assert fa[2] < 0 and np.array_equal(fa, fb), "the wall is pushed, by the same force"
    assert plain.energies() == replay.energies()


def test_a_scene_with_dies_steps_without_the_graph(copper: ws.Material) -> None:
    dx = 1.0e-3
    body = ws.box((0, 0, 0), (4 * dx, 4 * dx, 4 * dx), dx)
    die = ws.dies.FlatDie("top", point=(0, 0, 4.5 * dx), normal=(0, 0, -1), velocity=(0, 0, -5.0))
    sim = ws.Simulation(ws.Scene(body, copper, dies=[die]), ws.SolverSettings(device="cpu"))
    sim.run(steps=3)
    assert sim.integrator.graph is None, "dies are integrated on the host at every stage: no replay"
    assert sim.die_points[0][2] < 4.5 * dx, "the die moved"


def test_neighbour_major_lists_give_the_same_step(monkeypatch: pytest.MonkeyPatch) -> None:
    """The GPU's memory order of the neighbour lists (neighbour-major, indexed through strides) on the CPU: the
    same entries in the same order, so the same result to the bit."""
    scene = _pulled_block(ws.Material.copper())
    plain = _run(scene, True, 6)
    monkeypatch.setattr(ws.solver.neighbours, "neighbour_major", lambda: True)
    strided = _run(scene, True, 6, regrow_at=3)
    assert not strided.neighbours.is_contiguous and plain.neighbours.is_contiguous
    k = min(plain.capacity, strided.capacity)
    assert np.array_equal(plain.neighbours.numpy()[:, :k], strided.neighbours.numpy()[:, :k]), "the same lists"
    a, b = plain.state.numpy(), strided.state.numpy()
    for name in a:
        assert np.array_equal(a[name], b[name]), f"state '{name}' differs with neighbour-major lists"


def test_a_failed_capture_falls_back_to_plain_launches(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the device cannot capture (an old driver), the step warns once and launches one by one: same result."""
    scene = _pulled_block(ws.Material.copper())
    plain = _run(scene, False, 4)

    class NoCapture:
        def __init__(self, *args, **kwargs) -> None:
            pass

        def __enter__(self):
            raise RuntimeError("capture not supported here")

        def __exit__(self, *exc) -> None:
            return None

    monkeypatch.setattr(ws.solver.integrator.wp, "ScopedCapture", NoCapture)
    with pytest.warns(RuntimeWarning, match="graph capture failed"):
        fallback = _run(scene, True, 4)
    assert fallback.integrator.graph is None and fallback.integrator.graph_unavailable
    a, b = plain.state.numpy(), fallback.state.numpy()
    for name in a:
        assert np.array_equal(a[name], b[name]), f"state '{name}' differs after the fallback"


def test_verlet_skin_gives_the_same_neighbours_and_step() -> None:
    """Verlet skin: neighbour lists selected from candidates built with 2h + 0.3 dx and rebuilt only when
    a particle has moved 0.15 dx: at every step the same neighbour sets as the plain query, and the state after
    80 steps within 1e-12 relative (the lists' order differs, so the sums round differently)."""
    scene = _pulled_block(ws.Material.copper())
    plain = ws.Simulation(scene, ws.SolverSettings(device="cpu"))
    skin = ws.Simulation(scene, ws.SolverSettings(device="cpu", verlet_skin=0.3))
    for _ in range(80):
        plain.step()
        skin.step()
        np.testing.assert_array_equal(plain.count.numpy(), skin.count.numpy())
    rows_p, rows_s = plain.neighbours.numpy(), skin.neighbours.numpy()
    for a in range(plain.n):
        c = plain.count.numpy()[a]
        assert sorted(rows_p[a, :c]) == sorted(rows_s[a, :c]), f"particle {a} has other neighbours"
    builds = skin.neighbour_search.candidate_builds
    assert 2 <= builds < 20, f"{builds} candidate builds in 80 steps"
    a, b = plain.state.numpy(), skin.state.numpy()
    for name in ("x_n", "v_n", "F", "J", "e_p", "L"):
        scale = np.abs(a[name]).max()
        assert np.abs(a[name] - b[name]).max() <= 1e-12 * scale, f"state '{name}' differs beyond round-off"


def test_verlet_skin_is_refused_with_ghost_dies() -> None:
    dx = 1.0e-3
    body = ws.box((0, 0, 0), (4 * dx, 4 * dx, 4 * dx), dx)
    wall = ws.dies.FlatDie("wall", point=(0, 0, 0), normal=(0, 0, 1), ghosts=True)
    scene = ws.Scene(body, ws.Material.copper(), dies=[wall])
    with pytest.raises(ws.InputError, match="verlet_skin"):
        ws.Simulation(scene, ws.SolverSettings(device="cpu", verlet_skin=0.3))


def test_every_lever_together_reproduces_the_plain_step() -> None:
    """The identity check with all the levers at once: graph replay, Verlet skin 0.3 dx and a Z-order re-sort
    every 10 steps against plain launches with none of them, the pulled plastic block in a shuffled order, 60 steps:
    every output field (body order) within 1e-12 of its largest magnitude."""
    scene = _pulled_block(ws.Material.copper())
    rng = np.random.default_rng(5)
    perm = rng.permutation(scene.body.count)
    shuffled = ws.Scene(scene.body.reordered(perm), scene.material, prescribed=scene.prescribed,
                        initial_velocity=scene.initial_velocity[perm], name="pulled-block-shuffled")  # fmt: skip
    plain = _run(shuffled, graph=False, steps=60)
    fast = _run(shuffled, graph=True, steps=60, verlet_skin=0.3, reorder_interval=10)
    assert fast.neighbour_search.candidate_builds < 60, "the skin must skip rebuilds"
    assert not np.array_equal(fast.particle_ids, np.arange(fast.n)), "the rows must have been re-sorted"
    a, b = plain.fields(), fast.fields()
    assert a["peeq"].max() > 1e-3, "the block must yield"
    for name in ("position", "velocity", "pressure", "von_mises", "peeq", "J"):
        scale = np.abs(a[name]).max()
        assert np.abs(a[name] - b[name]).max() <= 1e-12 * scale, f"field '{name}' differs beyond round-off"


@pytest.mark.parametrize("lanes", [3, 8])
def test_neighbour_lanes_give_the_one_lane_result_to_round_off(lanes: int) -> None:
    """Several threads per particle in the gradient and flux passes (SolverSettings.neighbour_lanes): the same
    sums in another order, so the state agrees with one lane to round-off (1e-12 of each field's largest value,
    the issue-7 criterion) and a repeat is bitwise the same (the lanes are added in a fixed order). 3 lanes do not
    divide the neighbour counts; 8 leave some lanes of the sparse edge particles with no neighbour."""
    scene = _pulled_block(ws.Material.copper())
    one = _run(scene, True, 12, reference_interval=3, volume_dissipation=True)
    many = _run(scene, True, 12, reference_interval=3, volume_dissipation=True, neighbour_lanes=lanes)
    again = _run(scene, True, 12, reference_interval=3, volume_dissipation=True, neighbour_lanes=lanes)
    a, b, c = one.state.numpy(), many.state.numpy(), again.state.numpy()
    assert np.abs(a["x_n"] - scene.body.positions).max() > 1e-6 and a["e_p"].max() > 0, "the block moves and yields"
    for name in a:
        scale = max(np.abs(a[name]).max(), 1e-300)
        assert np.abs(a[name] - b[name]).max() <= 1e-12 * scale, f"state '{name}' with {lanes} lanes"
        assert np.array_equal(b[name], c[name]), f"state '{name}': {lanes} lanes not deterministic"
    assert abs(many.energies()["plastic"] / one.energies()["plastic"] - 1) < 1e-12
    assert many.integrator.flux_lanes.shape == (many.n, lanes) and any(not np.array_equal(a[n], b[n]) for n in a), (
        "the lanes must have run (their sums in another order leave round-off differences)"
    )


def test_neighbour_lanes_are_checked() -> None:
    for bad in (0, 65, 2.5):
        with pytest.raises(ws.InputError, match="neighbour_lanes"):
            ws.SolverSettings(neighbour_lanes=bad)


def test_neighbour_lanes_with_a_ghost_wall(copper: ws.Material) -> None:
    """The lanes' sums include the ghost die's share of the pair terms: 4 lanes give one lane's wall force, upwind
    dissipation and state to round-off."""
    dx = 1.0e-3
    body = ws.box((0, 0, 0), (4 * dx, 4 * dx, 4 * dx), dx, symmetry=[("x", 0.0)])
    wall = ws.dies.FlatDie("wall", point=(0, 0, 0), normal=(0, 0, 1), ghosts=True)
    scene = ws.Scene(body, copper, dies=[wall], initial_velocity=np.tile([0.0, 0.0, -60.0], (body.count, 1)))
    one, four = _run(scene, True, 8), _run(scene, True, 8, neighbour_lanes=4)
    fa, fb = one.die_reaction("wall"), four.die_reaction("wall")
    assert fa[2] < 0 and abs(fb[2] / fa[2] - 1) < 1e-12, "the wall is pushed, by the same force"
    a, b = one.state.numpy(), four.state.numpy()
    for name in a:
        assert np.abs(a[name] - b[name]).max() <= 1e-12 * max(np.abs(a[name]).max(), 1e-300), name
    ea, eb = one.energies(), four.energies()
    da, db = ea["numerical_dissipation"], eb["numerical_dissipation"]
    assert da > 0 and abs(db / da - 1) < 1e-10


def test_compact_records_move_the_state_by_float32_round_off_only() -> None:
    """SolverSettings.compact_records keeps the flux pass's copies of the neighbours' fields in float32 while every
    sum and the state stay float64: on the pulled plastic block over 30 steps the committed state stays within 2e-7 of
    each field's largest magnitude from the float64 run (measured: 7.7e-8 for the upwind dissipation, 3.1e-8 for the
    velocity, 1.2e-8 for the plastic strain), the last stage's rates within 1e-6 (the upwind force, a difference of
    neighbouring velocities: 5.4e-7), and the run is not the float64 one (the records were rounded)."""
    scene = _pulled_block(ws.Material.copper())
    exact = _run(scene, True, 30, volume_dissipation=True)
    compact = _run(scene, True, 30, volume_dissipation=True, compact_records=True)
    assert compact.integrator.records.dtype is fluxes.CompactNeighbourRecord
    a, b = exact.state.numpy(), compact.state.numpy()
    assert a["e_p"].max() > 1e-3, "the block must yield"
    committed = ("x_n", "v_n", "F", "H", "J", "V", "bbar_e", "e_p", "plastic_work", "numerical_dissipation")
    for names, bound in ((committed, 2e-7), (("force", "upwind_force", "dissipation_rate", "dj_dt"), 1e-6)):
        for name in names:
            scale = np.abs(a[name]).max()
            assert np.abs(a[name] - b[name]).max() <= bound * scale, f"'{name}' beyond float32 round-off"
    assert np.abs(a["v_n"] - b["v_n"]).max() > 1e-12 * np.abs(a["v_n"]).max(), "the records must have been float32"
