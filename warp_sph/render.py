"""Offscreen snapshots of particle frames with pyvista (imported lazily: not needed to simulate)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from warp_sph.errors import InputError

FIELDS = {
    "pressure": ("pressure_Pa", "pressure [MPa]", 1e-6),
    "von_mises": ("von_mises_Pa", "von Mises [MPa]", 1e-6),
    "peeq": ("peeq", "PEEQ [-]", 1.0),
    "J": ("J", "volume map J [-]", 1.0),
    "displacement": ("displacement_m", "|u| [mm]", 1e3),
    "velocity": ("velocity_m_per_s", "speed [m/s]", 1.0),
    "neighbours": ("neighbours", "neighbour count [-]", 1.0),
}


def frame_list(run_dir: str | Path, collection: str = "particles.pvd") -> list[tuple[float, Path]]:
    """(time [s], VTU path) of every frame of a run folder, from its PVD collection."""
    run_dir = Path(run_dir)
    pvd = run_dir / collection
    if not pvd.is_file():
        raise InputError(f"'{run_dir}' holds no {collection}: give the --out folder of a finished or running scene.")
    items = re.findall(r'timestep="([^"]+)"\s+file="([^"]+)"', pvd.read_text())
    return [(float(t), run_dir / f) for t, f in items]


def render(
    run_dir: str | Path,
    field: str = "peeq",
    time: float | None = None,
    out: str | Path | None = None,
    mirror: str = "",
    cmap: str = "viridis",
    window: tuple[int, int] = (900, 700),
    view: str = "iso",
    dies: bool = True,
    section: str = "",
    clim: tuple[float, float] | None = None,
) -> Path:
    """Render the frame nearest to ``time`` [s] (default: the last) coloured by ``field`` to a PNG.

    Args:
        run_dir: Output folder of a scene run.
        field: One of :data:`FIELDS` (pressure, von_mises, peeq, J, displacement, velocity, neighbours).
        time: Process time [s]; the nearest frame is drawn.
        out: PNG path (default ``run_dir/snapshot_<field>_<time>.png``).
        mirror: Axes to mirror the model across (e.g. ``"xy"`` turns a quarter into the full part).
        cmap: Matplotlib colour map name.
        window: Image size in pixels.
        view: ``"iso"``, ``"xy"``, ``"xz"`` or ``"yz"``.
        dies: Draw the dies of the run (``die_*.pvd``) semi-transparent.
        section: An axis letter: draw only the particle layer next to the plane through the origin normal to
            it (a symmetry plane of the model), i.e. the particles that started within 0.75 spacings of it,
            so that the inside of the part is seen (e.g. ``section="y", mirror="x", view="xz"``: the axial section of a
            quarter bar). The axis is then not mirrored.
        clim: Colour range in the field's display unit (default: the frame's range); fix it to compare frames.
    """
    if field not in FIELDS:
        raise InputError(f"unknown field '{field}': choose one of {', '.join(FIELDS)}.")
    if any(c not in "xyz" for c in mirror):
        raise InputError(f"--mirror '{mirror}' may only contain the letters x, y, z.")
    if section not in ("", "x", "y", "z"):
        raise InputError(f"--section '{section}' must be one axis letter, x, y or z.")
    frames = frame_list(run_dir)
    if not frames:
        raise InputError(f"'{run_dir}' has no frames yet.")
    t, path = frames[-1] if time is None else min(frames, key=lambda f: abs(f[0] - time))
    import meshio
    import pyvista as pv

    pv.OFF_SCREEN = True
    mesh = meshio.read(path)
    key, title, scale = FIELDS[field]
    values = np.asarray(mesh.point_data[key], dtype=float)
    if values.ndim == 2:
        values = np.linalg.norm(values, axis=1)
    pts = np.asarray(mesh.points, dtype=float)
    vals = values * scale
    spacing = _typical_spacing(pts)
    if section:  # the layer is chosen in the reference configuration (x - u), where it is flat
        ref_pts = (
            pts - np.asarray(mesh.point_data["displacement_m"], dtype=float)
            if "displacement_m" in mesh.point_data
            else pts
        )
        keep = np.abs(ref_pts[:, "xyz".index(section)]) <= 0.75 * _typical_spacing(ref_pts)
        if not keep.any():
            raise InputError(f"no particle lies within 0.75 spacings of the plane {section} = 0: choose another axis.")
        pts, vals = pts[keep], vals[keep]
    for axis in mirror.replace(section, ""):  # the section's own axis is not mirrored
        i = "xyz".index(axis)
        ref = pts.copy()
        ref[:, i] *= -1
        pts, vals = np.vstack([pts, ref]), np.concatenate([vals, vals])
    cloud = pv.PolyData(pts)
    cloud[title] = vals

    plotter = pv.Plotter(off_screen=True, window_size=list(window))
    plotter.set_background("white")
    size = max(3, int(1.0 * window[1] / (np.ptp(pts, axis=0).max() / spacing)))
    bar = {"title": title, "color": "black", "vertical": True, "position_x": 0.8, "fmt": "%.3g",
           "title_font_size": 14, "label_font_size": 12}  # fmt: skip
    plotter.add_mesh(
        cloud, scalars=title, cmap=cmap, render_points_as_spheres=True, point_size=size, scalar_bar_args=bar, clim=clim
    )
    if dies:
        for die_pvd in sorted(Path(run_dir).glob("die_*.pvd")):  # the dies, semi-transparent
            surfaces = frame_list(run_dir, die_pvd.name)
            if surfaces:
                _, spath = min(surfaces, key=lambda f: abs(f[0] - t))
                plotter.add_mesh(pv.read(str(spath)), color="lightgray", opacity=0.3, show_edges=False)
    plotter.add_text(f"t = {t:.4g} s", color="black", font_size=10)
    {"iso": plotter.view_isometric, "xy": plotter.view_xy, "xz": plotter.view_xz, "yz": plotter.view_yz}[view]()
    out = Path(out) if out else Path(run_dir) / f"snapshot_{field}_{t:.4g}.png"
    plotter.screenshot(str(out))
    plotter.close()

    return out


def _typical_spacing(pts: np.ndarray) -> float:
    """Median nearest-neighbour distance of a sample of the points [m] (sets the sphere size)."""
    sample = pts[:: max(1, len(pts) // 300)]
    d = np.linalg.norm(sample[:, None, :] - pts[None, :, :], axis=2)
    d[d == 0] = np.inf
    return float(np.median(d.min(axis=1)))
