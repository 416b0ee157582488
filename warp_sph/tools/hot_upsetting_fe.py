"""Coupled thermo-mechanical FE reference of a hot upsetting, with CalculiX (ccx 2.20).

A C45 cylinder (diameter 30 mm, height 45 mm, uniformly at 1100 C) is upset between two flat dies at 250 C to
50 % height reduction. The model is axisymmetric (CAX8R) and uses the mid-height symmetry plane: half the billet
(height 22.5 mm) on the plane z = 0 and one die moving down at 25 mm/s through 11.25 mm (the two dies of the full
cylinder approach each other at 50 mm/s). The die is rigid and isothermal: a row of CAX4 elements whose nodes all
have prescribed displacements and the temperature 250 C. Contact: node-to-face penalty with Coulomb friction; the
die contact conductance of the original top face (in contact throughout) is a film towards 250 C. Free surface:
convection and radiation to 20 C.

ccx 2.20 turns no plastic work into heat (its *COUPLED TEMPERATURE-DISPLACEMENT couples temperature to deformation
through expansion and temperature-dependent properties only; the example in its stock dflux.f integrates a strain
measure that is not the logarithmic one and over-predicts the heat by ~70 % at a strain of 0.22). Plastic heating is
therefore applied as an element body flux (*DFLUX BF with one amplitude per element) computed from the plastic work
of the previous run: beta * sigma_Mises * d(PEEQ)/dt per element and output interval, a fixed-point iteration over
runs. ccx 2.20 has no *GAP HEAT GENERATION: the friction heat is not included (see docs/HOT_UPSETTING_FE.md).

Usage (element size in mm, increments in s)::

    python -m warp_sph.tools.hot_upsetting_fe --out /tmp/fe --mesh 1.0 --dt 0.0025 --write-reference
    python -m warp_sph.tools.hot_upsetting_fe --out /tmp/fe --convergence   # the mesh/increment study (STUDY)

Writes, in ``--out``, the decks and ccx results of every run, and (with ``--write-reference``, or always for the
convergence study) ``scenes/reference/hot_upsetting_fe.csv``, ``hot_upsetting_fe_profiles.csv`` and (the study)
``hot_upsetting_fe_convergence.csv``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from warp_sph.tools.hot_upsetting_fe_model import (
    AXI_FORCE_FACTOR,
    MATERIALS,
    REFERENCE,
    Case,
    Heat,
    Material,
    Mesh,
    build_mesh,
    load_material,
    placeholder_material,
    write_deck,
)

# ---------------------------------------------------------------------------------------------------- results

_HEADER = re.compile(r"^\s*(.+?)\s*for set (\S+) and time\s+(\S+)")


def parse_dat(path: Path) -> dict[tuple[str, str], list[tuple[float, np.ndarray]]]:
    """Blocks of a ccx .dat file: (quantity, set) -> [(time [s], rows)], quantity the header's first word(s)."""
    out: dict[tuple[str, str], list[tuple[float, np.ndarray]]] = {}
    cur: list[list[float]] | None = None
    for line in path.read_text().splitlines():
        m = _HEADER.match(line)
        if m:
            quantity = m.group(1).split("(")[0].strip()
            cur = []
            out.setdefault((quantity, m.group(2)), []).append((float(m.group(3)), cur))  # type: ignore[arg-type]
            continue
        parts = line.split()
        if cur is not None and parts:
            try:
                cur.append([float(x) for x in parts])
            except ValueError:
                cur = None
    return {k: [(t, np.array(rows)) for t, rows in v] for k, v in out.items()}


def _block(dat: dict, quantity: str, nset: str) -> list[tuple[float, np.ndarray]]:
    for (q, s), v in dat.items():
        if q.startswith(quantity) and s.upper() == nset.upper():
            return v
    raise KeyError(f"no '{quantity}' block for set {nset} in the .dat file")


def parse_frd_final(path: Path, block: str = "DISP") -> dict[int, np.ndarray]:
    """Nodal values of the last ``block`` (DISP: displacements [m]; NDTEMP: temperatures [C]) of a ccx .frd file:
    node -> values."""
    vals: dict[int, np.ndarray] = {}
    reading = False
    head = f" -4  {block} "
    with path.open() as f:
        for line in f:
            if line.startswith(head):
                reading, vals = True, {}
                continue
            if reading:
                if line.startswith(" -3"):
                    reading = False
                elif line.startswith(" -1"):
                    n = int(line[3:13])
                    m = (len(line.rstrip("\n")) - 13) // 12
                    vals[n] = np.array([float(line[13 + 12 * k : 25 + 12 * k]) for k in range(m)])
    return vals


@dataclass
class Result:
    """Histories of one run at the output times; SI units, temperatures in C."""

    time: np.ndarray  # [s]
    stroke: np.ndarray  # total die travel of the full cylinder [m]
    force: np.ndarray  # die force of the full cylinder [N]
    t_centre: np.ndarray  # mid-height, axis [C]
    t_top: np.ndarray  # top face centre (touching the die) [C]
    t_side: np.ndarray  # mid-height free surface [C]
    barrel_radius: np.ndarray  # largest radius of the lateral face [m]
    heat: Heat  # plastic heat rates of this run, for the next one
    plastic_work: float  # total plastic work of the full cylinder [J]
    die_work: float  # work of the die force on the full cylinder [J]
    increments: int = 0  # converged increments
    wall_s: float = 0.0
    heat_pass: int = 0  # 0: no plastic heat; k: heated by the plastic work of pass k - 1
    robust: int = 0  # the write_deck robustness level the run needed
    profiles: dict[str, np.ndarray] = field(default_factory=dict)  # final (r, z, T) along axis, mid-plane, top face


def read_results(job: Path, case: Case, mesh: Mesh) -> Result:
    """Parse ``job``.dat (and .frd for the final shape) into a :class:`Result`."""
    dat = parse_dat(_file(job, ".dat"))
    forces = _block(dat, "total force", "DNODES")
    time_ = np.array([0.0] + [t for t, _ in forces])
    force = np.array([0.0] + [AXI_FORCE_FACTOR * abs(rows[0][1]) for _, rows in forces])
    temps = _block(dat, "temperatures", "PROBES")
    tmap = [dict((int(r[0]), r[1]) for r in rows) for _, rows in temps]
    t_centre = np.array([case.t_billet] + [m[mesh.centre] for m in tmap])
    t_top = np.array([case.t_billet] + [m[mesh.top_centre] for m in tmap])
    t_side = np.array([case.t_billet] + [m[mesh.mid_surface] for m in tmap])
    disp = _block(dat, "displacements", "OUTER")
    barrel = np.array([case.radius] + [max(mesh.nodes[int(r[0])][0] + r[1] for r in rows) for _, rows in disp])
    # plastic heat: beta * mean over the integration points of the Mises stress (mean of the interval's ends) times
    # the increment of PEEQ, per interval length
    stress = _block(dat, "stresses", "BILLET")
    peeq = _block(dat, "equivalent plastic strain", "BILLET")
    elems = sorted(mesh.billet)
    n_ip = int(round(len(peeq[0][1]) / len(elems)))
    mises, pe = [np.zeros((len(elems), n_ip))], [np.zeros((len(elems), n_ip))]
    for (_, s), (_, p) in zip(stress, peeq, strict=True):
        sx, sy, sz, sxy, sxz, syz = (s[:, 2 + k] for k in range(6))
        vm = np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3.0 * (sxy**2 + sxz**2 + syz**2))
        mises.append(vm.reshape(len(elems), n_ip))
        pe.append(p[:, 2].reshape(len(elems), n_ip))
    vol = np.array([_element_volume(mesh, mesh.billet[e]) for e in elems])
    w_int = np.array(
        [(0.5 * (mises[k] + mises[k - 1]) * np.maximum(pe[k] - pe[k - 1], 0.0)).mean(axis=1) for k in range(1, len(pe))]
    )  # plastic work per unit volume on each interval, (intervals, elements) [J/m^3]
    work = 2.0 * float((w_int * vol[None, :]).sum())  # full cylinder [J]
    rate = case.beta * w_int / np.diff(time_)[:, None]
    order = np.array([[1 + ie + je * mesh.n_r for ie in range(mesh.n_r)] for je in range(mesh.n_z)])
    index = {e: i for i, e in enumerate(elems)}
    rate_grid = rate[:, np.vectorize(index.get)(order)]
    heat = Heat(
        times=time_, r=(np.arange(mesh.n_r) + 0.5) * mesh.element_size[0],
        z=(np.arange(mesh.n_z) + 0.5) * mesh.element_size[1], rate=rate_grid,
    )  # fmt: skip
    stroke = 2.0 * case.die_travel * time_ / case.duration
    fin = _file(job, ".frd")
    profiles: dict[str, np.ndarray] = {}
    if fin.exists():
        u = parse_frd_final(fin, "DISP")
        nt = parse_frd_final(fin, "NDTEMP")
        rmax = max(mesh.nodes[n][0] + u[n][0] for n in mesh.outer_nodes if n in u)
        barrel[-1] = max(barrel[-1], rmax)
        # final temperature along the axis, the symmetry plane and the original top face: (r, z) deformed [m], T [C]
        top = sorted((n for n in mesh.billet_nodes if mesh.nodes[n][1] >= case.half_height - 1e-12), key=mesh.nodes.get)
        for name, ids in (("axis", mesh.axis_nodes), ("mid_plane", mesh.plane_nodes), ("top_face", top)):
            profiles[name] = np.array(
                [[mesh.nodes[n][0] + u[n][0], mesh.nodes[n][1] + u[n][1], nt[n][0]] for n in ids if n in u and n in nt]
            )
    return Result(
        time=time_, stroke=stroke, force=force, t_centre=t_centre, t_top=t_top, t_side=t_side, barrel_radius=barrel,
        heat=heat, plastic_work=work, die_work=float(np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(stroke))),
        increments=_increments(_file(job, ".sta")), profiles=profiles,
    )  # fmt: skip


def _increments(sta: Path) -> int:
    """Number of converged increments in a ccx .sta file."""
    if not sta.exists():
        return 0
    rows = [ln.split() for ln in sta.read_text().splitlines()[2:]]
    return len({r[1] for r in rows if len(r) > 2 and not r[2].endswith("U")})


def _element_volume(mesh: Mesh, conn: list[int]) -> float:
    """Volume of the full 360 degree ring of an (undeformed, rectangular) axisymmetric element [m^3]."""
    r = [mesh.nodes[n][0] for n in conn[:4]]
    z = [mesh.nodes[n][1] for n in conn[:4]]
    return math.pi * (max(r) ** 2 - min(r) ** 2) * (max(z) - min(z))


# ---------------------------------------------------------------------------------------------------- driver


def _file(job: Path, ext: str) -> Path:
    """``job`` (a path without extension, its name may hold dots) with the extension ``ext``."""
    return job.parent / (job.name + ext)


def run_ccx(job: Path, ccx: str = "ccx", threads: int = 1) -> tuple[float, str]:
    """Run ``ccx`` on ``job``.inp in its folder; returns (wall time [s], the log's tail). Raises on failure."""
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_EQUATION_SOLVER=str(threads))
    t0 = time.perf_counter()
    with _file(job, ".log").open("w") as log:
        p = subprocess.run([ccx, job.name], cwd=job.parent, stdout=log, stderr=subprocess.STDOUT, env=env)
    wall = time.perf_counter() - t0
    tail = _file(job, ".log").read_text()[-2000:]
    if p.returncode != 0 or "*ERROR" in tail:
        raise RuntimeError(f"ccx failed on {job}.inp (rc {p.returncode}):\n{tail}")
    return wall, tail


def simulate(
    case: Case,
    mat: Material,
    size: float,
    dt: float,
    out: Path,
    *,
    heat_passes: int = 2,
    out_dt: float = 0.01,
    initial_heat: Heat | None = None,
    ccx: str = "ccx",
    log: bool = True,
    reuse: bool = False,
    top_film: bool = True,
) -> list[Result]:
    """Run the model with elements of ``size`` [m] and increments of at most ``dt`` [s]: passes 0 … ``heat_passes``,
    pass 0 without plastic heat and pass k heated by the plastic work of pass k - 1. With ``initial_heat`` (heat
    from another run, e.g. a coarser mesh), pass 0 is skipped and pass 1 is heated by ``initial_heat``. With
    ``reuse``, a run whose deck is unchanged and whose ccx run finished is read, not rerun. ``top_film``: see
    :func:`write_deck`. Returns every run's result (the last is the answer)."""
    mesh = build_mesh(case, size)
    out.mkdir(parents=True, exist_ok=True)
    results: list[Result] = []
    heat = initial_heat
    first = 0 if initial_heat is None else 1
    for p in range(first, heat_passes + 1):
        job = out / f"upset_h{size * 1e3:.3g}mm_dt{dt * 1e3:.3g}ms_p{p}"
        deck = _file(job, ".inp")
        old = deck.read_text() if deck.exists() else None
        decks = [write_deck(deck, case, mat, mesh, dt, out_dt, heat, top_film, robust=r) for r in (2, 1, 0)][::-1]
        done = _file(job, ".log").exists() and "Total CalculiX Time" in _file(job, ".log").read_text()
        if reuse and done and old in decks:
            deck.write_text(old)
            level = decks.index(old)
            wall = float(re.findall(r"Total CalculiX Time:\s*(\S+)", _file(job, ".log").read_text())[-1])
        else:
            # ccx's default incrementation first; if ccx gives up, more cutbacks and smaller increments; then also
            # a ten times softer contact penalty
            for level, text in enumerate(decks):
                deck.write_text(text)
                try:
                    wall, _ = run_ccx(job, ccx)
                    break
                except RuntimeError:
                    if level == len(decks) - 1:
                        raise
                    if log:
                        print(f"{job.name}: ccx gave up at level {level}, rerun at level {level + 1}", flush=True)
        res = read_results(job, case, mesh)
        res.wall_s = wall
        # the pass counts the heated runs behind this one, through the runs the initial heat came from
        res.heat_pass = p if initial_heat is None else initial_heat.heat_pass + p
        res.heat.heat_pass = res.heat_pass
        res.robust = level
        results.append(res)
        heat = res.heat
        if log:
            print(
                f"{job.name}: {mesh.n_r}x{mesh.n_z} {mesh.element}, level {level}, {res.increments} increments,"
                f" {wall:.0f} s:"
                f" F = {res.force[-1] / 1e3:.2f} kN, T centre/top/side = {res.t_centre[-1]:.1f}/{res.t_top[-1]:.1f}/"
                f"{res.t_side[-1]:.1f} C, barrel r = {res.barrel_radius[-1] * 1e3:.3f} mm, plastic work"
                f" {res.plastic_work:.0f} J, die work {res.die_work:.0f} J",
                flush=True,
            )
    return results


def write_reference(path: Path, res: Result, size: float, dt: float, case: Case, mat: Material) -> None:
    """Write the reference CSV: die force [N] and probe temperatures [C] against stroke [m], the final values."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        f.write(
            "# Hot upsetting of a C45 cylinder (D 30 mm x H 45 mm at 1100 C, dies 250 C, 50 % reduction, dies"
            " approaching at 50 mm/s), CalculiX 2.20 coupled temperature-displacement, axisymmetric CAX8R half model\n"
            f"# element size {size * 1e3:g} mm, increment <= {dt * 1e3:g} ms; mu = {case.mu:g} (Coulomb),"
            f" h_c = {case.h_contact:g} W/(m^2 K), h_air = {case.h_air:g} W/(m^2 K), emissivity {case.emissivity:g},"
            f" Taylor-Quinney {case.beta:g}; no friction heat (ccx 2.20). See docs/HOT_UPSETTING_FE.md.\n"
            f"# flow stress: {mat.sources[-1]}, the rate column used as rate-independent plasticity,"
            " clamped below 800 C and above strain 1.\n"
            "# stroke_m: total die travel of the full cylinder; force_N: die force of the full cylinder;"
            " T_centre_C: mid-height on the axis; T_top_C: top face centre (die contact); T_side_C: mid-height free"
            " surface; barrel_radius_m: largest radius of the lateral face.\n"
            f"# final: force_N = {res.force[-1]:.6g}, T_centre_C = {res.t_centre[-1]:.2f}, T_top_C ="
            f" {res.t_top[-1]:.2f}, T_side_C = {res.t_side[-1]:.2f}, barrel_radius_m = {res.barrel_radius[-1]:.6g}\n"
        )
        w = csv.writer(f)
        w.writerow(["time_s", "stroke_m", "force_N", "T_centre_C", "T_top_C", "T_side_C", "barrel_radius_m"])
        for k in range(res.time.size):
            w.writerow([
                f"{res.time[k]:.5f}", f"{res.stroke[k]:.6e}", f"{res.force[k]:.6e}", f"{res.t_centre[k]:.3f}",
                f"{res.t_top[k]:.3f}", f"{res.t_side[k]:.3f}", f"{res.barrel_radius[k]:.6e}",
            ])  # fmt: skip


def write_profiles(path: Path, res: Result, size: float, dt: float) -> None:
    """Write the final temperature profiles: along the axis, the symmetry plane and the original top face."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        f.write(
            "# Hot upsetting FE (CalculiX 2.20), final state at 50 % reduction, half model (z = 0: mid-height"
            f" symmetry plane, die face at z = 11.25 mm): element size {size * 1e3:g} mm, increment <="
            f" {dt * 1e3:g} ms.\n# line: axis (r = 0), mid_plane (z = 0), top_face (the billet's original top face);"
            " r_m, z_m: deformed position [m]; T_C: nodal temperature [C].\n"
        )
        w = csv.writer(f)
        w.writerow(["line", "r_m", "z_m", "T_C"])
        for name, a in res.profiles.items():
            for r, z, t in a:
                w.writerow([name, f"{r:.6e}", f"{z:.6e}", f"{t:.3f}"])


def write_convergence(path: Path, rows: list[dict[str, float]]) -> None:
    """Write the mesh/increment convergence table (sizes in mm, increments in ms, force in N, temperatures in C)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = ["mesh_mm", "dt_ms", "heat_pass", "robust", "increments", "force_N", "T_centre_C", "T_top_C", "T_side_C",
            "barrel_radius_m", "plastic_work_J", "die_work_J", "wall_s"]  # fmt: skip
    with path.open("w", newline="") as f:
        f.write(
            "# Hot upsetting FE (CalculiX 2.20): final values at 50 % reduction against element size, largest time"
            " increment and plastic-heat pass (0: no plastic heat; k: heated by the plastic work of a pass k-1 run, of"
            " the same or a coarser mesh).\n# robust: 0 ccx's incrementation; 1 ten cutbacks, increments down to 1e-7"
            " dt; 2 also a ten times softer contact penalty (1e12 Pa/m). increments: converged increments.\n"
        )
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in keys})


def _row(size: float, dt: float, r: Result) -> dict[str, float]:
    return {
        "mesh_mm": size * 1e3, "dt_ms": dt * 1e3, "heat_pass": r.heat_pass, "robust": r.robust,
        "increments": r.increments,
        "force_N": float(r.force[-1]),
        "T_centre_C": float(r.t_centre[-1]), "T_top_C": float(r.t_top[-1]), "T_side_C": float(r.t_side[-1]),
        "barrel_radius_m": float(r.barrel_radius[-1]), "plastic_work_J": r.plastic_work, "die_work_J": r.die_work,
        "wall_s": r.wall_s,
    }  # fmt: skip


#: the convergence study: (element size [m], largest increment [s], heated passes, heat source): the first run
#: iterates the plastic heat to a fixed point on the coarse mesh; the others start from the heat of the run named by
#: their index (mapped onto their mesh) and take one heated pass
STUDY: list[tuple[float, float, int, int | None]] = [
    (2.0e-3, 0.010, 1, None),
    (2.0e-3, 0.0025, 1, 0),
    (1.0e-3, 0.010, 1, 1),
    (1.0e-3, 0.0025, 1, 2),
]


def main(argv: list[str] | None = None) -> int:
    """Command line: one run (``--mesh``, ``--dt``) or the convergence study (``--convergence``)."""
    ap = argparse.ArgumentParser(prog="python -m warp_sph.tools.hot_upsetting_fe", description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="folder for the decks and ccx results")
    ap.add_argument("--mesh", type=float, default=1.0, help="element size [mm] (default 1.0)")
    ap.add_argument("--dt", type=float, default=0.0025, help="largest time increment [s] (default 0.0025)")
    ap.add_argument("--out-dt", type=float, default=0.01, help="output / heat-history interval [s] (default 0.01)")
    ap.add_argument("--heat-passes", type=int, default=2, help="runs heated by the previous run (default 2)")
    ap.add_argument("--convergence", action="store_true", help="run the study (STUDY) and write both CSVs")
    ap.add_argument("--write-reference", action="store_true", help="write scenes/reference/hot_upsetting_fe.csv")
    ap.add_argument("--reference-dir", type=Path, default=REFERENCE, help="where the CSVs go")
    ap.add_argument("--reuse", action="store_true", help="read finished runs with unchanged decks instead of rerunning")
    ap.add_argument(
        "--node-wise-conductance", action="store_true", help="gap conductance on the whole slave surface, no top film"
    )
    ap.add_argument("--placeholder", action="store_true", help="placeholder material (development only)")
    ap.add_argument("--ccx", default="ccx", help="the ccx executable")
    a = ap.parse_args(argv)
    if shutil.which(a.ccx) is None:
        print(f"{a.ccx} not found (apt-get install calculix-ccx)", file=sys.stderr)
        return 2
    case = Case()
    if a.placeholder:
        mat = placeholder_material()
    else:
        mat = load_material(MATERIALS / "c45_thermal.csv", MATERIALS / "c45_hot_flow_stress.csv", case.flow_rate)
    kw = dict(out_dt=a.out_dt, ccx=a.ccx, reuse=a.reuse, top_film=not a.node_wise_conductance)
    if not a.convergence:
        res = simulate(case, mat, a.mesh * 1e-3, a.dt, a.out, heat_passes=a.heat_passes, **kw)
        if a.write_reference:
            write_reference(a.reference_dir / "hot_upsetting_fe.csv", res[-1], a.mesh * 1e-3, a.dt, case, mat)
            write_profiles(a.reference_dir / "hot_upsetting_fe_profiles.csv", res[-1], a.mesh * 1e-3, a.dt)
        return 0
    rows: list[dict[str, float]] = []
    finals: list[Result] = []
    for size, dt, passes, source in STUDY:
        heat = finals[source].heat if source is not None else None
        res = simulate(case, mat, size, dt, a.out, heat_passes=passes, initial_heat=heat, **kw)
        rows += [_row(size, dt, r) for r in res]
        finals.append(res[-1])
        write_convergence(a.reference_dir / "hot_upsetting_fe_convergence.csv", rows)
        write_reference(a.reference_dir / "hot_upsetting_fe.csv", res[-1], size, dt, case, mat)  # the last: finest
        write_profiles(a.reference_dir / "hot_upsetting_fe_profiles.csv", res[-1], size, dt)
    return 0


if __name__ == "__main__":
    sys.exit(main())
