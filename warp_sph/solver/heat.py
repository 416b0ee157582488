"""Heat transfer of a hot run (METHOD.md §11): the temperature field, its stage rates, the RK stages and the commit's
plastic and contact heat, the thermal time-step limit and what the history reports.

Passes, in the order the step runs them:
  neighbour build: free-surface particles, their normals and face areas (:meth:`HeatTransfer.find_surface`);
  each step: k(T_n), c(T_n) (:meth:`HeatTransfer.properties`);
  each stage: conduction, die and air exchange, dT/dt (:meth:`rates`), then the temperature's stage update
  (:meth:`stage_update`);
  commit: beta dW_p and the billet's share of the contact dissipation as heat (:meth:`commit`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import warp as wp

from warp_sph.kernels import heat, heat_balance, integrate
from warp_sph.kernels.thermal_fields import ThermalFields, ThermalParams
from warp_sph.material import property_table

if TYPE_CHECKING:
    from warp_sph.kernels.constitutive import MaterialParams
    from warp_sph.kernels.mirror import MirrorPlanes
    from warp_sph.kernels.neighbour_list import NeighbourList
    from warp_sph.kernels.particles import Particles
    from warp_sph.scene import Scene
    from warp_sph.settings import SolverSettings
    from warp_sph.solver.dies import DieSet

KELVIN = 273.15  # 0 C [K]
# the stable step of the explicit SPH conduction: dt = safety rho c dx^2 / k (kernels/heat.py measures the spectrum)
THERMAL_SAFETY = heat.THERMAL_SAFETY
STEFAN_BOLTZMANN = 5.670374419e-8  # [W/(m^2 K^4)]

#: the per-particle arrays of the field (all float64 but the flags): state kept by checkpoints and reorderings
FIELDS = (
    "T_n", "T", "dT_dt", "conductivity", "capacity", "stretch", "conduction", "die_heat", "air_heat", "surface",
    "in_contact", "area", "normal", "conduction_scale", "heat_from_dies", "heat_from_air", "plastic_heat",
    "friction_heat", "contact_booked", "thermal_work",
)  # fmt: skip
STATE = ("T_n", "heat_from_dies", "heat_from_air", "plastic_heat", "friction_heat", "contact_booked", "thermal_work")


@dataclass
class DieHeat:
    """A die's contact heat transfer: h_c [W/(m^2 K)] and its temperature [K]."""

    heat_transfer: float
    temperature: float


class HeatTransfer:
    """The temperature field of a hot run and its passes (on the current device).

    Args:
        scene: The scene (its heat conditions, the material's thermal properties, the dies' h_c and temperatures).
        settings: The solver settings (time scale, mass scaling).
        ps: The particle arrays (``ps.T_n`` becomes this field's temperature at t_n).
        dx: Lattice spacing [m].
        h: Smoothing length [m].
    """

    def __init__(self, scene: Scene, settings: SolverSettings, ps: Particles, dx: float, h: float) -> None:
        cond, mat = scene.heat, scene.material
        assert cond is not None and mat.thermal is not None  # checked by Scene
        th_props = mat.thermal
        n = len(scene.body.positions)
        self.n, self.dx, self.h, self.ps = n, dx, h, ps
        self.fields = ThermalFields()
        for name in FIELDS:
            dtype = wp.int32 if name in ("surface", "in_contact") else wp.vec3d if name == "normal" else wp.float64
            setattr(self.fields, name, wp.zeros(n, dtype=dtype))
        T0 = cond.initial(n)
        self.fields.T_n.assign(T0)
        self.fields.T.assign(T0)
        ps.T_n = self.fields.T_n
        self.T_initial = wp.array(T0, dtype=wp.float64)  # [K] per row (moved with the rows)
        # a decomposed run (warp_sph/parallel): the rows this rank owns, and how the ranks' shares combine
        self.owned: np.ndarray | None = None
        self.combine: Callable[[str, float], float] = lambda how, value: value
        p = ThermalParams()
        p.time_scale, p.mass_scaling = settings.time_scale, settings.mass_scaling
        p.taylor_quinney, p.friction_share = th_props.taylor_quinney, cond.friction_share
        p.ambient, p.air_film, p.emissivity = cond.ambient_temperature, cond.air_film, cond.emissivity
        p.reference_temperature = th_props.reference_temperature
        tk, k = property_table("conductivity", th_props.conductivity)
        tc, c = property_table("specific_heat", th_props.specific_heat)
        ta, alpha = property_table("expansion", th_props.expansion)
        for name, values in (("k_temperature", tk), ("k_value", k), ("c_temperature", tc), ("c_value", c),
                             ("alpha_temperature", ta), ("alpha_value", alpha)):  # fmt: skip
            setattr(p, name, wp.array(np.asarray(values, dtype=np.float64), dtype=wp.float64))
        self.params = p
        self.rho = mat.rho0  # the physical density [kg/m^3] (mass scaling does not change the heat capacity)
        self.die_heat = [
            DieHeat(d.heat_transfer, d.temperature if d.temperature is not None else float(T0.max()))
            for d in scene.dies
        ]
        # stable step: the conduction's spectrum (the largest diffusivity k / (rho c) over the tables' temperatures)
        # plus the exchange's, h A / (m c) per face of h / (rho c dx) (a die's h_c in series with the half cell's
        # conduction, the air's film with its radiation linearised at the hottest temperature); the rates add
        grid = sorted(set(tk) | set(tc))
        diffusivity = max(np.interp(grid, tk, k) / (self.rho * np.interp(grid, tc, c)))
        hottest = max([float(T0.max()), cond.ambient_temperature] + [d.temperature for d in self.die_heat])
        air = cond.air_film + 4.0 * cond.emissivity * STEFAN_BOLTZMANN * hottest**3  # radiation linearised
        k_min = min(k)
        die = max([d.heat_transfer / (1.0 + 0.5 * d.heat_transfer * dx / k_min) for d in self.die_heat], default=0.0)
        # a particle has at most three faces in the air (a corner) or two on dies (a flash corner)
        rate = diffusivity / (dx * dx) + (3.0 * air + 2.0 * die) / (self.rho * min(c) * dx)  # [1/s]
        self.real_time_step = THERMAL_SAFETY / rate  # [s] of the real process
        self.time_step = self.real_time_step / settings.time_scale  # [s] of simulated time

    # -- the passes
    def rows(self) -> list[wp.array]:
        """The per-particle arrays (moved with the particles by a reordering)."""
        return [*(getattr(self.fields, name) for name in FIELDS), self.T_initial]

    def find_surface(self, lists: NeighbourList, planes: MirrorPlanes) -> None:
        """Free-surface particles, their outward normals and face areas, and each particle's normalisation of the
        conduction, at the neighbour build."""
        heat.eval_free_surface(self.ps, lists, planes, self.h, self.dx, self.fields)
        heat.eval_conduction_normalisation(self.ps, lists, planes, self.h, self.fields)

    def properties(self) -> None:
        """k(T_n) and c(T_n) of every particle."""
        heat.eval_thermal_properties(self.params, self.fields)

    def rates(self, lists: NeighbourList, planes: MirrorPlanes, dies: DieSet) -> None:
        """Stage rates: conduction, the dies' contact heat, the air's on free surfaces not in contact, dT/dt."""
        th = self.fields
        heat.eval_clear_die_heat(th)
        for die, spec in zip(dies.dies, self.die_heat, strict=True):
            if spec.heat_transfer > 0:  # a ghost die's first layer sits dx/2 off its face: within dx is contact
                reach = self.dx if die.ghosts else None
                heat.eval_die_heat(die.struct, dies.gap, spec.heat_transfer, spec.temperature, self.ps, th, reach)
        heat.eval_air_exchange(self.params, th)  # free surfaces not in contact
        heat.eval_conduction(self.ps, th, lists, planes, self.h)
        heat.eval_temperature_rate(self.ps, self.params, th)

    def stage_update(self, A: float, B: float, W: float, dt: wp.array) -> None:
        """T = A T_n + B (T + dt dT/dt) of a stage with weight W in the step (dt [s] on the device)."""
        coef = integrate.StageCoefficients()
        coef.A, coef.B, coef.W = A, B, W
        heat_balance.eval_temperature_stage_update(coef, dt, self.params, self.fields)

    def commit(self, mat: MaterialParams) -> None:
        """The step's plastic and contact heat, the thermal strain's work (``mat``: its expansion); T^{n+1} becomes
        T_n."""
        heat_balance.eval_commit_heat(self.params, mat, self.ps, self.fields)

    def committed(self) -> dict[str, np.ndarray]:
        """Host copies of what a run continues from: the temperature at t_n, the heat booked, the initial
        temperature (the surface, properties and stage rates are rebuilt)."""
        out = {name: getattr(self.fields, name).numpy().copy() for name in STATE}
        out["T_initial"] = self.T_initial.numpy().copy()
        return out

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        """Overwrite from :meth:`committed` copies (a checkpoint); the stage temperature restarts at T_n."""
        for name in STATE:
            getattr(self.fields, name).assign(arrays[name])
        self.T_initial.assign(arrays["T_initial"])
        wp.copy(self.fields.T, self.fields.T_n)

    # -- what a run reports
    def summary(self, total: Callable[[wp.array], float]) -> dict[str, float]:
        """Billet temperatures [K] and heats [J] at t_n: ``total`` sums a per-particle array deterministically."""
        th = self.fields
        rows = slice(None) if self.owned is None else self.owned
        T = th.T_n.numpy()[rows]
        T0 = self.T_initial.numpy()[rows]
        m = self.ps.mass.numpy()[rows] / self.params.mass_scaling
        enthalpy = self.specific_enthalpy
        add = self.combine
        return {
            "mean_temperature": add("sum", float(np.sum(m * T))) / add("sum", float(np.sum(m))),
            "min_temperature": add("min", float(T.min(initial=np.inf))),
            "max_temperature": add("max", float(T.max(initial=-np.inf))),
            "heat_content_change": add("sum", float(np.sum(m * (enthalpy(T) - enthalpy(T0))))),
            "heat_from_dies": total(th.heat_from_dies),
            "heat_from_air": total(th.heat_from_air),
            "plastic_heat": total(th.plastic_heat),
            "friction_heat": total(th.friction_heat),
            "thermal_work": total(th.thermal_work),
        }

    def specific_enthalpy(self, T: np.ndarray) -> np.ndarray:
        """int c dT [J/kg] from the first table temperature to T [K] (c piecewise linear, constant beyond the ends)."""
        tc, c = self.params.c_temperature.numpy(), self.params.c_value.numpy()
        T = np.asarray(T, dtype=float)
        if len(tc) == 1:
            return c[0] * (T - tc[0])
        knots = np.concatenate([[0.0], np.cumsum(0.5 * (c[1:] + c[:-1]) * np.diff(tc))])
        inside = np.clip(T, tc[0], tc[-1])
        i = np.clip(np.searchsorted(tc, inside) - 1, 0, len(tc) - 2)
        dT = inside - tc[i]
        slope = (c[i + 1] - c[i]) / (tc[i + 1] - tc[i])
        h = knots[i] + c[i] * dT + 0.5 * slope * dT * dT
        return h + c[0] * np.minimum(T - tc[0], 0.0) + c[-1] * np.maximum(T - tc[-1], 0.0)


def celsius(T: float | np.ndarray) -> float | np.ndarray:
    """Kelvin to degrees Celsius."""
    return T - KELVIN


def kelvin(T_C: float | np.ndarray) -> float | np.ndarray:
    """Degrees Celsius to kelvin."""
    return T_C + KELVIN
