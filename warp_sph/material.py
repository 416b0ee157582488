"""Material model constants (METHOD.md §5) with validation and the paper's presets."""

from __future__ import annotations

import math
from dataclasses import dataclass

from warp_sph.errors import InputError


@dataclass(frozen=True)
class Material:
    """Compressible neo-Hookean solid with J2 plasticity (P-34..40).

    Attributes:
        E: Young's modulus [Pa].
        nu: Poisson's ratio [-], in (-1, 0.5).
        rho0: Reference density [kg/m^3].
        tau0: Initial yield stress [Pa]; ``math.inf`` for a purely elastic solid.
        H: Linear hardening modulus [Pa].
        tinf: Saturation yield stress [Pa]; ``None`` means tau0 (linear hardening only).
        delta: Saturation exponent [-].
        name: A label for outputs.
    """

    E: float
    nu: float
    rho0: float
    tau0: float = math.inf
    H: float = 0.0
    tinf: float | None = None
    delta: float = 0.0
    name: str = "material"

    def __post_init__(self) -> None:
        def bad(what: str, fix: str) -> InputError:
            return InputError(f"Material '{self.name}': {what}. {fix}")

        for field in ("E", "nu", "rho0", "tau0", "H", "delta"):
            value = getattr(self, field)
            if not isinstance(value, (int, float)) or math.isnan(value):
                raise bad(f"{field} = {value!r} is not a number", f"Give {field} as a float in SI units.")
        if not (self.E > 0 and math.isfinite(self.E)):
            raise bad(f"Young's modulus E = {self.E} Pa must be positive and finite", "Use e.g. E=117e9 for copper.")
        if not (-1.0 < self.nu < 0.5):
            raise bad(
                f"Poisson's ratio nu = {self.nu} is outside (-1, 0.5)",
                "nu = 0.5 (incompressible) has an infinite bulk modulus: use e.g. 0.49 at most.",
            )
        if not (self.rho0 > 0 and math.isfinite(self.rho0)):
            raise bad(f"density rho0 = {self.rho0} kg/m^3 must be positive", "Use e.g. rho0=8930 for copper.")
        if not self.tau0 > 0:
            raise bad(f"yield stress tau0 = {self.tau0} Pa must be positive", "Use math.inf for an elastic solid.")
        if self.H < 0 or not math.isfinite(self.H):
            raise bad(f"hardening modulus H = {self.H} Pa must be >= 0 and finite", "Use H=0 for perfect plasticity.")
        if self.delta < 0 or not math.isfinite(self.delta):
            raise bad(f"saturation exponent delta = {self.delta} must be >= 0", "Use delta=0 for linear hardening.")
        if self.tinf is not None and math.isfinite(self.tau0) and self.tinf < self.tau0:
            raise bad(
                f"saturation stress tinf = {self.tinf} Pa is below tau0 = {self.tau0} Pa",
                "Give tinf >= tau0, or leave it None for linear hardening.",
            )

    @property
    def K(self) -> float:
        """Bulk modulus [Pa]."""
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    @property
    def G(self) -> float:
        """Shear modulus [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def cp(self) -> float:
        """Elastic pressure-wave speed sqrt((K + 4G/3)/rho0) [m/s]."""
        return math.sqrt((self.K + 4.0 * self.G / 3.0) / self.rho0)

    @property
    def cs(self) -> float:
        """Elastic shear-wave speed sqrt(G/rho0) [m/s]."""
        return math.sqrt(self.G / self.rho0)

    @property
    def plastic(self) -> bool:
        """True when a finite yield stress is set."""
        return math.isfinite(self.tau0)

    @property
    def saturation_stress(self) -> float:
        """tinf, or tau0 when only linear hardening is given [Pa]."""
        return self.tau0 if self.tinf is None else self.tinf

    def yield_stress(self, e: float) -> float:
        """k(e) = tau0 + H e + (tinf - tau0)(1 - exp(-delta e)) [Pa] (P-40)."""
        return self.tau0 + self.H * e + (self.saturation_stress - self.tau0) * (1.0 - math.exp(-self.delta * e))

    @classmethod
    def necking_steel(cls, elastic: str = "classic") -> Material:
        """Table 1 of the paper (docs/VALIDATION.md §3); ``elastic='paper'`` takes its printed 117 GPa, 0.35."""
        if elastic not in ("classic", "paper"):
            raise InputError(f"elastic constants '{elastic}' unknown: use 'classic' or 'paper'.")
        E, nu = (206.9e9, 0.29) if elastic == "classic" else (117e9, 0.35)
        return cls(E=E, nu=nu, rho0=7850.0, tau0=450e6, H=129.24e6, tinf=715e6, delta=16.93, name=f"steel-{elastic}")

    @classmethod
    def copper(cls) -> Material:
        """Table 2 of the paper: rho 8930 kg/m^3, E 117 GPa, nu 0.35, tau0 400 MPa, H 100 MPa."""
        return cls(E=117e9, nu=0.35, rho0=8930.0, tau0=400e6, H=100e6, name="copper")
