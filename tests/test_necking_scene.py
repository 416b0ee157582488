"""The necking scene at a coarse resolution on the CPU forms its neck at the mid-plane."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))

import necking_bar  # noqa: E402

from warp_sph.job import run  # noqa: E402


def _run(argv: list[str], out: Path):
    """The necking scene's job with the script's options ``argv`` and its measures, run into ``out``."""
    b, job, extra = necking_bar.build(necking_bar.parser().parse_args([*argv, "--out", str(out), "--quiet"]))
    _, hist = run(job, out, built=b, extra=extra, extra_columns=necking_bar.EXTRA, quiet=True)
    return b.sim, hist


def test_coarse_necking_bar_necks_at_the_mid_plane(tmp_path):
    dx = 1.6e-3  # 4 particles across the radius
    sim, hist = _run(["--dx", str(dx), "--time-scale", "10", "--stroke", "4.5e-3", "--frames", "2"], tmp_path)
    z, r = necking_bar.radius_profile(sim)
    z_ref = np.unique(sim.scene.body.positions[:, 2])[: len(z)]  # layer heights before deformation
    k = int(np.argmin(r))
    assert z_ref[k] < dx, f"minimum radius in the layer at z0 = {z_ref[k] * 1e3:.2f} mm, not at the mid-plane"
    r_mid, r_end = r[0] / necking_bar.R0, r[-1] / necking_bar.R0
    assert r_mid < 0.85 and r_end > 0.9, f"no neck: r/r0 = {r_mid:.3f} at the middle, {r_end:.3f} near the end"
    # the force passed its maximum (about 77 kN, docs/VALIDATION.md §3) and is falling as the neck grows
    peak = hist["force_N"].max()
    assert 70e3 < peak < 85e3, f"peak force {peak / 1e3:.1f} kN"
    assert hist["force_N"][-1] < 0.95 * peak
    assert (tmp_path / "history.csv").exists() and (tmp_path / "particles.pvd").exists()


def test_mid_plane_radius_is_exact_for_a_uniform_stretch_and_converges_on_a_smooth_neck():
    """The neck-radius estimators against exact sections: a uniformly stretched bar, and the smooth
    necks of validation/neck_sampling.py, whose true minimum radius is known."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validation"))
    import neck_sampling

    r, lam, dZ = 2.0e-3, 1.7, 0.25e-3  # a bar of radius r stretched uniformly by lam (isochoric)
    z_ref = dZ * np.array([0.5, 1.5])
    vol = np.full(2, 0.25 * np.pi * r * r * dZ)  # quarter layers; the current radius is r / sqrt(lam)
    est = necking_bar.midplane_radius(z_ref, lam * z_ref, vol)
    assert abs(est / (r / np.sqrt(lam)) - 1.0) < 1e-12
    # the FE neck at u = 6 mm (0.507 r0), half-width r0: second order in dZ, within 0.3% at 16 across the radius
    e16, e32 = (neck_sampling.sample(0.507, 1.0, n) for n in (16, 32))
    assert 0.0 < e16["stretch_error"] < 0.003 and e16["stretch_error"] < e16["layer_error"] < 0.01
    assert e32["stretch_error"] < e16["stretch_error"] / 4 and e32["layer_error"] < e16["layer_error"] / 3


def test_graded_bar_matches_the_uniform_one_before_the_neck(tmp_path):
    # layers twice as close for |z| < r0/2: the same homogeneous stretch (radius, force) to 1.3 mm of end
    # displacement, on half the time step; the neck itself is where the grading pays (docs/VALIDATION.md section 3)
    out = {}
    for name, extra in (("uniform", []), ("graded", ["--midplane-refinement", "0.5", "--refined-length", "3.2e-3"])):
        argv = ["--dx", "1.6e-3", "--time-scale", "10", "--end-time", "2e-4", "--frames", "0", *extra]
        out[name] = _run(argv, tmp_path / name)[1]
    u, g = out["uniform"], out["graded"]
    assert abs(g["end_displacement_m"][-1] - 1.3e-3) < 1e-5
    assert abs(g["neck_radius_m"][-1] / u["neck_radius_m"][-1] - 1) < 3e-3
    assert abs(g["force_N"][-1] / u["force_N"][-1] - 1) < 1e-2
    assert 1.8 < g["step"][-1] / u["step"][-1] < 2.2  # the time step follows the finest layers
    assert abs(g["energy_balance_error"][-1]) < 1e-2


def test_history_every_sets_the_rows_of_history_csv(tmp_path):
    """--history-every (a common option of every scene): a row every N steps from step 0, and the last step."""
    from warp_sph.io import read_history

    argv = ["--dx", "1.6e-3", "--time-scale", "10", "--end-time", "1e-5", "--out", str(tmp_path), "--frames", "0",
            "--quiet", "--history-every", "7"]  # fmt: skip
    assert necking_bar.main(argv) == 0
    steps = read_history(tmp_path / "history.csv")["step"].astype(int)
    last = int(steps[-1])
    assert last > 7 * 10  # enough rows to see the spacing
    expected = list(range(0, last + 1, 7)) + ([last] if last % 7 else [])
    np.testing.assert_array_equal(steps, expected)


def test_family_checks_apply_the_acceptance_of_issue_3():
    """validation/necking_study.py's acceptance table: families across r0 and along the layers, the finest member's
    errors against FE, and the finest pair against the coarsest, on made-up rows with known answers."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validation"))
    import necking_study

    def run(n, ratio, r7, curve):
        return {"case": f"r0/{n} {ratio}", "particles_across_radius": n, "time_scale": 3.0,
                "midplane_refinement": ratio, "layers_per_r0_at_midplane": n / ratio, "r_over_r0_at_7mm": r7,
                "max_curve_error": curve}  # fmt: skip

    rows = [{"case": "FE reference", "r_over_r0_at_7mm": 0.303},
            run(8, 0.5, 0.383, 0.26), run(12, 0.5, 0.351, 0.16), run(16, 0.5, 0.343, 0.13),
            run(16, 0.25, 0.316, 0.043), run(16, 0.125, 0.310, 0.023), run(12, 0.125, np.nan, 0.1)]  # fmt: skip
    checks = {c["family"]: c for c in necking_study.family_checks(rows)}
    assert set(checks) == {"across: time scale 3, ratio 0.5", "layers: time scale 3, r0/16"}  # 0.125: one run to 7 mm
    across, layers = checks["across: time scale 3, ratio 0.5"], checks["layers: time scale 3, r0/16"]
    assert across["members"] == "8 / 12 / 16" and across["finest_pair_closer"]
    assert not across["seven_mm_within_3pct"] and not across["curve_within_5pct"]
    assert abs(across["coarsest_pair_difference"] - 0.032) < 1e-12
    assert abs(across["finest_pair_difference"] - 0.008) < 1e-12
    assert layers["members"] == "32 / 64 / 128" and abs(layers["finest_error_at_7mm"] - (0.310 / 0.303 - 1)) < 1e-12
    assert layers["seven_mm_within_3pct"] and layers["curve_within_5pct"] and layers["finest_pair_closer"]
    rows[-2]["r_over_r0_at_7mm"] = 0.290  # the finest overshoots: 0.026 apart against 0.027, 4.3% below FE
    layers = {c["family"]: c for c in necking_study.family_checks(rows)}["layers: time scale 3, r0/16"]
    assert layers["finest_pair_closer"] and not layers["seven_mm_within_3pct"]


def test_compare_reports_the_largest_relative_difference_at_common_steps(tmp_path):
    """validation/necking_study.py compare: histories of one run from two devices, matched by step (the rows one of
    them lacks are skipped); a known perturbation of one row is reported as its relative size, a bitwise copy as 0,
    and an odd number of files is refused before anything is written."""
    import argparse
    import csv

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validation"))
    import necking_study

    cols = ["step", *necking_study.COMPARED]
    steps = np.arange(0, 1001, 50)

    def write(path, every, bump):
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for s in steps[::every]:
                radius = 6e-3 - 1e-6 * s + (bump if s == 500 else 0.0)
                w.writerow([s, 1e-9 * s, 7e-9 * s, radius, 10.0 + s, 0.5 * s, 1e-3 * s])

    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    write(a, 1, 0.0), write(b, 2, 3e-9), write(c, 1, 0.0)  # b: every other row, one radius 3e-9 m off
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(SystemExit, match="two by two"):
        necking_study.compare(argparse.Namespace(pairs=[a, b, c], out=out))
    assert not (out / "necking_devices.csv").exists()
    necking_study.compare(argparse.Namespace(pairs=[a, b, a, c], out=out))
    rows = list(csv.DictReader((out / "necking_devices.csv").open()))
    assert rows[0]["rows_compared"] == "11" and rows[0]["last_step"] == "1000"
    assert abs(float(rows[0]["max_rel_diff_neck_radius_m"]) - 3e-9 / 6e-3) < 1e-15
    assert float(rows[0]["max_rel_diff_force_N"]) == 0.0
    assert all(float(rows[1][k]) == 0.0 for k in rows[1] if k.startswith("max_rel_diff"))
