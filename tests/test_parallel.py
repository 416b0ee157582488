"""The decomposed run (warp_sph/parallel, docs/METHOD.md §13) on 2 MPI ranks of the CPU against the single-rank run,
and the decomposition's checks. The MPI cases run tests/parallel_cases.py under mpiexec."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import warp_sph as ws
from warp_sph.parallel import slabs_by_count

HERE = Path(__file__).resolve().parent


def _mpiexec() -> str | None:
    """The mpiexec next to this Python (the mpich wheel of the ``mpi`` extra), else one on the PATH."""
    beside = Path(sys.executable).with_name("mpiexec")
    return str(beside) if beside.exists() else shutil.which("mpiexec")


def _run(cmd: list[str]) -> subprocess.CompletedProcess:
    """``cmd`` with its output captured; a run that hangs fails with what it printed so far."""
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired as err:
        raise AssertionError(f"{' '.join(cmd)} did not finish in 300 s:\n{err.stdout}\n{err.stderr}") from err


def _run_case(case: str, tmp_path: Path) -> dict:
    pytest.importorskip("mpi4py", reason="the mpi extra (pip install 'warp-sph[mpi]')")
    mpiexec = _mpiexec()
    if mpiexec is None:
        pytest.skip("no mpiexec: pip install 'warp-sph[mpi]'")
    out = tmp_path / f"{case}.json"
    cmd = [mpiexec, "-n", "2", sys.executable, str(HERE / "parallel_cases.py"), case, str(out)]
    proc = _run(cmd)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    return json.loads(out.read_text())


def _assert_same_run(r: dict) -> None:
    for name, (bitwise, rel) in [*r["state"].items(), *r["heat"].items()]:
        assert bitwise, f"state '{name}' differs between 2 ranks and 1 (largest relative difference {rel:.2e})"
    # sums over the particles add each rank's share in rank order: round-off (measured 0 to 9e-16)
    for name, (_, rel) in r["energies"].items():
        assert rel <= 1e-14, f"energy '{name}' differs by {rel:.2e}"
    assert r["die_force"][1] <= 1e-14, f"die force differs by {r['die_force'][1]:.2e}"


def test_block_flying_through_the_cut_keeps_every_particle_and_its_state(tmp_path: Path) -> None:
    """Issue tests 1 and 2: the plastic block crossing the cut between the two ranks over 200 steps (several
    decompositions, the particles moving to the other rank with all their state) gives the single-rank run's state
    to the bit: no particle lost (the ranks' particles put together are the body, each once), none changed."""
    r = _run_case("block", tmp_path)
    assert r["decompositions"] >= 4, "the block must have crossed the cut (particles moved between the ranks)"
    _assert_same_run(r)


def test_verlet_skin_on_two_ranks_rebuilds_where_one_rank_does(tmp_path: Path) -> None:
    """The flying block with a Verlet skin of 0.3 dx: the halo holds the candidates, and the particles change rank
    exactly where the single-rank run rebuilds its candidates (decided by the same check over all ranks), so the
    neighbours keep the single-rank order: the state to the bit."""
    r = _run_case("block_skin", tmp_path)
    assert r["decompositions"] >= 10, "the skin must have been rebuilt (measured: 13 times in 100 steps)"
    _assert_same_run(r)


def test_hot_block_on_two_ranks_is_the_single_rank_run(tmp_path: Path) -> None:
    """The flying block at 900 K cooling in air: the temperature field moves with the particles between the ranks
    (the halo rows' stage temperature and conduction scale from their owners); temperatures and booked heats to the
    bit, the heat content and the heat from the air to round-off."""
    r = _run_case("hot_block", tmp_path)
    assert r["decompositions"] >= 3 and "heat_T_n" in r["heat"]
    _assert_same_run(r)


def test_plate_on_two_ranks_is_the_single_rank_run(tmp_path: Path) -> None:
    """Issue test 1: the plate forging at dx = 6.4 mm (ghost dies, two symmetry planes) over 200 steps: state to the
    bit, die force and energies to round-off."""
    r = _run_case("plate", tmp_path)
    assert r["halo_bytes_rank0"] > 0
    _assert_same_run(r)


def test_reference_kept_over_windows_while_particles_change_rank(tmp_path: Path) -> None:
    """The flying block with the reference kept over 5 steps (reference_interval = 5): particles change rank inside
    a window, and the new rank rebuilds the lists of the kept reference: the single-rank state to the bit."""
    r = _run_case("block_windows", tmp_path)
    assert r["decompositions"] >= 3, "particles must have changed rank (measured: 4 decompositions in 100 steps)"
    _assert_same_run(r)


def test_necking_bar_with_a_prescribed_end_on_two_ranks(tmp_path: Path) -> None:
    """The necking bar at dx = 2.1 mm: the prescribed end velocity on the particles of one rank; the state to the
    bit and the end's reaction (summed over the ranks in rank order) to round-off."""
    r = _run_case("necking", tmp_path)
    _assert_same_run(r)


def test_press_driven_by_the_load_of_both_ranks(tmp_path: Path) -> None:
    """A cube on a hydraulic press: the ram's motion follows the die force summed over the ranks, so both runs
    stall at the same step with the same load and stroke, and the state is the single-rank state to the bit."""
    r = _run_case("press", tmp_path)
    parted, single = r["finished"]
    assert parted is not None and "capacity" in parted and parted == single
    _assert_same_run(r)


def test_checkpoint_of_two_ranks_resumes_on_one(tmp_path: Path) -> None:
    """Issue test 3: a checkpoint of the hot flying block written by the two ranks half way, resumed on one rank,
    reaches the uninterrupted run's state and temperatures to the bit."""
    r = _run_case("checkpoint", tmp_path)
    _assert_same_run(r)
    for name, (bitwise, rel) in r["resumed"].items():
        assert bitwise, f"state '{name}' of the resumed run differs (largest relative difference {rel:.2e})"


def test_what_the_decomposition_does_not_handle_is_refused_on_every_rank(tmp_path: Path) -> None:
    """Issue test 4: re-sorted rows on 2 ranks are refused before any work, with the reason, on each rank (no
    hang)."""
    r = _run_case("refused", tmp_path)
    assert r["refused"] and "re-sorting the rows" in r["refused"]


def test_slabs_by_count_split_the_body_evenly() -> None:
    """Slabs along the longest axis with particle counts as equal as the lattice allows."""
    body = ws.box((0, 0, 0), (4e-3, 4e-3, 20e-3), 1e-3)
    slabs = slabs_by_count(body.positions, 4)
    assert slabs.axis == 2
    counts = np.bincount(slabs.owners(body.positions), minlength=4)
    assert counts.tolist() == [80, 80, 80, 80]
    halo = slabs.halo(body.positions, 1, 2.6e-3 + 1e-3)  # within 3.6 mm of the slab 5-10 mm: z in (1.4, 13.6) mm
    z = body.positions[halo, 2]
    assert z.min() > 1.4e-3 and z.max() < 13.6e-3 and not np.any((z > 5e-3) & (z < 10e-3))


@pytest.mark.parametrize(
    ("positions", "ranks", "message"),
    [
        (np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1e-3]]), 3, "2 particles on 3 ranks"),
        (np.array([[0.0, 0.0, 0.0]] * 6 + [[0.0, 0.0, 1e-2]]), 3, "without particles"),
    ],
)
def test_bad_decompositions_are_refused(positions: np.ndarray, ranks: int, message: str) -> None:
    """More ranks than particles, a rank left empty: refused, with a fix."""
    with pytest.raises(ws.InputError, match=message):
        slabs_by_count(positions, ranks)


def test_warp_sph_run_under_mpiexec_writes_the_single_rank_run(tmp_path: Path) -> None:
    """``mpiexec -n 2 warp-sph run`` of the plate job to half its leg, then ``warp-sph run --resume`` on one rank
    to the end, against one rank throughout: the checkpoint's state and the last frame to the bit, the history to
    round-off (sums over the particles in another order: measured 2.6e-13 of a column's largest value, in the
    ledger's residual; the forces 1e-15)."""
    pytest.importorskip("mpi4py", reason="the mpi extra (pip install 'warp-sph[mpi]')")
    mpiexec = _mpiexec()
    if mpiexec is None:
        pytest.skip("no mpiexec: pip install 'warp-sph[mpi]'")
    job = str(HERE.parent / "scenes" / "plate_forging.toml")
    common = [sys.executable, "-m", "warp_sph.cli", "run", job, "--dx", "6.4e-3", "--time-scale", "100",
              "--set", "output.laps=false", "--quiet"]  # fmt: skip
    one, two = tmp_path / "one_rank", tmp_path / "two_ranks"
    for cmd in (
        [*common, "--end-time", "1.2e-4", "--out", str(one)],
        [mpiexec, "-n", "2", *common, "--end-time", "6e-5", "--out", str(two)],
        [*common, "--end-time", "1.2e-4", "--resume", str(two)],
    ):
        proc = _run(cmd)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    summary = json.loads((two / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["particles"] == 605
    with np.load(one / "checkpoint.npz") as a, np.load(two / "checkpoint.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        for k in a.files:
            if k != "meta":
                assert np.array_equal(a[k], b[k]), f"checkpoint array '{k}' differs"
    from warp_sph.io import read_history

    ha, hb = read_history(one / "history.csv"), read_history(two / "history.csv")
    assert np.array_equal(ha["step"], hb["step"])
    for k in ha:
        scale = max(float(np.abs(ha[k]).max()), 1e-300)
        assert np.abs(ha[k] - hb[k]).max() <= 1e-12 * scale, f"history column '{k}'"
