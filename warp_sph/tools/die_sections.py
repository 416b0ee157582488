"""Section snapshots of a part forged between a bottom and a top STL die (a symmetric quarter model about the z
axis): vertical sections A-A (plane y = 0) and B-B (plane x = y) with the dies cut from their meshes, coloured by
displacement or PEEQ, and an isometric view of the full part; saved states (.npz) and their PNGs.

    from warp_sph.tools import die_sections
    die_sections.snapshots(out_dir, [bottom_die, top_die])   # every OUT/snapshot_*.npz to PNGs
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

import warp_sph as ws
from warp_sph.cavity import DieGeometry
from warp_sph.dies import MeshDie


def save_snapshot(s: ws.Simulation, top_index: int, path: Path, process_time: float) -> Path:
    """Save positions [m], |u| [m], PEEQ, time [s], process time at time scale 1 [s], the top die's stroke [m], die
    translations [m] and dx [m] of the state at t_n to ``path`` (.npz), for :func:`render_snapshot`."""
    f = s.fields()
    top = s.scene.dies[top_index]
    np.savez(
        path,
        position=f["position"], displacement=np.linalg.norm(f["displacement"], axis=1), peeq=f["peeq"],
        time=s.t, process_time=process_time, stroke=float(top.offset[2] - s.die_points[top_index][2]),
        die_points=np.array(s.die_points), dx=s.dx,
    )  # fmt: skip
    return path


def snapshot_recorder(
    out: Path, times: list[float], time_scale: float, top_index: int
) -> Callable[[ws.Simulation], None]:
    """An on_step callback saving OUT/snapshot_t<time>s.npz in the step that crosses each of ``times`` [s] (resume-safe:
    a crossing happens in one step only)."""

    def on_step(s: ws.Simulation) -> None:
        for t in times:
            if s.t - s.info.dt < t * (1 - 1e-12) <= s.t:
                save_snapshot(s, top_index, out / f"snapshot_t{t:.4g}s.npz", t * time_scale)

    return on_step


def _polydata(points: np.ndarray, triangles: np.ndarray):
    """pyvista PolyData of a triangle surface [m], in mm."""
    import pyvista as pv

    faces = np.hstack([np.full((len(triangles), 1), 3), triangles]).astype(np.int64).ravel()
    return pv.PolyData(points * 1e3, faces)


FIELD_LABELS = {"displacement": ("|u| [mm]", 1e3), "peeq": ("PEEQ [-]", 1.0)}
SECTIONS = {"A-A": (1.0, 0.0), "B-B": (math.sqrt(0.5), math.sqrt(0.5))}  # directions in the x-y plane
SECTION_TITLES = {"A-A": "plane y = 0", "B-B": "plane x = y"}


def section_band(x: np.ndarray, direction: tuple[float, float], width: float) -> tuple[np.ndarray, np.ndarray]:
    """Particles of the quarter model x (N, 3) [m] within ``width`` [m] of the vertical plane through the axis
    along ``direction``, as (distance along the plane [m], mask); the other half of the section is their
    mirror image (the part is symmetric about the axis in both sections)."""
    e = np.array([direction[0], direction[1]])
    n = np.array([-e[1], e[0]])
    along, off = x[:, :2] @ e, x[:, :2] @ n
    return along, np.abs(off) < width


def draw_section(ax, data, field: str, geos: list[DieGeometry], name: str, vmax: float, dx: float):
    """One section of a snapshot (matplotlib): particles within dx/2 (A-A: within dx, the first layer lies
    dx/2 off the mirror plane) of the plane, mirrored about the axis, coloured by ``field``; the dies cut by
    the plane from their meshes (vertical ray casts) at the snapshot's translations, grey. Returns the scatter."""
    label, scale = FIELD_LABELS[field]
    x = np.asarray(data["position"])
    vals = np.asarray(data[field]) * scale
    direction = SECTIONS[name]
    along, sel = section_band(x, direction, dx if name == "A-A" else 0.5 * dx)
    die_pts = np.asarray(data["die_points"])
    reach = max(60e-3, 1.15 * float(np.abs(along[sel]).max()) + 5e-3)
    s = np.linspace(-reach, reach, 1201)
    xy = np.c_[s * direction[0], s * direction[1]]
    for k, (geo, upward) in enumerate(zip(geos, (False, True), strict=True)):
        z, hit = geo.face_height(xy - die_pts[k][:2], upward=upward)
        z = np.where(hit, z + die_pts[k][2], np.nan)
        back = (geo.hi[2] if upward else geo.lo[2]) + die_pts[k][2]
        ax.fill_between(1e3 * s, 1e3 * z, 1e3 * back, color="#c9ced3", lw=0)
        ax.plot(1e3 * s, 1e3 * z, color="0.25", lw=0.8)
    order = np.argsort(vals[sel])
    pts = np.r_[along[sel][order], -along[sel][order]] * 1e3
    zz = np.r_[x[sel, 2][order], x[sel, 2][order]] * 1e3
    cc = np.r_[vals[sel][order], vals[sel][order]]
    zlo, zhi = float(zz.min()) - 6.0, float(zz.max()) + 6.0
    ax.set_xlim(-1e3 * reach, 1e3 * reach)
    ax.set_ylim(zlo, zhi)
    ax.set_aspect("equal")
    fig = ax.figure
    fig.canvas.draw()
    width_pt = ax.get_window_extent().width * 72.0 / fig.dpi
    size = (0.9 * 1e3 * dx * width_pt / (2e3 * reach)) ** 2
    sc = ax.scatter(pts, zz, c=cc, s=size, cmap="viridis", vmin=0.0, vmax=vmax, linewidths=0)
    ax.set_title(f"section {name} ({SECTION_TITLES[name]})", fontsize=9)  # fmt: skip
    ax.set_xlabel("distance from the axis in the section [mm]")
    ax.set_ylabel("z [mm]")
    return sc


def iso_image(data, field: str, dies: list[MeshDie], window=(900, 700)) -> np.ndarray:
    """pyvista (offscreen) isometric picture of the full part (4 x the quarter) on the bottom die, as an RGB array."""
    import pyvista as pv

    pv.OFF_SCREEN = True
    label, scale = FIELD_LABELS[field]
    x = np.asarray(data["position"]) * 1e3
    vals = np.asarray(data[field]) * scale
    full = np.vstack([x * [sx, sy, 1.0] for sx in (1, -1) for sy in (1, -1)])
    cloud = pv.PolyData(full)
    cloud[label] = np.tile(vals, 4)
    die_pts = np.asarray(data["die_points"])
    p = pv.Plotter(off_screen=True, window_size=list(window))
    p.set_background("white")
    size = max(2, int(0.9 * window[1] * float(data["dx"]) * 1e3 / max(np.ptp(full[:, 0]), 1.0)))
    p.add_mesh(cloud, scalars=label, cmap="viridis", clim=[0.0, max(float(vals.max()), 1e-9)],
               render_points_as_spheres=True, point_size=size, show_scalar_bar=False)  # fmt: skip
    bottom = _polydata(*dies[0].surface_at(die_pts[0]))
    p.add_mesh(bottom.clip_box((-60, 60, -60, 60, -12, 10), invert=False), color="#9aa4ad", opacity=0.5)
    p.camera_position = [(130.0, -160.0, 140.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    img = p.screenshot(return_img=True)
    p.close()
    return img


def render_snapshot(npz: Path, field: str, dies: list[MeshDie], out: Path, iso: bool = True) -> Path:
    """A snapshot PNG: sections A-A (through a rib) and B-B (between ribs) with the dies cut from their meshes
    (matplotlib), and, with ``iso``, an isometric view of the full part on the bottom die (pyvista, offscreen;
    left out with a warning where pyvista cannot render)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.load(npz)
    dx = float(data["dx"])
    label, scale = FIELD_LABELS[field]
    vmax = max(float(np.asarray(data[field]).max()) * scale, 1e-9)
    geos = [DieGeometry(d, "cpu") for d in dies]
    image = None
    if iso:
        try:
            image = iso_image(data, field, dies)
        except Exception as exc:  # no OpenGL context or no pyvista: the sections alone
            sys.stderr.write(f"warning: isometric view not rendered ({exc!r}).\n")
    ncol = 3 if image is not None else 2
    fig, axes = plt.subplots(1, ncol, figsize=(5.6 * ncol, 3.4), gridspec_kw={"width_ratios": [1.0] * ncol})
    for ax, name in zip(axes[:2], SECTIONS, strict=True):
        sc = draw_section(ax, data, field, geos, name, vmax, dx)
    fig.colorbar(sc, ax=axes[:2], label=label, shrink=0.8)
    if image is not None:
        axes[2].imshow(image)
        axes[2].set_axis_off()
        axes[2].set_title("full part (4 x the quarter) on the bottom die", fontsize=9)
    when = f"t = {float(data['time']):.4g} s ({float(data['process_time']):.4g} s at time scale 1)"
    fig.suptitle(f"{label.split(' ')[0]}: {when}, stroke {1e3 * float(data['stroke']):.2f} mm, dx = {1e3 * dx:g} mm",
                 fontsize=10)  # fmt: skip
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return Path(out)


def snapshot_grid(out: Path, dies: list[MeshDie], path: Path) -> Path | None:
    """One PNG of every snapshot: a row per time, section A-A coloured by |u| and by PEEQ, section B-B by PEEQ."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = sorted([*Path(out).glob("snapshot_t*s.npz"), *Path(out).glob("snapshot_stopped.npz")],
                   key=lambda f: float(np.load(f)["process_time"]))  # fmt: skip
    if not files:
        return None
    geos = [DieGeometry(d, "cpu") for d in dies]
    data = [np.load(f) for f in files]
    vmax = {f: max(max(float(np.asarray(d[f]).max()) * FIELD_LABELS[f][1] for d in data), 1e-9) for f in FIELD_LABELS}
    fig, axes = plt.subplots(len(data), 3, figsize=(17.0, 3.3 * len(data)), squeeze=False)
    for i, d in enumerate(data):
        dx = float(d["dx"])
        for j, (field, name) in enumerate((("displacement", "A-A"), ("peeq", "A-A"), ("peeq", "B-B"))):
            sc = draw_section(axes[i, j], d, field, geos, name, vmax[field], dx)
            axes[i, j].set_title(f"{FIELD_LABELS[field][0].split(' ')[0]}, section {name}: t = "
                                 f"{float(d['time']):.4g} s, stroke {1e3 * float(d['stroke']):.2f} mm",
                                 fontsize=9)  # fmt: skip
            if i == len(data) - 1 and j < 2:
                fig.colorbar(sc, ax=axes[:, j if j == 0 else slice(1, 3)], label=FIELD_LABELS[field][0],
                             shrink=0.5, location="bottom")  # fmt: skip
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def snapshots(out: Path, dies: list[MeshDie]) -> list[Path]:
    """Render every OUT/snapshot_*.npz to displacement and PEEQ PNGs, and all of them into OUT/snapshots.png."""
    made = []
    for npz in sorted([*Path(out).glob("snapshot_t*s.npz"), *Path(out).glob("snapshot_stopped.npz")]):
        for field in ("displacement", "peeq"):
            png = npz.with_name(npz.stem.replace("snapshot_", f"snapshot_{field}_") + ".png")
            made.append(render_snapshot(npz, field, dies, png))
    grid = snapshot_grid(out, dies, Path(out) / "snapshots.png")
    return made + ([grid] if grid else [])
