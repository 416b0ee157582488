"""History column names: the names with SI units that history.csv carries, and the names earlier histories used.

``with_units(read_history(path))`` gives any history, earlier ones included, under the present names.
"""

from __future__ import annotations

import numpy as np

# earlier column name -> present name (the present name first, its SI unit after it)
LEGACY = {
    "time": "time_s", "stroke": "stroke_m", "end_displacement": "end_displacement_m", "neck_radius": "neck_radius_m",
    "neck_radius_stretch": "neck_radius_stretch_m", "force": "force_N", "die_force": "force_top_N",
    "bottom_force": "force_bottom_N", "wall_force": "force_wall_N", "kinetic_energy": "kinetic_energy_J",
    "internal_energy": "internal_energy_J", "plastic_work": "plastic_work_J", "external_work": "external_work_J",
    "contact_dissipation": "contact_dissipation_J", "numerical_dissipation": "numerical_dissipation_J",
    "total_energy": "total_energy_J", "length": "length_m", "foot_radius": "foot_radius_m",
    "foot_radius_r0": "foot_radius_r0_m", "fill_fraction": "fill_hub", "flash_volume": "flash_hub_m3",
    "max_penetration": "max_penetration_m", "total_volume": "total_volume_m3", "min_spacing": "min_spacing_m",
    "dt": "dt_s",
}  # fmt: skip


def with_units(hist: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The history columns under their present names (an earlier name is renamed; present names are kept)."""
    return {LEGACY.get(k, k) if LEGACY.get(k, k) not in hist else k: v for k, v in hist.items()}
