"""The hot upsetting's CalculiX model (python -m warp_sph.tools.hot_upsetting_fe): the case, the material tables, the
axisymmetric mesh of billet and die, the plastic heat carried between runs, and the input deck."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
MATERIALS = REPO / "scenes" / "materials"
REFERENCE = REPO / "scenes" / "reference"

#: ccx prints forces of an axisymmetric model for a 2 degree segment: the full ring carries 180 times that
AXI_FORCE_FACTOR = 180.0
#: normal penalty slope of the die contact [Pa/m]: 20 um overclosure at 200 MPa die pressure
CONTACT_SLOPE = 1.0e13


@dataclass(frozen=True)
class Case:
    """The hot upsetting case, SI units (m, s, N, Pa, W, J, kg), temperatures in C."""

    radius: float = 0.015  # billet radius [m] (at 1100 C)
    height: float = 0.045  # billet height [m] (full cylinder, at 1100 C)
    reduction: float = 0.5  # height reduction (fraction of the height)
    relative_speed: float = 0.050  # speed at which the two dies approach each other [m/s]
    t_billet: float = 1100.0  # initial billet temperature [C]
    t_die: float = 250.0  # die temperature [C] (held)
    t_ambient: float = 20.0  # ambient (sink) temperature for convection and radiation [C]
    mu: float = 0.3  # Coulomb friction coefficient
    h_contact: float = 1.0e4  # die contact (gap) conductance [W/(m^2 K)]
    h_air: float = 20.0  # free-surface convection coefficient [W/(m^2 K)]
    emissivity: float = 0.8  # free-surface emissivity
    beta: float = 0.9  # Taylor-Quinney factor: fraction of the plastic work turned into heat
    density: float = 7850.0  # [kg/m^3]
    flow_rate: float = 1.0  # strain rate of the flow-stress table column used [1/s] (ccx plasticity is rate-free)
    die_radius: float = 0.028  # radius of the die face [m] (the barrel stays well inside it)
    die_thickness: float = 0.002  # thickness of the die's element row [m] (the die is rigid)

    @property
    def half_height(self) -> float:
        """Height of the modelled half billet [m]."""
        return 0.5 * self.height

    @property
    def die_travel(self) -> float:
        """Travel of the modelled die towards the symmetry plane [m] (half the total die travel)."""
        return 0.5 * self.reduction * self.height

    @property
    def duration(self) -> float:
        """Process time [s]."""
        return self.reduction * self.height / self.relative_speed


@dataclass
class Material:
    """C45 tables: thermal/elastic against temperature [C] and flow stress [Pa] on a (temperature, strain) grid."""

    temperature: np.ndarray  # [C]
    conductivity: np.ndarray  # [W/(m K)]
    specific_heat: np.ndarray  # [J/(kg K)]
    expansion: np.ndarray  # secant coefficient from 20 C [1/K]
    youngs_modulus: np.ndarray  # [Pa]
    poisson: np.ndarray  # [-]
    flow_temperature: np.ndarray  # [C]
    flow_strain: np.ndarray  # equivalent plastic strain [-]
    flow_stress: np.ndarray  # [Pa], shape (len(flow_temperature), len(flow_strain))
    sources: list[str] = field(default_factory=list)

    def flow_curve(self, t: float) -> np.ndarray:
        """Flow stress [Pa] against :attr:`flow_strain` at temperature ``t`` [C], linear in temperature and clamped
        to the table's range (the table starts at 800 C: below it the 800 C curve is used)."""
        tc = float(np.clip(t, self.flow_temperature[0], self.flow_temperature[-1]))
        return np.array(
            [np.interp(tc, self.flow_temperature, self.flow_stress[:, j]) for j in range(self.flow_strain.size)]
        )


def _data_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a CSV file with '#' comment lines."""
    with path.open() as f:
        lines = [ln for ln in f if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.reader(lines))
    return rows[0], rows[1:]


def _rel(path: Path) -> str:
    """``path`` relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def load_material(thermal_csv: Path, flow_csv: Path, rate: float = 1.0) -> Material:
    """Read ``c45_thermal.csv`` and the column at strain rate ``rate`` [1/s] of ``c45_hot_flow_stress.csv``."""
    head, rows = _data_rows(thermal_csv)
    a = np.array([[float(x) for x in r] for r in rows])
    col = {name: a[:, i] for i, name in enumerate(head)}
    head_f, rows_f = _data_rows(flow_csv)
    b = np.array([[float(x) for x in r] for r in rows_f])
    ft = {name: b[:, i] for i, name in enumerate(head_f)}
    sel = np.isclose(ft["strain_rate_1_s"], rate)
    if not sel.any():
        raise ValueError(f"no strain rate {rate} 1/s in {flow_csv}")
    temps = np.unique(ft["temperature_C"][sel])
    strains = np.unique(ft["strain"][sel])
    stress = np.full((temps.size, strains.size), np.nan)
    for t, e, s in zip(ft["temperature_C"][sel], ft["strain"][sel], ft["stress_MPa"][sel], strict=True):
        stress[np.searchsorted(temps, t), np.searchsorted(strains, e)] = s * 1e6
    if np.isnan(stress).any():
        raise ValueError(f"{flow_csv}: the table at {rate} 1/s is not a full temperature x strain grid")
    return Material(
        temperature=col["temperature_C"], conductivity=col["conductivity_W_mK"],
        specific_heat=col["specific_heat_J_kgK"], expansion=col["expansion_1_K"],
        youngs_modulus=col["youngs_modulus_GPa"] * 1e9, poisson=col["poisson_ratio"],
        flow_temperature=temps, flow_strain=strains, flow_stress=stress,
        sources=[_rel(thermal_csv), f"{_rel(flow_csv)} (strain rate {rate:g} 1/s)"],
    )  # fmt: skip


def placeholder_material() -> Material:
    """Round-number C45-like tables for development without the material files (not for reference results)."""
    t = np.array([20.0, 400.0, 800.0, 1100.0, 1250.0])
    ft = np.array([800.0, 1000.0, 1100.0, 1250.0])
    fe = np.linspace(0.0, 1.0, 11)
    s0 = np.array([180.0, 110.0, 85.0, 60.0])[:, None] * 1e6
    return Material(
        temperature=t, conductivity=np.array([53.0, 41.0, 27.3, 27.3, 27.3]),
        specific_heat=np.array([440.0, 606.0, 803.0, 650.0, 650.0]), expansion=np.full(5, 1.4e-5),
        youngs_modulus=np.array([200e9, 172e9, 172e9, 172e9, 172e9]), poisson=np.full(5, 0.29),
        flow_temperature=ft, flow_strain=fe, flow_stress=s0 * (1.0 + 0.6 * np.sqrt(fe))[None, :],
        sources=["placeholder tables"],
    )  # fmt: skip


# ---------------------------------------------------------------------------------------------------- mesh


@dataclass
class Mesh:
    """Structured CAX8R billet (half height) and a CAX4 die row; node coordinates (r, z) [m]."""

    nodes: dict[int, tuple[float, float]]
    billet: dict[int, list[int]]  # CAX8R connectivity
    die: dict[int, list[int]]  # CAX4 connectivity
    n_r: int
    n_z: int
    billet_nodes: list[int]
    die_nodes: list[int]
    axis_nodes: list[int]
    plane_nodes: list[int]  # on the symmetry plane z = 0
    outer_nodes: list[int]  # billet nodes on r = R, bottom to top
    top_faces: list[int]  # billet elements with face 3 on the top face
    outer_faces: list[int]  # billet elements with face 2 on the lateral face
    die_faces: list[int]  # die elements whose face 1 is the master surface
    centre: int  # node at r = 0, z = 0
    top_centre: int  # node at r = 0, z = H/2
    mid_surface: int  # node at r = R, z = 0
    element_size: tuple[float, float]  # (dr, dz) [m]
    element: str = "CAX8R"  # the billet's element type


def build_mesh(case: Case, size: float, element: str = "CAX8R") -> Mesh:
    """Mesh the half billet with ``element`` (CAX8R, CAX8, CAX4R or CAX4) elements of about ``size`` [m] and the
    die face with CAX4 elements."""
    n_r = max(1, round(case.radius / size))
    n_z = max(1, round(case.half_height / size))
    dr, dz = case.radius / n_r, case.half_height / n_z
    q = 2 if element.startswith("CAX8") else 1  # lattice steps per element
    w = q * n_r + 1
    nodes: dict[int, tuple[float, float]] = {}

    def nid(i: int, j: int) -> int:
        return 1 + i + j * w

    for j in range(q * n_z + 1):
        for i in range(q * n_r + 1):
            if q == 2 and i % 2 and j % 2:
                continue
            nodes[nid(i, j)] = (i * dr / q, j * dz / q)
    billet: dict[int, list[int]] = {}
    top_faces, outer_faces = [], []
    for je in range(n_z):
        for ie in range(n_r):
            i, j = q * ie, q * je
            e = 1 + ie + je * n_r
            billet[e] = [nid(i, j), nid(i + q, j), nid(i + q, j + q), nid(i, j + q)]
            if q == 2:
                billet[e] += [nid(i + 1, j), nid(i + 2, j + 1), nid(i + 1, j + 2), nid(i, j + 1)]
            if je == n_z - 1:
                top_faces.append(e)
            if ie == n_r - 1:
                outer_faces.append(e)
    billet_nodes = sorted(nodes)
    # the die: elements of about the billet's radial size from r = eps to die_radius (ccx cannot take master faces
    # with a node on the axis; the die is rigid, so nothing is needed between the axis and eps)
    eps = 1.0e-5
    n_d = max(1, round((case.die_radius - eps) / dr))
    r_die = np.linspace(eps, case.die_radius, n_d + 1)
    base = 10 ** (len(str(max(nodes))) + 1)
    z0, z1 = case.half_height, case.half_height + case.die_thickness
    die_nodes = []
    for k, r in enumerate(r_die):
        nodes[base + 2 * k] = (float(r), z0)
        nodes[base + 2 * k + 1] = (float(r), z1)
        die_nodes += [base + 2 * k, base + 2 * k + 1]
    die: dict[int, list[int]] = {}
    ebase = 10 ** (len(str(max(billet))) + 1)
    for k in range(r_die.size - 1):
        die[ebase + k] = [base + 2 * k, base + 2 * k + 2, base + 2 * k + 3, base + 2 * k + 1]
    return Mesh(
        nodes=nodes, billet=billet, die=die, n_r=n_r, n_z=n_z, billet_nodes=billet_nodes, die_nodes=die_nodes,
        axis_nodes=[nid(0, j) for j in range(q * n_z + 1)], plane_nodes=[nid(i, 0) for i in range(q * n_r + 1)],
        outer_nodes=[nid(q * n_r, j) for j in range(q * n_z + 1)], top_faces=top_faces, outer_faces=outer_faces,
        die_faces=sorted(die), centre=nid(0, 0), top_centre=nid(0, q * n_z), mid_surface=nid(q * n_r, 0),
        element_size=(dr, dz), element=element,
    )  # fmt: skip


# ---------------------------------------------------------------------------------------------------- deck


def _id_lines(ids: list[int], per_line: int = 12) -> str:
    return "\n".join(", ".join(str(i) for i in ids[k : k + per_line]) for k in range(0, len(ids), per_line))


def _g(x: float) -> str:
    return f"{x:.8g}"


@dataclass
class Heat:
    """Plastic heat rates [W/m^3] of a structured billet mesh: the mean rate on each output interval of each
    element, on the grid of the element centres in the undeformed configuration (r, z) [m]."""

    times: np.ndarray  # interval ends [s], times[0] = 0
    r: np.ndarray  # element centre radii [m], (n_r,)
    z: np.ndarray  # element centre heights [m], (n_z,)
    rate: np.ndarray  # (intervals, n_z, n_r) [W/m^3]
    heat_pass: int = 0  # the plastic-heat pass of the run that produced it

    def for_mesh(self, mesh: Mesh) -> dict[int, np.ndarray]:
        """Rates of the elements of ``mesh`` (element -> rate on each interval), bilinear in the undeformed centre
        position (the heat of a material point follows it: the mesh is Lagrangian)."""
        rc = (np.arange(mesh.n_r) + 0.5) * mesh.element_size[0]
        zc = (np.arange(mesh.n_z) + 0.5) * mesh.element_size[1]
        # interpolate along r, then along z, for every interval at once
        a = np.stack([np.stack([np.interp(rc, self.r, row) for row in self.rate[k]]) for k in range(len(self.rate))])
        b = np.stack([np.stack([np.interp(zc, self.z, a[k][:, i]) for i in range(mesh.n_r)], axis=1)
                      for k in range(len(a))])  # fmt: skip
        return {1 + ie + je * mesh.n_r: b[:, je, ie] for je in range(mesh.n_z) for ie in range(mesh.n_r)}


def write_deck(
    path: Path,
    case: Case,
    mat: Material,
    mesh: Mesh,
    dt: float,
    out_dt: float,
    heat: Heat | None,
    top_film: bool = True,
    robust: int = 0,
) -> str:
    """Write (and return) the ccx input deck ``path`` (.inp): the coupled step with increments of at most ``dt``
    [s], results every ``out_dt`` [s] and, with ``heat``, the plastic heat as element body fluxes. ``robust`` >= 1
    allows ten cutbacks per increment (ccx: five) and increments down to 1e-7 dt (else 1e-4 dt); ``robust`` = 2
    also softens the contact penalty ten times (CONTACT_SLOPE / 10). With ``top_film`` the die contact conductance
    of the billet's original top face (in contact throughout) is a film condition towards the die temperature,
    integrated over the faces, and the contact pair carries no conductance (lateral faces folding onto the die get
    none); without it the pair's node-wise gap conductance, which over-weights the corner nodes of the quadratic
    faces and under-weights the node on the axis (the nodal temperatures of the top face zig-zag by ~35 K)."""
    L: list[str] = ["** hot upsetting of a C45 cylinder, axisymmetric half model (warp_sph.tools.hot_upsetting_fe)"]
    L.append("*NODE, NSET=NALL")
    L += [f"{n}, {_g(r)}, {_g(z)}" for n, (r, z) in sorted(mesh.nodes.items())]
    L.append(f"*ELEMENT, TYPE={mesh.element}, ELSET=BILLET")
    L += [f"{e}, " + ", ".join(map(str, c)) for e, c in sorted(mesh.billet.items())]
    L.append("*ELEMENT, TYPE=CAX4, ELSET=DIE")
    L += [f"{e}, " + ", ".join(map(str, c)) for e, c in sorted(mesh.die.items())]
    sets = {
        "BNODES": mesh.billet_nodes, "DNODES": mesh.die_nodes, "AXIS": mesh.axis_nodes, "PLANE": mesh.plane_nodes,
        "OUTER": mesh.outer_nodes, "PROBES": [mesh.centre, mesh.top_centre, mesh.mid_surface],
    }  # fmt: skip
    for name, ids in sets.items():
        L += [f"*NSET, NSET={name}", _id_lines(ids)]
    L += ["*ELSET, ELSET=TOPEL", _id_lines(mesh.top_faces), "*ELSET, ELSET=OUTEL", _id_lines(mesh.outer_faces)]
    L += ["*ELSET, ELSET=DIEFACE", _id_lines(mesh.die_faces)]
    L += ["*SURFACE, NAME=BSLAVE", "TOPEL, S3", "OUTEL, S2", "*SURFACE, NAME=DMASTER", "DIEFACE, S1"]
    L += ["*SURFACE, NAME=BTOP", "TOPEL, S3", "*SURFACE, NAME=BSIDE", "OUTEL, S2"]
    # material: every table at the thermal file's temperatures (ccx interpolates the hardening curves at the
    # elastic temperature points); the flow curve is clamped to the flow table's temperature range
    L += ["*MATERIAL, NAME=C45", "*ELASTIC"]
    L += [
        f"{_g(e)}, {_g(nu)}, {_g(t)}" for t, e, nu in zip(mat.temperature, mat.youngs_modulus, mat.poisson, strict=True)
    ]
    L.append("*PLASTIC")
    for t in mat.temperature:
        L += [f"{_g(s)}, {_g(e)}, {_g(t)}" for e, s in zip(mat.flow_strain, mat.flow_curve(t), strict=True)]
    L.append(f"*EXPANSION, ZERO={_g(20.0)}")
    L += [f"{_g(a)}, {_g(t)}" for t, a in zip(mat.temperature, mat.expansion, strict=True)]
    L.append("*CONDUCTIVITY")
    L += [f"{_g(k)}, {_g(t)}" for t, k in zip(mat.temperature, mat.conductivity, strict=True)]
    L.append("*SPECIFIC HEAT")
    L += [f"{_g(c)}, {_g(t)}" for t, c in zip(mat.temperature, mat.specific_heat, strict=True)]
    L += ["*DENSITY", _g(case.density)]
    # the die: all its degrees of freedom are prescribed, its properties only fill the element definitions
    L += ["*MATERIAL, NAME=DIE", "*ELASTIC", "2.1e11, 0.3", "*EXPANSION", "0.", "*CONDUCTIVITY", "40.",
          "*SPECIFIC HEAT", "500.", "*DENSITY", "7850."]  # fmt: skip
    L += ["*SOLID SECTION, ELSET=BILLET, MATERIAL=C45", "*SOLID SECTION, ELSET=DIE, MATERIAL=DIE"]
    L.append("*PHYSICAL CONSTANTS, ABSOLUTE ZERO=-273.15, STEFAN BOLTZMANN=5.670374e-8")
    # contact: node-to-face penalty (the face-to-face penalty contact of ccx 2.20 does not converge in a coupled
    # temperature-displacement step); penalty slope k_n [Pa/m], stick slope a tenth of it
    k_n = CONTACT_SLOPE / (10.0 if robust >= 2 else 1.0)

    def interaction(name: str, h: float) -> list[str]:
        return [f"*SURFACE INTERACTION, NAME={name}", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR", _g(k_n),
                "*FRICTION", f"{_g(case.mu)}, {_g(0.1 * k_n)}", "*GAP CONDUCTANCE", f"{_g(h)},, 20."]  # fmt: skip

    if top_film:
        # mechanical contact only (a vanishing conductance: ccx needs one in a coupled step); a second pair for the
        # lateral face's thermal contact shares the corner node and made ccx give up at 1 mm
        L += interaction("DIEMECH", 1.0e-6)
        L += ["*CONTACT PAIR, INTERACTION=DIEMECH, TYPE=NODE TO SURFACE", "BSLAVE, DMASTER"]
    else:
        L += interaction("DIECONTACT", case.h_contact)
        L += ["*CONTACT PAIR, INTERACTION=DIECONTACT, TYPE=NODE TO SURFACE", "BSLAVE, DMASTER"]
    L += ["*INITIAL CONDITIONS, TYPE=TEMPERATURE", f"BNODES, {_g(case.t_billet)}", f"DNODES, {_g(case.t_die)}"]
    L += ["*AMPLITUDE, NAME=STROKE", f"0., 0., {_g(case.duration)}, 1."]
    n_out = round(case.duration / out_dt)
    step = _g(case.duration / n_out)
    L += ["*TIME POINTS, NAME=TOUT, GENERATE", f"{step}, {_g(case.duration)}, {step}"]
    rates = heat.for_mesh(mesh) if heat is not None else {}
    if heat is not None:
        for e, q in sorted(rates.items()):
            pts: list[float] = []
            for k in range(q.size):
                t0, t1 = heat.times[k], heat.times[k + 1]
                pts += [t0 + 1e-6 * (t1 - t0) if k else 0.0, q[k], t1, q[k]]
            L.append(f"*AMPLITUDE, NAME=Q{e}")
            L += [", ".join(_g(v) for v in pts[m : m + 8]) for m in range(0, len(pts), 8)]
    L += ["*STEP, NLGEOM, INC=100000", "*COUPLED TEMPERATURE-DISPLACEMENT"]
    L.append(f"{_g(dt)}, {_g(case.duration)}, {_g(dt * (1e-7 if robust else 1e-4))}, {_g(dt)}")
    if robust >= 1:
        L += ["*CONTROLS, PARAMETERS=TIME INCREMENTATION", "4, 8, 9, 16, 10, 4, 0, 10"]
    L += ["*BOUNDARY", "AXIS, 1, 1, 0.", "PLANE, 2, 2, 0.", "DNODES, 1, 1, 0.", f"DNODES, 11, 11, {_g(case.t_die)}"]
    L += ["*BOUNDARY, AMPLITUDE=STROKE", f"DNODES, 2, 2, {_g(-case.die_travel)}"]
    L += ["*FILM"] + [f"{e}, F2, {_g(case.t_ambient)}, {_g(case.h_air)}" for e in mesh.outer_faces]
    if top_film:
        L += [f"{e}, F3, {_g(case.t_die)}, {_g(case.h_contact)}" for e in mesh.top_faces]
    L += ["*RADIATE"] + [f"{e}, R2, {_g(case.t_ambient)}, {_g(case.emissivity)}" for e in mesh.outer_faces]
    if heat is not None:
        for e in sorted(rates):
            L += [f"*DFLUX, AMPLITUDE=Q{e}", f"{e}, BF, 1."]
    L += ["*NODE PRINT, NSET=DNODES, TOTALS=ONLY, TIME POINTS=TOUT", "RF"]
    L += ["*NODE PRINT, NSET=PROBES, TIME POINTS=TOUT", "NT"]
    L += ["*NODE PRINT, NSET=OUTER, TIME POINTS=TOUT", "U"]
    L += ["*EL PRINT, ELSET=BILLET, TIME POINTS=TOUT", "S, PEEQ"]
    L += ["*NODE FILE, TIME POINTS=TOUT", "U, NT", "*EL FILE", "PEEQ"]
    L += ["*END STEP", ""]
    text = "\n".join(L)
    path.write_text(text)
    return text
