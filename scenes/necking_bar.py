"""Necking of a circular bar (the paper's §3.1, VALIDATION.md §A).

One eighth of the bar (quarter cross-section x half length; symmetry planes x = 0, y = 0 and the
mid-plane z = 0, by mirror images). Radius r0 = 6.413 mm, length L = 53.334 mm, the radius
falling linearly from r0 at the end to 0.982 r0 at the mid-plane. The end face z = L/2 is pulled
to an end displacement of 7 mm on the half-length. The end is a grip: the particle layer on
z = L/2 and three layers beyond it move with the prescribed velocity, so that the particles of
the gauge length next to the end have full kernel support (a driven layer on its own leaves
them one-sided and the bar then necks at the end instead of the middle).

Defaults chosen from measurements (docs/VALIDATION.md §3): the reference configuration is kept
from the start (``--reference-interval 0``, total Lagrangian) because with the paper's update
every step the bar tears apart between particle layers (the tensile instability of Eulerian
kernels) instead of necking; D^j is off because in this slow loading it lets det F drift from J.

Time scaling: the nominal process pulls the end at 1 m/s (7 mm in 7 ms, the speed reached
smoothly over the first 10% of the stroke). ``--time-scale S`` multiplies the speed by S and
divides the end time by S; the history records kinetic energy and plastic work so that a run
shows whether it stayed quasi-static (kinetic energy below 1% of plastic work).

Writes OUT/history.csv (step,time,end_displacement,neck_radius,neck_radius_stretch,force,kinetic_energy,
internal_energy,plastic_work,external_work,contact_dissipation,numerical_dissipation,
energy_balance_error,ke_over_ie; m, N, J; force and energies for the full bar), ParaView frames
(OUT/particles.pvd), OUT/summary.json and OUT/neck_radius.png against the FE reference.

    python scenes/necking_bar.py --device cpu --dx 1e-3 --out results/necking

The neck radius is that of the cross-section on the mid-plane (what the FE reference reports: its
surface node on z = 0). The particles give the volume of each layer, not the section at a point:
``neck_radius`` is the first layer's mean section (its volume over its current thickness, the
measure of every study so far), ``neck_radius_stretch`` the section on the mid-plane from the
axial stretch there (the odd cubic z(Z) through the two layers next to it). Both read high once
the neck is sharper than a layer: ``validation/neck_sampling.py`` measures by how much.

Local refinement: ``--midplane-refinement 0.5`` puts the layers twice as close for |z| < ``--refined-length``
(default r0), growing back to ``--dx`` over ``--refinement-ramp`` (default r0), the way a finite-element mesh is
refined at the neck: the kernel shrinks with the layers (``warp_sph.particles.AxialGrading``), the time step
with the finest spacing.

The validated run (docs/VALIDATION.md §3, session 15: r/r0 = 0.304 at 7 mm against FE's 0.303, the whole curve
within 0.5%; 28 014 particles, 850 076 steps, 25 minutes on one H100):

    python scenes/necking_bar.py --device cuda:0 --dx 4.008125e-4 --time-scale 3 --midplane-refinement 0.125 \
        --refined-length 3.2065e-3 --refinement-ramp 6.413e-3 --neighbour-lanes 4 --history-every 50 --out DIR

Four particles across r0 with the same grading (``--dx 1.60325e-3 --midplane-refinement 0.125``, 481 particles)
runs on one CPU core in about 40 minutes and reads 0.32 at 7 mm.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp_sph as ws  # noqa: E402
from warp_sph.errors import InputError  # noqa: E402
from warp_sph.io import read_reference_csv  # noqa: E402
from warp_sph.runner import (  # noqa: E402
    ENERGY_COLUMNS,
    check_common,
    common_parser,
    energy_row,
    run_options,
    run_scene,
    scene_main,
    smoothstep_ramp,
)

R0 = 6.413e-3  # [m]
LENGTH = 53.334e-3  # [m]
HALF = LENGTH / 2
NECK = 0.982  # radius ratio at the mid-plane
STROKE = 7e-3  # end displacement of the half bar [m]
BASE_SPEED = 1.0  # [m/s] nominal pulling speed
GRIP_LAYERS = 3  # particle layers beyond the end face, moved with it (>= 2h / dx)
REFERENCE = Path(__file__).resolve().parent / "reference" / "necking_fe_clamped.csv"
COLUMNS = ["step", "time", "end_displacement", "neck_radius", "neck_radius_stretch", "force", *ENERGY_COLUMNS]


def radius(z: np.ndarray) -> np.ndarray:
    """Bar radius at height z [m]: linear from 0.982 r0 at z = 0 to r0 at z = L/2."""
    return R0 * (NECK + (1 - NECK) * np.clip(np.asarray(z) / HALF, 0.0, 1.0))


def parser():
    p = common_parser(__doc__.split("\n\n")[0], dx=R0 / 8, end_time=STROKE / BASE_SPEED)
    p.add_argument(
        "--end-condition",
        choices=["clamped", "free"],
        default="clamped",
        help="radial displacement of the pulled end face held (clamped) or free",
    )
    p.add_argument(
        "--material",
        choices=["classic", "paper"],
        default="classic",
        help="elastic constants: classic E = 206.9 GPa, nu = 0.29, or the paper's printed 117 GPa, 0.35",
    )
    p.add_argument("--stroke", type=float, default=STROKE, help="end displacement of the half bar [m]")
    p.add_argument(
        "--midplane-refinement",
        type=float,
        default=1.0,
        metavar="RATIO",
        help="axial layer spacing near the mid-plane as a fraction of --dx (e.g. 0.5: layers twice as close for "
        "|z| < --refined-length, growing smoothly back to --dx over --refinement-ramp; the kernel shrinks with "
        "them). 1 (default): a uniform lattice. The neck's last millimetre concentrates in a slice of material "
        "far thinner than r0/16 (docs/VALIDATION.md section 3)",
    )
    p.add_argument("--refined-length", type=float, default=R0, metavar="METRES",
                   help="half-length of the refined zone around the mid-plane [m] (default r0)")  # fmt: skip
    p.add_argument("--refinement-ramp", type=float, default=R0, metavar="METRES",
                   help="length over which the refined spacing grows back to --dx [m] (default r0)")  # fmt: skip
    p.add_argument(
        "--volume-dissipation",
        action="store_true",
        help="switch the D^j term on (off by default here: in this slow tension it lets det F drift from J "
        "and the bar tears at 2.5-3 mm instead of necking; docs/VALIDATION.md)",
    )
    p.add_argument(
        "--no-momentum-dissipation",
        action="store_true",
        help="switch the upwind momentum term D^p off (a diagnostic of how much it holds the neck back, "
        "docs/VALIDATION.md section 3; the method needs it against zig-zag modes)",
    )
    p.add_argument(
        "--reference-interval",
        type=int,
        default=0,
        help="steps between reference updates: 0 never (total Lagrangian, the default here: with the "
        "paper's update every step, 1, the bar tears apart instead of necking: tensile instability)",
    )
    p.add_argument(
        "--h-over-dx",
        type=float,
        default=1.3,
        help="smoothing length over particle spacing (the paper's 1.3); with --reference-interval 1, use 2.0 "
        "to delay the tensile instability (W'' <= 0 at the nearest neighbour)",
    )
    return p


def build(args) -> tuple[ws.Simulation, float, callable]:
    """The simulation, its end time [s] and the history-row function."""
    check_common(args)
    if args.dx > R0 / 3:
        raise InputError(f"--dx {args.dx:g} m is too coarse for r0 = {R0:g} m: use at most {R0 / 3:.3g} m.")
    speed = BASE_SPEED * args.time_scale
    stroke = args.stroke
    full_time = stroke / speed
    ramp_time = 0.2 * full_time  # 10% of the stroke with a smoothstep start
    v_end, u_end = smoothstep_ramp(speed, ramp_time)
    full_time = ramp_time + (stroke - u_end(ramp_time)) / speed
    grading = None
    if args.midplane_refinement != 1.0:
        grading = ws.AxialGrading(args.midplane_refinement, args.refined_length, args.refinement_ramp)
        if args.refined_length + args.refinement_ramp > HALF - (GRIP_LAYERS + 2) * args.dx:
            raise InputError(
                f"--refined-length + --refinement-ramp = {args.refined_length + args.refinement_ramp:g} m reaches "
                f"the grip: keep it below {HALF - (GRIP_LAYERS + 2) * args.dx:g} m."
            )
    to_xi = (lambda z: z) if grading is None else (lambda z: float(grading.xi_of_z(z)))
    to_z = (lambda xi: xi) if grading is None else (lambda xi: float(grading.z_of_xi(xi)))
    # layers at (i + 1/2) dz from the mid-plane in the lattice coordinate (z itself on a uniform lattice), one of
    # them exactly on z = L/2, then the grip (in the uniform part of a graded lattice)
    dz = to_xi(HALF) / (round(to_xi(HALF) / args.dx - 0.5) + 0.5)
    z_top = to_z(to_xi(HALF) + GRIP_LAYERS * dz)
    body = ws.cylinder(radius, (0.0, z_top), args.dx, sector="quarter", symmetry_z=[0.0], node_z=[z_top],
                       z_grading=grading)  # fmt: skip
    mat = ws.Material.necking_steel(args.material)
    end = body.positions[:, 2] > HALF - 1e-6 * args.dx
    comps = (True, True, True) if args.end_condition == "clamped" else (False, False, True)
    pulled = ws.PrescribedVelocity("end", end, lambda t: (0.0, 0.0, v_end(t)), components=comps)
    settings = ws.SolverSettings(
        device=args.device,
        volume_dissipation=args.volume_dissipation,
        momentum_dissipation=not args.no_momentum_dissipation,
        h_over_dx=args.h_over_dx,
        reference_interval=args.reference_interval,
        mass_scaling=args.mass_scaling,
        cfl_length_floor=args.cfl_floor,
        reorder_interval=args.reorder_every,
        neighbour_lanes=args.neighbour_lanes,
    )
    sim = ws.Simulation(ws.Scene(body, mat, prescribed=[pulled], name="necking_bar"), settings)

    z0 = body.positions[:, 2]
    heights = np.unique(np.round(z0 / (1e-6 * args.dx)))[:2] * 1e-6 * args.dx
    first = [np.abs(z0 - zk) < 1e-5 * args.dx for zk in heights]  # the two layers next to the mid-plane

    def row(s: ws.Simulation) -> dict[str, float]:
        z, V = s.positions()[:, 2], s.volumes()
        zm = np.array([np.mean(z[first[k]]) for k in range(2)])
        vol = np.array([np.sum(V[first[k]]) for k in range(2)])
        return {
            "step": s.step_count,
            "time": s.t,
            "end_displacement": u_end(s.t),
            "neck_radius": float(np.sqrt(4.0 * vol[0] / (2.0 * zm[0]) / np.pi)),
            "neck_radius_stretch": midplane_radius(heights, zm, vol),
            "force": 4.0 * float(s.reaction("end")[2]),
            **energy_row(s, 8.0),
        }

    end_time = full_time if args.end_time is None else min(args.end_time, full_time)
    sim.layer_ids = np.searchsorted(np.unique(z0), z0)  # for radius_profile (layers in the order of height)
    return sim, end_time, row


def midplane_radius(z_ref: np.ndarray, z_now: np.ndarray, vol: np.ndarray) -> float:
    """Radius [m] of the cross-section on the mid-plane from the two particle layers next to it.

    Layer k lies at the reference height ``z_ref[k]`` = (k + 1/2) dZ and the current mean height
    ``z_now[k]`` [m] (z = 0 the mid-plane, a symmetry plane, so z(Z) is odd); ``vol`` are the layers'
    current volumes [m^3] (any fixed fraction of the section: a quarter here). The axial stretch on
    the mid-plane is dz/dZ(0) = c1 of the odd cubic z(Z) = c1 Z + c3 Z^3 through the two layers, and
    the section area there is vol[0] / (dZ c1), so the radius of the full section is
    sqrt(4 vol[0] / (dZ c1) / pi) for a quarter. (The first layer's mean, vol[0] / (2 z_now[0]),
    is the same with the linear z(Z) = c1 Z through one layer.)"""
    Z0, Z1 = float(z_ref[0]), float(z_ref[1])
    c1 = (z_now[0] * Z1**3 - z_now[1] * Z0**3) / (Z0 * Z1**3 - Z1 * Z0**3)
    dZ = Z1 - Z0
    return float(np.sqrt(4.0 * vol[0] / (dZ * c1) / np.pi))


def radius_profile(sim: ws.Simulation) -> tuple[np.ndarray, np.ndarray]:
    """Current mean height [m] and equivalent radius sqrt(4 A / pi) [m] of each particle layer of
    the gauge length, A the layer's volume over its current thickness."""
    ids = sim.layer_ids
    z = sim.positions()[:, 2]
    V = sim.volumes()
    n = ids.max() + 1
    zm = np.array([z[ids == k].mean() for k in range(n)])
    vol = np.array([V[ids == k].sum() for k in range(n)])
    edges = np.concatenate([[0.0], 0.5 * (zm[1:] + zm[:-1]), [zm[-1] + 0.5 * (zm[-1] - zm[-2])]])
    radius = np.sqrt(4.0 * vol / np.diff(edges) / np.pi)
    gauge = zm < zm[-1] - (GRIP_LAYERS + 0.5) * (zm[-1] - zm[-2])  # not the grip nor the end layer
    return zm[gauge], radius[gauge]


read_reference = read_reference_csv


def plot(history: dict[str, np.ndarray], path: Path) -> None:
    """r/r0 against end displacement, with the FE reference of VALIDATION.md §A."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = read_reference(REFERENCE)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.plot(ref["end_displacement_mm"], ref["r_over_r0"], "k--", label="FE reference (clamped)")
    ax.plot(1e3 * history["end_displacement"], history["neck_radius"] / R0, "C0-", label="warp-sph")
    ax.set_xlabel("end displacement u [mm] (half bar)")
    ax.set_ylabel("neck radius r / r0 [-]")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    sim, end_time, row = build(args)
    hist = run_scene(sim, args.out, end_time, row, COLUMNS, **run_options(args),
                     summary={"end_condition": args.end_condition, "time_scale": args.time_scale,
                              "pulling_speed_m_per_s": BASE_SPEED * args.time_scale})  # fmt: skip
    plot(hist, Path(args.out) / "neck_radius.png")
    k = int(np.argmax(hist["force"]))
    print(
        f"final u = {1e3 * hist['end_displacement'][-1]:.3f} mm, r/r0 = {hist['neck_radius'][-1] / R0:.4f}, "
        f"peak force {1e-3 * hist['force'][k]:.2f} kN at u = {1e3 * hist['end_displacement'][k]:.2f} mm, "
        f"KE/W_p at the end = {hist['kinetic_energy'][-1] / max(hist['plastic_work'][-1], 1e-30):.2e}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(scene_main(main))
