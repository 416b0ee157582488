"""The job format: dataclasses whose fields are the keys of a job file, with their units, ranges and docs.

Every field carries its documentation in ``metadata`` (``doc``, ``unit``, ``lo``/``hi`` bounds, ``choices``):
:func:`warp_sph.job.parse.from_dict` validates a TOML table against them and :func:`warp_sph.job.docs.reference`
writes docs/JOBS.md from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

Vec3 = tuple[float, float, float]


def key(
    default: Any,
    doc: str,
    unit: str = "",
    kind: str = "float",
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: tuple[str, ...] | None = None,
    item: type | None = None,
) -> Any:
    """A job key: a dataclass field with its documentation, unit [SI], kind, allowed range and choices.

    Args:
        default: The default value (a list or a dataclass type: a fresh one per job).
        doc: What the key means, in a sentence or two.
        unit: SI unit, e.g. ``"m"``, ``"m/s"``, ``"Pa"``; ``"-"`` for a ratio.
        kind: ``float``, ``int``, ``bool``, ``str``, ``vec3``, ``floats``, ``vec3s``, ``strs``, ``table``
            (a nested table: ``item`` is its dataclass) or ``tables`` (an array of tables of ``item``).
        lo: Smallest allowed value (numbers).
        hi: Largest allowed value (numbers).
        lo_open: ``lo`` itself is not allowed.
        hi_open: ``hi`` itself is not allowed.
        choices: The allowed strings (closed choices).
        item: The dataclass of a ``table`` or of each of ``tables``.
    """
    md = {
        "doc": doc,
        "unit": unit,
        "kind": kind,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "hi_open": hi_open,
        "choices": choices,
        "item": item,
    }
    if kind == "table":
        return field(default_factory=item, metadata=md)
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: type(d)(d), metadata=md)
    return field(default=default, metadata=md)


@dataclass
class Motion:
    """Prescribed motion of a die or of a particle set: a constant speed along a direction (with an optional smooth
    start) or a table of velocities. Speeds and times are those of the real process; ``solver.time_scale``
    multiplies the speeds and divides the times."""

    speed: float = key(
        0.0,
        "Speed along `direction` (0: at rest). With a `stroke`, the motion ends the job when the stroke is made.",
        "m/s",
        lo=0.0,
    )
    direction: Vec3 = key(
        (0.0, 0.0, -1.0),
        "Direction of the motion (normalised), e.g. [0, 0, -1] for a top die moving down.",
        "-",
        kind="vec3",
    )
    stroke: float | None = key(
        None,
        "Travel after which the job ends (the end time is when the slowest moving die "
        "or set has made its stroke); none: the job needs `end_time`.",
        "m",
        lo=0.0,
        lo_open=True,
    )
    smooth_start: float = key(
        0.0,
        "Share of the stroke time stroke/speed over which the speed rises from 0 "
        "smoothly (C1, a smoothstep); the end time grows by half of it, so the whole stroke "
        "is made. 0: full speed from t = 0.",
        "-",
        lo=0.0,
        hi=1.0,
    )
    table_times: list[float] = key(
        [],
        "Times of a velocity table, increasing (replaces speed and direction; "
        "linear between rows, the end values before and after).",
        "s",
        kind="floats",
    )
    table_velocities: list[Vec3] = key([], "Velocities of the table, one [vx, vy, vz] per time.", "m/s", kind="vec3s")


@dataclass
class PressSpec:
    """The press that drives a die ([dies.press], in place of [dies.motion]): a hydraulic press (constant speed up to
    its capacity), a mechanical crank press (the slider-crank law to bottom dead centre), a hammer or a screw press
    (a blow energy spent against the forging load). Process-time values; ``solver.time_scale`` runs them faster."""

    kind: Literal["none", "hydraulic", "crank", "hammer", "screw"] = key(
        "none",
        "The press: hydraulic, crank, hammer or screw; none: the die follows [dies.motion].",
        kind="str",
        choices=("none", "hydraulic", "crank", "hammer", "screw"),
    )
    direction: Vec3 = key((0.0, 0.0, -1.0), "Direction of the ram's motion (normalised).", "-", kind="vec3")
    capacity: float | None = key(
        None,
        "Hydraulic and crank press: the press force (tonnage, e.g. 1e7 for 1000 t); a larger load stalls the ram "
        "and ends the job (press capacity reached). Needed by a hydraulic press; none: a crank press without limit.",
        "N",
        lo=0.0,
        lo_open=True,
    )
    speed: float = key(0.0, "Hydraulic press: ram speed.", "m/s", lo=0.0)
    ramp_time: float = key(0.0, "Hydraulic press: time over which the ram reaches its speed (C1).", "s", lo=0.0)
    stroke: float | None = key(
        None,
        "Hydraulic press: travel that ends the job (none: the job needs end_time). Crank press: the ram's height "
        "above bottom dead centre at t = 0 (the job ends at BDC), at most 2 crank_radius.",
        "m",
        lo=0.0,
        lo_open=True,
    )
    crank_radius: float = key(0.0, "Crank press: crank radius r (press stroke 2 r).", "m", lo=0.0)
    rod_length: float = key(0.0, "Crank press: connecting-rod length, > crank_radius.", "m", lo=0.0)
    strokes_per_minute: float = key(0.0, "Crank press: crank speed.", "1/min", lo=0.0)
    rated_distance: float = key(
        0.0,
        "Crank press: height above BDC where the capacity is rated; above it the crank torque limits the force "
        "(the tonnage curve). 0: the capacity at every angle.",
        "m",
        lo=0.0,
    )
    mass: float = key(0.0, "Hammer and screw press: mass of the ram with its die.", "kg", lo=0.0)
    blow_energy: float = key(0.0, "Hammer and screw press: energy of one blow.", "J", lo=0.0)
    efficiency: float = key(1.0, "Hammer and screw press: share of the blow energy that reaches the ram.", "-",
                            lo=0.0, hi=1.0, lo_open=True)  # fmt: skip
    blows: int = key(1, "Hammer and screw press: blows in a row (each from where the last stopped).", kind="int",
                     lo=1)  # fmt: skip
    flywheel_inertia: float = key(0.0, "Screw press: moment of inertia of the flywheel.", "kg m^2", lo=0.0)
    screw_pitch: float | None = key(None, "Screw press: ram travel per flywheel turn (the screw's lead).", "m",
                                    lo=0.0, lo_open=True)  # fmt: skip


@dataclass
class Billet:
    """The workpiece: its shape, placement, lattice and initial velocity."""

    shape: Literal["box", "cylinder", "ring", "stl"] = key(
        "cylinder",
        "Shape of the billet: a box (corners `lo`, "
        "`hi`), a cylinder or ring (annulus) on the z axis, or "
        "any closed surface file (`file`).",
        kind="str",
        choices=("box", "cylinder", "ring", "stl"),
    )
    lo: Vec3 = key((0.0, 0.0, 0.0), "Box: the lower corner.", "m", kind="vec3")
    hi: Vec3 = key((0.0, 0.0, 0.0), "Box: the upper corner.", "m", kind="vec3")
    radius: float = key(0.0, "Cylinder, ring: the (outer) radius.", "m", lo=0.0)
    inner_radius: float = key(0.0, "Ring: the inner radius (less than `radius`).", "m", lo=0.0)
    height: float = key(0.0, "Cylinder, ring: the height, from `z0` up.", "m", lo=0.0)
    z0: float = key(0.0, "Cylinder, ring: the height of the bottom face (replaced by `rest_on`).", "m")
    rest_on: str = key(
        "",
        "Cylinder, ring: name of an STL die the billet rests on: its bottom face is put at the "
        "highest point of that die's face under the billet (plus the contact gap dx/2 with kinematic "
        "contact). Empty: `z0` holds.",
        kind="str",
    )
    file: str = key(
        "",
        "STL billet: the closed surface file (relative to the job file); symmetry planes must be "
        "faces of its bounding box (the file is the modelled part).",
        kind="str",
    )
    scale: float = key(
        1.0, "STL billet: factor from the file's units to metres (1e-3 for mm).", "-", lo=0.0, lo_open=True
    )
    offset: Vec3 = key((0.0, 0.0, 0.0), "STL billet: translation of the surface after scaling.", "m", kind="vec3")
    face_layers: Literal["auto", "none", "bottom", "top", "both"] = key(
        "auto",
        "Cylinder, box: end faces (normal to z) that get a particle layer (half volume) on the face "
        "instead of the lattice dx/2 inside it: the faces a kinematic-contact die or a driven set touches. "
        "auto: both with any kinematic-contact die, none otherwise.",
        kind="str",
        choices=("auto", "none", "bottom", "top", "both"),
    )
    section: Literal["square", "rings", "rim"] = key(
        "square",
        "Cylinder: cross-section layout: a square lattice cut "
        "by the circle, rings, or the square core with two rings at the "
        "rim.",
        kind="str",
        choices=("square", "rings", "rim"),
    )
    taper_ratio: float = key(
        1.0,
        "Cylinder: radius at z0 over `radius`; the radius grows linearly to `radius` at "
        "z0 + `taper_length` (an imperfection that seeds a neck). 1: straight.",
        "-",
        lo=0.0,
        hi=1.0,
        lo_open=True,
    )
    taper_length: float = key(0.0, "Cylinder: length of the taper from z0 (with `taper_ratio` < 1).", "m", lo=0.0)
    grading_ratio: float = key(
        1.0,
        "Cylinder: axial layer spacing near z = 0 over dx (e.g. 0.5: twice as close); "
        "needs the symmetry plane z. 1: uniform.",
        "-",
        lo=0.0,
        hi=1.0,
        lo_open=True,
    )
    grading_length: float = key(0.0, "Cylinder: half-length of the refined zone around z = 0.", "m", lo=0.0)
    grading_ramp: float = key(0.0, "Cylinder: length over which the refined spacing grows back to dx.", "m", lo=0.0)
    grip_layers: int = key(
        0,
        "Cylinder on the symmetry plane z = 0: particle layers added beyond the top face "
        "z0 + height (one layer then lies on that face), a grip for a [[prescribed]] set.",
        "-",
        kind="int",
        lo=0,
        hi=20,
    )
    velocity: Vec3 = key((0.0, 0.0, 0.0), "Initial velocity of every particle (e.g. an impact).", "m/s", kind="vec3")


@dataclass
class MaterialSpec:
    """The billet's material: a preset of warp_sph.Material, any of whose constants a key replaces."""

    preset: Literal["copper", "necking_steel", "necking_steel_paper", "c45", "c42crmo4", "aa6082", "none"] = key(
        "copper",
        "Material preset: copper (the paper's Table 2), necking_steel (Table 1 with the classic elastic "
        "constants), necking_steel_paper (its printed E, nu); hot-forging alloys with thermal properties and a flow "
        "stress of strain, rate and temperature (warp_sph.alloys, sources there): c45 (C45 / AISI 1045), c42crmo4 "
        "(42CrMo4 / AISI 4140: needs flow_stress = table), aa6082 (EN AW-6082); none: give every constant.",
        kind="str",
        choices=("copper", "necking_steel", "necking_steel_paper", "c45", "c42crmo4", "aa6082", "none"),
    )
    flow_stress: Literal["preset", "saturation", "table"] = key(
        "preset",
        "Flow-stress law: preset, the preset's own (saturation for copper and the necking steel, Hensel-Spittel "
        "for c45 and aa6082); saturation, k(e) = tau0 + H e + (tinf - tau0)(1 - exp(-delta e)) of the "
        "equivalent plastic strain e; table, sigma(e, rate, T) from the CSV of flow_table (linear in strain and "
        "temperature, in log rate, clamped at its ends).",
        kind="str",
        choices=("preset", "saturation", "table"),
    )
    flow_table: str = key(
        "",
        "CSV of the tabulated flow stress (with flow_stress = table; relative to the job file): columns "
        "temperature_C, strain_rate_1_s, strain, stress_MPa, a full grid (warp_sph.flow_stress).",
        kind="str",
    )
    E: float | None = key(None, "Young's modulus.", "Pa", lo=0.0, lo_open=True)
    nu: float | None = key(None, "Poisson's ratio.", "-", lo=-1.0, hi=0.5, lo_open=True, hi_open=True)
    rho0: float | None = key(None, "Density.", "kg/m^3", lo=0.0, lo_open=True)
    tau0: float | None = key(None, "Initial yield stress (inf: elastic).", "Pa", lo=0.0, lo_open=True)
    H: float | None = key(None, "Linear hardening modulus.", "Pa", lo=0.0)
    tinf: float | None = key(None, "Saturation yield stress.", "Pa", lo=0.0, lo_open=True)
    delta: float | None = key(None, "Saturation exponent.", "-", lo=0.0)
    name: str = key("", "Label of the material in the outputs (default: the preset's).", kind="str")
    conductivity: float | None = key(None, "Thermal conductivity k (replaces the preset's table).", "W/(m K)", lo=0.0,
                                     lo_open=True)  # fmt: skip
    specific_heat: float | None = key(
        None, "Specific heat c (replaces the preset's table).", "J/(kg K)", lo=0.0, lo_open=True
    )
    expansion: float | None = key(None, "Secant thermal expansion coefficient from 20 C.", "1/K", lo=0.0)
    taylor_quinney: float | None = key(None, "Share of the plastic work that becomes heat (0.9 usual).", "-", lo=0.0,
                                       hi=1.0)  # fmt: skip


@dataclass
class Die:
    """A rigid die: a flat half-space or a closed STL solid, its motion, friction and contact model."""

    name: str = key("die", "Label of the die; its force column is force_NAME_N.", kind="str")
    kind: Literal["flat", "stl"] = key(
        "flat", "flat: the half-space behind a plane; stl: a closed surface file.", kind="str", choices=("flat", "stl")
    )
    point: Vec3 = key(
        (0.0, 0.0, 0.0),
        "Flat die: a point of its face at t = 0 (with kinematic contact the die is "
        "put the contact gap dx/2 beyond it, so that the billet's face layer lies on it).",
        "m",
        kind="vec3",
    )
    normal: Vec3 = key((0.0, 0.0, 1.0), "Flat die: normal of the face, from the die into the billet.", "-", kind="vec3")
    file: str = key(
        "", "STL die: the closed surface file, normals out of the die (relative to the job file).", kind="str"
    )
    scale: float = key(1.0, "STL die: factor from the file's units to metres (1e-3 for mm).", "-", lo=0.0, lo_open=True)
    offset: Vec3 = key((0.0, 0.0, 0.0), "STL die: translation of the surface at t = 0 after scaling.", "m", kind="vec3")
    contact: Literal["ghost", "kinematic"] = key(
        "ghost",
        "ghost: mirror ghosts across the die face (full kernel support, bonded); kinematic: contact with "
        "lift-off, particle centres kept dx/2 from the face.",
        kind="str",
        choices=("ghost", "kinematic"),
    )
    friction: Literal["coulomb", "tresca", "sticking"] = key(
        "coulomb",
        "coulomb: shear mu p; tresca: shear m k (k the shear yield stress); sticking.",
        kind="str",
        choices=("coulomb", "tresca", "sticking"),
    )
    mu: float = key(
        0.0,
        "Coulomb friction coefficient, with friction = coulomb (0: frictionless).",
        "-",
        lo=0.0,
    )
    m: float = key(0.0, "Tresca friction factor (with friction = tresca).", "-", lo=0.0, hi=1.0)
    force_axis: Vec3 | None = key(
        None,
        "Direction of the die's force column: the force of the part on the die "
        "along it (positive pressing). Default: against the flat die's normal; for an STL "
        "die against its motion, or along the moving dies' motion if it is fixed.",
        "-",
        kind="vec3",
    )
    motion: Motion = key(None, "The die's motion ([dies.motion]); none: fixed.", kind="table", item=Motion)
    loads: bool = key(
        True,
        "STL die: its loads per vertex (contact pressure and shear, the fill map, the largest pressure, the wear) "
        "in its frames, and die_fill_NAME, pressure_max_NAME_Pa and wear_max_NAME_m in history.csv.",
        kind="bool",
    )
    wear_coefficient: float = key(
        0.0, "STL die: Archard's wear coefficient K (e.g. 1e-4 for hot forging steel; 0: no wear).", "-", lo=0.0
    )
    hardness: float = key(6e9, "STL die: hardness H of Archard's law (6 GPa: about 600 HV).", "Pa", lo=0.0,
                          lo_open=True)  # fmt: skip
    press: PressSpec = key(
        None, "The press that drives the die ([dies.press]), in place of a motion.", kind="table", item=PressSpec
    )
    temperature_C: float | None = key(
        None, "Die temperature of a hot job (with [heat]); default: the billet's initial temperature.", "C", lo=-273.15,
        lo_open=True,
    )  # fmt: skip
    heat_transfer: float = key(
        0.0,
        "Contact heat-transfer coefficient h_c between die and billet of a hot job (typical 5e3 to 5e4; 0: insulated).",
        "W/(m^2 K)",
        lo=0.0,
    )


@dataclass
class Heat:
    """Temperatures and heat exchange of a hot job (METHOD.md §11): the billet's initial temperature makes a job hot
    (the material then needs thermal properties: a hot-forging preset or conductivity and specific_heat)."""

    initial_temperature_C: float | None = key(
        None, "The billet's initial temperature (none: an isothermal job).", "C", lo=-273.15, lo_open=True
    )
    ambient_temperature_C: float = key(20.0, "Temperature of the air around the free surfaces.", "C", lo=-273.15,
                                       lo_open=True)  # fmt: skip
    air_film: float = key(10.0, "Convection coefficient h_air of the free surfaces.", "W/(m^2 K)", lo=0.0)
    emissivity: float = key(0.7, "Emissivity of the free surfaces (radiation to the ambient).", "-", lo=0.0, hi=1.0)
    friction_share: float = key(
        0.5, "Share of the friction and impact dissipation at the dies that heats the billet (the rest: the dies).",
        "-", lo=0.0, hi=1.0,
    )  # fmt: skip


@dataclass
class Prescribed:
    """A velocity prescribed on the particles inside a box region (e.g. the grip of a tensile bar)."""

    name: str = key("set", "Label of the set; its reaction column is reaction_NAME_N.", kind="str")
    region_min: Vec3 = key(
        (-math.inf, -math.inf, -math.inf),
        "Lower corner of the region of the reference "
        "configuration whose particles are driven (-inf: unbounded); a particle within 1e-6 dx "
        "of a bound is inside.",
        "m",
        kind="vec3",
    )
    region_max: Vec3 = key((math.inf, math.inf, math.inf), "Upper corner of the region.", "m", kind="vec3")
    components: list[str] = key(
        ["x", "y", "z"], "Prescribed velocity components; the others stay free.", kind="strs", choices=("x", "y", "z")
    )
    motion: Motion = key(None, "The set's motion ([prescribed.motion]); none: held at rest.", kind="table", item=Motion)


@dataclass
class Cavity:
    """A closed-die cavity: the space between a top and a bottom STL die (height fields along z) inside a
    parting-line radius around the z axis, for the fill and flash monitors."""

    name: str = key("cavity", "Label of the cavity; its columns are fill_NAME and flash_NAME_m3.", kind="str")
    top: str = key("top", "Name of the top die (an STL die).", kind="str")
    bottom: str = key("bottom", "Name of the bottom die (an STL die).", kind="str")
    parting_radius: float = key(0.0, "Radius of the parting line around the z axis.", "m", lo=0.0, lo_open=True)


@dataclass
class Monitor:
    """A quantity recorded in history.csv beside time, stroke, die forces, reactions and energies."""

    kind: Literal["die_force", "fill", "flash"] = key(
        "die_force",
        "die_force: a die's force (force_DIE_N; every die has one by default); fill: fill fraction of "
        "a cavity, the material volume between the dies inside the parting radius over that space (fill_CAVITY); "
        "flash: material volume outside the parting radius (flash_CAVITY_m3).",
        kind="str",
        choices=("die_force", "fill", "flash"),
    )
    die: str = key("", "die_force: the die's name.", kind="str")
    cavity: str = key("", "fill, flash: the cavity's name.", kind="str")


@dataclass
class Solver:
    """Numerical settings (warp_sph.SolverSettings, with the particle spacing and the time scale)."""

    dx: float = key(1e-3, "Particle spacing.", "m", lo=0.0, lo_open=True)
    device: str = key("cpu", "Warp device: cpu or cuda:0 (the command line's --device replaces it).", kind="str")
    time_scale: float = key(
        1.0,
        "Process speed-up: every speed multiplied, every time divided by it (the same "
        "stroke); inertia grows with it, watch ke_over_ie.",
        "-",
        lo=0.0,
        lo_open=True,
    )
    mass_scaling: float = key(
        1.0, "Density factor for quasi-static processes (the time step grows by its square root).", "-", lo=1.0
    )
    h_over_dx: float = key(1.3, "Smoothing length over particle spacing.", "-", lo=0.5, hi=4.0)
    cfl: float = key(0.3, "CFL number of the time step.", "-", lo=0.0, hi=1.0, lo_open=True)
    cfl_floor: float = key(
        0.0,
        "Lower bound on the length of the CFL rule as a fraction of dx (0: the smallest "
        "pair distance, the paper's rule).",
        "-",
        lo=0.0,
        hi=1.0,
    )
    reference_interval: int = key(
        1,
        "Steps between updates of the reference configuration: 1 updated Lagrangian "
        "(the paper), 0 never (total Lagrangian).",
        "steps",
        kind="int",
        lo=0,
    )
    artificial_stress: float = key(
        0.0,
        "Factor of the artificial stress against the tensile instability of the updated-Lagrangian kernel "
        "(docs/METHOD.md §3, artificial stress; 0: off).",
        "-",
        lo=0.0,
        hi=1.0,
    )
    artificial_stress_exponent: float = key(4.0, "Exponent on W(r) / W(dx) of the artificial stress.", "-", lo=1.0,
                                            hi=12.0)  # fmt: skip
    kernel_stretch: float = key(
        1.0,
        "Largest stretch the kernel follows (docs/METHOD.md §3, the stretch-following kernel; 1: the isotropic "
        "kernel).",
        "-",
        lo=1.0,
        hi=8.0,
    )
    momentum_dissipation: bool = key(True, "Upwind term D^p of the momentum equation.", kind="bool")
    volume_dissipation: bool = key(True, "Upwind term D^j of the volume map.", kind="bool")
    reconstruction: Literal["linear", "constant"] = key(
        "linear", "States at the pair midpoint: linear (MUSCL) or constant.", kind="str", choices=("linear", "constant")
    )
    cond_limit: float = key(
        1.0e8, "Condition number of a correction matrix above which it is regularised.", "-", lo=1.0, lo_open=True
    )
    dt_max: float = key(math.inf, "Upper bound on the time step.", "s", lo=0.0, lo_open=True)
    verlet_skin: float = key(
        0.0,
        "Verlet skin as a fraction of dx (0: the grid is queried every step); not with ghost dies.",
        "-",
        lo=0.0,
        hi=2.0,
    )
    reorder_interval: int = key(
        0, "Steps between Z-order re-sorts of the particle arrays (0: never).", "steps", kind="int", lo=0
    )
    neighbour_lanes: int = key(1, "Threads per particle in the neighbour passes.", "-", kind="int", lo=1, hi=64)
    compact_records: bool = key(
        False, "The neighbour fields the flux pass reads kept in float32 (sums and state stay float64).", kind="bool"
    )
    graph: bool = key(True, "Replay each step from a captured graph where the step allows it.", kind="bool")
    health_check_interval: int = key(1, "Steps between checks for NaN, J <= 0, det F <= 0.", "steps", kind="int", lo=1)


@dataclass
class Output:
    """What a run writes into its output folder."""

    frames: int = key(20, "ParaView frames over the run (0: none).", "-", kind="int", lo=0)
    frame_every: float | None = key(None, "Process time between frames (replaces `frames`).", "s", lo=0.0, lo_open=True)
    history_every: int = key(
        10, "Steps between rows of history.csv (the last step is always written).", "steps", kind="int", lo=1
    )
    checkpoint_minutes: float = key(10.0, "Wall-clock minutes between checkpoints.", "min", lo=0.0, lo_open=True)
    checkpoint_steps: int | None = key(None, "Also checkpoint every this many steps.", "steps", kind="int", lo=1)
    laps: bool = key(
        True,
        "Detect laps and folds (two parts of the free surface meeting) at every history row: laps in history.csv, "
        "lap_stroke_m in the frames, their particles in summary.json.",
        kind="bool",
    )


@dataclass
class Operation:
    """One operation of a sequence ([[operations]]): its own dies and end, the workpiece carried from the operation
    before with its whole state (deformation, plastic history, temperature) and moved rigidly first if asked."""

    name: str = key("operation", "Label of the operation; its outputs go to the subfolder NN_NAME.", kind="str")
    dies: list[Die] = key(
        [],
        "The operation's dies ([[operations.dies]], as [[dies]]); none: a dwell in air of a hot job (the workpiece "
        "cools and contracts freely for end_time; give it a time_scale of its own, e.g. 1e5: the heat flows are the "
        "process).",
        kind="tables",
        item=Die,
    )
    end_time: float | None = key(
        None,
        "Process time of this operation (from its start); default: when its moving dies have made their strokes.",
        "s",
        lo=0.0,
        lo_open=True,
    )
    time_scale: float | None = key(
        None,
        "This operation's solver.time_scale (e.g. 1 for a hammer blow, already fast); default: solver.time_scale.",
        "-",
        lo=0.0,
        lo_open=True,
    )
    dies_continue: bool = key(
        False,
        "Dies named as in the operation before start where that one left them (the same tools, a further stroke); "
        "false: every die where this operation's table puts it.",
        kind="bool",
    )
    rest_on: str | None = key(
        None,
        "An STL die of this operation the workpiece is set down on (moved along z after the turn and move: its "
        "lowest particles dx/2 above that die's face), e.g. the bottom die of the next cavity.",
        kind="str",
    )
    rotate_axis: Vec3 = key((0.0, 0.0, 1.0), "Axis of the workpiece's turn before the operation.", "-", kind="vec3")
    rotate_deg: float = key(
        0.0, "Turn of the workpiece about rotate_axis through the origin, before the operation.", "deg"
    )
    translate: Vec3 = key(
        (0.0, 0.0, 0.0), "Move of the workpiece before the operation (after the turn).", "m", kind="vec3"
    )


@dataclass
class Job:
    """A forging job: everything ``warp-sph run JOB.toml`` needs. Top-level keys, then the tables below."""

    name: str = key("job", "Label of the job in the outputs.", kind="str")
    end_time: float | None = key(
        None,
        "Process time to run to (divided by the time scale); default: when every motion with a stroke has made it.",
        "s",
        lo=0.0,
        lo_open=True,
    )
    symmetry: list[str] = key(
        [],
        "Symmetry planes x = 0, y = 0, z = 0 of the model (mirror images); the billet is "
        "the part on their positive side, and the dies must be symmetric about each (checked).",
        kind="strs",
        choices=("x", "y", "z"),
    )
    billet: Billet = key(None, "The workpiece.", kind="table", item=Billet)
    material: MaterialSpec = key(None, "Its material.", kind="table", item=MaterialSpec)
    dies: list[Die] = key([], "The rigid dies ([[dies]], one table each).", kind="tables", item=Die)
    operations: list[Operation] = key(
        [],
        "A sequence of operations ([[operations]], in place of [[dies]] and end_time), the workpiece carried from "
        "one to the next; one output subfolder each and one history across the sequence.",
        kind="tables",
        item=Operation,
    )
    prescribed: list[Prescribed] = key(
        [], "Particle sets with a prescribed velocity ([[prescribed]]).", kind="tables", item=Prescribed
    )
    cavities: list[Cavity] = key(
        [], "Named cavities for the fill and flash monitors ([[cavities]]).", kind="tables", item=Cavity
    )
    monitors: list[Monitor] = key([], "Extra history columns ([[monitors]]).", kind="tables", item=Monitor)
    heat: Heat = key(None, "Temperatures and heat exchange of a hot job ([heat]).", kind="table", item=Heat)
    solver: Solver = key(None, "Numerical settings.", kind="table", item=Solver)
    output: Output = key(None, "Outputs.", kind="table", item=Output)

    @classmethod
    def from_toml(cls, path: str | Path, settings: list[str] | None = None) -> Job:
        """The job of a TOML file (every key checked), with ``settings`` (``KEY=VALUE``, as ``--set``) applied."""
        from warp_sph.job.commands import load

        return load(path, settings)

    def build(self, end_time: float | None = None) -> Any:
        """The :class:`warp_sph.Simulation`, end time [s] and history of the job (:class:`warp_sph.job.build.Built`),
        nothing written."""
        from warp_sph.job.build import build

        return build(self, end_time)

    def run(self, out: str | Path, **kwargs: Any) -> dict[str, Any]:
        """Run the job into the folder ``out`` with every output of ``warp-sph run`` (history, frames,
        checkpoints, summary; ``resume=True`` continues it, ``overwrite=True`` replaces an earlier run); the keyword
        arguments are those of :func:`warp_sph.job.commands.run`. Returns the history columns."""
        from warp_sph.job.commands import run

        return run(self, out, **kwargs)[1]

    def check(self, probe_steps: int = 5) -> dict[str, Any]:
        """Particle count, memory estimate, first time step, estimated steps and run time (a short probe)."""
        from warp_sph.job.commands import check

        return check(self, probe_steps)
