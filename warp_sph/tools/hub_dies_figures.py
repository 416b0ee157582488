"""Pictures of the hub dies (warp_sph/tools/hub_dies.py): a 3D view of both dies (pyvista, offscreen) and a
dimensioned section drawing (matplotlib), both imported lazily.

    python -m warp_sph.tools.hub_dies      # writes the dies and these pictures into docs/img
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from warp_sph.tools.hub_dies import (
    DESIGN,
    IMG_DIR,
    HubDesign,
    billet_z,
    bottom_face_z,
    build_dies,
    cavity_height,
    top_face_z,
)


def _polydata(points: np.ndarray, triangles: np.ndarray):
    """pyvista PolyData of a triangle surface, in mm."""
    import pyvista as pv

    faces = np.hstack([np.full((len(triangles), 1), 3), triangles]).astype(np.int64).ravel()
    return pv.PolyData(points * 1e3, faces)


def render_dies(out: str | Path = IMG_DIR / "hub_dies.png", d: HubDesign = DESIGN, window=(1800, 640)) -> Path:
    """Offscreen pyvista picture: the two dies (semi-transparent) and the billet at t = 0, the
    bottom die's face, and the top die's face seen from below."""
    import pyvista as pv

    from warp_sph.console import quiet_vtk

    quiet_vtk()
    pv.OFF_SCREEN = True
    dies = build_dies(d)
    top, bottom = _polydata(*dies["top"]), _polydata(*dies["bottom"])
    zb0, zb1 = billet_z(d)
    billet = pv.Cylinder(
        center=(0.0, 0.0, 0.5e3 * (zb0 + zb1)),
        direction=(0.0, 0.0, 1.0),
        radius=d.billet_radius * 1e3,
        height=d.billet_height * 1e3,
        resolution=120,
    )
    steel, copper = "#9aa4ad", "#c87533"
    p = pv.Plotter(off_screen=True, shape=(1, 3), window_size=list(window), border=False, lighting="three lights")
    p.set_background("white")
    p.subplot(0, 0)
    p.add_mesh(bottom, color=steel, opacity=0.35, smooth_shading=False)
    p.add_mesh(top, color="#7f8fa6", opacity=0.25, smooth_shading=False)
    p.add_mesh(billet, color=copper, smooth_shading=True)
    p.add_text("dies (semi-transparent) and billet at t = 0", font_size=10, color="black")
    p.camera_position = [(230.0, -260.0, 170.0), (0.0, 0.0, 8.0), (0.0, 0.0, 1.0)]
    p.subplot(0, 1)
    p.add_mesh(bottom, color=steel, smooth_shading=False, specular=0.2)
    p.add_text("bottom die: boss pocket, web floor, land", font_size=10, color="black")
    p.camera_position = [(150.0, -185.0, 180.0), (0.0, 0.0, -10.0), (0.0, 0.0, 1.0)]
    p.subplot(0, 2)
    p.add_mesh(top, color=steel, smooth_shading=False, specular=0.2)
    p.add_text("top die from below: boss and rib pockets, gutter", font_size=10, color="black")
    zc = 1e3 * (d.z_land_top + d.stroke)
    p.camera_position = [(150.0, -185.0, zc - 180.0), (0.0, 0.0, zc + 10.0), (0.0, 0.0, 1.0)]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    p.screenshot(str(out))
    p.close()
    return out


def _dim(ax, p1, p2, text: str, side=(0.0, 0.0), fs: float = 7.5, rot: float = 0.0, color: str = "k") -> None:
    """A dimension line with arrows between p1 and p2 [mm] and its text, shifted by ``side`` [mm]."""
    ax.annotate("", xy=p1, xytext=p2, arrowprops={"arrowstyle": "<->", "lw": 0.7, "color": color, "shrinkA": 0,
                                                   "shrinkB": 0})  # fmt: skip
    mid = (0.5 * (p1[0] + p2[0]) + side[0], 0.5 * (p1[1] + p2[1]) + side[1])
    ax.text(*mid, text, fontsize=fs, ha="center", va="center", rotation=rot, color=color,
            bbox={"fc": "white", "ec": "none", "pad": 0.6, "alpha": 0.85})  # fmt: skip


def _section(ax, s: np.ndarray, x: np.ndarray, y: np.ndarray, d: HubDesign, offset: float = 0.0) -> None:
    """Dies, with the top die ``offset`` [m] above closed, and the gap between them inside and
    outside the parting line, along the line (x(s), y(s)) [m], drawn in mm against s. With an
    offset, the billet and the closed top-die face are drawn too."""
    zt, zb = top_face_z(x, y, d, offset) * 1e3, bottom_face_z(x, y, d) * 1e3
    S = s * 1e3
    part = np.abs(s) <= d.parting_radius
    hatch = {"facecolor": "#d5d9dd", "edgecolor": "#9aa2a9", "lw": 0.0}
    ax.fill_between(S, d.z_back_bottom * 1e3, zb, hatch="///", **hatch)
    ax.fill_between(S, zt, (d.z_back_top + offset) * 1e3, hatch="\\\\\\", **hatch)
    if offset == 0.0:
        ax.fill_between(S, zb, zt, where=part, color="#e3a574", lw=0.0, label="part")
        ax.fill_between(S, zb, zt, where=~part, color="#f3dcc6", lw=0.0, label="flash land and gutter (gap)")
    else:
        r, (z0, z1) = d.billet_radius * 1e3, (v * 1e3 for v in billet_z(d))
        ax.fill_between([-r, r], z0, z1, color="#c87533", lw=0.0, label="billet")
        ax.plot(S, top_face_z(x, y, d) * 1e3, color="#4060a0", lw=0.8, ls="-.", label="top die face, closed")
    ax.plot(S, zb, "k", lw=0.9)
    ax.plot(S, zt, "k", lw=0.9)
    ax.axhline(0.0, color="0.35", lw=0.5, ls=":")
    ax.set_aspect("equal")
    ax.set_xlim(S[0], S[-1])
    ax.set_ylim(-32, 50 if offset else 33)
    ax.set_ylabel("z [mm]")


def draw_sections(out: str | Path = IMG_DIR / "hub_dies_section.png", d: HubDesign = DESIGN) -> Path:
    """Matplotlib drawing: plan view with the section lines, section A-A along a rib (y = 0),
    section B-B through the web between ribs (the 45 degree diagonal), both closed, a detail of
    the flash land and gutter, and section A-A at t = 0 with the billet; main dimensions [mm]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mm = 1e3
    t = d.tan_draft
    zwt, zwb, zl = d.z_web_top * mm, d.z_web_bottom * mm, d.z_land_top * mm
    rb, rp = 0.5 * d.boss_diameter * mm, d.parting_radius * mm
    g = [v * mm for v in d.gutter_radii]
    L = 0.5 * d.block_size * mm
    zr, zbt, zbb = zwt + d.rib_height * mm, zwt + d.boss_height_top * mm, zwb - d.boss_height_bottom * mm
    fig = plt.figure(figsize=(13.0, 20.0))
    gs = fig.add_gridspec(4, 2, height_ratios=[1.1, 0.8, 0.8, 1.0], hspace=0.22, wspace=0.15)

    # plan view
    ax = fig.add_subplot(gs[0, 0])
    xs = np.linspace(-L / mm, L / mm, 601)
    X, Y = np.meshgrid(xs, xs)
    im = ax.imshow(cavity_height(X, Y, d) * mm, origin="lower", extent=[-L, L, -L, L], cmap="copper_r", vmin=0)
    fig.colorbar(im, ax=ax, shrink=0.8, label="gap between the closed dies [mm]")
    for rr in (rp, g[0]):
        ax.add_patch(plt.Circle((0, 0), rr, fill=False, lw=0.6, ls="--", color="w"))
    ax.plot([-L, L], [0, 0], "b-.", lw=0.8)
    ax.plot([-L, L], [-L, L], "b-.", lw=0.8)
    for lab, (px, py) in {"A": (L - 6, 2.5), "B": (L - 9, L - 4)}.items():
        ax.text(px, py, lab, color="b", fontsize=11, weight="bold")
        ax.text(-px, -py - (6 if lab == "A" else 0), lab, color="b", fontsize=11, weight="bold")
    ax.text(-L + 2, L - 6, "dashed: parting line, land edge", color="w", fontsize=7.5)
    ax.set_title("plan view (cavity height) and section lines")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")

    # detail of the web edge, land and gutter
    ax = fig.add_subplot(gs[0, 1])
    s = np.linspace(32e-3, L / mm, 1500)
    _section(ax, s, s, np.zeros_like(s), d)
    ax.set_xlim(32, 60)
    ax.set_ylim(-6, 10)
    ax.set_title("detail C: web edge, flash land and gutter (dies closed)")
    _dim(ax, (rp, -3.2), (g[0], -3.2), f"land {d.land_width * mm:g}", (0, -0.8))
    _dim(ax, (36.2, zwb), (36.2, zwt), f"web {d.web_thickness * mm:g}", (-0.9, 0), rot=90)
    _dim(ax, (43.0, 0.0), (43.0, zl), f"{d.flash_gap * mm:g}", (-0.9, 0))
    _dim(ax, (g[1] + 1.5, 0.0), (g[1] + 1.5, zl + d.gutter_depth * mm), f"{(d.flash_gap + d.gutter_depth) * mm:g}",
         (0.9, 0), rot=90)  # fmt: skip
    _dim(ax, (g[0], 8.0), (g[3], 8.0), f"gutter r = {g[0]:g} to {g[3]:g}", (0, 0.8))
    ax.annotate(f"web edge, {d.draft_deg:g}° draft, at r = {rp:g}", xy=(rp - 0.07, zwt - 0.6), xytext=(33, 6.5),
                fontsize=7.5, arrowprops={"arrowstyle": "->", "lw": 0.6})  # fmt: skip
    ax.annotate(f"{d.gutter_wall_deg:g}° gutter walls", xy=(g[0] + 2.0, zl + 2.0), xytext=(48.5, -5.2), fontsize=7.5,
                arrowprops={"arrowstyle": "->", "lw": 0.6})  # fmt: skip
    ax.text(33, -5.5, "z = 0: bottom die parting plane", fontsize=7.5)
    ax.set_xlabel("r [mm]")

    # section A-A through the ribs (y = 0), closed
    ax = fig.add_subplot(gs[1, :])
    s = np.linspace(-L / mm, L / mm, 4001)
    _section(ax, s, s, np.zeros_like(s), d)
    ax.set_title("section A-A (y = 0): through the boss and two ribs, dies closed")
    _dim(ax, (-rp, -27), (rp, -27), f"parting line Ø{d.parting_diameter * mm:g}", (0, -1.9))
    _dim(ax, (-rb, zbt + 4), (rb, zbt + 4), f"boss Ø{d.boss_diameter * mm:g} at the root", (0, 1.9))
    _dim(ax, (0, -14), (d.rib_end_radius * mm, -14), f"rib end R{d.rib_end_radius * mm:g} at the root", (0, -1.9))
    _dim(ax, (-15.5, zwt), (-15.5, zbt), f"{d.boss_height_top * mm:g}", (-1.9, 0), rot=90)
    _dim(ax, (-15.5, zwb), (-15.5, zbb), f"{d.boss_height_bottom * mm:g}", (-1.9, 0), rot=90)
    _dim(ax, (29, zwt), (29, zr), f"rib {d.rib_height * mm:g}", (-2.2, 0), rot=90)
    _dim(ax, (-L + 3, 0), (-L + 3, d.z_back_bottom * mm), f"block {d.block_thickness * mm:g}", (1.9, 0), rot=90)
    _dim(ax, (-L + 3, zl), (-L + 3, d.z_back_top * mm), f"block {d.block_thickness * mm:g}", (1.9, 0), rot=90)
    ax.annotate(f"{d.draft_deg:g}° draft on boss, rib and rib-end walls;\n{d.chamfer * mm:g} mm x 45° root chamfers",
                xy=(d.rib_end_radius * mm - 0.6, zwt + 4.0), xytext=(36.0, 20.0), fontsize=7.5,
                arrowprops={"arrowstyle": "->", "lw": 0.6})  # fmt: skip
    ax.text(-52, -22, "bottom die (fixed)", fontsize=8)
    ax.text(-52, 25, "top die (closed)", fontsize=8)
    ax.legend(loc="lower right", fontsize=7.5, framealpha=0.9)
    ax.set_xlabel("x [mm]")

    # section B-B through the web between the ribs (diagonal), closed
    ax = fig.add_subplot(gs[2, :])
    c45 = math.sqrt(0.5)
    s = np.linspace(-L / mm / c45, L / mm / c45, 4001)
    _section(ax, s, s * c45, s * c45, d)
    ax.set_title("section B-B (x = y): through the boss and the web between the ribs, dies closed")
    _dim(ax, (-rb + d.boss_height_top * t * mm, zbt + 4), (rb - d.boss_height_top * t * mm, zbt + 4),
         f"boss top Ø{(d.boss_diameter - 2 * d.boss_height_top * t) * mm:.2f}", (0, 1.9))  # fmt: skip
    rbe = rb - d.boss_height_bottom * t * mm
    _dim(ax, (-rbe, zbb - 3), (rbe, zbb - 3), f"bottom boss end Ø{2 * rbe:.2f}", (0, -1.9))
    _dim(ax, (-g[3], 24), (g[3], 24), f"gutter outer Ø{2 * g[3]:g}", (0, 1.9))
    _dim(ax, (-g[0], -20), (g[0], -20), f"land outer Ø{2 * g[0]:g}", (0, -1.9))
    _dim(ax, (-rb - 3, zwt), (-rb - 3, zbt), f"{(zbt - zwt):g}", (-1.9, 0), rot=90)
    ax.set_xlabel("distance from the axis along the diagonal [mm]")

    # section A-A at t = 0 with the billet
    ax = fig.add_subplot(gs[3, :])
    s = np.linspace(-L / mm, L / mm, 4001)
    _section(ax, s, s, np.zeros_like(s), d, offset=d.stroke)
    z0, z1 = (v * mm for v in billet_z(d))
    rB = d.billet_radius * mm
    ax.set_title(f"section A-A at t = 0: top die {d.stroke * mm:.3f} mm above closed, billet on the web floor")
    _dim(ax, (-rB, z0 - 4), (rB, z0 - 4), f"billet Ø{2 * rB:g}", (0, -1.9))
    _dim(ax, (rB + 3, z0), (rB + 3, z1), f"{d.billet_height * mm:g}", (1.9, 0), rot=90)
    _dim(ax, (-rB - 3, z1), (-rB - 3, zwt + d.stroke * mm), f"clearance {(zwt + d.stroke * mm - z1):.3f}", (0.0, 3.2))
    _dim(ax, (-44, zl), (-44, zl + d.stroke * mm), f"stroke {d.stroke * mm:.3f}", (-2.0, 0), rot=90)
    ax.text(-52, -22, "bottom die (fixed)", fontsize=8)
    ax.text(-52, 42, f"top die, moving down at {d.speed * mm:g} mm/s for {d.duration:g} s", fontsize=8)
    ax.legend(loc="lower right", fontsize=7.5, framealpha=0.9)
    ax.set_xlabel("x [mm]")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return out
